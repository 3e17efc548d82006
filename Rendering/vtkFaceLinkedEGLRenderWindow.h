/**
 * @class   vtkFaceLinkedEGLRenderWindow
 * @brief   an offscreen OpenGL render window on EGL, needing no X server
 *
 * Debian's VTK 9.2 and ParaView 5.11 are built for X only: without a display
 * they cannot render. This window creates its own EGL display, pbuffer
 * surface and OpenGL 3.2+ core context and hands them to
 * vtkGenericOpenGLRenderWindow, so C++ and Python programs render headless:
 * on Mesa (llvmpipe) through the surfaceless platform, on NVIDIA through the
 * EGL device platform. It is always offscreen; read images back with
 * vtkWindowToImageFilter (ReadFrontBufferOff) or vtkRenderWindow::GetPixelData.
 *
 * Display choice, in order: the EGL device named by the environment variable
 * FACELINKED_EGL_DEVICE (an index), the first EGL device that initializes
 * (EGL_EXT_device_enumeration), Mesa's surfaceless platform, the default
 * display. GetEGLInfo() says which one was used.
 *
 * VTK 9.2 initializes GLEW through GLX and logs "GLEW could not be
 * initialized" although the GL entry points load and rendering works; this
 * window drops that one message and passes every other error on.
 *
 * @warning When no EGL display or context can be created,
 * SupportsOpenGL() returns 0, GetEGLError() says why and Render() does
 * nothing (tests use this to skip).
 *
 * @sa vtkGenericOpenGLRenderWindow vtkFaceLinkedVolumeMapper
 */
#ifndef vtkFaceLinkedEGLRenderWindow_h
#define vtkFaceLinkedEGLRenderWindow_h

#include "FaceLinkedVTKModule.h" // for export macro
#include "vtkGenericOpenGLRenderWindow.h"

#include <memory> // for std::unique_ptr
#include <string> // for std::string

class FACELINKEDVTK_EXPORT vtkFaceLinkedEGLRenderWindow : public vtkGenericOpenGLRenderWindow
{
public:
  static vtkFaceLinkedEGLRenderWindow* New();
  vtkTypeMacro(vtkFaceLinkedEGLRenderWindow, vtkGenericOpenGLRenderWindow);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /**
   * Creates the EGL display, surface and context if not done yet. Returns
   * false (see GetEGLError) when that is impossible. Render() calls it.
   */
  bool InitializeEGL();

  /**
   * Why InitializeEGL failed; empty when it succeeded.
   */
  const char* GetEGLError() const { return this->EGLError.c_str(); }

  /**
   * The EGL platform and vendor in use, e.g. "surfaceless (Mesa Project)".
   */
  const char* GetEGLInfo() const { return this->EGLInfo.c_str(); }

  ///@{
  /**
   * vtkGenericOpenGLRenderWindow asks its user for these through events;
   * this window answers them itself.
   */
  void MakeCurrent() override;
  void ReleaseCurrent() override;
  bool IsCurrent() override;
  int SupportsOpenGL() override;
  vtkTypeBool IsDirect() override;
  void Render() override;
  void SetSize(int width, int height) override;
  void SetSize(int a[2]) override { this->SetSize(a[0], a[1]); }
  void Finalize() override;
  ///@}

protected:
  vtkFaceLinkedEGLRenderWindow();
  ~vtkFaceLinkedEGLRenderWindow() override;

private:
  vtkFaceLinkedEGLRenderWindow(const vtkFaceLinkedEGLRenderWindow&) = delete;
  void operator=(const vtkFaceLinkedEGLRenderWindow&) = delete;

  bool ResizeSurface(int width, int height);

  struct vtkInternals;
  std::unique_ptr<vtkInternals> Internals;
  std::string EGLError;
  std::string EGLInfo;
};

#endif
