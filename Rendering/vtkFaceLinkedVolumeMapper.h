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
 * every entry (a BVH over the boundary faces).
 *
 * Interpolation and integration modes (Module/RenderModes.h; the README's
 * benchmark compares them): CellConstant for cell scalars (exact per
 * segment), SegmentLinear for point scalars (values on the entry and exit
 * faces by polygon mean value coordinates, linear along the segment) and
 * MeanValue (Ju et al.'s 3D mean value coordinates inside the cell, the
 * paper's choice, sampled every SampleDistance); each segment PreIntegrated
 * (partial pre-integration, Module/PreIntegration.h: exact for a linear
 * scalar) or Sampled every SampleDistance. Automatic interpolation (default)
 * follows the active array's association. Only what the mode reads is
 * uploaded: cell scalars need no polygons except where a face needs a
 * polygon test. Segments (SegmentLinear) and convex cells (MeanValue) whose
 * scalar range the opacity function maps to zero are skipped without
 * sampling (SkipTransparentCells). The transfer functions are tabulated
 * (TransferFunctionSize entries) over their node range for sampling, and
 * approximated by piecewise-linear colour and extinction nodes for
 * pre-integration.
 *
 * Rays the shader cannot complete (bounded steps) are drawn magenta and
 * counted (GetNumberOfIncompleteRays), never silently black.
 *
 * @warning Under Mesa's llvmpipe (the CPU OpenGL of CI machines) a shader
 * invocation's loops end after 65535 iterations in all, counted per group
 * of pixels shaded together. A frame therefore takes as many passes as its
 * rays need (see LoopIterationsPerPass): a ray keeps its state between
 * passes and goes on from its last checkpoint, a point between two cells.
 * Only a ray that cannot reach its next checkpoint within the driver's count
 * (one cell segment sampled more than about 40000 times over its faces'
 * triangles) or within MaximumNumberOfPasses is given up (magenta, counted
 * in GetNumberOfRaysOverLoopBudget).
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

  /**
   * The bounds of the input's finite points: points with an infinite or NaN
   * coordinate are left out (with a warning naming the first), so that the
   * camera frames the mesh and not infinity.
   */
  double* GetBounds() override;
  using Superclass::GetBounds;

  ///@{
  /**
   * Interpolation of the scalar inside cells: Automatic (0, default:
   * CellConstant for cell scalars, SegmentLinear for point scalars),
   * CellConstant (1), SegmentLinear (2), MeanValue (3). A mode the active
   * scalars cannot serve falls back to Automatic with a warning.
   */
  vtkSetClampMacro(InterpolationMode, int, 0, 3);
  vtkGetMacro(InterpolationMode, int);
  void SetInterpolationModeToAutomatic() { this->SetInterpolationMode(0); }
  void SetInterpolationModeToCellConstant() { this->SetInterpolationMode(1); }
  void SetInterpolationModeToSegmentLinear() { this->SetInterpolationMode(2); }
  void SetInterpolationModeToMeanValue() { this->SetInterpolationMode(3); }
  /// The mode the last render used (Automatic resolved).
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
   * Sampling step in world units, for Sampled integration and for MeanValue
   * interpolation; 0 (default) means 1/500 of the grid's diagonal. At most
   * 512 steps are taken per cell segment.
   */
  vtkSetClampMacro(SampleDistance, double, 0.0, VTK_DOUBLE_MAX);
  vtkGetMacro(SampleDistance, double);
  ///@}

  ///@{
  /**
   * Skip the sampling of segments and convex cells whose scalar range the
   * opacity transfer function maps to zero (default on). Off only to
   * measure what it saves.
   */
  vtkSetMacro(SkipTransparentCells, bool);
  vtkGetMacro(SkipTransparentCells, bool);
  vtkBooleanMacro(SkipTransparentCells, bool);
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
   * Interactive rendering, as vtkUnstructuredGridVolumeRayCastMapper has it
   * (same names, ranges and defaults). ImageSampleDistance (default 1) is
   * the distance in pixels between rays: at 2 one ray is cast for every
   * 2 x 2 pixels, into an image of a quarter of the viewport's pixels that
   * is then drawn over the viewport with linear filtering. With
   * AutoAdjustSampleDistances (default on) every render sets it from the
   * time the renderer allocates to the volume, T (vtkProp::
   * GetAllocatedRenderTime, which follows the render window's desired
   * update rate), and the last render of this volume in this renderer of
   * the same kind, interactive (T under 1 s, VTK's convention) or still:
   * its distance d and its time t give d * sqrt(t / T), clamped to
   * [MinimumImageSampleDistance, MaximumImageSampleDistance] (defaults 1
   * and 10). Before the first render of a kind, the last render of the
   * other kind stands in. An interactor raises the desired update rate
   * while the user drags (ParaView's view asks for 5 frames per second) and
   * lowers it for the still frame (1e-4 in VTK, 0.002 in ParaView), which
   * then comes back at the still frames' distance: 1, full resolution,
   * wherever a still frame fits its allocation. The first render of a
   * volume, with no time yet, uses the minimum. Below 1 the image is
   * larger than the viewport and drawn with the same linear filter, which
   * averages at most 2 x 2 rays per pixel.
   */
  vtkSetClampMacro(ImageSampleDistance, float, 0.1f, 100.0f);
  vtkGetMacro(ImageSampleDistance, float);
  vtkSetClampMacro(MinimumImageSampleDistance, float, 0.1f, 100.0f);
  vtkGetMacro(MinimumImageSampleDistance, float);
  vtkSetClampMacro(MaximumImageSampleDistance, float, 0.1f, 100.0f);
  vtkGetMacro(MaximumImageSampleDistance, float);
  vtkSetClampMacro(AutoAdjustSampleDistances, vtkTypeBool, 0, 1);
  vtkGetMacro(AutoAdjustSampleDistances, vtkTypeBool);
  vtkBooleanMacro(AutoAdjustSampleDistances, vtkTypeBool);
  ///@}

  /**
   * The size in pixels of the image the last render cast its rays into:
   * the viewport's size divided by the ImageSampleDistance it used.
   */
  vtkGetVector2Macro(LastImageSize, int);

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
   * GPU memory the fan records may take, in bytes (default 64 MiB; 0: no
   * fan records). A warped face is crossed as a fan of triangles; its fan
   * record copies the point (16 bytes) of each of its vertices, so that the
   * ray's fan test reads one texel per vertex instead of a vertex id and a
   * point. On Mesa's llvmpipe that made the flange's frames 7 to 18 %
   * faster, for 16 bytes per fanned vertex (the flange: 48.6 to 80.3 GPU
   * bytes per face). A grid whose records would take more, or more texels
   * than one texture buffer holds (MaximumTextureBufferTexels), does
   * without them, with the same pictures. LastFanRecordBytes: what the last upload
   * holds (0: none).
   */
  vtkSetClampMacro(MaximumFanRecordBytes, vtkIdType, 0, VTK_ID_MAX);
  vtkGetMacro(MaximumFanRecordBytes, vtkIdType);
  vtkGetMacro(LastFanRecordBytes, vtkIdType);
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
   * Count the rays the shader could not complete (they are drawn magenta,
   * (1, 0, 1)) after each render, from the rays' states read back after each
   * pass (default on; costs a glReadPixels of 4 bytes per ray, which a
   * frame that may take more passes needs anyway). A warning reports them.
   * In a subsampled image a ray counts once, however many pixels its colour
   * is spread over.
   * NumberOfRaysOverLoopBudget are those of them that ran out of llvmpipe's
   * loop budget (see LoopBudget) rather than failing in the walk.
   */
  vtkSetMacro(CountIncompleteRays, bool);
  vtkGetMacro(CountIncompleteRays, bool);
  vtkBooleanMacro(CountIncompleteRays, bool);
  vtkGetMacro(NumberOfIncompleteRays, vtkIdType);
  vtkGetMacro(NumberOfRaysOverLoopBudget, vtkIdType);
  ///@}

  /**
   * Bytes on the GPU for the current input (all buffers, the transfer
   * function table and, when pre-integrating, the psi table and nodes), and
   * the grid's buffers per face (without those tables).
   * Zero after ReleaseGraphicsResources.
   */
  vtkGetMacro(GPUMemoryBytes, vtkIdType);
  double GetBytesPerFace() const;

  /**
   * How the uploaded grid stores its face-vertex point ids: 16 (brick-local
   * ids, where the point numbering has the locality for them) or 32 bits;
   * and whether its faces' vertex offsets are implicit (every face has the
   * same number of vertices); and how many ids a texel of their texture
   * buffer holds: 1, or 4 where there are more ids than texels allowed
   * (GL_MAX_TEXTURE_BUFFER_SIZE, MaximumTextureBufferTexels). 0 / false
   * before an upload. Module/FaceLinkedGPULayout.h has the layout.
   */
  int GetVertexIdBits() const;
  bool GetImplicitVertexOffsets() const;
  int GetVertexIdsPerTexel() const;

  /**
   * Nodes of the piecewise-linear (colour, extinction) function the last
   * pre-integrating render used (0 when it did not pre-integrate). On the
   * GPU they take 20 bytes each, besides the 512 x 512 float psi table.
   */
  vtkGetMacro(NumberOfPreIntegrationNodes, int);

  /**
   * Loop iterations a ray may use under the last render's OpenGL driver:
   * 40000 under Mesa's llvmpipe (which ends a shader invocation's loops after
   * 65535 in all), 0 (no budget) elsewhere. See the class @warning.
   */
  vtkGetMacro(LoopBudget, int);

  ///@{
  /**
   * Resumable passes. A ray that has used LoopIterationsPerPass loop
   * iterations in a pass stops at its next checkpoint (between two cells,
   * or between two runs through the mesh) and goes on from there in the
   * next pass; its state takes 96 bytes per ray, twice (one set read, one
   * written). 0 (default) means automatic: 24000 under llvmpipe (its
   * driver ends a shader's loops at 65535), unbounded elsewhere (one pass).
   * A finite value on a GPU keeps each pass short, under a driver's
   * watchdog. MaximumNumberOfPasses (default 64) bounds the passes of a
   * frame: a ray not done by then is given up. LastNumberOfPasses is what
   * the last render took.
   */
  vtkSetClampMacro(LoopIterationsPerPass, int, 0, VTK_INT_MAX);
  vtkGetMacro(LoopIterationsPerPass, int);
  vtkSetClampMacro(MaximumNumberOfPasses, int, 1, 65536);
  vtkGetMacro(MaximumNumberOfPasses, int);
  vtkGetMacro(LastNumberOfPasses, int);
  ///@}

  ///@{
  /**
   * Rasterized entries (default on), as the paper's section 4.2 has them:
   * before the first pass the boundary faces' triangles (the fans of warped
   * faces) are drawn into an image of the nearest and the farthest face
   * under each ray. A ray whose line meets the mesh's box only in front of
   * the near plane then starts at the nearest face, once the watertight
   * test through that face confirms it, instead of querying the boundary
   * BVH, and a run that leaves the mesh through the farthest looks for no
   * further entry. The BVH stays for everything else: re-entries of
   * non-convex meshes, a camera inside or near the mesh, parts that
   * overlap, and a hint the exact test does not confirm (an edge the
   * rasterizer gave to the neighbouring face). Off only to measure it.
   */
  vtkSetMacro(RasterizedEntries, bool);
  vtkGetMacro(RasterizedEntries, bool);
  vtkBooleanMacro(RasterizedEntries, bool);
  ///@}

  /**
   * Bytes of the boundary triangles that the entry pass draws (40 per
   * triangle: three float points and the triangle's face), part of
   * GPUMemoryBytes but not of GetBytesPerFace. Zero before an upload.
   */
  vtkIdType GetRasterizedEntryBytes() const;

  /**
   * Rays of the last render whose first entry was the rasterized one (no
   * BVH query); counted with the incomplete rays (CountIncompleteRays).
   */
  vtkGetMacro(NumberOfRasterizedEntries, vtkIdType);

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
  float ImageSampleDistance = 1.0f;
  float MinimumImageSampleDistance = 1.0f;
  float MaximumImageSampleDistance = 10.0f;
  vtkTypeBool AutoAdjustSampleDistances = 1;
  int LastImageSize[2] = { 0, 0 };
  int InterpolationMode = 0;
  int LastInterpolationMode = 0;
  int IntegrationMode = 0;
  bool SkipTransparentCells = true;
  int TransferFunctionSize = 1024;
  int MaximumNumberOfCrossings = 16384; // FaceLinkedConstants.h: DefaultMaximumCrossings
  int MaximumTextureBufferTexels = 0;
  vtkIdType MaximumFanRecordBytes = vtkIdType(64) << 20; // FaceLinkedGPULayout.h: uFanRecords
  vtkIdType LastFanRecordBytes = 0;
  vtkIdType GPUMemoryBytes = 0;
  int NumberOfPreIntegrationNodes = 0;
  int LoopBudget = 0;
  int LoopIterationsPerPass = 0;
  int MaximumNumberOfPasses = 64;
  int LastNumberOfPasses = 0;
  bool RasterizedEntries = true;
  vtkIdType NumberOfRasterizedEntries = 0;
  int NumberOfGeometryUploads = 0;
  bool CountIncompleteRays = true;
  vtkIdType NumberOfIncompleteRays = 0;
  vtkIdType NumberOfRaysOverLoopBudget = 0;
  std::string LastError;

private:
  vtkFaceLinkedVolumeMapper(const vtkFaceLinkedVolumeMapper&) = delete;
  void operator=(const vtkFaceLinkedVolumeMapper&) = delete;

  struct vtkInternals;
  std::unique_ptr<vtkInternals> Internals;
};

#endif
