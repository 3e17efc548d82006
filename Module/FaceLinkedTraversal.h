// FaceLinkedTraversal.h: CPU ray propagation through a FaceLinkedStructure
// (paper section 4.2, figure 6), in double precision: the walk of
// FaceLinkedWalk.h over the structure itself. It is the reference the GPU
// shader and the shader's float twin (FaceLinkedFloatTracer) are held
// against. FaceLinkedWalk.h lists the rules beyond the paper.
#ifndef FaceLinkedTraversal_h
#define FaceLinkedTraversal_h

#include "FaceLinkedStructure.h"
#include "FaceLinkedWalk.h"

#include <glm/vec3.hpp>

#include <cstdint>
#include <memory>
#include <vector>

namespace facelinked
{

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
  /// coordinates. `counters`, when given, add up what the walk did.
  TraceStatus Trace(const glm::dvec3& origin, const glm::dvec3& direction, double tMin,
    double tMax, std::vector<RaySegment>& out, WalkCounters* counters = nullptr) const;

  const FaceLinkedStructure& Structure() const { return S; }
  /// Point p in the structure's local frame (world minus Origin).
  glm::dvec3 LocalPoint(std::int64_t id) const { return LocalPoints[static_cast<std::size_t>(id)]; }
  /// Polygon of face f in the local frame, appended to poly.
  void FacePolygon(FaceId f, std::vector<glm::dvec3>& poly) const;
  /// The vertex average of face f, local frame: the centre of its fan.
  glm::dvec3 FanCentre(FaceId f) const;
  /// The point scalar (`values` by point id) where the ray o + t dir (local
  /// frame) crosses fanned face f nearest to tFace: barycentric on the fan
  /// triangle it crosses, the walk's geometry (FaceLinkedWalk.h).
  double FanValue(FaceId f, const glm::dvec3& o, const glm::dvec3& dir, double tFace,
    const std::vector<double>& values) const;
  /// Largest extent of the grid (the diagonal of its bounds).
  double Diagonal() const { return Diag; }
  /// Faces of the largest cell.
  std::int64_t MaxFacesPerCell() const { return MaxLoop; }
  /// Cell crossings a ray may take before it is given up.
  std::int64_t MaxCrossings() const { return MaxSteps; }
  /// The boundary BVH, flattened: per node 8 numbers (lo.xyz, first,
  /// hi.xyz, count; count = 0 for an inner node, whose left child follows it
  /// and whose right child is `first`), and the boundary faces of the leaves.
  void BVHArrays(std::vector<double>& nodes, std::vector<FaceId>& faces) const;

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

  /// The walk's view of the structure (FaceLinkedWalk.h), in double.
  class View;
  const View& GetView() const { return *TheView; }

private:
  /// Winding number of the boundary surface at p along direction d, or
  /// INT_MIN where the ray runs through an edge or vertex of it.
  int BoundaryWinding(const glm::dvec3& p, const glm::dvec3& d) const;
  /// A cell containing p other than `besides`, found by walking from every
  /// entry of the line through p along d that lies before p (overlaps only).
  std::int64_t CellAt(const glm::dvec3& p, const glm::dvec3& d, std::int64_t besides) const;

  const FaceLinkedStructure& S;
  std::vector<glm::dvec3> LocalPoints;
  std::unique_ptr<BoundaryBVH> BVH;
  std::unique_ptr<View> TheView;
  double Diag = 0.0;
  std::int64_t MaxSteps = 0; ///< bound on cell crossings per ray
  std::int64_t MaxLoop = 0;  ///< faces of the largest cell
};

} // namespace facelinked

#endif
