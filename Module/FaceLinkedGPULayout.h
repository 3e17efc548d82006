// FaceLinkedGPULayout.h: the GPU record layout of the face-linked structure,
// mirrored field by field in Rendering/shaders/vtkFaceLinkedStructureFS.glsl
// (the names below are the shader's) and read the same way by GPUStructure's
// accessors below (the float twin, FaceLinkedFloatTracer, uses them). All
// buffers are texture buffers (samplerBuffer / usamplerBuffer, texelFetch).
// Coordinates are float32 in the structure's local frame (world minus
// FaceLinkedStructure::Origin).
//
// Per face f, always (24 bytes):
//   uFacePlanes    RGBA32F   (n.x, n.y, n.z, d)     plane towards the front cell;
//                            for a fanned face (the front word's fanned bit)
//                            instead its fan's centre (x, y, z, 0): a fan
//                            needs no plane; with fan records, w says
//                            where its records are (uFanRecords below)
//   uFaceLinks     RG32UI    (front word, back word): each word is a link
//                  (the next face of the cell on that side, LinkBits bits;
//                  LinkNone on the back of a boundary face) and three flag
//                  bits above it. Both words hold, at the same bits, the
//                  side the linked face has that cell on (the paper's phi
//                  and beta) and whether that cell is non-convex, so the
//                  walk's TRAVERSEFACES step reads one word. The front word
//                  adds "fanned", the back word "winding along the normal".
//                  Cost: faces are limited to 2^29 - 1 (GL's texture buffers
//                  stop far below: 2^27 texels on llvmpipe). Gain: 8 bytes
//                  per face against a separate flags word and vertex offset.
// Per face, only where faces have different vertex counts (4 bytes):
//   uVertexOffsets R32UI     first vertex reference of face f, F + 1 entries
//                  (the last is the end). A grid whose faces all have n
//                  vertices (hexahedra: 4; tetrahedra: 3) uploads none: face
//                  f's references are n f .. n f + n (FL_FACE_SIZE n, a
//                  shader #define). Gain: 4 bytes per face on such grids.
// Per vertex reference (2 or 4 bytes) and per point (16 bytes), for the
// polygon tests (ties, non-convex cells, boundary entry), fans and point
// scalars; with cell scalars only for the faces that need a polygon test
// (PackForGPU):
//   uVertexIds     R16UI or R32UI: reference k is texel k; where the
//                  references exceed GL_MAX_TEXTURE_BUFFER_SIZE, the same
//                  bytes as RGBA16UI or RGBA32UI: reference k is component
//                  k % 4 of texel k / 4 (the mapper's FL_IDS_PER_TEXEL, 1 or
//                  4; the list is padded to a multiple of 4). On llvmpipe a
//                  fetch gathers the whole texel, so one id per texel is
//                  cheaper where it fits. 16-bit ids are brick-local,
//                  as the paper's: the references go in bricks of
//                  2^BrickShift (FL_BRICK_SHIFT), and reference k's point is
//                  uBrickBases[k >> BrickShift] + its id; one brick (shift
//                  31) has base 0 and no table. The bricks are
//                  the largest power of two (at least 2^8 references) for
//                  which every brick's points lie within BrickSpan ids of
//                  its lowest: numberings with locality, such as a block's
//                  lattice order or a renumbered OpenFOAM mesh. Where none
//                  fits, the ids stay 32-bit global ids (BrickShift 0, no
//                  bases). Points are not duplicated per brick, so every
//                  reference to a point reads the same coordinates, which
//                  the watertight edge order (Watertight.h) compares. Gain:
//                  2 bytes per reference (8 per hexahedral
//                  face). Cost: a fetch from a small table per vertex, and
//                  4 bytes per brick.
//   uBrickBases    R32UI     per brick, its lowest point id
//   uPoints        RGBA32F   (x, y, z, point scalar or 0): only the points
//                  the faces name, in the input's order, or where that has
//                  too little locality for 16-bit ids, in the order the faces
//                  first name them (PointIds maps them back to the input)
// Per vertex reference of a fanned face, only where the mapper's
// MaximumFanRecordBytes allows (16 bytes; AddFanRecords):
//   uFanRecords    RGBA32F   a copy of the uPoints texel of each of the
//                  fanned faces' references, face after face, so that the
//                  walk's fan test (CrossFanAhead, its most frequent loop)
//                  fetches one texel per vertex instead of an id and a point,
//                  and no offsets: the fanned face's plane record then holds
//                  in its w, as float bits, FanRecordBias + (first record <<
//                  FanCountBits | vertex count - 3) (FL_FAN_RECORDS,
//                  FL_FAN_COUNT_BITS). The bias keeps the bits a normal
//                  float (no denormal a GPU might flush). On llvmpipe every
//                  fetch is a call that gathers 8 pixels' texels: the flange's
//                  frames took 7 to 18 % less time (docs/gpu.md). Cost: 16
//                  bytes per fanned reference (the flange 48.6 to 80.3 bytes
//                  per face). The edge order needs no ids (Watertight.h), so
//                  none are fetched there. The float twin reads the same
//                  points through the ids.
// Per face, only for cell scalars (8 bytes):
//   uFaceCellValues RG32F    (front cell's value, back cell's value)
// Boundary BVH, per node (32 bytes) and per boundary face (4 bytes):
//   uBVHNodes      RGBA32F x 2  (lo.xyz, first), (hi.xyz, count): a leaf has
//                  count > 0 faces at uBVHFaces[first ..]; an inner node has
//                  count = 0, its left child next to it and its right child
//                  at first. Indices are stored as floats: exact below 2^24.
//   uBVHFaces      R32UI     face id
//
// The paper packs a face into 30 bytes (table 1: 20-bit links, four 16-bit
// vertex ids, a float plane). Here a hexahedral face with point scalars
// takes 32 (plane 16, links 8, ids 8) plus its share of the points (16
// bytes each, about a third of a point per face) and of the BVH; faces
// with any number of vertices add their offset.
#ifndef FaceLinkedGPULayout_h
#define FaceLinkedGPULayout_h

#include "FaceLinkedStructure.h"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace facelinked
{

struct GPUFacePlane
{
  float Nx, Ny, Nz, D;
};
struct GPUFaceLinks
{
  std::uint32_t Front, Back; ///< link in the low LinkBits bits, flags above
};

/// The link words' bits (the shaders get them as FL_... defines).
inline constexpr int LinkBits = 29;
inline constexpr std::uint32_t LinkMask = (1u << LinkBits) - 1u;
/// The link of the back word of a boundary face.
inline constexpr std::uint32_t LinkNone = LinkMask;
/// In both words: the linked face has the cell on its front side.
inline constexpr std::uint32_t LinkSideIsFront = 1u << 29;
/// In both words: the cell on this side of the face is not convex.
inline constexpr std::uint32_t LinkCellNonConvex = 1u << 30;
/// In the front word: the face is fanned. In the back word: its stored
/// winding is along its normal.
inline constexpr std::uint32_t LinkFanned = 1u << 31;
inline constexpr std::uint32_t LinkWindingAlongNormal = 1u << 31;
/// 16-bit ids reach this many points above their brick's base.
inline constexpr std::uint32_t BrickSpan = 1u << 16;
struct GPUPoint
{
  float X, Y, Z, Scalar;
};
struct GPUBVHNode
{
  float LoX, LoY, LoZ, First;
  float HiX, HiY, HiZ, Count;
};

/// The ray state the mapper keeps between its resumable passes: per pixel,
/// RayStateLayers RGBA32UI texels, the layers of one 3D texture (floats as
/// their bits). vtkFaceLinkedVolumeMapperFS.glsl's StoreRayState writes
/// them:
///   layer 0  accumulated premultiplied RGBA
///   layer 1  stage word, tEnd, lastEntry, prevT
///   layer 2  reentryT, and within a walk: t, tLow, the run's entry t
///   layer 3  prevFace, reentryFace, and within a walk: entry face, back face
///   layer 4  crossings, run, back t, entry scalar
///   layer 5  whether the ray was moved off the boundary (1, else 0;
///            Walker::MoveBy), and the offset of its origin (x, y, z)
/// The stage word: a RayStage in its low 4 bits, the flags below above them.
inline constexpr int RayStateLayers = 6;
enum RayStage : std::uint32_t
{
  RayBetweenRuns = 1, ///< suspended before the next entry is looked for
  RayInWalk = 2,      ///< suspended between two cells of a walk
  RayDone = 3,        ///< layer 0 is the ray's colour
  RayGivenUp = 4,     ///< the walk could not complete it (drawn magenta)
  RayOverBudget = 5,  ///< no pass could complete it within the loop budget
};
inline constexpr std::uint32_t RayStageMask = 15u;
inline constexpr std::uint32_t RayEntrySideIsFront = 1u << 4;
inline constexpr std::uint32_t RayBackSideIsFront = 1u << 5;
inline constexpr std::uint32_t RayHaveEntryScalar = 1u << 6;
/// Bits 8-11: passes in a row in which the ray reached no checkpoint. The
/// driver's loop count is shared by a group of pixels, so a ray whose group
/// spent it elsewhere may get further once its neighbours are done; after
/// RayMaxStalls such passes it is given up (RayOverBudget).
inline constexpr int RayStallShift = 8;
inline constexpr std::uint32_t RayStallMask = 15u << RayStallShift;
inline constexpr int RayMaxStalls = 3;
/// The ray's first entry came from the rasterized entries (counted).
inline constexpr std::uint32_t RayEnteredByHint = 1u << 12;

static_assert(sizeof(GPUFacePlane) == 16, "one RGBA32F texel");
static_assert(sizeof(GPUFaceLinks) == 8, "one RG32UI texel");
static_assert(offsetof(GPUFaceLinks, Back) == 4, "y channel");
static_assert(sizeof(GPUPoint) == 16, "one RGBA32F texel");
static_assert(sizeof(GPUBVHNode) == 32, "two RGBA32F texels");

/// The packed arrays, ready for upload.
struct GPUStructure
{
  std::vector<GPUFacePlane> Planes; ///< F
  std::vector<GPUFaceLinks> Links;  ///< F
  /// F + 1, or empty where every face has FaceSize vertices (FaceSize is
  /// 0 when they differ).
  std::vector<std::uint32_t> VertexOffsets;
  std::uint32_t FaceSize = 0;
  /// One of the two, padded to a multiple of 4: brick-local 16-bit ids
  /// (BrickShift > 0) or global 32-bit ones.
  std::vector<std::uint16_t> VertexIds16;
  std::vector<std::uint32_t> VertexIds32;
  std::uint32_t BrickShift = 0;
  std::vector<std::uint32_t> BrickBases;
  std::vector<GPUPoint> Points;
  /// The input's id of each of Points (kept on the CPU, for point scalars).
  std::vector<std::int64_t> PointIds;
  std::vector<GPUBVHNode> BVHNodes;
  std::vector<std::uint32_t> BVHFaces;
  std::uint32_t MaxFacesPerCell = 0;
  /// Fan records (AddFanRecords): per fanned face reference, the index of
  /// its point in Points, face after face; empty where there are none.
  /// FanCountBits: the bits of the vertex count in a fanned face's plane w.
  std::vector<std::uint32_t> FanRecordPoints;
  std::uint32_t FanCountBits = 0;
  /// Added to a fanned plane's encoded w so that its bits are a normal
  /// float (2^-126 and up): the first exponent above the denormals.
  static constexpr std::uint32_t FanRecordBias = 1u << 23;
  /// The encoded value (before the bias) stays below 2^30: the biased bits
  /// are then a finite float below 4.
  static constexpr std::uint32_t FanRecordCodeLimit = 1u << 30;

  /// Bytes of the arrays that are always uploaded, per face.
  static constexpr std::size_t FaceBytes = sizeof(GPUFacePlane) + sizeof(GPUFaceLinks);
  std::size_t Bytes() const;
  /// The layout's #defines for the shader (FL_FACE_SIZE, FL_BRICK_SHIFT,
  /// and FL_HAS_FANS and FL_HAS_NON_CONVEX: whether any face is fanned, any
  /// cell non-convex): compiled in rather than uniforms, because llvmpipe
  /// runs both sides of a branch, so that a uniform choice between a fetch
  /// and none still paid the fetch (the flange's frames were 25 % slower),
  /// and a mesh without fans paid for the fan tests of every face visit.
  /// FL_PLANAR_LOOP (1 where at most PlanarLoopMaxFannedShare of the faces
  /// are fanned, and some are): the walk's common crossings run first in a
  /// loop compiled without fan tests, left for the loop with them where a
  /// pixel's cell has a fanned face (vtkFaceLinkedWalkFS.glsl:
  /// CommonCrossings). A schedule, not a rule: the pictures are the same.
  std::string ShaderDefines() const;
  /// Measured with the shader's instruction count (docs/gpu.md): squareBend
  /// (0.4 % of its faces fanned) 14 % fewer with the planar loop, the
  /// flange (47.6 %) 1.3 % more.
  static constexpr double PlanarLoopMaxFannedShare = 0.05;

  // The records read as the shader reads them (vtkFaceLinkedStructureFS.glsl).
  FaceId FrontLink(std::size_t f) const { return Links[f].Front & LinkMask; }
  FaceId BackLink(std::size_t f) const
  {
    const std::uint32_t l = Links[f].Back & LinkMask;
    return l == LinkNone ? NoFace : l;
  }
  bool IsBoundary(std::size_t f) const { return (Links[f].Back & LinkMask) == LinkNone; }
  /// The face's flags as FlagBits (FaceLinkedStructure::Flags).
  std::uint32_t Flags(std::size_t f) const;
  std::uint32_t VertexBegin(std::size_t f) const
  {
    return VertexOffsets.empty() ? FaceSize * static_cast<std::uint32_t>(f) : VertexOffsets[f];
  }
  std::uint32_t VertexEnd(std::size_t f) const { return VertexBegin(f + 1); }
  /// The base of reference k's brick: 0 for one brick (shift 31, no table).
  std::uint32_t BrickBase(std::size_t k) const { return BrickShift < 31 ? BrickBases[k >> BrickShift] : 0u; }
  std::uint32_t VertexPointId(std::size_t k) const
  {
    return BrickShift ? BrickBase(k) + VertexIds16[k] : VertexIds32[k];
  }
  /// A fanned face's first fan record and vertex count, decoded from its
  /// plane record's w as the shader decodes them (FanRecords only).
  std::uint32_t FanCode(std::size_t f) const;
  std::uint32_t FanRecordBegin(std::size_t f) const { return FanCode(f) >> FanCountBits; }
  std::uint32_t FanRecordCount(std::size_t f) const { return (FanCode(f) & ((1u << FanCountBits) - 1u)) + 3u; }
  bool FanRecords() const { return FanCountBits > 0; }
};

/// Adds the fan records (uFanRecords above) where they take at most
/// maxBytes and their indices fit the plane's w; returns whether it did.
/// Without them (maxBytes 0, or a mesh beyond that) the fan tests read ids
/// and points, as every other polygon loop does.
bool AddFanRecords(GPUStructure& g, std::size_t maxBytes);

/// The boundary faces as triangles, for the mapper's rasterized entries:
/// a fanned face's fan (its centre, each edge), a planar face's fan from its
/// first vertex, the triangles the shader's watertight entry test takes
/// (vtkFaceLinkedPolygonFS.glsl: CrossFan, CrossPlanarFace). Three xyz
/// points per triangle, in the records' frame, and each triangle's face.
void BoundaryTriangles(const GPUStructure& g, std::vector<float>& xyz, std::vector<std::uint32_t>& faces);

class FaceLinkedTracer;

/// Packs the structure (and the tracer's boundary BVH) for the GPU.
/// allPolygons: every face keeps its vertices (point scalars: mean value
/// coordinates on every face). Otherwise (cell scalars) only the faces that
/// may need a polygon test keep them: boundary faces, faces of non-convex
/// cells, faces coplanar with another face of their cell, and fanned faces
/// (their fans are their vertices); the others get an empty vertex range.
/// Either way only the points those faces use are uploaded, renumbered.
/// Returns false, and says why, when an index would not fit the
/// float-encoded BVH (2^24) or the links (2^29 faces).
bool PackForGPU(const FaceLinkedTracer& tracer, bool allPolygons, GPUStructure& out, std::string* why = nullptr);

} // namespace facelinked

#endif
