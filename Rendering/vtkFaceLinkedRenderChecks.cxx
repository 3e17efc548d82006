// vtkFaceLinkedRenderChecks.cxx: see the header.
#include "vtkFaceLinkedRenderChecks.h"

#include "vtkFaceLinkedTransferFunction.h"

#include "vtkCamera.h"
#include "vtkDataArray.h"
#include "vtkPiecewiseFunction.h"
#include "vtkVolumeProperty.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace vtkFaceLinkedRenderChecks
{

bool CheckProperty(vtkVolumeProperty* prop, Optics& out, std::string& error, std::string& warnings)
{
  out.UnitDistance = prop->GetScalarOpacityUnitDistance(0);
  if (!(out.UnitDistance > 0.0) || !std::isfinite(out.UnitDistance))
  {
    std::ostringstream msg;
    msg << "the volume property's ScalarOpacityUnitDistance is " << out.UnitDistance
        << "; it must be a positive length (the distance over which the opacity function's "
           "opacity accumulates)";
    error = msg.str();
    return false;
  }
  std::string dropped;
  out.Function = vtkFaceLinkedConvertTransferFunction(prop, &dropped);
  warnings += dropped;
  // What the property asks for beyond emission and absorption of a scalar:
  // not modelled, so said (the picture is the unshaded one).
  if (prop->GetShade(0))
  {
    warnings += "the volume property asks for shading (ShadeOn), which this renderer does not "
                "implement: the volume is drawn unshaded, by emission and absorption alone. ";
  }
  if (vtkPiecewiseFunction* gradient = prop->GetGradientOpacity(0))
  {
    // VTK's default function (and the one returned while
    // DisableGradientOpacity is on) is 1 everywhere: no effect.
    double node[4];
    bool constantOne = true;
    for (int i = 0; i < gradient->GetSize(); ++i)
    {
      gradient->GetNodeValue(i, node);
      constantOne = constantOne && node[1] == 1.0;
    }
    if (!constantOne)
    {
      warnings += "the volume property has a gradient opacity function, which this renderer does "
                  "not implement: the opacity depends on the scalar alone (DisableGradientOpacityOn "
                  "says so and silences this). ";
    }
  }
  const facelinked::TransferFunction& tf = out.Function;
  if (tf.OpacityX.empty())
  {
    error = "the volume property's scalar opacity function has no finite node";
    return false;
  }
  double lo = tf.OpacityX.front(), hi = tf.OpacityX.back();
  if (!tf.ColorX.empty())
  {
    lo = std::min(lo, tf.ColorX.front());
    hi = std::max(hi, tf.ColorX.back());
  }
  if (!tf.ColorTable.empty())
  {
    lo = std::min(lo, tf.TableLo);
    hi = std::max(hi, tf.TableHi);
  }
  out.Range[0] = lo;
  out.Range[1] = hi > lo ? hi : lo + 1.0;
  return true;
}

bool CheckCamera(vtkCamera* camera, std::string& error)
{
  double p[3], f[3], up[3], clip[2];
  camera->GetPosition(p);
  camera->GetFocalPoint(f);
  camera->GetViewUp(up);
  camera->GetClippingRange(clip);
  bool finite = true;
  for (int k = 0; k < 3; ++k)
  {
    finite = finite && std::isfinite(p[k]) && std::isfinite(f[k]) && std::isfinite(up[k]);
  }
  finite = finite && std::isfinite(clip[0]) && std::isfinite(clip[1]) &&
    std::isfinite(camera->GetViewAngle()) && std::isfinite(camera->GetParallelScale());
  std::ostringstream msg;
  if (!finite)
  {
    msg << "the camera is not finite (position " << p[0] << " " << p[1] << " " << p[2]
        << ", focal point " << f[0] << " " << f[1] << " " << f[2] << ", view up " << up[0] << " "
        << up[1] << " " << up[2] << ", clipping range " << clip[0] << " " << clip[1]
        << "): reset it (vtkRenderer::ResetCamera)";
  }
  else if (!(clip[1] > clip[0]) || (!camera->GetParallelProjection() && !(clip[0] > 0.0)))
  {
    msg << "the camera's clipping range " << clip[0] << " .. " << clip[1]
        << " is empty (it needs 0 < near < far): reset it (vtkRenderer::ResetCameraClippingRange)";
  }
  error = msg.str();
  return error.empty();
}

ScalarRange FiniteRange(vtkDataArray* a)
{
  ScalarRange r;
  r.Lo = std::numeric_limits<double>::infinity();
  r.Hi = -r.Lo;
  const vtkIdType n = a->GetNumberOfTuples();
  for (vtkIdType i = 0; i < n; ++i)
  {
    const double v = a->GetComponent(i, 0);
    if (std::isnan(v))
    {
      ++r.NaN;
    }
    else if (std::isinf(v))
    {
      ++r.Infinite;
    }
    else
    {
      ++r.Finite;
      r.Lo = std::min(r.Lo, v);
      r.Hi = std::max(r.Hi, v);
    }
  }
  if (r.Finite == 0)
  {
    r.Lo = r.Hi = 0.0;
  }
  return r;
}

std::string ScalarWarnings(const ScalarRange& r, vtkDataArray* a)
{
  const std::string name = a->GetName() ? std::string("'") + a->GetName() + "'" : "(unnamed)";
  std::ostringstream msg;
  if (r.Finite == 0)
  {
    msg << "the scalar array " << name << " has no finite value (" << r.NaN << " NaN, "
        << r.Infinite << " infinite): nothing is drawn. ";
  }
  else if (r.Infinite > 0)
  {
    msg << "the scalar array " << name << " has " << r.Infinite
        << " infinite values: they are drawn as NaN values are (transparent). ";
  }
  return msg.str();
}

} // namespace vtkFaceLinkedRenderChecks
