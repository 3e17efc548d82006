// RenderModes.h: the interpolation and integration modes shared by the CPU
// reference renderer and the GPU mapper (their VTK setters use these values).
//
// Interpolation: how the scalar varies inside a cell.
//   CellConstant   cell scalars, constant per cell: every segment is exact
//   SegmentLinear  point scalars interpolated on the entry and exit faces
//                  (polygon mean value coordinates, barycentric on
//                  triangles), linear along the segment between them
//   MeanValue      point scalars interpolated inside the cell by Ju et al.'s
//                  3D mean value coordinates (the paper's choice), sampled
// Automatic picks CellConstant for cell scalars and SegmentLinear for point
// scalars (the benchmark in the README shows why).
//
// Integration: how a segment is composited.
//   PreIntegrated  exact for a scalar linear along the piece (partial
//                  pre-integration, PreIntegration.h). MeanValue samples the
//                  scalar every SampleDistance and pre-integrates the linear
//                  pieces between the samples.
//   Sampled        midpoint samples every SampleDistance (VTK's ray casters
//                  do this), composited as constant steps.
// Cell-constant segments are exact under either.
#ifndef RenderModes_h
#define RenderModes_h

#include <string>

namespace facelinked
{

enum InterpolationMode : int
{
  InterpolationAutomatic = 0,
  InterpolationCellConstant = 1,
  InterpolationSegmentLinear = 2,
  InterpolationMeanValue = 3
};

enum IntegrationMode : int
{
  IntegrationPreIntegrated = 0,
  IntegrationSampled = 1
};

/// The mode used for `requested` with point or cell scalars. A request the
/// scalars cannot meet (CellConstant with point scalars, a point mode with
/// cell scalars) falls back to the automatic choice and says why in
/// `warning` (empty otherwise).
inline InterpolationMode ResolveInterpolation(int requested, bool pointScalars, std::string& warning)
{
  warning.clear();
  const InterpolationMode automatic =
    pointScalars ? InterpolationSegmentLinear : InterpolationCellConstant;
  if (requested == InterpolationAutomatic)
  {
    return automatic;
  }
  if (requested == InterpolationCellConstant && pointScalars)
  {
    warning = "CellConstant interpolation needs cell scalars; the active scalars are point "
              "data, rendered SegmentLinear (convert them with vtkPointDataToCellData to use "
              "CellConstant)";
    return automatic;
  }
  if ((requested == InterpolationSegmentLinear || requested == InterpolationMeanValue) &&
    !pointScalars)
  {
    warning = std::string(requested == InterpolationMeanValue ? "MeanValue" : "SegmentLinear") +
      " interpolation needs point scalars; the active scalars are cell data, rendered "
      "CellConstant (convert them with vtkCellDataToPointData to interpolate)";
    return automatic;
  }
  return static_cast<InterpolationMode>(requested);
}

inline const char* InterpolationModeName(int m)
{
  switch (m)
  {
    case InterpolationCellConstant:
      return "CellConstant";
    case InterpolationSegmentLinear:
      return "SegmentLinear";
    case InterpolationMeanValue:
      return "MeanValue";
    default:
      return "Automatic";
  }
}

inline const char* IntegrationModeName(int m)
{
  return m == IntegrationSampled ? "Sampled" : "PreIntegrated";
}

} // namespace facelinked

#endif
