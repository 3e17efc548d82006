#include "vtkFaceLinkedVolumeMapper.h"

#include "FaceLinkedConstants.h"
#include "FaceLinkedGPULayout.h"
#include "FaceLinkedTraversal.h"
#include "PreIntegration.h"
#include "RenderModes.h"
#include "vtkFaceLinkedRenderChecks.h"
#include "vtkFaceLinkedStructureArrays.h"
#include "vtkFaceLinkedTransferFunction.h"
#include "vtkFaceLinkedEntriesFS.h"
#include "vtkFaceLinkedMeanValueFS.h"
#include "vtkFaceLinkedOpticsFS.h"
#include "vtkFaceLinkedPolygonFS.h"
#include "vtkFaceLinkedStructureFS.h"
#include "vtkFaceLinkedVolumeMapperFS.h"
#include "vtkFaceLinkedWalkFS.h"

#include "vtkCamera.h"
#include "vtkCellData.h"
#include "vtkColorTransferFunction.h"
#include "vtkDataArray.h"
#include "vtkMath.h"
#include "vtkMatrix4x4.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkOpenGLBufferObject.h"
#include "vtkOpenGLFramebufferObject.h"
#include "vtkOpenGLRenderUtilities.h"
#include "vtkOpenGLRenderWindow.h"
#include "vtkOpenGLShaderCache.h"
#include "vtkOpenGLState.h"
#include "vtkOpenGLVertexArrayObject.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPlane.h"
#include "vtkPlaneCollection.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkRenderer.h"
#include "vtkShaderProgram.h"
#include "vtkSmartPointer.h"
#include "vtkWeakPointer.h"
#include "vtkTextureObject.h"
#include "vtkUnstructuredGrid.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtk_glew.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

vtkStandardNewMacro(vtkFaceLinkedVolumeMapper);

namespace
{

// The fragment shader, its pieces substituted for its tags (the top of
// vtkFaceLinkedVolumeMapperFS.glsl lists them), the constants of
// FaceLinkedConstants.h given as #defines and the layout's variant
// (GPUStructure::ShaderDefines) as further ones.
std::string FragmentShader(const std::string& layoutDefines)
{
  static const std::string source = []()
  {
    std::string fs = vtkFaceLinkedVolumeMapperFS;
    const std::pair<const char*, const char*> pieces[] = {
      { "//VTK::FaceLinked::Structure\n", vtkFaceLinkedStructureFS },
      { "//VTK::FaceLinked::Polygon\n", vtkFaceLinkedPolygonFS },
      { "//VTK::FaceLinked::Entries\n", vtkFaceLinkedEntriesFS },
      { "//VTK::FaceLinked::Optics\n", vtkFaceLinkedOpticsFS },
      { "//VTK::FaceLinked::MeanValue\n", vtkFaceLinkedMeanValueFS },
      { "//VTK::FaceLinked::Walk\n", vtkFaceLinkedWalkFS },
    };
    for (const auto& piece : pieces)
    {
      vtkShaderProgram::Substitute(fs, piece.first, piece.second);
    }
    return fs;
  }();
  std::string fs = source;
  vtkShaderProgram::Substitute(
    fs, "//VTK::FaceLinked::Constants\n", facelinked::ShaderDefines() + layoutDefines);
  return fs;
}

// The mode as #defines, not uniforms: llvmpipe runs both sides of every
// branch, so a shader that held every mode's code paid for all of them in
// each (removing the others' made the flange's default frame about 8 %
// faster). FL_INTERPOLATION: the InterpolationMode's value (1 cell constant,
// 2 segment-linear, 3 mean value); FL_PRE_INTEGRATED: 1 or 0.
std::string ModeDefines(facelinked::InterpolationMode mode, bool preIntegrated)
{
  return "#define FL_INTERPOLATION " + std::to_string(static_cast<int>(mode)) +
    "\n#define FL_PRE_INTEGRATED " + std::string(preIntegrated ? "1" : "0") + "\n";
}

// A full-screen-quad program with fragment shader fs, bound, and its VAO
// prepared for it (again only when the shader cache returns another
// program); nullptr with `error` naming `what` otherwise.
vtkShaderProgram* ReadyQuadProgram(vtkOpenGLRenderWindow* rw, const char* fs,
  vtkOpenGLVertexArrayObject* vao, vtkShaderProgram*& prepared, const char* what, std::string& error)
{
  const std::string vs = vtkOpenGLRenderUtilities::GetFullScreenQuadVertexShader();
  vtkShaderProgram* program = rw->GetShaderCache()->ReadyShaderProgram(vs.c_str(), fs, "");
  if (!program)
  {
    error = std::string(what) + " does not compile or link (see the error above)";
    return nullptr;
  }
  if (prepared != program)
  {
    vao->ReleaseGraphicsResources();
    if (!vtkOpenGLRenderUtilities::PrepFullScreenVAO(rw, vao, program))
    {
      error = std::string("cannot prepare the full-screen quad of ") + what;
      return nullptr;
    }
    prepared = program;
  }
  return program;
}

} // namespace

namespace
{

// Texels a texture buffer may hold: GL_MAX_TEXTURE_BUFFER_SIZE, or `limit`
// where that is smaller (MaximumTextureBufferTexels).
std::size_t TexelLimit(int limit)
{
  GLint maxTexels = 0;
  glGetIntegerv(GL_MAX_TEXTURE_BUFFER_SIZE, &maxTexels);
  if (limit > 0 && limit < maxTexels)
  {
    maxTexels = limit;
  }
  return static_cast<std::size_t>(maxTexels);
}

// One texture buffer: a buffer object and the texture that views it.
struct GPUBuffer
{
  vtkNew<vtkOpenGLBufferObject> Buffer;
  vtkNew<vtkTextureObject> Texture;
  std::size_t Bytes = 0;

  template <typename T>
  bool Upload(vtkOpenGLRenderWindow* rw, const std::vector<T>& data, int comps, int vtkType,
    unsigned int internalFormat, std::string& error, const char* what, int limit)
  {
    // Components are 4 bytes, or 2 for the 16-bit vertex ids.
    const std::size_t texelBytes = comps * (vtkType == VTK_UNSIGNED_SHORT ? 2 : 4);
    const std::size_t texels = data.empty() ? 1 : data.size() * sizeof(T) / texelBytes;
    const std::size_t maxTexels = TexelLimit(limit);
    if (texels > maxTexels)
    {
      error = std::string("the grid needs ") + std::to_string(texels) + " texels of " + what +
        ", more than GL_MAX_TEXTURE_BUFFER_SIZE (" + std::to_string(maxTexels) +
        ") allows: split the grid (e.g. vtkRedistributeDataSetFilter) or use a larger GPU";
      return false;
    }
    // An empty buffer still gets one texel (a texture buffer needs storage);
    // a full one is uploaded from `data` itself, never copied (at 16M cells
    // a copy of the planes alone is 0.8 GB).
    std::vector<T> placeholder;
    if (data.empty())
    {
      placeholder.resize(texelBytes / sizeof(T) > 0 ? texelBytes / sizeof(T) : 1);
    }
    const std::vector<T>& upload = data.empty() ? placeholder : data;
    this->Buffer->SetType(vtkOpenGLBufferObject::TextureBuffer);
    if (!this->Buffer->Upload(upload, vtkOpenGLBufferObject::TextureBuffer))
    {
      error = std::string("cannot upload ") + what;
      return false;
    }
    this->Texture->SetContext(rw);
    // Integer and float buffer formats must be named explicitly (VTK 9.2
    // cannot derive them for integer buffers).
    this->Texture->SetInternalFormat(internalFormat);
    if (!this->Texture->CreateTextureBuffer(
          static_cast<unsigned int>(texels), comps, vtkType, this->Buffer))
    {
      error = std::string("cannot create the texture buffer of ") + what;
      return false;
    }
    this->Bytes = upload.size() * sizeof(T);
    return true;
  }

  void Release(vtkWindow* w)
  {
    this->Texture->ReleaseGraphicsResources(w);
    this->Buffer->ReleaseGraphicsResources();
    this->Bytes = 0;
  }
};

} // namespace

struct vtkFaceLinkedVolumeMapper::vtkInternals
{
  // Geometry, rebuilt when the input changes.
  vtkUnstructuredGrid* GeometryFor = nullptr;
  vtkMTimeType GeometryTime = 0;
  const void* GeometryPoints = nullptr; // identity only, never dereferenced
  const void* GeometryCells = nullptr;
  // The structure and its tracer live only while the grid is packed: once
  // the GPU holds the records they are freed (a second copy of the
  // pipeline's structure arrays, 4.7 GB at 16M cells), and a new packing
  // (another scalar association, a new context) obtains them again. What
  // the later stages need of them stays: the frame, the diagonal, the face
  // count, whether parts overlap, and for cell scalars the cells on either
  // side of each face.
  facelinked::FaceLinkedStructure Structure;
  std::vector<double> Points;
  std::unique_ptr<facelinked::FaceLinkedTracer> Tracer;
  glm::dvec3 Origin{ 0.0 };
  double Diagonal = 0.0;
  std::size_t NumberOfFaces = 0;
  bool PartsOverlap = false;
  std::vector<std::int64_t> FrontCell, BackCell;
  facelinked::GPUStructure Packed;
  GPUBuffer Planes, Links, VertexOffsets, VertexIds, BrickBases, BVHNodes, BVHFaces;
  // The layout's variant (FaceLinkedGPULayout.h) and its #defines, once per
  // upload; PrepareRayPass composes the shader from them and the mode's.
  int FaceSize = 0, BrickShift = 0, IdsPerTexel = 1;
  std::string LayoutDefines; // the uploaded layout's variant (GPUStructure::ShaderDefines)
  // The shader last composed and the #defines it was composed with.
  std::string FragmentDefines, FragmentSource;
  // Scalars, rebuilt when the array or the geometry changes. They go to the
  // GPU normalised in double, u = (s - ScalarShift) * ScalarScale over the
  // array's finite range, so that float32 keeps their precision however
  // large their magnitude (values around 1e8 with a range of 12, or 1e37).
  vtkDataArray* ScalarsFor = nullptr;
  vtkMTimeType ScalarsTime = 0;
  bool PointScalars = true;
  bool PackedForPoints = true;
  std::size_t PackedForFanRecordBytes = 0;
  double ScalarShift = 0.0, ScalarScale = 1.0;
  std::string LastModeWarning, LastInputWarning;
  GPUBuffer PointBuffer, CellValues;
  // Fan records (FaceLinkedGPULayout.h: uFanRecords): a copy of the points
  // of the fanned faces' references, written with each scalar array.
  GPUBuffer FanRecords;
  // Transfer function table, over the functions' node range.
  vtkMTimeType TransferTime = 0;
  vtkVolumeProperty* TransferFor = nullptr;
  vtkNew<vtkTextureObject> TransferTexture;
  GPUBuffer OpacityPrefix; ///< per table entry: entries so far with opacity > 0
  // Pre-integration: the psi table (fixed) and the transfer function's
  // (colour, extinction) nodes, built only when a render pre-integrates.
  vtkNew<vtkTextureObject> PsiTexture;
  bool PsiOnGPU = false;
  GPUBuffer OpticalX, OpticalY;
  facelinked::OpticalNodes Optical;
  vtkMTimeType OpticalTime = 0;
  vtkVolumeProperty* OpticalFor = nullptr;
  double OpticalShift = 0.0, OpticalScale = 1.0; ///< the normalisation the nodes were uploaded with
  double Range[2] = { 0.0, 1.0 };
  bool ClampColor = true, ClampOpacity = true;
  // Opaque depth, blitted into a framebuffer of our own. Its colour
  // attachment is never read (the passes write the rays' own targets): it
  // keeps the framebuffer complete whatever draw buffer is current (OpenGL
  // 3.2 calls a draw buffer without an attachment incomplete).
  vtkNew<vtkTextureObject> DepthTexture;
  vtkNew<vtkTextureObject> DepthColor;
  vtkNew<vtkOpenGLFramebufferObject> DepthFBO;
  int DepthSize[2] = { 0, 0 };
  int DepthFormat = -2;
  // Drawing.
  vtkNew<vtkOpenGLVertexArrayObject> VAO;
  vtkShaderProgram* PreparedProgram = nullptr;
  // The rays' image, one ray per pixel at ImageSampleDistance: the state of
  // every ray (FaceLinkedGPULayout.h, RayStateLayers), in two sets that the
  // passes read and write in turn, each a 3D integer texture with its layers
  // as the colour attachments of a framebuffer. A frame's first pass reads
  // NoRayState instead (a sampler needs a texture of its type). A second
  // full-viewport quad draws the colour layer over the viewport.
  struct RayStateSet
  {
    vtkNew<vtkTextureObject> Texture;
    vtkNew<vtkOpenGLFramebufferObject> FBO;
    int Size[2] = { 0, 0 };
  };
  RayStateSet RayStates[2];
  vtkNew<vtkTextureObject> NoRayState;
  // Rasterized entries (RasterizedEntries): the boundary faces' triangles
  // (FaceLinkedGPULayout.h: BoundaryTriangles) and each one's face, drawn
  // twice before the first pass into EntryHints, a one-layer texture of
  // the ray state's type (the first pass reads it through the state's
  // sampler, which it has no state for yet): x the nearest triangle's
  // face + 1 (depth test LESS), y the farthest's (GREATER).
  vtkNew<vtkOpenGLBufferObject> HintVertices;
  GPUBuffer HintFaces;
  std::size_t HintTriangles = 0, HintBytes = 0;
  vtkNew<vtkTextureObject> EntryHints;
  vtkNew<vtkTextureObject> EntryHintsDepth;
  vtkNew<vtkOpenGLFramebufferObject> EntryHintsFBO;
  int EntryHintsSize[2] = { 0, 0 };
  vtkNew<vtkOpenGLVertexArrayObject> HintVAO;
  vtkShaderProgram* HintProgram = nullptr;
  int LastRayState = 0; ///< the set the last pass wrote
  int ImageSize[2] = { 0, 0 };
  std::vector<std::uint32_t> StageWords; ///< read back after each pass
  /// Loop iterations after which a ray stops at its next checkpoint.
  static int PassBudget(const vtkFaceLinkedVolumeMapper* self, bool llvmpipe)
  {
    return self->LoopIterationsPerPass > 0 ? self->LoopIterationsPerPass
      : llvmpipe                            ? 24000
                                            : VTK_INT_MAX;
  }
  vtkNew<vtkOpenGLVertexArrayObject> CompositeVAO;
  vtkShaderProgram* CompositeProgram = nullptr;
  // The last render of each (renderer, volume), for
  // AutoAdjustSampleDistances (identities only, never dereferenced): its
  // time and image sample distance, kept apart for interactive renders
  // (an allocated time under 1 s) and still ones, as
  // vtkGPUVolumeRayCastMapper keeps its SmallTimeToDraw and BigTimeToDraw.
  // A still render that followed a slow interactive one would otherwise
  // scale the interactive distance (10) by a root of the still budget and
  // come out just above 1: not quite full resolution, and only when the
  // machine is busy.
  struct RenderTime
  {
    const void* Renderer;
    const void* Volume;
    double Seconds[2]; ///< [still, interactive]; 0: none yet
    float Distance[2];
  };
  std::vector<RenderTime> RenderTimes;
  static int RenderClass(vtkVolume* vol) { return vol->GetAllocatedRenderTime() < 1.0 ? 1 : 0; }
  RenderTime* FindRenderTime(const void* ren, const void* vol)
  {
    for (RenderTime& r : this->RenderTimes)
    {
      if (r.Renderer == ren && r.Volume == vol)
      {
        return &r;
      }
    }
    return nullptr;
  }
  void StoreRenderTime(const void* ren, vtkVolume* vol, double seconds, float distance)
  {
    RenderTime* r = this->FindRenderTime(ren, vol);
    if (!r)
    {
      this->RenderTimes.push_back({ ren, vol, { 0.0, 0.0 }, { 1.0f, 1.0f } });
      r = &this->RenderTimes.back();
    }
    r->Seconds[RenderClass(vol)] = seconds;
    r->Distance[RenderClass(vol)] = distance;
  }
  vtkWeakPointer<vtkWindow> Window; // where the GPU resources live
  bool GeometryOnGPU = false;
  std::size_t GridBytes = 0; ///< the grid's buffers (not the transfer function)
  // Bounds of the finite points (GetBounds), and when they were computed.
  double WarnedSample = 0.0; ///< the SampleDistance last warned about
  int WarnedPlanes = 0;      ///< the number of clipping planes last seen
  double Bounds[6] = { 0, -1, 0, -1, 0, -1 };
  vtkMTimeType BoundsTime = 0;
  const void* BoundsFor = nullptr;

  /// The viewport the pass draws into.
  struct Viewport
  {
    int Width = 0, Height = 0, X0 = 0, Y0 = 0;
    int DrawFramebuffer = 0;
    bool HasDepth = false;
  };
  // Whether every ray that meets the box `bounds` (model coordinates, grown
  // by a thousandth of its diagonal) meets it beyond the near plane only:
  // then the entry image tells which rays may meet the mesh at all
  // (MarkCoverage). The shader asks the same of each ray's line, against
  // the BVH's padded box, before it takes a rasterized entry.
  static bool BoxBeyondNearPlane(const double bounds[6], vtkMatrix4x4* modelToClip)
  {
    const double pad = 1e-3 *
      std::sqrt((bounds[1] - bounds[0]) * (bounds[1] - bounds[0]) +
        (bounds[3] - bounds[2]) * (bounds[3] - bounds[2]) + (bounds[5] - bounds[4]) * (bounds[5] - bounds[4]));
    for (int corner = 0; corner < 8; ++corner)
    {
      const double p[4] = { (corner & 1) ? bounds[1] + pad : bounds[0] - pad,
        (corner & 2) ? bounds[3] + pad : bounds[2] - pad, (corner & 4) ? bounds[5] + pad : bounds[4] - pad,
        1.0 };
      double c[4];
      modelToClip->MultiplyPoint(p, c);
      // Window depth above 1e-6: no triangle rasterizes at depth 0 there.
      if (!(c[3] > 0.0) || !(c[2] / c[3] > -1.0 + 2e-6))
      {
        return false;
      }
    }
    return true;
  }
  /// The volume's model coordinates to the viewport's clip coordinates.
  static void ModelToClip(vtkRenderer* ren, vtkVolume* vol, const Viewport& vp, vtkMatrix4x4* out)
  {
    const double aspect = static_cast<double>(vp.Width) / vp.Height;
    vtkNew<vtkMatrix4x4> worldToClip;
    worldToClip->DeepCopy(ren->GetActiveCamera()->GetCompositeProjectionTransformMatrix(aspect, -1.0, 1.0));
    vtkMatrix4x4::Multiply4x4(worldToClip, vol->GetMatrix(), out);
  }

  // The stages of a render, in order (vtkOpenGLGPUVolumeRayCastMapper's
  // GPURender has the same shape). Each returns false with `error` set.
  bool UploadGrid(vtkFaceLinkedVolumeMapper* self, vtkOpenGLRenderWindow* rw,
    vtkUnstructuredGrid* grid, bool pointScalars, std::string& error, std::string& warnings);
  bool UploadScalars(vtkFaceLinkedVolumeMapper* self, vtkOpenGLRenderWindow* rw,
    vtkUnstructuredGrid* grid, vtkDataArray* scalars, bool pointScalars, std::string& error,
    std::string& warnings);
  bool UploadTransferFunction(vtkFaceLinkedVolumeMapper* self, vtkOpenGLRenderWindow* rw,
    vtkVolumeProperty* prop, const vtkFaceLinkedRenderChecks::Optics& optics, bool preIntegrated,
    std::string& error);
  bool CaptureDepth(vtkOpenGLRenderWindow* rw, Viewport& vp, std::string& error);
  vtkShaderProgram* PrepareRayPass(vtkFaceLinkedVolumeMapper* self, vtkOpenGLRenderWindow* rw,
    vtkRenderer* ren, vtkVolume* vol, const Viewport& vp, facelinked::InterpolationMode mode,
    bool preIntegrated, std::string& error);
  // The ray passes into the image, as many as its rays need (at most
  // `maxPasses`); `readBack`: read the rays' stages after each pass, which
  // counts them (and is needed wherever a ray may stop before its end).
  struct PassCounts
  {
    int Passes = 0;
    vtkIdType GivenUp = 0, OverBudget = 0, EnteredByHint = 0;
  };
  bool UploadBoundaryTriangles(vtkOpenGLRenderWindow* rw, std::string& error, int limit)
  {
    std::vector<float> xyz;
    std::vector<std::uint32_t> faces;
    facelinked::BoundaryTriangles(this->Packed, xyz, faces);
    this->HintTriangles = faces.size();
    this->HintVAO->ReleaseGraphicsResources();
    this->HintProgram = nullptr; // its VAO is set up again for the new buffer
    if (!this->HintVertices->Upload(xyz, vtkOpenGLBufferObject::ArrayBuffer))
    {
      error = "cannot upload the boundary triangles";
      return false;
    }
    this->HintBytes = xyz.size() * sizeof(float) + faces.size() * sizeof(std::uint32_t);
    return this->HintFaces.Upload(
      rw, faces, 1, VTK_UNSIGNED_INT, GL_R32UI, error, "boundary triangle faces", limit);
  }
  bool AllocateRayStates(vtkOpenGLRenderWindow* rw, int set, const int size[2], std::string& error);
  // The entry pass: the boundary triangles into EntryHints, seen through
  // localToClip (the local frame to clip coordinates, transposed).
  bool DrawEntryHints(vtkOpenGLRenderWindow* rw, vtkMatrix4x4* localToClip, const int size[2],
    std::string& error);
  bool RayPasses(vtkOpenGLRenderWindow* rw, vtkShaderProgram* program, const int size[2],
    int maxPasses, bool readBack, vtkTextureObject* hints, vtkTextureObject* coverage, PassCounts& counts,
    std::string& error);
  bool CompositeImage(vtkOpenGLRenderWindow* rw, std::string& error);
  // Depth 1 in the bound framebuffer's depth attachment where a ray may
  // enter the mesh (its pixel or one of the 8 around it holds a rasterized
  // entry), 0 elsewhere.
  bool MarkCoverage(vtkOpenGLRenderWindow* rw, vtkTextureObject* hints, const int size[2], std::string& error);
  vtkNew<vtkOpenGLVertexArrayObject> CoverageVAO;
  vtkShaderProgram* CoverageProgram = nullptr;
  // AutoAdjustSampleDistances: the distance for this render.
  float AdjustImageSampleDistance(vtkFaceLinkedVolumeMapper* self, vtkRenderer* ren, vtkVolume* vol);
  std::vector<vtkTextureObject*> BoundTextures;
  void ReleaseBoundTextures()
  {
    for (vtkTextureObject* t : this->BoundTextures)
    {
      t->Deactivate();
    }
    this->BoundTextures.clear();
  }
};

vtkFaceLinkedVolumeMapper::vtkFaceLinkedVolumeMapper()
  : Internals(new vtkInternals)
{
}

vtkFaceLinkedVolumeMapper::~vtkFaceLinkedVolumeMapper() = default;

double vtkFaceLinkedVolumeMapper::GetBytesPerFace() const
{
  const std::size_t nf = this->Internals->NumberOfFaces;
  return nf ? static_cast<double>(this->Internals->GridBytes) / static_cast<double>(nf) : 0.0;
}

vtkIdType vtkFaceLinkedVolumeMapper::GetRasterizedEntryBytes() const
{
  return static_cast<vtkIdType>(this->Internals->HintBytes);
}

int vtkFaceLinkedVolumeMapper::GetVertexIdBits() const
{
  const vtkInternals& in = *this->Internals;
  return in.GridBytes == 0 ? 0 : in.BrickShift > 0 ? 16 : 32;
}

int vtkFaceLinkedVolumeMapper::GetVertexIdsPerTexel() const
{
  return this->Internals->GridBytes == 0 ? 0 : this->Internals->IdsPerTexel;
}

bool vtkFaceLinkedVolumeMapper::GetImplicitVertexOffsets() const
{
  return this->Internals->GridBytes != 0 && this->Internals->FaceSize > 0;
}

double* vtkFaceLinkedVolumeMapper::GetBounds()
{
  // The bounds of the finite points only: a point at infinity (or NaN) would
  // frame the camera on infinite bounds and draw a blank picture. The cells
  // with such points are skipped by the structure's builder, which names
  // them; the first such point is named here.
  vtkInternals& in = *this->Internals;
  vtkUnstructuredGrid* grid = vtkUnstructuredGrid::SafeDownCast(this->GetInput());
  vtkPoints* pts = grid ? grid->GetPoints() : nullptr;
  if (!pts || pts->GetNumberOfPoints() == 0)
  {
    vtkMath::UninitializeBounds(this->Bounds);
    return this->Bounds;
  }
  if (in.BoundsFor != pts || in.BoundsTime < pts->GetMTime())
  {
    double lo[3] = { VTK_DOUBLE_MAX, VTK_DOUBLE_MAX, VTK_DOUBLE_MAX };
    double hi[3] = { -VTK_DOUBLE_MAX, -VTK_DOUBLE_MAX, -VTK_DOUBLE_MAX };
    vtkIdType bad = 0, firstBad = -1;
    for (vtkIdType i = 0; i < pts->GetNumberOfPoints(); ++i)
    {
      double p[3];
      pts->GetPoint(i, p);
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      {
        firstBad = bad++ == 0 ? i : firstBad;
        continue;
      }
      for (int k = 0; k < 3; ++k)
      {
        lo[k] = std::min(lo[k], p[k]);
        hi[k] = std::max(hi[k], p[k]);
      }
    }
    for (int k = 0; k < 3; ++k)
    {
      in.Bounds[2 * k] = lo[k];
      in.Bounds[2 * k + 1] = hi[k];
    }
    if (bad == pts->GetNumberOfPoints())
    {
      vtkMath::UninitializeBounds(in.Bounds);
    }
    if (bad > 0)
    {
      double p[3];
      pts->GetPoint(firstBad, p);
      vtkWarningMacro(<< bad << " points are not finite (the first is point " << firstBad << " at "
                      << p[0] << " " << p[1] << " " << p[2]
                      << "): left out of the bounds, their cells out of the picture");
    }
    in.BoundsFor = pts;
    in.BoundsTime = pts->GetMTime();
  }
  std::copy(in.Bounds, in.Bounds + 6, this->Bounds);
  return this->Bounds;
}

void vtkFaceLinkedVolumeMapper::ReleaseGraphicsResources(vtkWindow* w)
{
  vtkInternals& in = *this->Internals;
  for (GPUBuffer* b : { &in.Planes, &in.Links, &in.VertexOffsets, &in.VertexIds, &in.BrickBases,
         &in.BVHNodes, &in.BVHFaces,
         &in.PointBuffer, &in.CellValues, &in.FanRecords, &in.OpacityPrefix, &in.OpticalX, &in.OpticalY })
  {
    b->Release(w);
  }
  in.TransferTexture->ReleaseGraphicsResources(w);
  in.PsiTexture->ReleaseGraphicsResources(w);
  in.PsiOnGPU = false;
  in.OpticalFor = nullptr;
  in.DepthTexture->ReleaseGraphicsResources(w);
  in.DepthColor->ReleaseGraphicsResources(w);
  in.DepthFBO->ReleaseGraphicsResources(w);
  in.VAO->ReleaseGraphicsResources();
  in.PreparedProgram = nullptr;
  for (vtkInternals::RayStateSet& set : in.RayStates)
  {
    set.Texture->ReleaseGraphicsResources(w);
    set.FBO->ReleaseGraphicsResources(w);
    set.Size[0] = set.Size[1] = 0;
  }
  in.NoRayState->ReleaseGraphicsResources(w);
  in.HintVertices->ReleaseGraphicsResources();
  in.HintFaces.Release(w);
  in.HintTriangles = in.HintBytes = 0;
  in.EntryHints->ReleaseGraphicsResources(w);
  in.EntryHintsDepth->ReleaseGraphicsResources(w);
  in.EntryHintsFBO->ReleaseGraphicsResources(w);
  in.EntryHintsSize[0] = in.EntryHintsSize[1] = 0;
  in.HintVAO->ReleaseGraphicsResources();
  in.HintProgram = nullptr;
  in.ImageSize[0] = in.ImageSize[1] = 0;
  in.CompositeVAO->ReleaseGraphicsResources();
  in.CompositeProgram = nullptr;
  in.CoverageVAO->ReleaseGraphicsResources();
  in.CoverageProgram = nullptr;
  in.GeometryOnGPU = false;
  in.ScalarsFor = nullptr;
  in.TransferFor = nullptr;
  in.DepthSize[0] = in.DepthSize[1] = 0;
  this->GPUMemoryBytes = 0;
  this->LastFanRecordBytes = 0;
  in.GridBytes = 0;
}

bool vtkFaceLinkedVolumeMapper::vtkInternals::UploadGrid(vtkFaceLinkedVolumeMapper* self,
  vtkOpenGLRenderWindow* rw, vtkUnstructuredGrid* grid, bool pointScalars, std::string& error,
  std::string& warnings)
{
  // The mesh's time, not the grid's: new scalar values must not rebuild it.
  // (New points or cell objects may carry older times: compare them too.)
  const vtkMTimeType meshTime = grid->GetMeshMTime();
  const bool sameMesh = this->GeometryFor == grid && this->GeometryTime >= meshTime &&
    this->GeometryPoints == grid->GetPoints() && this->GeometryCells == grid->GetCells();
  // Fan records are a speed-up, not a need: they take at most what the
  // setting and one texture buffer allow, else the grid goes without.
  const std::size_t fanRecordBytes = std::min(static_cast<std::size_t>(self->MaximumFanRecordBytes),
    TexelLimit(self->MaximumTextureBufferTexels) * sizeof(facelinked::GPUPoint));
  if (sameMesh && this->GeometryOnGPU && this->PackedForPoints == pointScalars &&
    this->PackedForFanRecordBytes == fanRecordBytes)
  {
    return true;
  }
  if (!sameMesh || !this->Tracer)
  {
    std::string why;
    this->Tracer.reset();
    if (!vtkFaceLinkedStructureArrays::Obtain(grid, this->Structure, this->Points, why, warnings))
    {
      error = "cannot build the face-linked structure: " + why;
      return false;
    }
    this->Tracer = std::make_unique<facelinked::FaceLinkedTracer>(
      this->Structure, this->Points.data(), static_cast<std::int64_t>(this->Points.size() / 3));
  }
  if (!facelinked::PackForGPU(*this->Tracer, pointScalars, this->Packed, &error))
  {
    return false;
  }
  facelinked::AddFanRecords(this->Packed, fanRecordBytes);
  this->PackedForPoints = pointScalars;
  this->PackedForFanRecordBytes = fanRecordBytes;
  this->LayoutDefines = this->Packed.ShaderDefines();
  this->FaceSize = static_cast<int>(this->Packed.FaceSize);
  this->BrickShift = static_cast<int>(this->Packed.BrickShift);
  const int limit = self->MaximumTextureBufferTexels;
  const facelinked::GPUStructure& g = this->Packed;
  // One vertex id per texel where they fit, else four (FL_IDS_PER_TEXEL):
  // the same bytes either way, but on llvmpipe a fetch gathers every
  // component of the texel for each of the 8 pixels shaded together, and a
  // fan test fetches an id per vertex (4.2 % of the flange's shader
  // instructions went to the three components it did not use).
  const std::size_t references = g.BrickShift ? g.VertexIds16.size() : g.VertexIds32.size();
  this->IdsPerTexel = references <= TexelLimit(limit) ? 1 : 4;
  this->LayoutDefines += "#define FL_IDS_PER_TEXEL " + std::to_string(this->IdsPerTexel) + "\n";
  const int idComps = this->IdsPerTexel;
  const bool ok =
    this->Planes.Upload(rw, g.Planes, 4, VTK_FLOAT, GL_RGBA32F, error, "face planes", limit) &&
    this->Links.Upload(rw, g.Links, 2, VTK_UNSIGNED_INT, GL_RG32UI, error, "face links", limit) &&
    this->VertexOffsets.Upload(rw, g.VertexOffsets, 1, VTK_UNSIGNED_INT, GL_R32UI, error, "vertex offsets", limit) &&
    (g.BrickShift ? this->VertexIds.Upload(rw, g.VertexIds16, idComps, VTK_UNSIGNED_SHORT,
                      idComps == 1 ? GL_R16UI : GL_RGBA16UI, error, "vertex ids", limit)
                  : this->VertexIds.Upload(rw, g.VertexIds32, idComps, VTK_UNSIGNED_INT,
                      idComps == 1 ? GL_R32UI : GL_RGBA32UI, error, "vertex ids", limit)) &&
    this->BrickBases.Upload(rw, g.BrickBases, 1, VTK_UNSIGNED_INT, GL_R32UI, error, "brick bases", limit) &&
    this->BVHNodes.Upload(rw, this->Packed.BVHNodes, 4, VTK_FLOAT, GL_RGBA32F, error, "BVH nodes", limit) &&
    this->BVHFaces.Upload(rw, this->Packed.BVHFaces, 1, VTK_UNSIGNED_INT, GL_R32UI, error, "BVH faces", limit) &&
    this->UploadBoundaryTriangles(rw, error, limit);
  // The GPU holds them now; only the points stay (UploadScalars writes each
  // new scalar array into a copy of them), and of the structure what the
  // later stages read (see vtkInternals).
  this->Origin = this->Structure.Origin;
  this->Diagonal = this->Tracer->Diagonal();
  this->NumberOfFaces = this->Structure.NumberOfFaces();
  this->PartsOverlap = this->Structure.PartsOverlap;
  this->FrontCell.clear();
  this->BackCell.clear();
  if (!pointScalars)
  {
    this->FrontCell = std::move(this->Structure.FrontCell);
    this->BackCell = std::move(this->Structure.BackCell);
  }
  this->Tracer.reset();
  this->Structure = facelinked::FaceLinkedStructure();
  std::vector<double>().swap(this->Points);
  std::vector<facelinked::GPUFacePlane>().swap(this->Packed.Planes);
  std::vector<facelinked::GPUFaceLinks>().swap(this->Packed.Links);
  std::vector<std::uint32_t>().swap(this->Packed.VertexOffsets);
  std::vector<std::uint16_t>().swap(this->Packed.VertexIds16);
  std::vector<std::uint32_t>().swap(this->Packed.VertexIds32);
  std::vector<std::uint32_t>().swap(this->Packed.BrickBases);
  std::vector<facelinked::GPUBVHNode>().swap(this->Packed.BVHNodes);
  std::vector<std::uint32_t>().swap(this->Packed.BVHFaces);
  if (!ok)
  {
    return false;
  }
  this->GeometryFor = grid;
  this->GeometryTime = meshTime;
  this->GeometryPoints = grid->GetPoints();
  this->GeometryCells = grid->GetCells();
  this->GeometryOnGPU = true;
  this->ScalarsFor = nullptr; // the scalar buffers depend on the geometry
  ++self->NumberOfGeometryUploads;
  return true;
}

bool vtkFaceLinkedVolumeMapper::vtkInternals::UploadScalars(vtkFaceLinkedVolumeMapper* self,
  vtkOpenGLRenderWindow* rw, vtkUnstructuredGrid* grid, vtkDataArray* scalars, bool pointScalars,
  std::string& error, std::string& warnings)
{
  if (this->ScalarsFor == scalars && this->ScalarsTime >= scalars->GetMTime() &&
    this->PointScalars == pointScalars)
  {
    return true;
  }
  const vtkIdType expected = pointScalars ? grid->GetNumberOfPoints() : grid->GetNumberOfCells();
  if (scalars->GetNumberOfTuples() != expected)
  {
    error = "the scalar array has " + std::to_string(scalars->GetNumberOfTuples()) +
      " tuples, the grid has " + std::to_string(expected) + (pointScalars ? " points" : " cells");
    return false;
  }
  const vtkFaceLinkedRenderChecks::ScalarRange range = vtkFaceLinkedRenderChecks::FiniteRange(scalars);
  warnings += vtkFaceLinkedRenderChecks::ScalarWarnings(range, scalars);
  this->ScalarShift = range.Lo;
  this->ScalarScale = range.Hi > range.Lo ? 1.0 / (range.Hi - range.Lo) : 1.0;
  auto normalised = [this, scalars](vtkIdType i)
  {
    const double v = vtkFaceLinkedRenderChecks::Usable(scalars->GetComponent(i, 0));
    return static_cast<float>((v - this->ScalarShift) * this->ScalarScale);
  };
  std::vector<facelinked::GPUPoint> pts = this->Packed.Points;
  if (pointScalars)
  {
    for (std::size_t i = 0; i < pts.size(); ++i)
    {
      pts[i].Scalar = normalised(static_cast<vtkIdType>(this->Packed.PointIds[i]));
    }
  }
  const int limit = self->MaximumTextureBufferTexels;
  if (!this->PointBuffer.Upload(rw, pts, 4, VTK_FLOAT, GL_RGBA32F, error, "points", limit))
  {
    return false;
  }
  std::vector<facelinked::GPUPoint> fanRecords(this->Packed.FanRecordPoints.size());
  for (std::size_t i = 0; i < fanRecords.size(); ++i)
  {
    fanRecords[i] = pts[this->Packed.FanRecordPoints[i]];
  }
  if (!this->FanRecords.Upload(rw, fanRecords, 4, VTK_FLOAT, GL_RGBA32F, error, "fan records", limit))
  {
    return false;
  }
  self->LastFanRecordBytes = static_cast<vtkIdType>(fanRecords.size() * sizeof(facelinked::GPUPoint));
  std::vector<float> cellValues;
  if (!pointScalars)
  {
    cellValues.resize(2 * this->FrontCell.size());
    for (std::size_t f = 0; f < this->FrontCell.size(); ++f)
    {
      cellValues[2 * f] = normalised(this->FrontCell[f]);
      cellValues[2 * f + 1] = this->BackCell[f] == facelinked::NoCell ? 0.0f : normalised(this->BackCell[f]);
    }
  }
  if (!this->CellValues.Upload(rw, cellValues, 2, VTK_FLOAT, GL_RG32F, error, "cell values", limit))
  {
    return false;
  }
  this->ScalarsFor = scalars;
  this->ScalarsTime = scalars->GetMTime();
  this->PointScalars = pointScalars;
  return true;
}

bool vtkFaceLinkedVolumeMapper::vtkInternals::UploadTransferFunction(vtkFaceLinkedVolumeMapper* self,
  vtkOpenGLRenderWindow* rw, vtkVolumeProperty* prop, const vtkFaceLinkedRenderChecks::Optics& optics,
  bool preIntegrated, std::string& error)
{
  // One channel: the grey function; three: the RGB function.
  const bool gray = prop->GetColorChannels(0) == 1;
  vtkObject* color = gray ? static_cast<vtkObject*>(prop->GetGrayTransferFunction(0))
                          : static_cast<vtkObject*>(prop->GetRGBTransferFunction(0));
  vtkPiecewiseFunction* opacity = prop->GetScalarOpacity(0);
  const vtkMTimeType transferTime = std::max({ prop->GetMTime(), color->GetMTime(), opacity->GetMTime() });
  if (this->TransferFor != prop || this->TransferTime < transferTime)
  {
    // The table samples the functions both backends use (the checked copy
    // of the property's functions), over their node range.
    const facelinked::TransferFunction& tf = optics.Function;
    this->Range[0] = optics.Range[0];
    this->Range[1] = optics.Range[1];
    this->ClampColor = tf.ClampColor;
    this->ClampOpacity = tf.ClampOpacity;
    const int n = self->TransferFunctionSize;
    std::vector<float> table(4 * static_cast<std::size_t>(n));
    std::vector<float> prefix(static_cast<std::size_t>(n));
    float visible = 0.0f;
    for (int i = 0; i < n; ++i)
    {
      const double s = this->Range[0] + (this->Range[1] - this->Range[0]) * i / (n - 1);
      const glm::dvec3 c = tf.Color(s);
      const double a = tf.Opacity(s);
      table[4 * i] = static_cast<float>(c.x);
      table[4 * i + 1] = static_cast<float>(c.y);
      table[4 * i + 2] = static_cast<float>(c.z);
      table[4 * i + 3] = static_cast<float>(a);
      // Prefix counts of visible entries: a scalar range is transparent when
      // the count does not change across it (the shader's Transparent()).
      visible += a > 0.0 ? 1.0f : 0.0f;
      prefix[static_cast<std::size_t>(i)] = visible;
    }
    this->TransferTexture->SetContext(rw);
    this->TransferTexture->SetWrapS(vtkTextureObject::ClampToEdge);
    this->TransferTexture->SetWrapT(vtkTextureObject::ClampToEdge);
    this->TransferTexture->SetMinificationFilter(vtkTextureObject::Linear);
    this->TransferTexture->SetMagnificationFilter(vtkTextureObject::Linear);
    this->TransferTexture->SetInternalFormat(GL_RGBA32F);
    if (!this->TransferTexture->Create2DFromRaw(n, 1, 4, VTK_FLOAT, table.data()))
    {
      error = "cannot create the transfer-function texture";
      return false;
    }
    if (!this->OpacityPrefix.Upload(rw, prefix, 1, VTK_FLOAT, GL_R32F, error, "opacity prefix", 0))
    {
      return false;
    }
    this->TransferFor = prop;
    this->TransferTime = transferTime;
  }
  // Pre-integration: the psi table once, the nodes when the functions or the
  // scalars' normalisation change.
  if (preIntegrated && !this->PsiOnGPU)
  {
    const int psiSize = 512;
    const std::vector<float> psi = facelinked::PsiTable(psiSize);
    this->PsiTexture->SetContext(rw);
    this->PsiTexture->SetWrapS(vtkTextureObject::ClampToEdge);
    this->PsiTexture->SetWrapT(vtkTextureObject::ClampToEdge);
    this->PsiTexture->SetMinificationFilter(vtkTextureObject::Linear);
    this->PsiTexture->SetMagnificationFilter(vtkTextureObject::Linear);
    this->PsiTexture->SetInternalFormat(GL_R32F);
    if (!this->PsiTexture->Create2DFromRaw(psiSize, psiSize, 1, VTK_FLOAT, const_cast<float*>(psi.data())))
    {
      error = "cannot create the pre-integration table";
      return false;
    }
    this->PsiOnGPU = true;
  }
  if (preIntegrated &&
    (this->OpticalFor != prop || this->OpticalTime < transferTime ||
      this->OpticalShift != this->ScalarShift || this->OpticalScale != this->ScalarScale))
  {
    this->Optical = facelinked::BuildOpticalNodes(optics.Function, optics.UnitDistance);
    std::vector<float> xs, ys;
    for (std::size_t i = 0; i < this->Optical.X.size(); ++i)
    {
      xs.push_back(static_cast<float>((this->Optical.X[i] - this->ScalarShift) * this->ScalarScale));
      for (int c = 0; c < 4; ++c)
      {
        ys.push_back(static_cast<float>(this->Optical.Y[i][c]));
      }
    }
    if (!this->OpticalX.Upload(rw, xs, 1, VTK_FLOAT, GL_R32F, error, "pre-integration nodes", 0) ||
      !this->OpticalY.Upload(rw, ys, 4, VTK_FLOAT, GL_RGBA32F, error, "pre-integration nodes", 0))
    {
      return false;
    }
    this->OpticalFor = prop;
    this->OpticalTime = transferTime;
    this->OpticalShift = this->ScalarShift;
    this->OpticalScale = this->ScalarScale;
  }
  this->GridBytes = this->Planes.Bytes + this->Links.Bytes + this->VertexOffsets.Bytes +
    this->VertexIds.Bytes + this->BrickBases.Bytes +
    this->BVHNodes.Bytes + this->BVHFaces.Bytes + this->PointBuffer.Bytes + this->CellValues.Bytes +
    (this->Packed.FanRecords() ? this->FanRecords.Bytes : 0);
  self->GPUMemoryBytes = static_cast<vtkIdType>(this->GridBytes + this->HintBytes) +
    16 * self->TransferFunctionSize + static_cast<vtkIdType>(this->OpacityPrefix.Bytes);
  self->NumberOfPreIntegrationNodes = preIntegrated ? static_cast<int>(this->Optical.X.size()) : 0;
  // What pre-integration holds, while it is allocated (it stays after a
  // switch to sampling, for a switch back).
  self->GPUMemoryBytes += static_cast<vtkIdType>(
    (this->PsiOnGPU ? 4 * 512 * 512 : 0) + this->OpticalX.Bytes + this->OpticalY.Bytes);
  return true;
}

bool vtkFaceLinkedVolumeMapper::vtkInternals::CaptureDepth(
  vtkOpenGLRenderWindow* rw, Viewport& vp, std::string& error)
{
  vtkOpenGLState* state = rw->GetState();
  // The pass keeps a depth and a colour texture of the viewport's size: a
  // viewport beyond the texture limit cannot be drawn (it crashed before).
  GLint maxTexture = 0;
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &maxTexture);
  if (vp.Width > maxTexture || vp.Height > maxTexture)
  {
    error = "the viewport is " + std::to_string(vp.Width) + " x " + std::to_string(vp.Height) +
      " pixels, more than this OpenGL's GL_MAX_TEXTURE_SIZE (" + std::to_string(maxTexture) +
      ") allows: render a smaller window, or tiles of one (vtkRenderLargeImage)";
    return false;
  }
  // Blit (not copy) the depth of whatever framebuffer the renderer draws
  // into: it may be multisampled, and ParaView renders into its own
  // framebuffers, not into 0 (vtkOpenGLGPUVolumeRayCastMapper does the
  // same). A depth blit needs our depth texture in the source's format.
  GLint drawFramebuffer = 0;
  glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &drawFramebuffer);
  vp.DrawFramebuffer = drawFramebuffer;
  state->PushReadFramebufferBinding();
  state->vtkglBindFramebuffer(GL_READ_FRAMEBUFFER, static_cast<unsigned int>(drawFramebuffer));
  // The default framebuffer names its depth buffer GL_DEPTH, others
  // GL_DEPTH_ATTACHMENT.
  const GLenum depthAttachment = drawFramebuffer == 0 ? GL_DEPTH : GL_DEPTH_ATTACHMENT;
  GLint depthBits = 0, stencilBits = 0, depthType = 0;
  glGetFramebufferAttachmentParameteriv(GL_READ_FRAMEBUFFER, depthAttachment,
    GL_FRAMEBUFFER_ATTACHMENT_DEPTH_SIZE, &depthBits);
  glGetFramebufferAttachmentParameteriv(GL_READ_FRAMEBUFFER, depthAttachment,
    GL_FRAMEBUFFER_ATTACHMENT_STENCIL_SIZE, &stencilBits);
  glGetFramebufferAttachmentParameteriv(GL_READ_FRAMEBUFFER, depthAttachment,
    GL_FRAMEBUFFER_ATTACHMENT_COMPONENT_TYPE, &depthType);
  const int depthFormat = stencilBits > 0 ? -1
    : depthType == GL_FLOAT                 ? vtkTextureObject::Float32
    : depthBits >= 32                       ? vtkTextureObject::Fixed32
    : depthBits >= 24                       ? vtkTextureObject::Fixed24
                                            : vtkTextureObject::Fixed16;
  vp.HasDepth = depthBits > 0;
  if (vp.HasDepth &&
    (this->DepthSize[0] != vp.Width || this->DepthSize[1] != vp.Height || this->DepthFormat != depthFormat))
  {
    for (vtkTextureObject* t : { this->DepthTexture.GetPointer(), this->DepthColor.GetPointer() })
    {
      t->ReleaseGraphicsResources(rw);
      t->SetContext(rw);
      t->SetWrapS(vtkTextureObject::ClampToEdge);
      t->SetWrapT(vtkTextureObject::ClampToEdge);
      t->SetMinificationFilter(vtkTextureObject::Nearest);
      t->SetMagnificationFilter(vtkTextureObject::Nearest);
    }
    const bool allocated = (depthFormat < 0
                               ? this->DepthTexture->AllocateDepthStencil(vp.Width, vp.Height)
                               : this->DepthTexture->AllocateDepth(vp.Width, vp.Height, depthFormat)) &&
      this->DepthColor->Allocate2D(vp.Width, vp.Height, 4, VTK_UNSIGNED_CHAR);
    if (!allocated)
    {
      state->PopReadFramebufferBinding();
      error = "cannot allocate the " + std::to_string(vp.Width) + " x " + std::to_string(vp.Height) +
        " depth and colour textures of the pass (out of GPU memory?)";
      return false;
    }
    this->DepthFBO->ReleaseGraphicsResources(rw);
    this->DepthFBO->SetContext(rw);
    state->PushDrawFramebufferBinding();
    this->DepthFBO->Bind(GL_DRAW_FRAMEBUFFER);
    this->DepthFBO->AddDepthAttachment(this->DepthTexture);
    this->DepthFBO->AddColorAttachment(0, this->DepthColor);
    state->PopDrawFramebufferBinding();
    this->DepthSize[0] = vp.Width;
    this->DepthSize[1] = vp.Height;
    this->DepthFormat = depthFormat;
  }
  if (vp.HasDepth)
  {
    state->PushDrawFramebufferBinding();
    this->DepthFBO->Bind(GL_DRAW_FRAMEBUFFER);
    state->vtkglBlitFramebuffer(vp.X0, vp.Y0, vp.X0 + vp.Width, vp.Y0 + vp.Height, 0, 0, vp.Width,
      vp.Height, GL_DEPTH_BUFFER_BIT, GL_NEAREST);
    state->PopDrawFramebufferBinding();
  }
  state->PopReadFramebufferBinding();
  return true;
}

vtkShaderProgram* vtkFaceLinkedVolumeMapper::vtkInternals::PrepareRayPass(
  vtkFaceLinkedVolumeMapper* self, vtkOpenGLRenderWindow* rw, vtkRenderer* ren, vtkVolume* vol,
  const Viewport& vp, facelinked::InterpolationMode mode, bool preIntegrated, std::string& error)
{
  const double unitDistance = vol->GetProperty()->GetScalarOpacityUnitDistance(0);
  // One program per layout variant and mode: a mode change compiles (or
  // takes from VTK's shader cache) another, as vtkOpenGLGPUVolumeRayCastMapper
  // rebuilds its shader when its blend mode changes.
  const std::string defines = this->LayoutDefines + ModeDefines(mode, preIntegrated);
  if (defines != this->FragmentDefines || this->FragmentSource.empty())
  {
    this->FragmentSource = FragmentShader(defines);
    this->FragmentDefines = defines;
  }
  vtkShaderProgram* program = ReadyQuadProgram(rw, this->FragmentSource.c_str(), this->VAO,
    this->PreparedProgram, "the face-linked ray-casting shader", error);
  if (!program)
  {
    return nullptr;
  }

  // The pixel rays: near- and far-plane points as affine functions of NDC
  // (x, y), in double, in the local frame. (At a fixed NDC z the
  // unprojection of VTK's projections is affine in x and y.)
  vtkCamera* cam = ren->GetActiveCamera();
  vtkNew<vtkMatrix4x4> modelToNdc, ndcToModel;
  ModelToClip(ren, vol, vp, modelToNdc);
  vtkMatrix4x4::Invert(modelToNdc, ndcToModel);
  auto toLocal = [&](double x, double y, double z, double p[3])
  {
    const double in4[4] = { x, y, z, 1.0 };
    double out4[4];
    ndcToModel->MultiplyPoint(in4, out4);
    for (int k = 0; k < 3; ++k)
    {
      p[k] = out4[k] / out4[3] - this->Origin[k];
    }
  };
  for (const auto& plane : { std::make_pair(-1.0, "uNear"), std::make_pair(1.0, "uFar") })
  {
    double c[3], px[3], py[3];
    toLocal(0.0, 0.0, plane.first, c);
    toLocal(1.0, 0.0, plane.first, px);
    toLocal(0.0, 1.0, plane.first, py);
    const float origin[3] = { float(c[0]), float(c[1]), float(c[2]) };
    const float dx[3] = { float(px[0] - c[0]), float(px[1] - c[1]), float(px[2] - c[2]) };
    const float dy[3] = { float(py[0] - c[0]), float(py[1] - c[1]), float(py[2] - c[2]) };
    program->SetUniform3f((std::string(plane.second) + "Origin").c_str(), origin);
    program->SetUniform3f((std::string(plane.second) + "DX").c_str(), dx);
    program->SetUniform3f((std::string(plane.second) + "DY").c_str(), dy);
  }
  // Local vectors to world lengths: the linear part of the volume's matrix
  // (column-major for GLSL).
  float linear[9];
  for (int r = 0; r < 3; ++r)
  {
    for (int c = 0; c < 3; ++c)
    {
      linear[c * 3 + r] = static_cast<float>(vol->GetMatrix()->GetElement(r, c));
    }
  }
  program->SetUniformMatrix3x3("uLocalToWorldLinear", linear);
  // Clipping planes, moved from the world into the local frame in double:
  // keep n.(x_world - p) >= 0 with x_world = A (x_local + Origin) + c.
  {
    float planes[6 * 4];
    int count = 0;
    vtkPlaneCollection* collection = self->GetClippingPlanes();
    vtkMatrix4x4* m = vol->GetMatrix();
    for (int i = 0; collection && i < collection->GetNumberOfItems() && count < 6; ++i)
    {
      vtkPlane* plane = collection->GetItem(i);
      double n[3], p[3];
      plane->GetNormal(n);
      plane->GetOrigin(p);
      double d = 0.0;
      for (int r = 0; r < 3; ++r)
      {
        double worldOfOrigin = m->GetElement(r, 3);
        for (int c = 0; c < 3; ++c)
        {
          worldOfOrigin += m->GetElement(r, c) * this->Origin[c];
        }
        d += n[r] * (worldOfOrigin - p[r]);
      }
      for (int c = 0; c < 3; ++c)
      {
        double nl = 0.0;
        for (int r = 0; r < 3; ++r)
        {
          nl += m->GetElement(r, c) * n[r];
        }
        planes[4 * count + c] = static_cast<float>(nl);
      }
      planes[4 * count + 3] = static_cast<float>(d);
      ++count;
    }
    // Once per change of the number of planes, not every frame.
    const int given = collection ? collection->GetNumberOfItems() : 0;
    if (given > 6 && given != this->WarnedPlanes)
    {
      vtkWarningWithObjectMacro(
        self, << "only the first 6 of " << given << " clipping planes are used");
    }
    this->WarnedPlanes = given;
    program->SetUniformi("uNumberOfClippingPlanes", count);
    if (count > 0)
    {
      program->SetUniform4fv("uClippingPlanes", count, planes);
    }
  }
  double clip[2];
  cam->GetClippingRange(clip);
  const float clipRange[2] = { static_cast<float>(clip[0]), static_cast<float>(clip[1]) };
  program->SetUniform2f("uClipRange", clipRange);
  program->SetUniformi("uParallel", cam->GetParallelProjection() ? 1 : 0);

  struct Binding
  {
    const char* Name;
    vtkTextureObject* Texture;
  };
  const Binding bindings[] = { { "uFacePlanes", this->Planes.Texture },
    { "uFaceLinks", this->Links.Texture }, { "uVertexIds", this->VertexIds.Texture },
    // The layout's optional buffers, only where its variant declares them.
    { "uVertexOffsets", this->FaceSize == 0 ? this->VertexOffsets.Texture.GetPointer() : nullptr },
    { "uBrickBases", this->BrickShift > 0 && this->BrickShift < 31 ? this->BrickBases.Texture.GetPointer() : nullptr },
    { "uPoints", this->PointBuffer.Texture }, { "uFaceCellValues", this->CellValues.Texture },
    { "uFanRecords", this->Packed.FanRecords() ? this->FanRecords.Texture.GetPointer() : nullptr },
    { "uBVHNodes", this->BVHNodes.Texture }, { "uBVHFaces", this->BVHFaces.Texture },
    { "uTransferFunction", this->TransferTexture }, { "uOpaqueDepth", this->DepthTexture },
    { "uOpacityPrefix", this->OpacityPrefix.Texture },
    // Without pre-integration the samplers still need a valid texture: any
    // bound one serves, they are not read.
    { "uPsiTable", preIntegrated ? this->PsiTexture.GetPointer() : this->TransferTexture.GetPointer() },
    { "uOpticalX", preIntegrated ? this->OpticalX.Texture.GetPointer() : this->OpacityPrefix.Texture.GetPointer() },
    { "uOpticalY", preIntegrated ? this->OpticalY.Texture.GetPointer() : this->Planes.Texture.GetPointer() } };
  this->BoundTextures.clear();
  for (const Binding& b : bindings)
  {
    if (!b.Texture)
    {
      continue;
    }
    b.Texture->Activate();
    program->SetUniformi(b.Name, b.Texture->GetTextureUnit());
    this->BoundTextures.push_back(b.Texture);
  }
  program->SetUniformi("uSkipTransparent", self->SkipTransparentCells ? 1 : 0);
  if (preIntegrated)
  {
    program->SetUniformi("uOpticalCount", static_cast<int>(this->Optical.X.size()));
    const float below[4] = { float(this->Optical.Below[0]), float(this->Optical.Below[1]),
      float(this->Optical.Below[2]), float(this->Optical.Below[3]) };
    const float above[4] = { float(this->Optical.Above[0]), float(this->Optical.Above[1]),
      float(this->Optical.Above[2]), float(this->Optical.Above[3]) };
    program->SetUniform4f("uOpticalBelow", below);
    program->SetUniform4f("uOpticalAbove", above);
  }
  // The transfer functions' range in the scalars' normalised units.
  const float range[2] = { static_cast<float>((this->Range[0] - this->ScalarShift) * this->ScalarScale),
    static_cast<float>((this->Range[1] - this->ScalarShift) * this->ScalarScale) };
  program->SetUniform2f("uScalarRange", range);
  program->SetUniformf("uUnitDistance", static_cast<float>(unitDistance));
  const double diag = this->Diagonal;
  // World units: the model diagonal scaled by the volume's matrix (its
  // mean linear scale).
  const double scale = std::cbrt(std::abs(vol->GetMatrix()->Determinant()));
  const double sample = self->SampleDistance > 0.0 ? self->SampleDistance : diag * scale / 500.0;
  program->SetUniformf("uSampleDistance", static_cast<float>(sample));
  const bool sampling = mode == facelinked::InterpolationMeanValue || !preIntegrated;
  if (sampling && sample * facelinked::MaxSamplesPerSegment < diag * scale && sample != this->WarnedSample)
  {
    vtkWarningWithObjectMacro(self, << "SampleDistance " << sample << " asks for more than "
                                    << facelinked::MaxSamplesPerSegment
                                    << " samples in cell segments longer than "
                                    << sample * facelinked::MaxSamplesPerSegment
                                    << "; those are sampled " << facelinked::MaxSamplesPerSegment
                                    << " times, as on the CPU");
  }
  this->WarnedSample = sampling ? sample : 0.0;
  // The walk's bounds and mode, as its CPU twin has them (FaceLinkedWalk.h).
  program->SetUniformi("uMaxLoop", static_cast<int>(this->Packed.MaxFacesPerCell));
  program->SetUniformi("uPartsOverlap", this->PartsOverlap ? 1 : 0);
  // Mesa's llvmpipe ends a shader invocation's loops after 65535 iterations
  // in all (see the shader): a ray's loops give up at 40000 of its own, and
  // the shader's probe (uProbeLoops) catches a group of pixels whose paths
  // differ so much that the group ran out first; either way the ray goes
  // on from its last checkpoint in the next pass. It stops at a checkpoint
  // of its own accord past uPassBudget, 24000 there: what is left below
  // 40000 serves the cell it is in. Other drivers: no budget, one pass
  // unless LoopIterationsPerPass asks for shorter ones.
  const char* glRenderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  const bool llvmpipe = glRenderer && std::strstr(glRenderer, "llvmpipe");
  self->LoopBudget = llvmpipe ? 40000 : 0;
  program->SetUniformi("uLoopBudget", llvmpipe ? self->LoopBudget : VTK_INT_MAX);
  program->SetUniformi("uPassBudget", this->PassBudget(self, llvmpipe));
  program->SetUniformi("uProbeLoops", 2);
  program->SetUniformi("uMaxCrossings",
    static_cast<int>(std::min<std::size_t>(2 * this->NumberOfFaces + 64,
      static_cast<std::size_t>(self->MaximumNumberOfCrossings))));
  program->SetUniformf("uDiagonal", static_cast<float>(diag));
  program->SetUniformi("uUseDepth", vp.HasDepth ? 1 : 0);
  program->SetUniformi("uClampColor", this->ClampColor ? 1 : 0);
  program->SetUniformi("uClampOpacity", this->ClampOpacity ? 1 : 0);

  return program;
}

namespace
{
// A 3D RGBA32UI texture of `layers` layers, filtered Nearest (an integer
// texture is incomplete with a linear filter, and reads as zero).
bool AllocateIntegerLayers(vtkOpenGLRenderWindow* rw, vtkTextureObject* t, int width, int height, int layers)
{
  t->ReleaseGraphicsResources(rw);
  t->SetContext(rw);
  t->SetWrapS(vtkTextureObject::ClampToEdge);
  t->SetWrapT(vtkTextureObject::ClampToEdge);
  t->SetWrapR(vtkTextureObject::ClampToEdge);
  t->SetMinificationFilter(vtkTextureObject::Nearest);
  t->SetMagnificationFilter(vtkTextureObject::Nearest);
  // VTK 9.2 derives normalised formats for integer types: name them.
  t->SetInternalFormat(GL_RGBA32UI);
  t->SetFormat(GL_RGBA_INTEGER);
  t->SetDataType(GL_UNSIGNED_INT);
  return t->Allocate3D(width, height, layers, 4, VTK_UNSIGNED_INT);
}
} // namespace

bool vtkFaceLinkedVolumeMapper::vtkInternals::AllocateRayStates(
  vtkOpenGLRenderWindow* rw, int index, const int size[2], std::string& error)
{
  RayStateSet& set = this->RayStates[index];
  if (set.Size[0] == size[0] && set.Size[1] == size[1])
  {
    return true;
  }
  if (!AllocateIntegerLayers(rw, set.Texture, size[0], size[1], facelinked::RayStateLayers))
  {
    error = "cannot allocate the ray state of a " + std::to_string(size[0]) + " x " +
      std::to_string(size[1]) + " image (" +
      std::to_string(16 * facelinked::RayStateLayers) + " bytes per ray; out of GPU memory?)";
    return false;
  }
  vtkOpenGLState* state = rw->GetState();
  set.FBO->ReleaseGraphicsResources(rw);
  set.FBO->SetContext(rw);
  state->PushDrawFramebufferBinding();
  set.FBO->Bind(GL_DRAW_FRAMEBUFFER);
  for (int layer = 0; layer < facelinked::RayStateLayers; ++layer)
  {
    set.FBO->AddColorAttachment(layer, set.Texture, layer);
  }
  const bool complete = set.FBO->CheckFrameBufferStatus(GL_DRAW_FRAMEBUFFER);
  state->PopDrawFramebufferBinding();
  if (!complete)
  {
    error = "this OpenGL cannot render into the ray state's integer layers (framebuffer incomplete)";
    return false;
  }
  set.Size[0] = size[0];
  set.Size[1] = size[1];
  return true;
}

bool vtkFaceLinkedVolumeMapper::vtkInternals::DrawEntryHints(vtkOpenGLRenderWindow* rw,
  vtkMatrix4x4* localToClip, const int size[2], std::string& error)
{
  static const char* const vs = "//VTK::System::Dec\n"
                                "in vec3 vertexMC;\n"
                                "uniform mat4 uLocalToClip;\n"
                                "void main() { gl_Position = uLocalToClip * vec4(vertexMC, 1.0); }\n";
  static const char* const fs =
    "//VTK::System::Dec\n"
    "#extension GL_ARB_explicit_attrib_location : require\n"
    "uniform usamplerBuffer uTriangleFaces;\n"
    "layout(location = 0) out uvec4 fragHint;\n"
    "//VTK::Output::Dec\n"
    "void main()\n"
    "{\n"
    "  uint f = texelFetch(uTriangleFaces, gl_PrimitiveID).x + 1u;\n"
    "  fragHint = uvec4(f, f, 0u, 0u);\n"
    "}\n";
  vtkShaderProgram* program = rw->GetShaderCache()->ReadyShaderProgram(vs, fs, "");
  if (!program)
  {
    error = "the shader that rasterizes the entries does not compile or link (see the error above)";
    return false;
  }
  if (this->HintProgram != program)
  {
    this->HintVAO->ReleaseGraphicsResources();
    this->HintVAO->Bind();
    if (!this->HintVAO->AddAttributeArray(
          program, this->HintVertices, "vertexMC", 0, 3 * sizeof(float), VTK_FLOAT, 3, false))
    {
      error = "cannot bind the boundary triangles to the entry shader";
      return false;
    }
    this->HintVAO->Release();
    this->HintProgram = program;
  }
  vtkOpenGLState* state = rw->GetState();
  if (this->EntryHintsSize[0] != size[0] || this->EntryHintsSize[1] != size[1])
  {
    this->EntryHintsDepth->ReleaseGraphicsResources(rw);
    this->EntryHintsDepth->SetContext(rw);
    if (!AllocateIntegerLayers(rw, this->EntryHints, size[0], size[1], 1) ||
      !this->EntryHintsDepth->AllocateDepth(size[0], size[1], vtkTextureObject::Float32))
    {
      error = "cannot allocate the " + std::to_string(size[0]) + " x " + std::to_string(size[1]) +
        " entry image (out of GPU memory?)";
      return false;
    }
    this->EntryHintsFBO->ReleaseGraphicsResources(rw);
    this->EntryHintsFBO->SetContext(rw);
    state->PushDrawFramebufferBinding();
    this->EntryHintsFBO->Bind(GL_DRAW_FRAMEBUFFER);
    this->EntryHintsFBO->AddColorAttachment(0, this->EntryHints, 0);
    this->EntryHintsFBO->AddDepthAttachment(this->EntryHintsDepth);
    state->PopDrawFramebufferBinding();
    this->EntryHintsSize[0] = size[0];
    this->EntryHintsSize[1] = size[1];
  }
  this->HintFaces.Texture->Activate();
  program->SetUniformi("uTriangleFaces", this->HintFaces.Texture->GetTextureUnit());
  program->SetUniformMatrix("uLocalToClip", localToClip);
  state->PushDrawFramebufferBinding();
  this->EntryHintsFBO->Bind(GL_DRAW_FRAMEBUFFER);
  this->EntryHintsFBO->ActivateDrawBuffer(0);
  {
    vtkOpenGLState::ScopedglViewport viewport(state);
    vtkOpenGLState::ScopedglEnableDisable scissor(state, GL_SCISSOR_TEST);
    vtkOpenGLState::ScopedglEnableDisable depthTest(state, GL_DEPTH_TEST);
    vtkOpenGLState::ScopedglEnableDisable blend(state, GL_BLEND);
    vtkOpenGLState::ScopedglEnableDisable cull(state, GL_CULL_FACE);
    vtkOpenGLState::ScopedglDepthMask depthMask(state);
    vtkOpenGLState::ScopedglDepthFunc depthFunc(state);
    vtkOpenGLState::ScopedglColorMask colorMask(state);
    state->vtkglDisable(GL_SCISSOR_TEST);
    state->vtkglDisable(GL_BLEND);
    state->vtkglDisable(GL_CULL_FACE);
    state->vtkglEnable(GL_DEPTH_TEST);
    state->vtkglDepthMask(GL_TRUE);
    state->vtkglViewport(0, 0, size[0], size[1]);
    // Integer colour is cleared with glClearBuffer (glClear's colour is a
    // float one); the depth twice, for the nearest and for the farthest.
    const GLuint none[4] = { 0, 0, 0, 0 };
    state->vtkglColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glClearBufferuiv(GL_COLOR, 0, none);
    const GLfloat far = 1.0f, near = 0.0f;
    this->HintVAO->Bind();
    glClearBufferfv(GL_DEPTH, 0, &far);
    state->vtkglDepthFunc(GL_LESS);
    state->vtkglColorMask(GL_TRUE, GL_FALSE, GL_FALSE, GL_FALSE);
    glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(3 * this->HintTriangles));
    glClearBufferfv(GL_DEPTH, 0, &near);
    state->vtkglDepthFunc(GL_GREATER);
    state->vtkglColorMask(GL_FALSE, GL_TRUE, GL_FALSE, GL_FALSE);
    glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(3 * this->HintTriangles));
    this->HintVAO->Release();
  }
  state->PopDrawFramebufferBinding();
  this->HintFaces.Texture->Deactivate();
  return true;
}

bool vtkFaceLinkedVolumeMapper::vtkInternals::RayPasses(vtkOpenGLRenderWindow* rw,
  vtkShaderProgram* program, const int size[2], int maxPasses, bool readBack, vtkTextureObject* hints,
  vtkTextureObject* coverage, PassCounts& counts, std::string& error)
{
  vtkOpenGLState* state = rw->GetState();
  if (this->NoRayState->GetHandle() == 0 &&
    !AllocateIntegerLayers(rw, this->NoRayState, 1, 1, facelinked::RayStateLayers))
  {
    error = "cannot allocate a 1 x 1 ray state texture";
    return false;
  }
  if (!this->AllocateRayStates(rw, 0, size, error))
  {
    return false;
  }
  this->ImageSize[0] = size[0];
  this->ImageSize[1] = size[1];
  const std::size_t rays = static_cast<std::size_t>(size[0]) * size[1];
  counts = PassCounts();
  vtkOpenGLState::ScopedglViewport viewport(state);
  // The renderer's scissor box is the viewport's, in the window: it would
  // cut this image where the viewport does not start at the origin.
  vtkOpenGLState::ScopedglEnableDisable scissor(state, GL_SCISSOR_TEST);
  vtkOpenGLState::ScopedglEnableDisable depthTest(state, GL_DEPTH_TEST);
  vtkOpenGLState::ScopedglEnableDisable blend(state, GL_BLEND);
  vtkOpenGLState::ScopedglDepthMask depthMask(state);
  vtkOpenGLState::ScopedglDepthFunc depthFunc(state);
  state->vtkglDisable(GL_SCISSOR_TEST);
  state->vtkglDisable(GL_DEPTH_TEST);
  state->vtkglDisable(GL_BLEND);
  state->vtkglDepthMask(GL_FALSE);
  state->vtkglViewport(0, 0, size[0], size[1]);
  bool ok = true;
  for (int pass = 0; pass < maxPasses; ++pass)
  {
    // Pass k writes set k % 2 and reads the other.
    const int write = pass % 2;
    if (!this->AllocateRayStates(rw, write, size, error))
    {
      ok = false;
      break;
    }
    vtkTextureObject* input = pass > 0 ? this->RayStates[1 - write].Texture.GetPointer()
      : hints                        ? hints
                                     : this->NoRayState.GetPointer();
    input->Activate();
    program->SetUniformi("uRayStateIn", input->GetTextureUnit());
    program->SetUniformi("uResume", pass == 0 ? 0 : 1);
    program->SetUniformi("uEntryHints", pass == 0 && hints ? 1 : 0);
    program->SetUniformi("uLastPass", pass + 1 == maxPasses ? 1 : 0);
    state->PushDrawFramebufferBinding();
    this->RayStates[write].FBO->Bind(GL_DRAW_FRAMEBUFFER);
    this->RayStates[write].FBO->ActivateDrawBuffers(facelinked::RayStateLayers);
    // The first pass shades only the rays MarkCoverage marks: the others
    // are done and transparent, and on llvmpipe an 8-pixel group that the
    // early depth test masks off entirely skips the shader, where a
    // full-screen quad ran all of its code, masked, for every group.
    const bool skip = pass == 0 && coverage;
    if (skip)
    {
      const GLuint zero[4] = { 0, 0, 0, 0 }, done[4] = { facelinked::RayDone, 0, 0, 0 };
      for (int layer = 0; layer < facelinked::RayStateLayers; ++layer)
      {
        glClearBufferuiv(GL_COLOR, layer, layer == 1 ? done : zero);
      }
      this->RayStates[write].FBO->AddDepthAttachment(coverage);
      if (!this->MarkCoverage(rw, hints, size, error))
      {
        this->RayStates[write].FBO->RemoveDepthAttachment();
        state->PopDrawFramebufferBinding();
        input->Deactivate();
        ok = false;
        break;
      }
      rw->GetShaderCache()->ReadyShaderProgram(program);
      state->vtkglEnable(GL_DEPTH_TEST);
      state->vtkglDepthFunc(GL_LESS);
      glDepthRange(0.0, 0.0); // the quad at depth 0: drawn where 1 was marked
    }
    this->VAO->Bind();
    vtkOpenGLRenderUtilities::DrawFullScreenQuad();
    this->VAO->Release();
    if (skip)
    {
      glDepthRange(0.0, 1.0);
      state->vtkglDisable(GL_DEPTH_TEST);
      this->RayStates[write].FBO->RemoveDepthAttachment();
    }
    state->PopDrawFramebufferBinding();
    input->Deactivate();
    this->LastRayState = write;
    counts.Passes = pass + 1;
    if (!readBack)
    {
      break;
    }
    // The stage words (layer 1, x): how many rays go on, and how many
    // were given up.
    this->StageWords.resize(rays);
    state->PushReadFramebufferBinding();
    this->RayStates[write].FBO->Bind(GL_READ_FRAMEBUFFER);
    state->vtkglReadBuffer(GL_COLOR_ATTACHMENT1);
    glReadPixels(0, 0, size[0], size[1], GL_RED_INTEGER, GL_UNSIGNED_INT, this->StageWords.data());
    state->PopReadFramebufferBinding();
    std::size_t going = 0;
    counts.GivenUp = counts.OverBudget = counts.EnteredByHint = 0;
    for (const std::uint32_t word : this->StageWords)
    {
      const std::uint32_t stage = word & facelinked::RayStageMask;
      going += stage < facelinked::RayDone ? 1 : 0;
      counts.GivenUp += stage >= facelinked::RayGivenUp ? 1 : 0;
      counts.OverBudget += stage == facelinked::RayOverBudget ? 1 : 0;
      counts.EnteredByHint += (word & facelinked::RayEnteredByHint) ? 1 : 0;
    }
    if (going == 0)
    {
      break;
    }
  }
  this->ReleaseBoundTextures();
  return ok;
}

bool vtkFaceLinkedVolumeMapper::vtkInternals::MarkCoverage(
  vtkOpenGLRenderWindow* rw, vtkTextureObject* hints, const int size[2], std::string& error)
{
  // A ray whose pixel no boundary triangle covers can still meet the mesh
  // where its centre lies on a triangle's edge that the rasterizer gives to
  // no triangle (the silhouette's right and top edges: OpenGL's rule for
  // shared edges) or within the rasterizer's rounding of one: the pixels
  // next to a covered one run the walk too, and find their entries in the
  // BVH. (What this misses: a part of the mesh thinner than a pixel and
  // seen edge-on, whose edge passes through a pixel centre no other
  // triangle near it covers.)
  static const char* const fs =
    "//VTK::System::Dec\n"
    "in vec2 texCoord;\n"
    "uniform usampler3D uHints;\n"
    "uniform ivec2 uImageSize;\n"
    "//VTK::Output::Dec\n"
    "void main()\n"
    "{\n"
    "  ivec2 p = ivec2(texCoord * vec2(uImageSize));\n"
    "  uint near = 0u;\n"
    "  for (int dy = -1; dy <= 1; ++dy)\n"
    "  {\n"
    "    for (int dx = -1; dx <= 1; ++dx)\n"
    "    {\n"
    "      ivec2 q = clamp(p + ivec2(dx, dy), ivec2(0), uImageSize - 1);\n"
    "      near |= texelFetch(uHints, ivec3(q, 0), 0).x;\n"
    "    }\n"
    "  }\n"
    "  if (near == 0u)\n"
    "  {\n"
    "    discard;\n"
    "  }\n"
    "  gl_FragData[0] = vec4(0.0);\n"
    "}\n";
  vtkShaderProgram* program = ReadyQuadProgram(rw, fs, this->CoverageVAO, this->CoverageProgram,
    "the shader that marks the rays near the mesh", error);
  if (!program)
  {
    return false;
  }
  program->SetUniformi("uHints", hints->GetTextureUnit());
  program->SetUniform2i("uImageSize", size);
  vtkOpenGLState* state = rw->GetState();
  vtkOpenGLState::ScopedglColorMask colorMask(state);
  state->vtkglColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
  const GLfloat zero = 0.0f;
  glClearBufferfv(GL_DEPTH, 0, &zero);
  state->vtkglEnable(GL_DEPTH_TEST);
  state->vtkglDepthFunc(GL_ALWAYS);
  state->vtkglDepthMask(GL_TRUE);
  glDepthRange(1.0, 1.0);
  this->CoverageVAO->Bind();
  vtkOpenGLRenderUtilities::DrawFullScreenQuad();
  this->CoverageVAO->Release();
  glDepthRange(0.0, 1.0);
  state->vtkglDepthMask(GL_FALSE);
  return true;
}

bool vtkFaceLinkedVolumeMapper::vtkInternals::CompositeImage(
  vtkOpenGLRenderWindow* rw, std::string& error)
{
  // The colour layer of the rays' state, drawn over the viewport. Its
  // texels are integers (float bits), which a texture unit cannot filter:
  // OpenGL's linear filter with clamping to the edge, written out; where
  // the image is the viewport, each pixel reads its own ray.
  static const char* const fs =
    "//VTK::System::Dec\n"
    "#extension GL_ARB_shader_bit_encoding : require\n"
    "in vec2 texCoord;\n"
    "uniform usampler3D uRayState;\n"
    "uniform ivec2 uImageSize;\n"
    "uniform int uSameSize;\n"
    "//VTK::Output::Dec\n"
    "vec4 Ray(ivec2 p)\n"
    "{\n"
    "  p = clamp(p, ivec2(0), uImageSize - 1);\n"
    "  return uintBitsToFloat(texelFetch(uRayState, ivec3(p, 0), 0));\n"
    "}\n"
    "void main()\n"
    "{\n"
    "  vec2 u = texCoord * vec2(uImageSize);\n"
    "  if (uSameSize == 1)\n"
    "  {\n"
    "    gl_FragData[0] = Ray(ivec2(u));\n"
    "    return;\n"
    "  }\n"
    "  u -= 0.5;\n"
    "  vec2 i0 = floor(u), f = u - i0;\n"
    "  ivec2 p = ivec2(i0);\n"
    "  vec4 lo = mix(Ray(p), Ray(p + ivec2(1, 0)), f.x);\n"
    "  vec4 hi = mix(Ray(p + ivec2(0, 1)), Ray(p + ivec2(1, 1)), f.x);\n"
    "  gl_FragData[0] = mix(lo, hi, f.y);\n"
    "}\n";
  vtkShaderProgram* program = ReadyQuadProgram(rw, fs, this->CompositeVAO, this->CompositeProgram,
    "the shader that draws the rays' image", error);
  if (!program)
  {
    return false;
  }
  vtkTextureObject* image = this->RayStates[this->LastRayState].Texture;
  image->Activate();
  program->SetUniformi("uRayState", image->GetTextureUnit());
  program->SetUniform2i("uImageSize", this->ImageSize);
  vtkOpenGLState* state = rw->GetState();
  GLint viewport[4];
  glGetIntegerv(GL_VIEWPORT, viewport);
  program->SetUniformi(
    "uSameSize", viewport[2] == this->ImageSize[0] && viewport[3] == this->ImageSize[1] ? 1 : 0);
  {
    vtkOpenGLState::ScopedglEnableDisable depthTest(state, GL_DEPTH_TEST);
    vtkOpenGLState::ScopedglEnableDisable blend(state, GL_BLEND);
    vtkOpenGLState::ScopedglDepthMask depthMask(state);
    vtkOpenGLState::ScopedglBlendFuncSeparate blendFunc(state);
    state->vtkglDisable(GL_DEPTH_TEST);
    state->vtkglDepthMask(GL_FALSE);
    state->vtkglEnable(GL_BLEND);
    // Premultiplied colour composited over what is already drawn.
    state->vtkglBlendFuncSeparate(GL_ONE, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    this->CompositeVAO->Bind();
    vtkOpenGLRenderUtilities::DrawFullScreenQuad();
    this->CompositeVAO->Release();
  }
  image->Deactivate();
  return true;
}

float vtkFaceLinkedVolumeMapper::vtkInternals::AdjustImageSampleDistance(
  vtkFaceLinkedVolumeMapper* self, vtkRenderer* ren, vtkVolume* vol)
{
  // vtkUnstructuredGridVolumeRayCastMapper's rule: the image's pixel count
  // scales the time, so the distance goes with the square root of the
  // ratio of the last time to the allocated one; here the last render of
  // the same class (interactive or still), or, before the first of its
  // class, that of the other (so that the first interactive frame after a
  // slow still one subsamples already). No time yet (a first render) or no
  // allocation: the minimum.
  const RenderTime* r = this->FindRenderTime(ren, vol);
  int from = RenderClass(vol);
  if (r && r->Seconds[from] <= 0.0)
  {
    from = 1 - from;
  }
  const double last = r ? r->Seconds[from] : 0.0;
  const double distance = r ? r->Distance[from] : 1.0;
  const double allocated = vol->GetAllocatedRenderTime();
  const double factor =
    last > 0.0 && allocated > 0.0 && std::isfinite(allocated) ? std::sqrt(last / allocated) : 0.0;
  return static_cast<float>(std::min<double>(
    std::max<double>(distance * factor, self->MinimumImageSampleDistance),
    self->MaximumImageSampleDistance));
}

void vtkFaceLinkedVolumeMapper::Render(vtkRenderer* ren, vtkVolume* vol)
{
  vtkInternals& in = *this->Internals;
  this->LastError.clear();
  auto fail = [this](const std::string& why)
  {
    this->LastError = why;
    vtkErrorMacro(<< why);
  };
  vtkOpenGLRenderWindow* rw =
    ren ? vtkOpenGLRenderWindow::SafeDownCast(ren->GetRenderWindow()) : nullptr;
  if (!rw || !vol || !vol->GetProperty())
  {
    fail("needs an OpenGL render window and a volume with a property");
    return;
  }
  vtkUnstructuredGrid* grid = vtkUnstructuredGrid::SafeDownCast(this->GetInput());
  if (!grid)
  {
    fail("the input is not a vtkUnstructuredGrid");
    return;
  }
  if (grid->GetNumberOfCells() == 0)
  {
    return; // nothing to draw (an empty piece of a distributed grid, say)
  }
  if (in.Window && in.Window != rw)
  {
    // The resources live in the other window's context: free them there,
    // then come back to this one (rendering on in the other context left
    // both windows blank).
    vtkOpenGLRenderWindow* old = vtkOpenGLRenderWindow::SafeDownCast(in.Window);
    if (old)
    {
      old->MakeCurrent();
    }
    this->ReleaseGraphicsResources(in.Window);
    rw->MakeCurrent();
  }
  in.Window = rw;

  // Checks both backends make (vtkFaceLinkedRenderChecks.h).
  std::string error, warnings;
  vtkFaceLinkedRenderChecks::Optics optics;
  if (!vtkFaceLinkedRenderChecks::CheckProperty(vol->GetProperty(), optics, error, warnings) ||
    !vtkFaceLinkedRenderChecks::CheckCamera(ren->GetActiveCamera(), error))
  {
    fail(error);
    return;
  }

  // The active scalars decide what the geometry carries (see PackForGPU).
  int cellFlag = 0;
  vtkDataArray* scalars = vtkAbstractMapper::GetScalars(grid, this->ScalarMode,
    this->ArrayAccessMode, this->ArrayId, this->ArrayName, cellFlag);
  if (!scalars)
  {
    fail("the input has no scalars for the chosen scalar mode and array");
    return;
  }
  const bool pointScalars = cellFlag == 0;
  std::string modeWarning;
  const facelinked::InterpolationMode mode =
    facelinked::ResolveInterpolation(this->InterpolationMode, pointScalars, modeWarning);
  // Once per change, not every frame.
  if (!modeWarning.empty() && modeWarning != in.LastModeWarning)
  {
    vtkWarningMacro(<< modeWarning);
  }
  in.LastModeWarning = modeWarning;
  this->LastInterpolationMode = mode;
  const bool preIntegrated = this->IntegrationMode == facelinked::IntegrationPreIntegrated &&
    mode != facelinked::InterpolationCellConstant;

  // 1. The structure and its GPU copy, only when the input or the scalars'
  // association changed; 2. the scalars; 3. the transfer functions.
  if (!in.UploadGrid(this, rw, grid, pointScalars, error, warnings) ||
    !in.UploadScalars(this, rw, grid, scalars, pointScalars, error, warnings) ||
    !in.UploadTransferFunction(this, rw, vol->GetProperty(), optics, preIntegrated, error))
  {
    fail(error);
    return;
  }
  if (this->BlendMode != vtkUnstructuredGridVolumeMapper::COMPOSITE_BLEND)
  {
    warnings += "blend mode " + std::to_string(this->BlendMode) +
      " (maximum intensity) is not implemented: the volume is composited "
      "(SetBlendModeToComposite silences this). ";
  }
  // Warnings about the input, once per change, not every frame.
  if (!warnings.empty() && warnings != in.LastInputWarning)
  {
    vtkWarningMacro(<< warnings);
  }
  in.LastInputWarning = warnings;

  // 4. The image the rays go into: the viewport, or a smaller image at
  // ImageSampleDistance (adjusted to the time allocated to the volume).
  // The time measured is that of the stages below, as VTK's mappers
  // measure theirs (uploads, done once, are left out).
  const auto started = std::chrono::steady_clock::now();
  vtkInternals::Viewport vp;
  ren->GetTiledSizeAndOrigin(&vp.Width, &vp.Height, &vp.X0, &vp.Y0);
  if (vp.Width <= 0 || vp.Height <= 0)
  {
    return;
  }
  if (this->AutoAdjustSampleDistances)
  {
    this->ImageSampleDistance = in.AdjustImageSampleDistance(this, ren, vol);
  }
  const int image[2] = { std::max(1, static_cast<int>(vp.Width / this->ImageSampleDistance)),
    std::max(1, static_cast<int>(vp.Height / this->ImageSampleDistance)) };
  this->LastImageSize[0] = image[0];
  this->LastImageSize[1] = image[1];

  // 5. The opaque geometry's depth, so rays stop at it (a subsampled ray
  // reads the depth of the viewport pixel at its centre).
  if (!in.CaptureDepth(rw, vp, error))
  {
    fail(error);
    return;
  }

  // 6. The entry pass, where it may stand for the BVH: the parts of the mesh
  // do not overlap (the shader checks the rest, ray by ray).
  vtkTextureObject* hints = nullptr;
  vtkTextureObject* coverage = nullptr;
  if (this->RasterizedEntries && !in.PartsOverlap && in.HintTriangles > 0)
  {
    vtkNew<vtkMatrix4x4> modelToClip, localToClip, toModel;
    vtkInternals::ModelToClip(ren, vol, vp, modelToClip);
    coverage = vtkInternals::BoxBeyondNearPlane(grid->GetBounds(), modelToClip) ? in.EntryHintsDepth.GetPointer()
                                                                                : nullptr;
    for (int k = 0; k < 3; ++k)
    {
      toModel->SetElement(k, 3, in.Origin[k]);
    }
    vtkMatrix4x4::Multiply4x4(modelToClip, toModel, localToClip);
    // vtkShaderProgram::SetUniformMatrix hands its rows to GLSL as columns.
    localToClip->Transpose();
    if (!in.DrawEntryHints(rw, localToClip, image, error))
    {
      fail(error);
      return;
    }
    hints = in.EntryHints;
  }
  // 7. The passes: a full-image quad running the walk per ray.
  vtkShaderProgram* program = in.PrepareRayPass(this, rw, ren, vol, vp, mode, preIntegrated, error);
  if (!program)
  {
    fail(error);
    return;
  }
  // The passes: read back after each wherever a ray may stop before its
  // end (a finite budget) or the given-up rays are counted. PrepareRayPass
  // set a loop budget exactly where the driver is llvmpipe.
  const bool llvmpipe = this->LoopBudget > 0;
  const bool readBack = this->CountIncompleteRays || vtkInternals::PassBudget(this, llvmpipe) < VTK_INT_MAX;
  vtkInternals::PassCounts passes;
  if (!in.RayPasses(rw, program, image, this->MaximumNumberOfPasses, readBack, hints, coverage, passes, error) ||
    !in.CompositeImage(rw, error))
  {
    fail(error);
    return;
  }
  this->LastNumberOfPasses = passes.Passes;
  this->NumberOfRasterizedEntries = readBack ? passes.EnteredByHint : 0;

  // 8. The rays the shader gave up on.
  this->NumberOfIncompleteRays = readBack ? passes.GivenUp : 0;
  this->NumberOfRaysOverLoopBudget = readBack ? passes.OverBudget : 0;
  if (readBack)
  {
    const vtkIdType walkFailures = this->NumberOfIncompleteRays - this->NumberOfRaysOverLoopBudget;
    if (walkFailures > 0)
    {
      vtkWarningMacro(<< walkFailures << " rays could not be completed by the walk; their pixels "
                                         "are magenta.");
    }
    if (this->NumberOfRaysOverLoopBudget > 0)
    {
      vtkWarningMacro(<< this->NumberOfRaysOverLoopBudget << " rays could not be completed within "
                      << passes.Passes << " passes of at most " << this->LoopBudget
                      << " loop iterations (llvmpipe's budget); their pixels are magenta. A larger "
                         "SampleDistance, SegmentLinear interpolation or more "
                         "MaximumNumberOfPasses needs fewer.");
    }
  }
  else if (this->AutoAdjustSampleDistances)
  {
    // Without the read-back nothing waits for the GPU: wait here, so that the
    // time below is the frame's and not only its submission's.
    glFinish();
  }
  this->TimeToDraw =
    std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  in.StoreRenderTime(ren, vol, this->TimeToDraw, this->ImageSampleDistance);
}

void vtkFaceLinkedVolumeMapper::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "InterpolationMode: " << facelinked::InterpolationModeName(this->InterpolationMode)
     << "\n";
  os << indent << "IntegrationMode: " << facelinked::IntegrationModeName(this->IntegrationMode)
     << "\n";
  os << indent << "SampleDistance: " << this->SampleDistance << "\n";
  os << indent << "ImageSampleDistance: " << this->ImageSampleDistance << "\n";
  os << indent << "MinimumImageSampleDistance: " << this->MinimumImageSampleDistance << "\n";
  os << indent << "MaximumImageSampleDistance: " << this->MaximumImageSampleDistance << "\n";
  os << indent << "AutoAdjustSampleDistances: " << this->AutoAdjustSampleDistances << "\n";
  os << indent << "SkipTransparentCells: " << this->SkipTransparentCells << "\n";
  os << indent << "TransferFunctionSize: " << this->TransferFunctionSize << "\n";
  os << indent << "LoopIterationsPerPass: " << this->LoopIterationsPerPass << "\n";
  os << indent << "MaximumNumberOfPasses: " << this->MaximumNumberOfPasses << "\n";
  os << indent << "LastNumberOfPasses: " << this->LastNumberOfPasses << "\n";
  os << indent << "RasterizedEntries: " << this->RasterizedEntries << "\n";
  os << indent << "GPUMemoryBytes: " << this->GPUMemoryBytes << "\n";
  os << indent << "MaximumFanRecordBytes: " << this->MaximumFanRecordBytes << "\n";
  os << indent << "LastFanRecordBytes: " << this->LastFanRecordBytes << "\n";
  os << indent << "LastError: " << this->LastError << "\n";
}
