// FaceLinkedTraversal.h: CPU ray propagation through a FaceLinkedStructure
// (paper section 4.2, figure 6), in double precision. It is the reference the
// GPU shader is held against: same loop, same names.
//
// Beyond the paper:
//   - Non-convex meshes: a ray may leave through a boundary face and enter
//     again. Every entry is found by intersecting the ray with all boundary
//     faces (a BVH over them); the walk restarts at each entry past the last
//     exit.
//   - Rays are parametrised from their origin (x = o + t v) and every face
//     distance is computed from o, not from the last exit point, so rounding
//     does not accumulate along the ray (the paper's P <- P + s v).
//   - A ray never leaves a cell through the face it entered by (a grazing
//     entry face could otherwise win with s ~ 0 and bounce the ray back).
//   - Ties: faces whose exit distance lies within a tolerance of the
//     smallest (coplanar faces of one cell at a hanging node, rays through
//     edges and vertices) are decided by the face polygon: the face whose
//     polygon contains the exit point wins.
//   - Exit distances are clamped to the entry distance, so t never decreases.
//   - Non-convex cells (flagged by the builder): a plane crossing need not
//     be a face crossing, so the exit is the nearest crossing ahead whose
//     polygon holds the hit point. Convex cells keep the paper's rule.
//   - Every loop is bounded; a ray that cannot be completed reports why.
#ifndef FaceLinkedTraversal_h
#define FaceLinkedTraversal_h

#include "FaceLinkedStructure.h"

#include <glm/vec3.hpp>

#include <cstdint>
#include <memory>
#include <vector>

namespace facelinked
{

/// One cell crossed by a ray: t in ray-parameter units (world length when the
/// direction has unit length).
struct RaySegment
{
  std::int64_t Cell;
  double TEnter, TExit; ///< clipped to the traced range [tMin, tMax]
  FaceId EntryFace, ExitFace;
  /// Where the ray crosses EntryFace and ExitFace: equal to TEnter / TExit
  /// unless the segment was clipped (camera inside, far plane).
  double TEntryFace, TExitFace;
};

enum class TraceStatus
{
  Ok,
  InvalidRay,  ///< zero or non-finite direction, non-finite origin
  NoExitFace,  ///< a cell had no face the ray could leave through
  StepBound,   ///< more steps than the mesh can need: a cycle
};

const char* TraceStatusString(TraceStatus s);

class BoundaryBVH;

/// A cell that lies inside another part of the mesh without sharing a face
/// with it (FaceLinkedTracer::FindOverlappingCells).
struct CellOverlap
{
  std::int64_t Cell;   ///< the cell beside BoundaryFace
  FaceId BoundaryFace; ///< a boundary face of Cell whose inner side is covered twice
  std::int64_t Other;  ///< a cell of the other part covering that point, or NoCell
};

/// Thread-safe after construction: Trace is const and keeps no state.
class FaceLinkedTracer
{
public:
  /// The structure and points must outlive the tracer.
  FaceLinkedTracer(const FaceLinkedStructure& s, const double* points, std::int64_t numPoints);
  ~FaceLinkedTracer();
  FaceLinkedTracer(const FaceLinkedTracer&) = delete;
  FaceLinkedTracer& operator=(const FaceLinkedTracer&) = delete;

  /// Appends to `out` the segments of the ray o + t v, t in [tMin, tMax],
  /// in order of t. Segments of zero length are dropped. Points are in world
  /// coordinates.
  TraceStatus Trace(const glm::dvec3& origin, const glm::dvec3& direction, double tMin,
    double tMax, std::vector<RaySegment>& out) const;

  const FaceLinkedStructure& Structure() const { return S; }
  /// Point p in the structure's local frame (world minus Origin).
  glm::dvec3 LocalPoint(std::int64_t id) const { return LocalPoints[static_cast<std::size_t>(id)]; }
  /// Polygon of face f in the local frame, appended to poly.
  void FacePolygon(FaceId f, std::vector<glm::dvec3>& poly) const;
  /// Largest extent of the grid (the diagonal of its bounds).
  double Diagonal() const { return Diag; }
  /// Faces of the largest cell.
  std::int64_t MaxFacesPerCell() const { return MaxLoop; }
  /// Cells that lie inside another part of the mesh without sharing a face
  /// with it (overset grids, appended blocks, a cell placed inside another).
  /// Just inside each boundary face the winding number of the boundary
  /// surface (its faces as fans of triangles around their vertex average,
  /// crossed with the watertight test of Watertight.h) is counted along
  /// rays in two directions; where both give 2 or more, that point lies in
  /// two parts of the mesh. Rays through an edge or vertex of the surface
  /// are ambiguous and replaced by another direction, so a valid mesh
  /// reports nothing. Returns one entry per overlapping cell (at most
  /// `maxReports`) and their total count in `count`. Runs on every thread.
  std::vector<CellOverlap> FindOverlappingCells(std::int64_t& count, std::size_t maxReports = 20) const;

  /// The boundary BVH, flattened: per node 8 numbers (lo.xyz, first,
  /// hi.xyz, count; count = 0 for an inner node, whose left child follows it
  /// and whose right child is `first`), and the boundary faces of the leaves.
  void BVHArrays(std::vector<double>& nodes, std::vector<FaceId>& faces) const;

private:
  struct Entry
  {
    double T;
    FaceId Face;
  };
  /// A face of the current cell the ray could leave through.
  struct Candidate
  {
    FaceId Face;
    Side FaceSide; ///< the current cell's side of Face
    double T, Denom;
  };
  const Candidate* ConvexExit(const glm::dvec3& o, const glm::dvec3& v, double t, double minT,
    double tol, const std::vector<Candidate>& candidates, std::vector<glm::dvec3>& poly) const;
  const Candidate* NonConvexExit(const glm::dvec3& o, const glm::dvec3& v, double t, double tol,
    const std::vector<Candidate>& candidates, std::vector<glm::dvec3>& poly) const;
  void FindEntries(const glm::dvec3& o, const glm::dvec3& v, std::vector<Entry>& entries) const;
  /// Winding number of the boundary surface at p along direction d, or
  /// INT_MIN where the ray runs through an edge or vertex of it.
  int BoundaryWinding(const glm::dvec3& p, const glm::dvec3& d) const;
  /// Cells containing p, found by walking from every entry of the line
  /// through p along d that lies before p (overlaps only: slow).
  std::int64_t CellAt(const glm::dvec3& p, const glm::dvec3& d, std::int64_t besides) const;
  TraceStatus Walk(const glm::dvec3& o, const glm::dvec3& v, FaceId startFace, double tStart,
    double tMin, double tMax, double tol, std::int64_t& steps, double& tEnd,
    std::vector<RaySegment>& out) const;

  const FaceLinkedStructure& S;
  std::vector<glm::dvec3> LocalPoints;
  std::unique_ptr<BoundaryBVH> BVH;
  double Diag = 0.0;
  std::int64_t MaxCrossings = 0; ///< bound on cell crossings per ray
  std::int64_t MaxLoop = 0;      ///< faces of the largest cell
};

} // namespace facelinked

#endif
