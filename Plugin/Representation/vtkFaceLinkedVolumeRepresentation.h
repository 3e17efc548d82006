/**
 * @class   vtkFaceLinkedVolumeRepresentation
 * @brief   ParaView volume representation of unstructured grids through
 *          vtkFaceLinkedVolumeMapper, without tetrahedralization
 *
 * ParaView 5.11's vtkUnstructuredGridVolumeRepresentation runs every input
 * through vtkVolumeRepresentationPreprocessor, which always tetrahedralizes.
 * This subclass keeps its properties (so the server-manager XML can inherit
 * UnstructuredGridVolumeRepresentation's colour map, opacity function, unit
 * distance and array selection) but replaces its data handling: the input
 * grid is delivered to vtkFaceLinkedVolumeMapper as it is. Under MPI the
 * view redistributes it for ordered compositing (each boundary cell
 * assigned to exactly one rank) and IceT composites the pieces in
 * visibility order.
 */
#ifndef vtkFaceLinkedVolumeRepresentation_h
#define vtkFaceLinkedVolumeRepresentation_h

#include "FaceLinkedParaViewModule.h" // for export macro
#include "vtkUnstructuredGridVolumeRepresentation.h"

class vtkFaceLinkedVolumeMapper;
class vtkUnstructuredGrid;

class FACELINKEDPARAVIEW_EXPORT vtkFaceLinkedVolumeRepresentation
  : public vtkUnstructuredGridVolumeRepresentation
{
public:
  static vtkFaceLinkedVolumeRepresentation* New();
  vtkTypeMacro(vtkFaceLinkedVolumeRepresentation, vtkUnstructuredGridVolumeRepresentation);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /**
   * The shared "Volume Rendering Mode" property names VTK's tetrahedral
   * mappers; this representation always uses the face-linked mapper.
   */
  void SetActiveVolumeMapper(const char*) override;

  ///@{
  /**
   * Forwarded to vtkFaceLinkedVolumeMapper.
   */
  void SetSampleDistance(double d);
  void SetMaximumNumberOfCrossings(int n);
  void SetInterpolationMode(int mode);
  void SetIntegrationMode(int mode);
  void SetAutoAdjustSampleDistances(int on);
  void SetImageSampleDistance(double d);
  void SetMaximumImageSampleDistance(double d);
  ///@}

  int ProcessViewRequest(vtkInformationRequestKey* request, vtkInformation* inInfo,
    vtkInformation* outInfo) override;

protected:
  vtkFaceLinkedVolumeRepresentation();
  ~vtkFaceLinkedVolumeRepresentation() override;

  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

private:
  vtkFaceLinkedVolumeRepresentation(const vtkFaceLinkedVolumeRepresentation&) = delete;
  void operator=(const vtkFaceLinkedVolumeRepresentation&) = delete;

  vtkFaceLinkedVolumeMapper* FaceLinkedMapper;
  vtkUnstructuredGrid* Grid; ///< this rank's input, untouched
};

#endif
