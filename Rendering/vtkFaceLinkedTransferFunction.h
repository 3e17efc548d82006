// vtkFaceLinkedTransferFunction.h: a vtkVolumeProperty's colour and
// scalar-opacity functions in the core's form (EmissionAbsorption.h), shared
// by the CPU reference and the GPU mapper's pre-integration nodes, so that
// both integrate the same function. Private to the module.
#ifndef vtkFaceLinkedTransferFunction_h
#define vtkFaceLinkedTransferFunction_h

#include "EmissionAbsorption.h"

class vtkVolumeProperty;

/// Piecewise-linear RGB colour and opacity with default midpoint/sharpness
/// are copied node for node (exact); anything else is tabulated densely
/// (4096 entries over the function's range).
facelinked::TransferFunction vtkFaceLinkedConvertTransferFunction(vtkVolumeProperty* prop);

#endif
