// FaceLinkedStructure.h: the face-centred grid representation of Muigg,
// Hadwiger and Doleisch ("A Flexible and Memory Efficient Data Structure for
// GPU-based Polyhedral Grid Raycasting", section 4.1), plus its builder
// (figure 5) and validator. Plain C++17 with GLM; no VTK.
//
// Per face the structure stores exactly the paper's topology:
//   - a plane equation n.(x - Origin) - d = 0, unit n pointing into the
//     cell in front of the face,
//   - a front link and a back link: the next face (in an arbitrary but
//     circular order) of the cell in front of / behind the face,
//   - two flags, phi (front link) and beta (back link): on which side of the
//     linked face that same cell lies, i.e. which of the linked face's links
//     continues the loop,
//   - the face's vertex ids (any number >= 3).
// Boundary faces have a cell in front only (the builder makes every face face
// the first cell that names it) and no back link. There are no cell records.
//
// Two per-face arrays go beyond the paper's topology: FrontCell and BackCell,
// the input cell ids on either side. They are attribution, not topology: the
// CPU tracer uses them to name the cells a ray crosses and to fetch cell
// scalars; a renderer that needs neither may drop them.
#ifndef FaceLinkedStructure_h
#define FaceLinkedStructure_h

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace facelinked
{

using FaceId = std::uint32_t;
/// A link that leads nowhere (the back link of a boundary face).
inline constexpr FaceId NoFace = 0xFFFFFFFFu;
/// The cell id stored in BackCell of a boundary face.
inline constexpr std::int64_t NoCell = -1;

/// The paper's "F" / "B": on which side of a face a cell lies.
enum class Side : std::uint8_t
{
  Back = 0,
  Front = 1
};

inline Side Opposite(Side s)
{
  return s == Side::Front ? Side::Back : Side::Front;
}

/// Bits of FaceLinkedStructure::Flags.
enum FlagBits : std::uint8_t
{
  PhiIsFront = 1u << 0,  ///< phi: the front link's face has this cell in front
  BetaIsFront = 1u << 1, ///< beta: the back link's face has this cell in front
  /// Beyond the paper: the cell in front of / behind this face is not convex.
  /// The walk then tests the face polygons (a plane crossing need not be a
  /// face crossing in a non-convex cell). Set on every face of such a cell.
  FrontCellNonConvex = 1u << 2,
  BackCellNonConvex = 1u << 3,
  /// The face's stored vertex order winds counter-clockwise about its plane
  /// normal (its Newell normal points into the front cell). Fans and mean
  /// value coordinates orient their triangles by it.
  WindingAlongNormal = 1u << 4,
  /// The face is intersected as a fan of triangles around its vertex
  /// average: its non-planarity exceeds FanNonPlanarity
  /// (FaceLinkedConstants.h).
  Fanned = 1u << 5,
};

/// One cell's faces: what a CellSource hands the builder.
struct CellBuffer
{
  std::vector<std::int64_t> FaceOffsets{ 0 }; ///< faces+1 entries into Vertices
  std::vector<std::int64_t> Vertices;

  void Clear()
  {
    FaceOffsets.assign(1, 0);
    Vertices.clear();
  }
  void AddFace(const std::int64_t* ids, std::int64_t n)
  {
    Vertices.insert(Vertices.end(), ids, ids + n);
    FaceOffsets.push_back(static_cast<std::int64_t>(Vertices.size()));
  }
  std::int64_t NumberOfFaces() const { return static_cast<std::int64_t>(FaceOffsets.size()) - 1; }
};

/// The builder's input: cells, each a list of faces, each a list of point
/// ids, handed out one cell at a time. The builder asks for every cell
/// twice and from several threads at once, so the input is never copied:
/// vtkFaceLinkedGrid serves cells straight from a vtkUnstructuredGrid.
class CellSource
{
public:
  virtual ~CellSource() = default;
  virtual std::int64_t NumberOfCells() const = 0;
  /// The caller's id of cell c (what FrontCell / BackCell store).
  virtual std::int64_t CellId(std::int64_t c) const = 0;
  /// Cell c's faces into out (cleared first). Called concurrently from
  /// several threads with different buffers: must not modify shared state.
  virtual void GetCell(std::int64_t c, CellBuffer& out) const = 0;

  const double* Points = nullptr; ///< xyz triples
  std::int64_t NumberOfPoints = 0;
};

/// Cells given by their faces, held in memory: the source the core's tests
/// and small callers fill directly.
struct CellFaces : CellSource
{
  std::vector<std::int64_t> CellIds;         ///< id of each cell in the caller's grid
  std::vector<std::int64_t> CellFaceOffsets; ///< size cells+1, into FaceOffsets
  std::vector<std::int64_t> FaceOffsets;     ///< size faces+1, into FaceVertices
  std::vector<std::int64_t> FaceVertices;

  void Clear();
  /// Starts a new cell; add its faces with AddFace, then call EndCell.
  void BeginCell(std::int64_t cellId);
  void AddFace(const std::int64_t* ids, std::int64_t n);
  void EndCell();
  std::int64_t NumberOfCells() const override
  {
    return CellFaceOffsets.empty() ? 0 : static_cast<std::int64_t>(CellFaceOffsets.size()) - 1;
  }
  std::int64_t CellId(std::int64_t c) const override { return CellIds[static_cast<std::size_t>(c)]; }
  void GetCell(std::int64_t c, CellBuffer& out) const override;
};

/// Counts and measures reported after a build.
struct Statistics
{
  std::int64_t Cells = 0;         ///< cells in the structure
  std::int64_t SkippedCells = 0;  ///< cells refused by the builder (see Messages)
  std::int64_t Faces = 0;
  std::int64_t BoundaryFaces = 0;
  std::int64_t MinFacesPerCell = 0;
  double AverageFacesPerCell = 0.0;
  std::int64_t MaxFacesPerCell = 0;
  std::int64_t MaxVerticesPerFace = 0;
  /// Largest distance of a face vertex from the face's plane, divided by the
  /// face's diameter (0 for planar faces).
  double MaxFaceNonPlanarity = 0.0;
  /// Faces whose non-planarity exceeds FanNonPlanarity: crossed as fans of
  /// triangles around their vertex average (FlagBits::Fanned).
  std::int64_t FannedFaces = 0;
  /// Cells with a vertex more than 2e-6 cell diameters (plus what the face's
  /// own warp explains) behind one of the cell's face planes. The tracer
  /// handles them with polygon tests (see FrontCellNonConvex).
  std::int64_t NonConvexCells = 0;
  /// Faces named by more than two cells (non-manifold input). The cell that
  /// names such a face a third time is skipped (and counted in SkippedCells).
  std::int64_t NonManifoldFaces = 0;
  /// Cells with the same points and faces as an earlier cell: skipped (and
  /// counted in SkippedCells).
  std::int64_t DuplicateCells = 0;
  /// Faces listed with fewer than 3 vertices (0, 1 or 2): no polygon, so
  /// dropped from their cell, each one warned about. (Faces that shrink
  /// below 3 vertices only because repeated vertices collapse, as in a wedge
  /// written as a hexahedron, are dropped without a word.)
  std::int64_t DegenerateFaces = 0;
  /// Cells that lie inside another part of the mesh without sharing a face
  /// with it (overset grids, appended blocks): found by FindOverlappingCells,
  /// not by the build itself.
  std::int64_t OverlappingCells = 0;
  /// Interior faces whose two cells lie on the same side (overlapping or
  /// folded cells); warned about, rays there are unreliable.
  std::int64_t OverlappingFaces = 0;
  /// Bytes per face of the topology arrays as stored (planes, links, flags,
  /// vertex offsets and ids; without the FrontCell/BackCell attribution).
  double BytesPerFace = 0.0;
  double BuildSeconds = 0.0;
};

/// The structure itself. Struct of arrays, indexed by face id.
struct FaceLinkedStructure
{
  /// Planes are stored relative to Origin (the centre of the grid's bounds)
  /// so that d stays small for grids far from the world origin; float32
  /// copies of them remain accurate.
  glm::dvec3 Origin{ 0.0 };
  /// Parts of the mesh overlap without sharing faces (the overlap check of
  /// FaceLinkedTracer found some): the walk then takes entries inside the
  /// last run too, so that rays draw the union of the parts.
  bool PartsOverlap = false;
  std::vector<glm::dvec4> Planes; ///< (n.x, n.y, n.z, d)
  std::vector<FaceId> FrontLink;
  std::vector<FaceId> BackLink;
  std::vector<std::uint8_t> Flags;
  std::vector<std::int64_t> VertexOffsets; ///< size faces+1
  std::vector<std::int64_t> VertexIds;
  std::vector<std::int64_t> FrontCell;
  std::vector<std::int64_t> BackCell;

  std::size_t NumberOfFaces() const { return FrontLink.size(); }
  bool IsBoundary(FaceId f) const { return BackLink[f] == NoFace; }
  FaceId Link(FaceId f, Side s) const { return s == Side::Front ? FrontLink[f] : BackLink[f]; }
  Side LinkFlag(FaceId f, Side s) const
  {
    const std::uint8_t bit = s == Side::Front ? PhiIsFront : BetaIsFront;
    return (Flags[f] & bit) ? Side::Front : Side::Back;
  }
  std::int64_t Cell(FaceId f, Side s) const { return s == Side::Front ? FrontCell[f] : BackCell[f]; }
  bool CellIsNonConvex(FaceId f, Side s) const
  {
    return (Flags[f] & (s == Side::Front ? FrontCellNonConvex : BackCellNonConvex)) != 0;
  }
  /// Plane oriented towards the cell on side s of face f.
  glm::dvec4 PlaneTowards(FaceId f, Side s) const
  {
    return s == Side::Front ? Planes[f] : -Planes[f];
  }
  /// The paper's TRAVERSEFACES step (figure 4): from face f of the cell on
  /// side s, the next face of that cell and the side of it the cell is on.
  void Next(FaceId& f, Side& s) const
  {
    const FaceId next = Link(f, s);
    s = LinkFlag(f, s);
    f = next;
  }
};

/// What the builder reports besides the structure.
struct BuildResult
{
  bool Ok = false;
  Statistics Stats;
  /// Errors that made the build fail (non-manifold faces, ...).
  std::vector<std::string> Errors;
  /// Problems that made the builder skip a cell (open face stream, NaN
  /// point, degenerate face), one line per cell, at most 20 kept.
  std::vector<std::string> Warnings;
};

/// Builds the structure with the paper's ADDFACE / ADDFACETOCELLLIST
/// (figure 5). Shared faces are matched by their vertex set (independent of
/// vertex order and starting vertex) through an open-addressing hash table
/// of 8-byte slots (face id and hash tag), so the build is linear in the
/// number of face-vertex references. The per-cell checks, the face hashes,
/// the planes and the convexity test run on every hardware thread
/// (Parallel.h); the matching itself is sequential, so face ids are in order
/// of first appearance, as in the paper, and it prefetches the slots of the
/// cells ahead (random slot reads were nearly all of its time).
/// Memory beyond the finished structure, while matching: the table (2.5 to 5
/// slots of 8 bytes per face), a hash (8 bytes) and a sign (1 byte) per cell
/// face, and 14 bytes per cell: 40 to 60 bytes per face for hexahedra, below
/// the structure's own 81. The input is read through `cells`, never copied.
/// `progress`, when given, is called with the fraction done (0..1) from the
/// calling thread.
BuildResult BuildFaceLinkedStructure(const CellSource& cells, FaceLinkedStructure& out,
  const std::function<void(double)>& progress = {});

/// Checks the structure's invariants: every cell loop closes and visits
/// exactly that cell's faces, every face is in at most two loops, the planes
/// face their front cells. Returns an empty string when all hold, else the
/// first violation.
std::string ValidateFaceLinkedStructure(const FaceLinkedStructure& s, const double* points);

} // namespace facelinked

#endif
