#include "vtkFaceLinkedVolumeMapper.h"

#include "FaceLinkedGPULayout.h"
#include "FaceLinkedTraversal.h"
#include "PreIntegration.h"
#include "RenderModes.h"
#include "vtkFaceLinkedStructureArrays.h"
#include "vtkFaceLinkedTransferFunction.h"
#include "vtkFaceLinkedVolumeMapperFS.h"

#include "vtkCamera.h"
#include "vtkCellData.h"
#include "vtkColorTransferFunction.h"
#include "vtkDataArray.h"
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
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

vtkStandardNewMacro(vtkFaceLinkedVolumeMapper);

namespace
{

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
    const std::size_t texels = data.empty() ? 1 : data.size() * sizeof(T) / (comps * 4);
    GLint maxTexels = 0;
    glGetIntegerv(GL_MAX_TEXTURE_BUFFER_SIZE, &maxTexels);
    if (limit > 0 && limit < maxTexels)
    {
      maxTexels = limit;
    }
    if (texels > static_cast<std::size_t>(maxTexels))
    {
      error = std::string("the grid needs ") + std::to_string(texels) + " texels of " + what +
        ", more than GL_MAX_TEXTURE_BUFFER_SIZE (" + std::to_string(maxTexels) +
        ") allows: split the grid (e.g. vtkRedistributeDataSetFilter) or use a larger GPU";
      return false;
    }
    std::vector<T> padded = data;
    if (padded.empty())
    {
      padded.resize(comps * 4 / sizeof(T) > 0 ? comps * 4 / sizeof(T) : 1);
    }
    this->Buffer->SetType(vtkOpenGLBufferObject::TextureBuffer);
    if (!this->Buffer->Upload(padded, vtkOpenGLBufferObject::TextureBuffer))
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
    this->Bytes = padded.size() * sizeof(T);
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
  facelinked::FaceLinkedStructure Structure;
  std::vector<double> Points;
  std::unique_ptr<facelinked::FaceLinkedTracer> Tracer;
  facelinked::GPUStructure Packed;
  GPUBuffer Planes, Topology, VertexIds, BVHNodes, BVHFaces;
  // Scalars, rebuilt when the array or the geometry changes.
  vtkDataArray* ScalarsFor = nullptr;
  vtkMTimeType ScalarsTime = 0;
  bool PointScalars = true;
  bool PackedForPoints = true;
  std::string LastModeWarning;
  GPUBuffer PointBuffer, CellValues;
  // Transfer function table.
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
  double Range[2] = { 0.0, 1.0 };
  bool ClampColor = true, ClampOpacity = true;
  // Opaque depth, blitted into a framebuffer of our own.
  vtkNew<vtkTextureObject> DepthTexture;
  vtkNew<vtkTextureObject> DepthColor;
  vtkNew<vtkOpenGLFramebufferObject> DepthFBO;
  int DepthSize[2] = { 0, 0 };
  int DepthFormat = -2;
  // Drawing.
  vtkNew<vtkOpenGLVertexArrayObject> VAO;
  vtkShaderProgram* PreparedProgram = nullptr;
  vtkWeakPointer<vtkWindow> Window; // where the GPU resources live
  bool GeometryOnGPU = false;
  std::size_t GridBytes = 0; ///< the grid's buffers (not the transfer function)
};

vtkFaceLinkedVolumeMapper::vtkFaceLinkedVolumeMapper()
  : Internals(new vtkInternals)
{
}

vtkFaceLinkedVolumeMapper::~vtkFaceLinkedVolumeMapper() = default;

double vtkFaceLinkedVolumeMapper::GetBytesPerFace() const
{
  const std::size_t nf = this->Internals->Structure.NumberOfFaces();
  return nf ? static_cast<double>(this->Internals->GridBytes) / static_cast<double>(nf) : 0.0;
}

void vtkFaceLinkedVolumeMapper::ReleaseGraphicsResources(vtkWindow* w)
{
  vtkInternals& in = *this->Internals;
  for (GPUBuffer* b : { &in.Planes, &in.Topology, &in.VertexIds, &in.BVHNodes, &in.BVHFaces,
         &in.PointBuffer, &in.CellValues, &in.OpacityPrefix, &in.OpticalX, &in.OpticalY })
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
  in.GeometryOnGPU = false;
  in.ScalarsFor = nullptr;
  in.TransferFor = nullptr;
  in.DepthSize[0] = in.DepthSize[1] = 0;
  this->GPUMemoryBytes = 0;
  in.GridBytes = 0;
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
    this->ReleaseGraphicsResources(in.Window);
  }
  in.Window = rw;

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

  // 1. The structure and its GPU copy: only when the input or the scalars'
  // association changed.
  // The mesh's time, not the grid's: new scalar values must not rebuild it.
  // (New points or cell objects may carry older times: compare them too.)
  const vtkMTimeType meshTime = grid->GetMeshMTime();
  const bool sameMesh = in.GeometryFor == grid && in.GeometryTime >= meshTime &&
    in.GeometryPoints == grid->GetPoints() && in.GeometryCells == grid->GetCells();
  if (!sameMesh || !in.GeometryOnGPU || in.PackedForPoints != pointScalars)
  {
    const bool newInput = !sameMesh || !in.Tracer;
    if (newInput)
    {
      std::string why, warnings;
      in.Tracer.reset();
      if (!vtkFaceLinkedStructureArrays::Obtain(grid, in.Structure, in.Points, why, warnings))
      {
        fail("cannot build the face-linked structure: " + why);
        return;
      }
      if (!warnings.empty())
      {
        vtkWarningMacro(<< warnings);
      }
      in.Tracer = std::make_unique<facelinked::FaceLinkedTracer>(
        in.Structure, in.Points.data(), static_cast<std::int64_t>(in.Points.size() / 3));
    }
    if (!facelinked::PackForGPU(*in.Tracer, pointScalars, in.Packed))
    {
      fail("the boundary has more faces than the GPU BVH can address (2^24)");
      return;
    }
    in.PackedForPoints = pointScalars;
    std::string err;
    const int limit = this->MaximumTextureBufferTexels;
    const bool ok =
      in.Planes.Upload(rw, in.Packed.Planes, 4, VTK_FLOAT, GL_RGBA32F, err, "face planes", limit) &&
      in.Topology.Upload(rw, in.Packed.Topology, 4, VTK_UNSIGNED_INT, GL_RGBA32UI, err, "face links", limit) &&
      in.VertexIds.Upload(rw, in.Packed.VertexIds, 1, VTK_UNSIGNED_INT, GL_R32UI, err, "vertex ids", limit) &&
      in.BVHNodes.Upload(rw, in.Packed.BVHNodes, 4, VTK_FLOAT, GL_RGBA32F, err, "BVH nodes", limit) &&
      in.BVHFaces.Upload(rw, in.Packed.BVHFaces, 1, VTK_UNSIGNED_INT, GL_R32UI, err, "BVH faces", limit);
    if (!ok)
    {
      fail(err);
      return;
    }
    in.GeometryFor = grid;
    in.GeometryTime = meshTime;
    in.GeometryPoints = grid->GetPoints();
    in.GeometryCells = grid->GetCells();
    in.GeometryOnGPU = true;
    in.ScalarsFor = nullptr; // the scalar buffers depend on the geometry
    ++this->NumberOfGeometryUploads;
  }

  // 2. The active scalars: point values in the point buffer, or per-face
  // front/back cell values. Only the buffer the association needs exists.
  if (in.ScalarsFor != scalars || in.ScalarsTime < scalars->GetMTime() ||
    in.PointScalars != pointScalars)
  {
    const vtkIdType expected = pointScalars ? grid->GetNumberOfPoints() : grid->GetNumberOfCells();
    if (scalars->GetNumberOfTuples() != expected)
    {
      fail("the scalar array has " + std::to_string(scalars->GetNumberOfTuples()) +
        " tuples, the grid has " + std::to_string(expected) + (pointScalars ? " points" : " cells"));
      return;
    }
    std::vector<facelinked::GPUPoint> pts = in.Packed.Points;
    if (pointScalars)
    {
      for (std::size_t i = 0; i < pts.size(); ++i)
      {
        pts[i].Scalar = static_cast<float>(scalars->GetComponent(static_cast<vtkIdType>(i), 0));
      }
    }
    std::string err;
    const int limit = this->MaximumTextureBufferTexels;
    if (!in.PointBuffer.Upload(rw, pts, 4, VTK_FLOAT, GL_RGBA32F, err, "points", limit))
    {
      fail(err);
      return;
    }
    std::vector<float> cellValues;
    if (!pointScalars)
    {
      const facelinked::FaceLinkedStructure& s = in.Structure;
      cellValues.resize(2 * s.NumberOfFaces());
      for (std::size_t f = 0; f < s.NumberOfFaces(); ++f)
      {
        cellValues[2 * f] = static_cast<float>(scalars->GetComponent(s.FrontCell[f], 0));
        cellValues[2 * f + 1] = s.BackCell[f] == facelinked::NoCell
          ? 0.0f
          : static_cast<float>(scalars->GetComponent(s.BackCell[f], 0));
      }
    }
    if (!in.CellValues.Upload(rw, cellValues, 2, VTK_FLOAT, GL_RG32F, err, "cell values", limit))
    {
      fail(err);
      return;
    }
    in.ScalarsFor = scalars;
    in.ScalarsTime = scalars->GetMTime();
    in.PointScalars = pointScalars;
  }

  // 3. The transfer functions, tabulated over their node range.
  vtkVolumeProperty* prop = vol->GetProperty();
  // One channel: the grey function; three: the RGB function.
  const bool gray = prop->GetColorChannels(0) == 1;
  vtkColorTransferFunction* color = gray ? nullptr : prop->GetRGBTransferFunction(0);
  vtkPiecewiseFunction* grayFunction = gray ? prop->GetGrayTransferFunction(0) : nullptr;
  vtkPiecewiseFunction* opacity = prop->GetScalarOpacity(0);
  const vtkMTimeType colorTime = gray ? grayFunction->GetMTime() : color->GetMTime();
  if (in.TransferFor != prop || in.TransferTime < prop->GetMTime() ||
    in.TransferTime < colorTime || in.TransferTime < opacity->GetMTime())
  {
    double cr[2], orange[2];
    if (gray)
    {
      grayFunction->GetRange(cr);
    }
    else
    {
      color->GetRange(cr);
    }
    opacity->GetRange(orange);
    in.Range[0] = std::min(cr[0], orange[0]);
    in.Range[1] = std::max(cr[1], orange[1]);
    if (!(in.Range[1] > in.Range[0]))
    {
      in.Range[1] = in.Range[0] + 1.0;
    }
    in.ClampColor = (gray ? grayFunction->GetClamping() : color->GetClamping()) != 0;
    in.ClampOpacity = opacity->GetClamping() != 0;
    const int n = this->TransferFunctionSize;
    std::vector<double> rgb(3 * n), a(n);
    if (gray)
    {
      grayFunction->GetTable(in.Range[0], in.Range[1], n, a.data());
      for (int i = 0; i < n; ++i)
      {
        rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = a[i];
      }
    }
    else
    {
      color->GetTable(in.Range[0], in.Range[1], n, rgb.data());
    }
    opacity->GetTable(in.Range[0], in.Range[1], n, a.data());
    std::vector<float> table(4 * n);
    for (int i = 0; i < n; ++i)
    {
      table[4 * i] = static_cast<float>(rgb[3 * i]);
      table[4 * i + 1] = static_cast<float>(rgb[3 * i + 1]);
      table[4 * i + 2] = static_cast<float>(rgb[3 * i + 2]);
      table[4 * i + 3] = static_cast<float>(a[i]);
    }
    in.TransferTexture->SetContext(rw);
    in.TransferTexture->SetWrapS(vtkTextureObject::ClampToEdge);
    in.TransferTexture->SetWrapT(vtkTextureObject::ClampToEdge);
    in.TransferTexture->SetMinificationFilter(vtkTextureObject::Linear);
    in.TransferTexture->SetMagnificationFilter(vtkTextureObject::Linear);
    in.TransferTexture->SetInternalFormat(GL_RGBA32F);
    if (!in.TransferTexture->Create2DFromRaw(n, 1, 4, VTK_FLOAT, table.data()))
    {
      fail("cannot create the transfer-function texture");
      return;
    }
    // Prefix counts of visible entries: a scalar range is transparent when
    // the count does not change across it (the shader's Transparent()).
    std::vector<float> prefix(static_cast<std::size_t>(n));
    float visible = 0.0f;
    for (int i = 0; i < n; ++i)
    {
      visible += a[i] > 0.0 ? 1.0f : 0.0f;
      prefix[static_cast<std::size_t>(i)] = visible;
    }
    std::string err;
    if (!in.OpacityPrefix.Upload(rw, prefix, 1, VTK_FLOAT, GL_R32F, err, "opacity prefix", 0))
    {
      fail(err);
      return;
    }
    in.TransferFor = prop;
    in.TransferTime = std::max({ prop->GetMTime(), colorTime, opacity->GetMTime() });
  }
  // Pre-integration: the psi table once, the nodes when the functions change.
  const vtkMTimeType transferTime = std::max({ prop->GetMTime(), colorTime, opacity->GetMTime() });
  if (preIntegrated && !in.PsiOnGPU)
  {
    const int psiSize = 512;
    const std::vector<float> psi = facelinked::PsiTable(psiSize);
    in.PsiTexture->SetContext(rw);
    in.PsiTexture->SetWrapS(vtkTextureObject::ClampToEdge);
    in.PsiTexture->SetWrapT(vtkTextureObject::ClampToEdge);
    in.PsiTexture->SetMinificationFilter(vtkTextureObject::Linear);
    in.PsiTexture->SetMagnificationFilter(vtkTextureObject::Linear);
    in.PsiTexture->SetInternalFormat(GL_R32F);
    if (!in.PsiTexture->Create2DFromRaw(psiSize, psiSize, 1, VTK_FLOAT, const_cast<float*>(psi.data())))
    {
      fail("cannot create the pre-integration table");
      return;
    }
    in.PsiOnGPU = true;
  }
  if (preIntegrated && (in.OpticalFor != prop || in.OpticalTime < transferTime))
  {
    in.Optical = facelinked::BuildOpticalNodes(
      vtkFaceLinkedConvertTransferFunction(prop), prop->GetScalarOpacityUnitDistance(0));
    std::vector<float> xs, ys;
    for (std::size_t i = 0; i < in.Optical.X.size(); ++i)
    {
      xs.push_back(static_cast<float>(in.Optical.X[i]));
      for (int c = 0; c < 4; ++c)
      {
        ys.push_back(static_cast<float>(in.Optical.Y[i][c]));
      }
    }
    std::string err;
    if (!in.OpticalX.Upload(rw, xs, 1, VTK_FLOAT, GL_R32F, err, "pre-integration nodes", 0) ||
      !in.OpticalY.Upload(rw, ys, 4, VTK_FLOAT, GL_RGBA32F, err, "pre-integration nodes", 0))
    {
      fail(err);
      return;
    }
    in.OpticalFor = prop;
    in.OpticalTime = transferTime;
  }
  in.GridBytes = in.Planes.Bytes + in.Topology.Bytes + in.VertexIds.Bytes + in.BVHNodes.Bytes +
    in.BVHFaces.Bytes + in.PointBuffer.Bytes + in.CellValues.Bytes;
  this->GPUMemoryBytes = static_cast<vtkIdType>(in.GridBytes) + 16 * this->TransferFunctionSize +
    static_cast<vtkIdType>(in.OpacityPrefix.Bytes);
  this->NumberOfPreIntegrationNodes = preIntegrated ? static_cast<int>(in.Optical.X.size()) : 0;
  // What pre-integration holds, while it is allocated (it stays after a
  // switch to sampling, for a switch back).
  this->GPUMemoryBytes += static_cast<vtkIdType>(
    (in.PsiOnGPU ? 4 * 512 * 512 : 0) + in.OpticalX.Bytes + in.OpticalY.Bytes);

  // 4. The opaque geometry's depth, so rays stop at it.
  int width = 0, height = 0, x0 = 0, y0 = 0;
  ren->GetTiledSizeAndOrigin(&width, &height, &x0, &y0);
  if (width <= 0 || height <= 0)
  {
    return;
  }
  vtkOpenGLState* state = rw->GetState();
  // Blit (not copy) the depth of whatever framebuffer the renderer draws
  // into: it may be multisampled, and ParaView renders into its own
  // framebuffers, not into 0 (vtkOpenGLGPUVolumeRayCastMapper does the
  // same). A depth blit needs our depth texture in the source's format.
  GLint drawFramebuffer = 0;
  glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &drawFramebuffer);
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
  const bool hasDepth = depthBits > 0;
  if (hasDepth &&
    (in.DepthSize[0] != width || in.DepthSize[1] != height || in.DepthFormat != depthFormat))
  {
    for (vtkTextureObject* t : { in.DepthTexture.GetPointer(), in.DepthColor.GetPointer() })
    {
      t->ReleaseGraphicsResources(rw);
      t->SetContext(rw);
      t->SetWrapS(vtkTextureObject::ClampToEdge);
      t->SetWrapT(vtkTextureObject::ClampToEdge);
      t->SetMinificationFilter(vtkTextureObject::Nearest);
      t->SetMagnificationFilter(vtkTextureObject::Nearest);
    }
    if (depthFormat < 0)
    {
      in.DepthTexture->AllocateDepthStencil(width, height);
    }
    else
    {
      in.DepthTexture->AllocateDepth(width, height, depthFormat);
    }
    in.DepthColor->Allocate2D(width, height, 4, VTK_UNSIGNED_CHAR);
    in.DepthFBO->ReleaseGraphicsResources(rw);
    in.DepthFBO->SetContext(rw);
    state->PushDrawFramebufferBinding();
    in.DepthFBO->Bind(GL_DRAW_FRAMEBUFFER);
    in.DepthFBO->AddDepthAttachment(in.DepthTexture);
    in.DepthFBO->AddColorAttachment(0, in.DepthColor);
    state->PopDrawFramebufferBinding();
    in.DepthSize[0] = width;
    in.DepthSize[1] = height;
    in.DepthFormat = depthFormat;
  }
  if (hasDepth)
  {
    state->PushDrawFramebufferBinding();
    in.DepthFBO->Bind(GL_DRAW_FRAMEBUFFER);
    state->vtkglBlitFramebuffer(x0, y0, x0 + width, y0 + height, 0, 0, width, height,
      GL_DEPTH_BUFFER_BIT, GL_NEAREST);
    state->PopDrawFramebufferBinding();
  }
  state->PopReadFramebufferBinding();

  // 5. The pass: a full-viewport quad running the walk per pixel.
  const std::string vs = vtkOpenGLRenderUtilities::GetFullScreenQuadVertexShader();
  vtkShaderProgram* program =
    rw->GetShaderCache()->ReadyShaderProgram(vs.c_str(), vtkFaceLinkedVolumeMapperFS, "");
  if (!program)
  {
    fail("the face-linked ray-casting shader does not compile or link (see the error above)");
    return;
  }
  if (in.PreparedProgram != program)
  {
    in.VAO->ReleaseGraphicsResources();
    if (!vtkOpenGLRenderUtilities::PrepFullScreenVAO(rw, in.VAO, program))
    {
      fail("cannot prepare the full-screen quad");
      return;
    }
    in.PreparedProgram = program;
  }

  // The pixel rays: near- and far-plane points as affine functions of NDC
  // (x, y), in double, in the local frame. (At a fixed NDC z the
  // unprojection of VTK's projections is affine in x and y.)
  vtkCamera* cam = ren->GetActiveCamera();
  const double aspect = static_cast<double>(width) / height;
  vtkNew<vtkMatrix4x4> worldToNdc, modelToNdc, ndcToModel;
  worldToNdc->DeepCopy(cam->GetCompositeProjectionTransformMatrix(aspect, -1.0, 1.0));
  vtkMatrix4x4::Multiply4x4(worldToNdc, vol->GetMatrix(), modelToNdc);
  vtkMatrix4x4::Invert(modelToNdc, ndcToModel);
  auto toLocal = [&](double x, double y, double z, double p[3])
  {
    const double in4[4] = { x, y, z, 1.0 };
    double out4[4];
    ndcToModel->MultiplyPoint(in4, out4);
    for (int k = 0; k < 3; ++k)
    {
      p[k] = out4[k] / out4[3] - in.Structure.Origin[k];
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
    vtkPlaneCollection* collection = this->GetClippingPlanes();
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
          worldOfOrigin += m->GetElement(r, c) * in.Structure.Origin[c];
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
    if (collection && collection->GetNumberOfItems() > 6)
    {
      vtkWarningMacro(<< "only the first 6 of " << collection->GetNumberOfItems()
                      << " clipping planes are used");
    }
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
  const Binding bindings[] = { { "uFacePlanes", in.Planes.Texture },
    { "uFaceTopology", in.Topology.Texture }, { "uVertexIds", in.VertexIds.Texture },
    { "uPoints", in.PointBuffer.Texture }, { "uFaceCellValues", in.CellValues.Texture },
    { "uBVHNodes", in.BVHNodes.Texture }, { "uBVHFaces", in.BVHFaces.Texture },
    { "uTransferFunction", in.TransferTexture }, { "uOpaqueDepth", in.DepthTexture },
    { "uOpacityPrefix", in.OpacityPrefix.Texture },
    // Without pre-integration the samplers still need a valid texture: any
    // bound one serves, they are not read.
    { "uPsiTable", preIntegrated ? in.PsiTexture.GetPointer() : in.TransferTexture.GetPointer() },
    { "uOpticalX", preIntegrated ? in.OpticalX.Texture.GetPointer() : in.OpacityPrefix.Texture.GetPointer() },
    { "uOpticalY", preIntegrated ? in.OpticalY.Texture.GetPointer() : in.Planes.Texture.GetPointer() } };
  for (const Binding& b : bindings)
  {
    b.Texture->Activate();
    program->SetUniformi(b.Name, b.Texture->GetTextureUnit());
  }
  program->SetUniformi("uInterpolation", static_cast<int>(mode));
  program->SetUniformi("uPreIntegrated", preIntegrated ? 1 : 0);
  program->SetUniformi("uSkipTransparent", this->SkipTransparentCells ? 1 : 0);
  if (preIntegrated)
  {
    program->SetUniformi("uOpticalCount", static_cast<int>(in.Optical.X.size()));
    const float below[4] = { float(in.Optical.Below[0]), float(in.Optical.Below[1]),
      float(in.Optical.Below[2]), float(in.Optical.Below[3]) };
    const float above[4] = { float(in.Optical.Above[0]), float(in.Optical.Above[1]),
      float(in.Optical.Above[2]), float(in.Optical.Above[3]) };
    program->SetUniform4f("uOpticalBelow", below);
    program->SetUniform4f("uOpticalAbove", above);
  }
  const float range[2] = { static_cast<float>(in.Range[0]), static_cast<float>(in.Range[1]) };
  program->SetUniform2f("uScalarRange", range);
  program->SetUniformf("uUnitDistance", static_cast<float>(prop->GetScalarOpacityUnitDistance(0)));
  const double diag = in.Tracer->Diagonal();
  // World units: the model diagonal scaled by the volume's matrix (its
  // mean linear scale).
  const double scale = std::cbrt(std::abs(vol->GetMatrix()->Determinant()));
  const double sample = this->SampleDistance > 0.0 ? this->SampleDistance : diag * scale / 500.0;
  program->SetUniformf("uSampleDistance", static_cast<float>(sample));
  program->SetUniformi("uMaxLoop", static_cast<int>(in.Packed.MaxFacesPerCell) + 1);
  // Mesa's llvmpipe ends a shader invocation's loops after 65535 iterations
  // in all (see the shader): stay below that, with a margin for pixels of
  // one SIMD group that take different paths. Other drivers: no budget.
  const char* glRenderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  const bool llvmpipe = glRenderer && std::strstr(glRenderer, "llvmpipe");
  this->LoopBudget = llvmpipe ? 40000 : 0;
  program->SetUniformi("uLoopBudget", llvmpipe ? this->LoopBudget : VTK_INT_MAX);
  program->SetUniformi("uMaxCrossings",
    static_cast<int>(std::min<std::size_t>(2 * in.Structure.NumberOfFaces() + 64,
      static_cast<std::size_t>(this->MaximumNumberOfCrossings))));
  program->SetUniformf("uDiagonal", static_cast<float>(diag));
  program->SetUniformi("uUseDepth", hasDepth ? 1 : 0);
  program->SetUniformi("uClampColor", in.ClampColor ? 1 : 0);
  program->SetUniformi("uClampOpacity", in.ClampOpacity ? 1 : 0);

  // Incomplete rays are drawn (1, 0, 1, 1), which the blend leaves as is. To
  // count them, read the viewport before and after the pass. The render
  // framebuffer may be multisampled (glReadPixels fails on it), so resolve it
  // with a blit into our own single-sampled colour texture and read that.
  auto readColor = [&](std::vector<unsigned char>& pixels)
  {
    pixels.resize(4 * static_cast<std::size_t>(width) * height);
    GLint drawBuffer = GL_COLOR_ATTACHMENT0;
    glGetIntegerv(GL_DRAW_BUFFER0, &drawBuffer);
    state->PushReadFramebufferBinding();
    state->PushDrawFramebufferBinding();
    state->vtkglBindFramebuffer(GL_READ_FRAMEBUFFER, static_cast<unsigned int>(drawFramebuffer));
    state->vtkglReadBuffer(static_cast<unsigned int>(drawBuffer));
    in.DepthFBO->Bind(GL_DRAW_FRAMEBUFFER);
    state->vtkglBlitFramebuffer(x0, y0, x0 + width, y0 + height, 0, 0, width, height,
      GL_COLOR_BUFFER_BIT, GL_NEAREST);
    in.DepthFBO->Bind(GL_READ_FRAMEBUFFER);
    state->vtkglReadBuffer(GL_COLOR_ATTACHMENT0);
    glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, pixels.data());
    state->PopDrawFramebufferBinding();
    state->PopReadFramebufferBinding();
  };
  std::vector<unsigned char> before;
  if (this->CountIncompleteRays && hasDepth)
  {
    readColor(before);
  }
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
    in.VAO->Bind();
    vtkOpenGLRenderUtilities::DrawFullScreenQuad();
    in.VAO->Release();
  }
  for (const Binding& b : bindings)
  {
    b.Texture->Deactivate();
  }
  this->NumberOfIncompleteRays = 0;
  if (this->CountIncompleteRays && hasDepth)
  {
    // Only pixels this pass turned magenta count: another volume's given-up
    // rays may be magenta already.
    std::vector<unsigned char> after;
    readColor(after);
    for (std::size_t i = 0; i < after.size(); i += 4)
    {
      const bool now = after[i] == 255 && after[i + 1] == 0 && after[i + 2] == 255;
      const bool was = before[i] == 255 && before[i + 1] == 0 && before[i + 2] == 255;
      this->NumberOfIncompleteRays += now && !was ? 1 : 0;
    }
    if (this->NumberOfIncompleteRays > 0)
    {
      const char* glName = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
      const bool cpuDriver = glName && std::strstr(glName, "llvmpipe");
      vtkWarningMacro(<< this->NumberOfIncompleteRays
                      << " rays could not be completed; their pixels are magenta."
                      << (cpuDriver ? " Under llvmpipe a ray may also run out of the driver's "
                                      "loop budget: a larger SampleDistance or SegmentLinear "
                                      "interpolation needs fewer iterations."
                                    : ""));
    }
  }
}

void vtkFaceLinkedVolumeMapper::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "InterpolationMode: " << facelinked::InterpolationModeName(this->InterpolationMode)
     << "\n";
  os << indent << "IntegrationMode: " << facelinked::IntegrationModeName(this->IntegrationMode)
     << "\n";
  os << indent << "SampleDistance: " << this->SampleDistance << "\n";
  os << indent << "SkipTransparentCells: " << this->SkipTransparentCells << "\n";
  os << indent << "TransferFunctionSize: " << this->TransferFunctionSize << "\n";
  os << indent << "GPUMemoryBytes: " << this->GPUMemoryBytes << "\n";
  os << indent << "LastError: " << this->LastError << "\n";
}
