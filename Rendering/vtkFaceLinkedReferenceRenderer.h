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
 * Scalars: point scalars are interpolated on the entry and exit faces of each
 * cell segment with mean value coordinates (barycentric on triangles) and
 * vary linearly along the segment; cell scalars are constant per cell.
 * Component 0 of the selected array is used.
 *
 * Integration: each segment is cut at the transfer functions' nodes and each
 * piece is integrated by the midpoint rule with steps of at most
 * MaximumStepLength (exact for cell scalars); see EmissionAbsorption.h.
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
   * Longest integration step in world units; 0 (default) means 1/1000 of the
   * grid's diagonal.
   */
  vtkSetClampMacro(MaximumStepLength, double, 0.0, VTK_DOUBLE_MAX);
  vtkGetMacro(MaximumStepLength, double);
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
  double MaximumStepLength = 0.0;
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
