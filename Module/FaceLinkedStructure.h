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
};

/// Cells given by their faces: the builder's input. Every cell is a list of
/// faces, every face a list of point ids. Standard VTK cells are converted to
/// this form by the caller (vtkFaceLinkedGrid does it).
struct CellFaces
{
  const double* Points = nullptr; ///< xyz triples
  std::int64_t NumberOfPoints = 0;
  std::vector<std::int64_t> CellIds;         ///< id of each cell in the caller's grid
  std::vector<std::int64_t> CellFaceOffsets; ///< size cells+1, into FaceOffsets
  std::vector<std::int64_t> FaceOffsets;     ///< size faces+1, into FaceVertices
  std::vector<std::int64_t> FaceVertices;

  void Clear();
  /// Starts a new cell; add its faces with AddFace, then call EndCell.
  void BeginCell(std::int64_t cellId);
  void AddFace(const std::int64_t* ids, std::int64_t n);
  void EndCell();
  std::int64_t NumberOfCells() const
  {
    return CellFaceOffsets.empty() ? 0 : static_cast<std::int64_t>(CellFaceOffsets.size()) - 1;
  }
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
  /// Cells with a vertex more than 2e-6 cell diameters (plus what the face's
  /// own warp explains) behind one of the cell's face planes. The tracer
  /// handles them with polygon tests (see FrontCellNonConvex).
  std::int64_t NonConvexCells = 0;
  /// Faces named by more than two cells (non-manifold input).
  std::int64_t NonManifoldFaces = 0;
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
/// vertex order and starting vertex) through a hash table, so the build is
/// linear in the number of face-vertex references.
/// `progress`, when given, is called with the fraction done (0..1).
BuildResult BuildFaceLinkedStructure(const CellFaces& cells, FaceLinkedStructure& out,
  const std::function<void(double)>& progress = {});

/// Checks the structure's invariants: every cell loop closes and visits
/// exactly that cell's faces, every face is in at most two loops, the planes
/// face their front cells. Returns an empty string when all hold, else the
/// first violation.
std::string ValidateFaceLinkedStructure(const FaceLinkedStructure& s, const double* points);

} // namespace facelinked

#endif
