// FaceLinkedFloatTracer.h: the GPU walk's twin on the CPU. It runs the walk
// of FaceLinkedWalk.h in float over the packed GPU records (GPUStructure),
// reading exactly what the shader reads, with the shader's tolerances
// (WalkTolerances<float>), so that the GPU's geometry can be tested ray by
// ray against the double-precision tracer: segments, cells and chords.
// Reachable from VTK as vtkFaceLinkedRayTracer::SetPrecisionToFloat().
#ifndef FaceLinkedFloatTracer_h
#define FaceLinkedFloatTracer_h

#include "FaceLinkedGPULayout.h"
#include "FaceLinkedTraversal.h"
#include "FaceLinkedWalk.h"

#include <glm/vec3.hpp>

#include <memory>
#include <vector>

namespace facelinked
{

class FaceLinkedFloatTracer
{
public:
  /// `reference` gives the cell ids of segments (the GPU needs none) and
  /// the frame; `packed` is what the GPU gets (PackForGPU of the same
  /// tracer). Both must outlive this tracer. maxCrossings: the GPU's bound.
  FaceLinkedFloatTracer(const FaceLinkedTracer& reference, const GPUStructure& packed,
    std::int64_t maxCrossings);
  ~FaceLinkedFloatTracer();

  /// As FaceLinkedTracer::Trace, in float: origin and direction are
  /// rounded to float in the local frame, as the GPU's pixel rays are.
  TraceStatus Trace(const glm::dvec3& originWorld, const glm::dvec3& direction, double tMin,
    double tMax, std::vector<RaySegment>& out, WalkCounters* counters = nullptr) const;

  class View;

private:
  const FaceLinkedTracer& Reference;
  std::unique_ptr<View> TheView;
};

} // namespace facelinked

#endif
