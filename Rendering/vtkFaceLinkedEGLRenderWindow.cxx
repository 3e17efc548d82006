#include "vtkFaceLinkedEGLRenderWindow.h"

#include "vtkCallbackCommand.h"
#include "vtkCommand.h"
#include "vtkObjectFactory.h"
#include "vtkOutputWindow.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstdlib>
#include <cstring>
#include <vector>

vtkStandardNewMacro(vtkFaceLinkedEGLRenderWindow);

struct vtkFaceLinkedEGLRenderWindow::vtkInternals
{
  EGLDisplay Display = EGL_NO_DISPLAY;
  EGLContext Context = EGL_NO_CONTEXT;
  EGLSurface Surface = EGL_NO_SURFACE;
  EGLConfig Config = nullptr;
  bool Tried = false;
  int SurfaceSize[2] = { 0, 0 };
  vtkNew<vtkCallbackCommand> ErrorFilter;
};

namespace
{

// Drops VTK 9.2's GLX-only GLEW complaint (harmless on EGL); shows the rest
// as VTK would have without an observer.
void FilterErrors(vtkObject*, unsigned long, void*, void* callData)
{
  const char* msg = static_cast<const char*>(callData);
  if (msg && std::strstr(msg, "GLEW could not be initialized"))
  {
    return;
  }
  vtkOutputWindowDisplayErrorText(msg ? msg : "");
}

const char* EGLErrorString(EGLint e)
{
  switch (e)
  {
    case EGL_SUCCESS:
      return "success";
    case EGL_NOT_INITIALIZED:
      return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ALLOC:
      return "EGL_BAD_ALLOC";
    case EGL_BAD_CONFIG:
      return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT:
      return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY:
      return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH:
      return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER:
      return "EGL_BAD_PARAMETER";
    default:
      return "EGL error";
  }
}

} // namespace

vtkFaceLinkedEGLRenderWindow::vtkFaceLinkedEGLRenderWindow()
  : Internals(new vtkInternals)
{
  this->Internals->ErrorFilter->SetCallback(FilterErrors);
  this->AddObserver(vtkCommand::ErrorEvent, this->Internals->ErrorFilter);
  this->SetOwnContext(false);
  this->SetOffScreenRendering(1);
  this->Size[0] = 300;
  this->Size[1] = 300;
}

vtkFaceLinkedEGLRenderWindow::~vtkFaceLinkedEGLRenderWindow()
{
  this->Finalize();
}

bool vtkFaceLinkedEGLRenderWindow::InitializeEGL()
{
  vtkInternals& in = *this->Internals;
  if (in.Context != EGL_NO_CONTEXT)
  {
    return true;
  }
  if (in.Tried)
  {
    return false; // failed before; EGLError says why
  }
  in.Tried = true;
  auto getPlatformDisplay =
    reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  auto queryDevices =
    reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  std::vector<std::pair<EGLDisplay, std::string>> candidates;
  if (getPlatformDisplay && queryDevices)
  {
    EGLint count = 0;
    EGLDeviceEXT devices[16];
    if (queryDevices(16, devices, &count) && count > 0)
    {
      const char* wanted = std::getenv("FACELINKED_EGL_DEVICE");
      for (EGLint i = 0; i < count; ++i)
      {
        if (wanted && std::atoi(wanted) != i)
        {
          continue;
        }
        EGLDisplay d = getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
        if (d != EGL_NO_DISPLAY)
        {
          candidates.emplace_back(d, "device " + std::to_string(i));
        }
      }
    }
  }
  if (getPlatformDisplay)
  {
    EGLDisplay d = getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (d != EGL_NO_DISPLAY)
    {
      candidates.emplace_back(d, "surfaceless");
    }
  }
  candidates.emplace_back(eglGetDisplay(EGL_DEFAULT_DISPLAY), "default display");

  std::string tried;
  for (const auto& [display, name] : candidates)
  {
    EGLint major = 0, minor = 0;
    if (display == EGL_NO_DISPLAY || !eglInitialize(display, &major, &minor))
    {
      tried += name + ": cannot initialize; ";
      continue;
    }
    const EGLint configAttribs[] = { EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RED_SIZE, 8,
      EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_ALPHA_SIZE, 8, EGL_DEPTH_SIZE, 24,
      EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE };
    EGLint n = 0;
    if (!eglChooseConfig(display, configAttribs, &in.Config, 1, &n) || n < 1 ||
      !eglBindAPI(EGL_OPENGL_API))
    {
      tried += name + ": no OpenGL pbuffer configuration; ";
      eglTerminate(display);
      continue;
    }
    const EGLint contextAttribs[] = { EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 2,
      EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE };
    EGLContext ctx = eglCreateContext(display, in.Config, EGL_NO_CONTEXT, contextAttribs);
    if (ctx == EGL_NO_CONTEXT)
    {
      tried += name + ": no OpenGL 3.2 core context (" + EGLErrorString(eglGetError()) + "); ";
      eglTerminate(display);
      continue;
    }
    in.Display = display;
    in.Context = ctx;
    const char* vendor = eglQueryString(display, EGL_VENDOR);
    this->EGLInfo = name + " (" + (vendor ? vendor : "unknown vendor") + ", EGL " +
      std::to_string(major) + "." + std::to_string(minor) + ")";
    break;
  }
  if (in.Context == EGL_NO_CONTEXT)
  {
    this->EGLError = "no EGL display gives an OpenGL 3.2 core context: " + tried;
    return false;
  }
  if (!this->ResizeSurface(this->Size[0], this->Size[1]))
  {
    return false;
  }
  this->SetReadyForRendering(true);
  this->SetSupportsOpenGL(1);
  this->SetIsDirect(1);
  this->SetMapped(1);
  this->MakeCurrent();
  return true;
}

bool vtkFaceLinkedEGLRenderWindow::ResizeSurface(int width, int height)
{
  vtkInternals& in = *this->Internals;
  width = width > 0 ? width : 1;
  height = height > 0 ? height : 1;
  if (in.Surface != EGL_NO_SURFACE && in.SurfaceSize[0] == width && in.SurfaceSize[1] == height)
  {
    return true;
  }
  const EGLint attribs[] = { EGL_WIDTH, width, EGL_HEIGHT, height, EGL_NONE };
  EGLSurface surface = eglCreatePbufferSurface(in.Display, in.Config, attribs);
  if (surface == EGL_NO_SURFACE)
  {
    this->EGLError = std::string("cannot create a pbuffer surface: ") + EGLErrorString(eglGetError());
    return false;
  }
  const bool wasCurrent = in.Surface != EGL_NO_SURFACE && this->IsCurrent();
  if (in.Surface != EGL_NO_SURFACE)
  {
    if (wasCurrent)
    {
      eglMakeCurrent(in.Display, surface, surface, in.Context);
    }
    eglDestroySurface(in.Display, in.Surface);
  }
  in.Surface = surface;
  in.SurfaceSize[0] = width;
  in.SurfaceSize[1] = height;
  return true;
}

void vtkFaceLinkedEGLRenderWindow::SetSize(int width, int height)
{
  this->Superclass::SetSize(width, height);
  if (this->Internals->Context != EGL_NO_CONTEXT)
  {
    this->ResizeSurface(width, height);
  }
}

void vtkFaceLinkedEGLRenderWindow::MakeCurrent()
{
  vtkInternals& in = *this->Internals;
  if (in.Context != EGL_NO_CONTEXT)
  {
    eglMakeCurrent(in.Display, in.Surface, in.Surface, in.Context);
  }
}

void vtkFaceLinkedEGLRenderWindow::ReleaseCurrent()
{
  vtkInternals& in = *this->Internals;
  if (in.Context != EGL_NO_CONTEXT && this->IsCurrent())
  {
    eglMakeCurrent(in.Display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  }
}

bool vtkFaceLinkedEGLRenderWindow::IsCurrent()
{
  return this->Internals->Context != EGL_NO_CONTEXT &&
    eglGetCurrentContext() == this->Internals->Context;
}

int vtkFaceLinkedEGLRenderWindow::SupportsOpenGL()
{
  return this->InitializeEGL() ? 1 : 0;
}

vtkTypeBool vtkFaceLinkedEGLRenderWindow::IsDirect()
{
  return this->Internals->Context != EGL_NO_CONTEXT ? 1 : 0;
}

void vtkFaceLinkedEGLRenderWindow::Render()
{
  if (!this->InitializeEGL())
  {
    vtkErrorMacro(<< "cannot render: " << this->EGLError);
    return;
  }
  this->MakeCurrent();
  this->Superclass::Render();
}

void vtkFaceLinkedEGLRenderWindow::Finalize()
{
  vtkInternals& in = *this->Internals;
  if (in.Context == EGL_NO_CONTEXT)
  {
    return;
  }
  // Release VTK's GL objects while the context still exists.
  this->MakeCurrent();
  this->ReleaseGraphicsResources(this);
  this->Superclass::Finalize();
  eglMakeCurrent(in.Display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  if (in.Surface != EGL_NO_SURFACE)
  {
    eglDestroySurface(in.Display, in.Surface);
  }
  eglDestroyContext(in.Display, in.Context);
  // No eglTerminate: EGL hands every window the same display, and
  // terminating it would pull the contexts of other windows away.
  in.Surface = EGL_NO_SURFACE;
  in.Context = EGL_NO_CONTEXT;
  in.Display = EGL_NO_DISPLAY;
  in.SurfaceSize[0] = in.SurfaceSize[1] = 0;
  in.Tried = false; // a later InitializeEGL starts afresh
  this->EGLError.clear();
  this->SetReadyForRendering(false);
}

void vtkFaceLinkedEGLRenderWindow::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "EGLInfo: " << this->EGLInfo << "\n";
  os << indent << "EGLError: " << this->EGLError << "\n";
}
