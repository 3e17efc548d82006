// vtkFaceLinkedTransferFunction.h: a vtkVolumeProperty's colour and
// scalar-opacity functions in the core's form (EmissionAbsorption.h), shared
// by the CPU reference and the GPU mapper's pre-integration nodes, so that
// both integrate the same function. Private to the module.
#ifndef vtkFaceLinkedTransferFunction_h
#define vtkFaceLinkedTransferFunction_h

#include "EmissionAbsorption.h"

#include <string>

class vtkVolumeProperty;

/// Piecewise-linear RGB colour and opacity with default midpoint/sharpness
/// are copied node for node (exact); anything else is tabulated densely
/// (4096 entries over the function's finite range). Nodes at a non-finite
/// scalar or with a non-finite value are left out; `dropped`, when given,
/// receives a sentence saying which function had how many.
facelinked::TransferFunction vtkFaceLinkedConvertTransferFunction(
  vtkVolumeProperty* prop, std::string* dropped = nullptr);

#endif
