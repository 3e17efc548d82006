// FaceLinkedConstants.h: the named constants of the walk and the optics, in
// one place for the C++ core and the shaders. The walk exists twice, as one
// template in two precisions (FaceLinkedWalk.h: double in the reference
// tracer, float in the GPU walk's CPU twin) and as its GLSL mirror
// (Rendering/shaders/vtkFaceLinkedWalkFS.glsl). The float values below are
// handed to the GLSL as #defines of the same names by ShaderDefines(), so
// the shader and its twin cannot drift.
#ifndef FaceLinkedConstants_h
#define FaceLinkedConstants_h

#include <cstdint>
#include <string>

namespace facelinked
{

/// Faces whose non-planarity (the largest distance of a vertex from the
/// face's Newell plane, over the face's diameter) exceeds this are
/// intersected as a fan of triangles around their vertex average (the
/// triangles OpenFOAM computes face areas and centres from) with the
/// watertight test of Watertight.h; flatter faces keep their plane. Both
/// cells of a face share its fan, so neighbouring cells cannot leave a crack
/// between them. The value is the double walk's Tie: a face kept planar
/// then passes through its vertices within the tolerance ties are decided
/// by, so that at a vertex its plane and the fans around it agree. At 1e-6,
/// planes 1e-7 off their vertices lost 1.1 % of the rays through boundary
/// vertices of the flange; the project's meshes have faces planar to 1e-14
/// or warped by more than 1e-9, so the lower value fans few more (flange:
/// 47.6 % of faces against 42.8 %). Entries through the boundary are
/// watertight for both kinds (FaceLinkedWalk.h) whatever this value.
inline constexpr double FanNonPlanarity = 1e-10;
/// A face's warp below this many units in the last place of its largest
/// input coordinate (over its diameter) is rounding of planar input, not a
/// warp: the planar faces of a mesh 1e6 from the origin measure up to 1e-9.
inline constexpr double FanRoundingUlps = 16;

/// The bits of a face's flags are FaceLinkedStructure.h's FlagBits; on the
/// GPU they ride in the link words (FaceLinkedGPULayout.h), whose bits the
/// shaders get as FL_LINK_... defines.

/// The default bound on the cell crossings of one GPU ray (and of the float
/// twin's): a ray that needs more is given up and drawn magenta.
/// vtkFaceLinkedVolumeMapper::SetMaximumNumberOfCrossings changes it; it is
/// never more than twice the number of faces plus 64 either way.
inline constexpr int DefaultMaximumCrossings = 16384;

/// Samples per cell segment at most, for sampled integration and mean value
/// interpolation: a very small SampleDistance is capped per segment to this
/// many steps, on the GPU and the CPU alike (a warning says so), so that a
/// step of 1e-7 of the diagonal cannot run for hours.
inline constexpr int MaxSamplesPerSegment = 512;

/// Compositing stops once a ray's opacity reaches this: the rest of it
/// changes a pixel by at most 1 - TerminationAlpha (0.1 %, a quarter of an
/// 8-bit step). One value for the GPU and the CPU reference.
inline constexpr double TerminationAlpha = 0.999;

/// The walk's tolerances, per precision. Tie: exit distances within
/// Tie * (diagonal + |origin|) / |direction| of the smallest are ties,
/// decided by the face polygons (coplanar faces of one cell at a hanging
/// node, rays through edges). PolygonMiss: a planar face's
/// polygon holds its crossing, at an exit, within this fraction of its
/// size. NonConvexBehind: there, a crossing this fraction of its face's size
/// behind the ray still counts (warped faces make neighbouring planes
/// disagree by a fraction of a face). StepBackSlack: a ray stepped back
/// into a cell may leave it by a segment outside the cell's planes up to
/// this fraction of the exit face's size (a ray through a vertex next to a
/// sliver face, 1e-5 of a face wide, crosses such a piece). BoxPad: the BVH's boxes are grown by
/// this fraction of their size (float boxes from double ones).
/// InsideBoundary: a cell entered by a tie over a boundary face holds its
/// segment's midpoint when that lies outside none of its boundary faces by
/// more than InsideBoundary * (diagonal + |origin|): a tenth of Tie, as a
/// ray that grazes the boundary outside it stays within Tie of it for long
/// (the snappy flange: 9.7e-7 outside at the midpoint in float, where Tie's
/// length is 2.2e-6), and rounding of the test is far below either.
template <typename Real>
struct WalkTolerances;

template <>
struct WalkTolerances<double>
{
  static constexpr double Tie = 1e-10;
  static constexpr double PolygonMiss = 1e-9;
  static constexpr double NonConvexBehind = 0.05;
  static constexpr double StepBackSlack = 1e-4;
  static constexpr double BoxPad = 1e-9;
  static constexpr double InsideBoundary = 1e-11;
};

template <>
struct WalkTolerances<float>
{
  static constexpr float Tie = 1e-5f;
  static constexpr float PolygonMiss = 1e-5f;
  static constexpr float NonConvexBehind = 0.05f;
  static constexpr float StepBackSlack = 1e-4f;
  static constexpr float BoxPad = 1e-5f;
  static constexpr float InsideBoundary = 1e-6f;
};

/// Bounded state of the walk, the same in every precision (the GPU cannot
/// keep lists). ZeroStepMemory: faces remembered as crossed since t last
/// advanced; none of them is crossed again at the same t (zero-length
/// steps could cycle where warped faces leave slivers). ZeroStepNudgeAfter /
/// ZeroStepNudge: after that many zero-length steps in a row, t moves on by
/// that many tolerances (a negligible length) to leave a cycle of three or
/// more cells around a point. Not sooner: a ray through a vertex that many
/// slivers share crosses many of them at one t without any cycle, and a
/// nudge there lengthens its chord (after 4 steps, the stability report's
/// Delaunay slivers had vertex rays 2e-9 of the diagonal long, twice its
/// bound; after 24, none).
inline constexpr int ZeroStepMemory = 8;
inline constexpr int ZeroStepNudgeAfter = 24;
inline constexpr int ZeroStepNudge = 8;

/// The #defines of the float constants for the shaders (one per line, the
/// C++ names prefixed FL_).
std::string ShaderDefines();

} // namespace facelinked

#endif
