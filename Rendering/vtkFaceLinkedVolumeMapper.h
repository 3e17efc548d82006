/**
 * @class   vtkFaceLinkedVolumeMapper
 * @brief   GPU raycasting of polyhedral unstructured grids through the
 *          face-linked structure, with no tetrahedralization
 *
 * vtkFaceLinkedVolumeMapper volume-renders any vtkUnstructuredGrid of linear
 * 3D cells and polyhedra. It uses the face-linked structure attached by
 * vtkFaceLinkedGrid when present and current (and builds it otherwise),
 * uploads it as texture buffers (layout: Module/FaceLinkedGPULayout.h) and
 * runs, per pixel, the single loop over face links of Muigg et al.
 * (figure 6) in a fragment shader, compositing front to back.
 *
 * It follows VTK's volume mappers: the vtkVolumeProperty's colour and
 * scalar-opacity transfer functions with the same ScalarOpacityUnitDistance
 * meaning as vtkOpenGLGPUVolumeRayCastMapper (alpha = 1 - (1 - a)^(L/u),
 * L in world units), point or cell scalars chosen by ScalarMode /
 * SelectScalarArray, rays that stop at opaque geometry (the depth buffer),
 * a camera inside the volume (rays start at the near plane), parallel and
 * perspective projection, the volume's matrix, several volumes.
 *
 * Rays that leave a non-convex mesh and enter it again are followed through
 * every entry (a BVH over the boundary faces). Point scalars vary linearly
 * along each cell segment between their values on the entry and exit faces
 * (mean value coordinates) and are sampled every SampleDistance; cell
 * scalars are integrated exactly per segment. The transfer functions are
 * tabulated (TransferFunctionSize entries) over their node range.
 *
 * Rays the shader cannot complete (bounded steps) are drawn magenta and
 * counted (GetNumberOfIncompleteRays), never silently black.
 *
 * @warning Needs OpenGL 3.2 with texture buffers; errors (no OpenGL render
 * window, a grid larger than GL_MAX_TEXTURE_BUFFER_SIZE, a shader that does
 * not compile) are reported with vtkErrorMacro and nothing is drawn. An
 * empty grid draws nothing, silently (an empty piece under MPI).
 *
 * @sa vtkFaceLinkedGrid vtkFaceLinkedReferenceRenderer vtkFaceLinkedEGLRenderWindow
 */
#ifndef vtkFaceLinkedVolumeMapper_h
#define vtkFaceLinkedVolumeMapper_h

#include "FaceLinkedVTKModule.h" // for export macro
#include "vtkUnstructuredGridVolumeMapper.h"

#include <memory> // for std::unique_ptr
#include <string> // for std::string

class FACELINKEDVTK_EXPORT vtkFaceLinkedVolumeMapper : public vtkUnstructuredGridVolumeMapper
{
public:
  static vtkFaceLinkedVolumeMapper* New();
  vtkTypeMacro(vtkFaceLinkedVolumeMapper, vtkUnstructuredGridVolumeMapper);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  void Render(vtkRenderer* ren, vtkVolume* vol) override;
  void ReleaseGraphicsResources(vtkWindow*) override;

  ///@{
  /**
   * Sampling step along cell segments for point scalars, in world units;
   * 0 (default) means 1/500 of the grid's diagonal.
   */
  vtkSetClampMacro(SampleDistance, double, 0.0, VTK_DOUBLE_MAX);
  vtkGetMacro(SampleDistance, double);
  ///@}

  ///@{
  /**
   * Bound on the cell crossings of one ray (default 16384, and never more
   * than twice the number of faces): a ray that needs more is given up and
   * drawn magenta. It keeps a pathological ray from stalling the GPU.
   */
  vtkSetClampMacro(MaximumNumberOfCrossings, int, 16, VTK_INT_MAX);
  vtkGetMacro(MaximumNumberOfCrossings, int);
  ///@}

  ///@{
  /**
   * Texels allowed per texture buffer: 0 (default) means the OpenGL limit
   * GL_MAX_TEXTURE_BUFFER_SIZE; a smaller value simulates a smaller GPU.
   * A grid that does not fit is refused with an error saying what to do.
   */
  vtkSetClampMacro(MaximumTextureBufferTexels, int, 0, VTK_INT_MAX);
  vtkGetMacro(MaximumTextureBufferTexels, int);
  ///@}

  ///@{
  /**
   * Entries of the transfer-function table (default 1024).
   */
  vtkSetClampMacro(TransferFunctionSize, int, 2, 65536);
  vtkGetMacro(TransferFunctionSize, int);
  ///@}

  ///@{
  /**
   * Count the pixels whose ray the shader could not complete (they are drawn
   * magenta, (1, 0, 1)) after each render, by reading the viewport back
   * (default on; costs one glReadPixels). A warning reports them.
   */
  vtkSetMacro(CountIncompleteRays, bool);
  vtkGetMacro(CountIncompleteRays, bool);
  vtkBooleanMacro(CountIncompleteRays, bool);
  vtkGetMacro(NumberOfIncompleteRays, vtkIdType);
  ///@}

  /**
   * Bytes on the GPU for the current input (all buffers and the transfer
   * function table), and the grid's buffers per face (without the table).
   * Zero after ReleaseGraphicsResources.
   */
  vtkGetMacro(GPUMemoryBytes, vtkIdType);
  double GetBytesPerFace() const;

  /**
   * Number of uploads of the geometry so far (tests use it: changing the
   * transfer function, camera or window size uploads no geometry).
   */
  vtkGetMacro(NumberOfGeometryUploads, int);

  /**
   * The last error, empty after a successful render.
   */
  const char* GetLastError() const { return this->LastError.c_str(); }

protected:
  vtkFaceLinkedVolumeMapper();
  ~vtkFaceLinkedVolumeMapper() override;

  double SampleDistance = 0.0;
  int TransferFunctionSize = 1024;
  int MaximumNumberOfCrossings = 16384;
  int MaximumTextureBufferTexels = 0;
  vtkIdType GPUMemoryBytes = 0;
  int NumberOfGeometryUploads = 0;
  bool CountIncompleteRays = true;
  vtkIdType NumberOfIncompleteRays = 0;
  std::string LastError;

private:
  vtkFaceLinkedVolumeMapper(const vtkFaceLinkedVolumeMapper&) = delete;
  void operator=(const vtkFaceLinkedVolumeMapper&) = delete;

  struct vtkInternals;
  std::unique_ptr<vtkInternals> Internals;
};

#endif
