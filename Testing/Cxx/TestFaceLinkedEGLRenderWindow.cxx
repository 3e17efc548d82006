// TestFaceLinkedEGLRenderWindow: renders a cone with no X server, reads it
// back, resizes and renders again. Returns VTK_SKIP_RETURN_CODE (125) when
// no EGL display or context can be made.
#include "TestCheck.h"
#include "vtkFaceLinkedEGLRenderWindow.h"

#include "vtkActor.h"
#include "vtkConeSource.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkPolyDataMapper.h"
#include "vtkRenderer.h"
#include "vtkUnsignedCharArray.h"
#include "vtkWindowToImageFilter.h"

#include <cstdlib>
#include <iostream>

namespace
{

// Pixels of the cone: those that differ from the background.
int ConePixels(vtkFaceLinkedEGLRenderWindow* win, int& w, int& h)
{
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(win);
  grab->ReadFrontBufferOff();
  grab->SetInputBufferTypeToRGB();
  grab->Update();
  int* dims = grab->GetOutput()->GetDimensions();
  w = dims[0];
  h = dims[1];
  auto* px = vtkUnsignedCharArray::SafeDownCast(grab->GetOutput()->GetPointData()->GetScalars());
  int count = 0;
  for (vtkIdType i = 0; i < px->GetNumberOfTuples(); ++i)
  {
    // Background is (0, 0, 255).
    count += px->GetTypedComponent(i, 0) > 40 || px->GetTypedComponent(i, 2) < 200;
  }
  return count;
}

} // namespace

int main()
{
  vtkNew<vtkFaceLinkedEGLRenderWindow> win;
  if (!win->InitializeEGL())
  {
    std::cerr << "skipped: " << win->GetEGLError() << "\n";
    return 125;
  }
  std::cout << "EGL: " << win->GetEGLInfo() << "\n";
  win->SetSize(160, 120);
  vtkNew<vtkRenderer> ren;
  ren->SetBackground(0.0, 0.0, 1.0);
  win->AddRenderer(ren);
  vtkNew<vtkConeSource> cone;
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputConnection(cone->GetOutputPort());
  vtkNew<vtkActor> actor;
  actor->SetMapper(mapper);
  ren->AddActor(actor);
  ren->ResetCamera();
  win->Render();
  int w = 0, h = 0;
  const int small = ConePixels(win, w, h);
  std::cout << w << "x" << h << ": " << small << " cone pixels\n";
  CHECK(w == 160 && h == 120);
  CHECK(small > 0.1 * w * h && small < 0.9 * w * h);
  win->SetSize(320, 240);
  win->Render();
  const int large = ConePixels(win, w, h);
  std::cout << w << "x" << h << ": " << large << " cone pixels\n";
  CHECK(w == 320 && h == 240);
  CHECK(large > 3 * small && large < 5 * small); // four times the area
  return EXIT_SUCCESS;
}
