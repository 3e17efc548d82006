// vtkFaceLinkedRenderChecks.h: what the GPU mapper and the CPU reference
// both check before a render, in one place, so that bad input is refused or
// clamped the same way on both backends and named in the same words:
// the volume property (unit distance, non-finite transfer-function nodes),
// the camera (non-finite, empty clipping range) and the scalars (infinite
// values are drawn as NaN, i.e. transparent; no finite value at all is
// said). Private to the module.
#ifndef vtkFaceLinkedRenderChecks_h
#define vtkFaceLinkedRenderChecks_h

#include "EmissionAbsorption.h"

#include "vtkType.h"

#include <cmath>
#include <limits>
#include <string>

class vtkCamera;
class vtkDataArray;
class vtkVolumeProperty;

namespace vtkFaceLinkedRenderChecks
{

/// The volume property as both backends render it.
struct Optics
{
  facelinked::TransferFunction Function; ///< without non-finite nodes
  double UnitDistance = 1.0;
  /// The functions' node range (a single node value widened to [v, v + 1]).
  double Range[2] = { 0.0, 1.0 };
};

/// False with `error` set when the property cannot be rendered
/// (ScalarOpacityUnitDistance <= 0 or not finite, no finite opacity node);
/// non-finite nodes are dropped with a sentence in `warnings`.
bool CheckProperty(vtkVolumeProperty* prop, Optics& out, std::string& error, std::string& warnings);

/// False with `error` set when the camera is not finite or its clipping
/// range is empty (near >= far).
bool CheckCamera(vtkCamera* camera, std::string& error);

/// The finite range of a scalar array's first component.
struct ScalarRange
{
  double Lo = 0.0, Hi = 0.0;
  vtkIdType Infinite = 0, NaN = 0, Finite = 0;
};
ScalarRange FiniteRange(vtkDataArray* a);

/// A scalar value as both backends use it: infinite values become NaN
/// (transparent), as NaN values already are.
inline double Usable(double v)
{
  return std::isfinite(v) ? v : std::numeric_limits<double>::quiet_NaN();
}

/// A warning sentence about the array's infinite or missing values, or "".
std::string ScalarWarnings(const ScalarRange& r, vtkDataArray* a);

} // namespace vtkFaceLinkedRenderChecks

#endif
