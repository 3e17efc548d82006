/**
 * @class   vtkFaceLinkedReferenceRenderer
 * @brief   CPU reference volume rendering of a polyhedral grid
 *
 * vtkFaceLinkedReferenceRenderer renders the emission-absorption image of an
 * unstructured grid as seen by a vtkRenderer's camera, with the colour and
 * scalar-opacity transfer functions of a vtkVolume's property, by tracing
 * every pixel's ray through the face-linked structure in double precision.
 * It is the accuracy reference of the face-linked GPU mapper.
 *
 * Optical model: the one of vtkVolumeProperty and VTK's GPU ray caster. The
 * opacity a read from the transfer function accumulates over the
 * ScalarOpacityUnitDistance u: a length L of constant a composites with
 * alpha = 1 - (1 - a)^(L/u). Colours are composited front to back with
 * premultiplied alpha; shading and gradient opacity are not applied.
 *
 * Interpolation and integration modes (RenderModes.h), as on
 * vtkFaceLinkedVolumeMapper: CellConstant (cell scalars, exact),
 * SegmentLinear (point scalars by mean value coordinates on the entry and
 * exit faces, linear along the segment) and MeanValue (Ju et al.'s 3D mean
 * value coordinates inside the cell, sampled every SampleDistance);
 * PreIntegrated (partial pre-integration, PreIntegration.h) or Sampled.
 * Automatic (default) is CellConstant for cell scalars and SegmentLinear
 * for point scalars. Sampled SegmentLinear cuts each segment at the transfer
 * functions' nodes and takes midpoint steps of at most SampleDistance
 * (EmissionAbsorption.h); Sampled MeanValue takes plain midpoint steps.
 * Component 0 of the selected array is used.
 *
 * The converged reference of the benchmark is MeanValue + Sampled with the
 * step halved until the image changes by less than a tolerance
 * (facelinked.scene.converged_reference).
 *
 * Rays run from the near to the far clipping plane of the camera, so a camera
 * inside the volume sees the cells in front of it. The volume's matrix
 * (vtkProp3D::GetMatrix) is honoured.
 *
 * The output is a float RGBA image (premultiplied colour, alpha) of the
 * requested size, array "RGBA". Pixels whose ray could not be completed are
 * set to magenta (1, 0, 1, 1) and counted (GetNumberOfIncompleteRays).
 *
 * @sa vtkFaceLinkedRayTracer vtkFaceLinkedGrid
 */
#ifndef vtkFaceLinkedReferenceRenderer_h
#define vtkFaceLinkedReferenceRenderer_h

#include "FaceLinkedVTKModule.h" // for export macro
#include "vtkObject.h"

#include <memory> // for std::unique_ptr
#include <string> // for std::string

class vtkFloatArray;
class vtkImageData;
class vtkPlaneCollection;
class vtkRenderer;
class vtkUnstructuredGrid;
class vtkVolume;

class FACELINKEDVTK_EXPORT vtkFaceLinkedReferenceRenderer : public vtkObject
{
public:
  static vtkFaceLinkedReferenceRenderer* New();
  vtkTypeMacro(vtkFaceLinkedReferenceRenderer, vtkObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  void SetInputData(vtkUnstructuredGrid* grid);
  vtkUnstructuredGrid* GetInput();

  ///@{
  /**
   * Which scalars to render, as in vtkAbstractMapper: VTK_SCALAR_MODE_DEFAULT
   * (active point scalars, else active cell scalars),
   * VTK_SCALAR_MODE_USE_POINT_DATA, VTK_SCALAR_MODE_USE_CELL_DATA,
   * VTK_SCALAR_MODE_USE_POINT_FIELD_DATA or VTK_SCALAR_MODE_USE_CELL_FIELD_DATA
   * (the last two with the array named by SelectScalarArray).
   */
  vtkSetMacro(ScalarMode, int);
  vtkGetMacro(ScalarMode, int);
  void SelectScalarArray(const char* name);
  const char* GetArrayName() const { return this->ArrayName.c_str(); }
  ///@}

  ///@{
  /**
   * Interpolation of the scalar inside cells (RenderModes.h): Automatic (0,
   * default), CellConstant (1), SegmentLinear (2), MeanValue (3). A mode the
   * active scalars cannot serve falls back to Automatic with a warning.
   */
  vtkSetClampMacro(InterpolationMode, int, 0, 3);
  vtkGetMacro(InterpolationMode, int);
  void SetInterpolationModeToAutomatic() { this->SetInterpolationMode(0); }
  void SetInterpolationModeToCellConstant() { this->SetInterpolationMode(1); }
  void SetInterpolationModeToSegmentLinear() { this->SetInterpolationMode(2); }
  void SetInterpolationModeToMeanValue() { this->SetInterpolationMode(3); }
  /// The mode the last Render used (Automatic resolved).
  vtkGetMacro(LastInterpolationMode, int);
  ///@}

  ///@{
  /**
   * Integration along segments: PreIntegrated (0, default) or Sampled (1).
   */
  vtkSetClampMacro(IntegrationMode, int, 0, 1);
  vtkGetMacro(IntegrationMode, int);
  void SetIntegrationModeToPreIntegrated() { this->SetIntegrationMode(0); }
  void SetIntegrationModeToSampled() { this->SetIntegrationMode(1); }
  ///@}

  ///@{
  /**
   * Step of the sampled integration and of mean value sampling, in world
   * units; 0 (default) means 1/1000 of the grid's diagonal.
   */
  vtkSetClampMacro(SampleDistance, double, 0.0, VTK_DOUBLE_MAX);
  vtkGetMacro(SampleDistance, double);
  ///@}

  ///@{
  /**
   * Threads used for the pixel loop; 0 (default) means all hardware threads.
   */
  vtkSetClampMacro(NumberOfThreads, int, 0, 1024);
  vtkGetMacro(NumberOfThreads, int);
  ///@}

  /**
   * Optional depth of opaque geometry, as vtkRenderWindow::GetZbufferData
   * gives it (window depth in [0, 1], one float per pixel, row 0 at the
   * bottom, the size of the rendered image): rays stop there, as the GPU
   * mapper's do at the depth buffer. Null (default) for none.
   */
  void SetOpaqueDepth(vtkFloatArray* depth);

  /**
   * Clipping planes in world coordinates, as vtkAbstractMapper's: each keeps
   * the half-space its normal points into. Null (default) for none.
   */
  void SetClippingPlanes(vtkPlaneCollection* planes);

  /**
   * Renders the volume (its property and matrix) as seen by the renderer's
   * active camera into `image`. Returns false with an error on bad input
   * (no grid, no scalars, no property, structure cannot be built).
   */
  bool Render(vtkRenderer* renderer, vtkVolume* volume, int width, int height, vtkImageData* image);

  /**
   * Rays of the last Render that could not be completed.
   */
  vtkGetMacro(NumberOfIncompleteRays, vtkIdType);
  /**
   * Cell segments integrated by the last Render.
   */
  vtkGetMacro(NumberOfSegments, vtkIdType);

protected:
  vtkFaceLinkedReferenceRenderer();
  ~vtkFaceLinkedReferenceRenderer() override;

  int ScalarMode = 0;
  std::string ArrayName;
  int InterpolationMode = 0;
  int LastInterpolationMode = 0;
  int IntegrationMode = 0;
  double SampleDistance = 0.0;
  int NumberOfThreads = 0;
  vtkIdType NumberOfIncompleteRays = 0;
  vtkIdType NumberOfSegments = 0;

private:
  vtkFaceLinkedReferenceRenderer(const vtkFaceLinkedReferenceRenderer&) = delete;
  void operator=(const vtkFaceLinkedReferenceRenderer&) = delete;

  struct vtkInternals;
  std::unique_ptr<vtkInternals> Internals;
};

#endif
