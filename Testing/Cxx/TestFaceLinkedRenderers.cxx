// TestFaceLinkedRenderers: the CPU reference renderer and the GPU mapper
// from C++, so that the sanitizer build (scripts/test.sh runs the C++ tests
// under ASan and UBSan; Python is not built there) runs Rendering/ too. The
// Python tests judge both in depth; here each mode renders a closed form:
// a 2 x 2 x 2 block of unit cubes with a constant scalar, seen along z in
// parallel projection, where a pixel inside the block has opacity
// 1 - (1 - a)^(L / u) (PLATFORM.md: vtkVolumeProperty's unit distance) with
// L = 2 and the colour of the transfer function at that scalar.
// Returns 125 (skipped) for the GPU half where no EGL context exists, unless
// the CPU half failed.
#include "TestCheck.h"
#include "vtkFaceLinkedEGLRenderWindow.h"
#include "vtkFaceLinkedGrid.h"
#include "vtkFaceLinkedReferenceRenderer.h"
#include "vtkFaceLinkedVolumeMapper.h"

#include "vtkCamera.h"
#include "vtkCellData.h"
#include "vtkCellType.h"
#include "vtkColorTransferFunction.h"
#include "vtkDoubleArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkRenderer.h"
#include "vtkUnsignedCharArray.h"
#include "vtkUnstructuredGrid.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtkWindowToImageFilter.h"

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

namespace
{

// (interpolation, integration, cell scalars): RenderModes.h's values.
struct Mode
{
  int Interpolation, Integration;
  bool Cells;
};
constexpr Mode Modes[] = { { 1, 0, true }, { 2, 0, false }, { 2, 1, false }, { 3, 0, false },
  { 3, 1, false } };

constexpr double Opacity = 0.3, Unit = 1.5, Value = 0.25;
constexpr int Size = 64;

// The block, through vtkFaceLinkedGrid (the renderers then load its
// structure); null if the build failed.
vtkSmartPointer<vtkUnstructuredGrid> Block()
{
  auto grid = vtkSmartPointer<vtkUnstructuredGrid>::New();
  vtkNew<vtkPoints> points;
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i)
        points->InsertNextPoint(i, j, k);
  grid->SetPoints(points);
  auto id = [](int i, int j, int k) -> vtkIdType { return i + 3 * j + 9 * k; };
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i)
      {
        const vtkIdType hex[8] = { id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k),
          id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1) };
        grid->InsertNextCell(VTK_HEXAHEDRON, 8, hex);
      }
  vtkNew<vtkDoubleArray> s;
  s->SetName("s");
  for (vtkIdType p = 0; p < 27; ++p)
    s->InsertNextValue(Value);
  grid->GetPointData()->AddArray(s);
  vtkNew<vtkDoubleArray> c;
  c->SetName("c");
  for (vtkIdType i = 0; i < 8; ++i)
    c->InsertNextValue(Value);
  grid->GetCellData()->AddArray(c);
  vtkNew<vtkFaceLinkedGrid> filter;
  filter->SetInputData(grid);
  filter->Update();
  if (!filter->GetBuildSucceeded())
  {
    return nullptr;
  }
  grid->ShallowCopy(filter->GetOutput());
  return grid;
}

vtkSmartPointer<vtkVolumeProperty> Property()
{
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(0.0, 0.0, 0.0, 1.0);
  color->AddRGBPoint(1.0, 1.0, 0.0, 0.0);
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(0.0, Opacity);
  opacity->AddPoint(1.0, Opacity);
  auto prop = vtkSmartPointer<vtkVolumeProperty>::New();
  prop->SetColor(color);
  prop->SetScalarOpacity(opacity);
  prop->SetScalarOpacityUnitDistance(Unit);
  return prop;
}

// The camera looks along -z at the block's centre; parallel scale 2 shows
// the block's 2 x 2 face as the middle half of the image.
void Camera(vtkRenderer* ren)
{
  vtkCamera* cam = ren->GetActiveCamera();
  cam->ParallelProjectionOn();
  cam->SetPosition(1.0, 1.0, 10.0);
  cam->SetFocalPoint(1.0, 1.0, 1.0);
  cam->SetViewUp(0.0, 1.0, 0.0);
  cam->SetParallelScale(2.0);
  cam->SetClippingRange(1.0, 20.0);
}

// The largest error of the inner pixels (those well inside the block's
// image) against the closed form, given premultiplied RGBA per pixel.
template <typename Pixel>
double InnerError(Pixel rgba)
{
  const double alpha = 1.0 - std::pow(1.0 - Opacity, 2.0 / Unit);
  const double want[4] = { Value * alpha, 0.0, (1.0 - Value) * alpha, alpha };
  double worst = 0.0;
  for (int y = Size / 4 + 2; y < 3 * Size / 4 - 2; ++y)
    for (int x = Size / 4 + 2; x < 3 * Size / 4 - 2; ++x)
    {
      double px[4];
      rgba(x, y, px);
      for (int c = 0; c < 4; ++c)
        worst = std::max(worst, std::abs(px[c] - want[c]));
    }
  return worst;
}

// Input, scalars and mode of either renderer (both take them the
// vtkVolumeMapper way).
template <typename Renderer>
void Configure(Renderer* r, vtkUnstructuredGrid* grid, const Mode& m)
{
  r->SetInputData(grid);
  r->SetScalarMode(m.Cells ? VTK_SCALAR_MODE_USE_CELL_FIELD_DATA : VTK_SCALAR_MODE_USE_POINT_FIELD_DATA);
  r->SelectScalarArray(m.Cells ? "c" : "s");
  r->SetInterpolationMode(m.Interpolation);
  r->SetIntegrationMode(m.Integration);
  r->SetSampleDistance(0.05);
}

int CPU(vtkUnstructuredGrid* grid, vtkVolumeProperty* prop)
{
  vtkNew<vtkRenderer> ren;
  Camera(ren);
  vtkNew<vtkVolume> vol;
  vol->SetProperty(prop);
  for (const Mode& m : Modes)
    {
      vtkNew<vtkFaceLinkedReferenceRenderer> ref;
      Configure(ref.Get(), grid, m);
      vtkNew<vtkImageData> image;
      CHECK(ref->Render(ren, vol, Size, Size, image));
      CHECK(ref->GetNumberOfIncompleteRays() == 0);
      auto* px = vtkDataArray::SafeDownCast(image->GetPointData()->GetScalars());
      CHECK(px != nullptr && px->GetNumberOfComponents() == 4);
      const double err = InnerError([&](int x, int y, double out[4]) { px->GetTuple(x + Size * y, out); });
      CHECK(ref->GetLastInterpolationMode() == m.Interpolation);
      std::cout << "CPU interpolation " << m.Interpolation << " integration " << m.Integration
                << ": largest error " << err << "\n";
      CHECK(err < 1e-6);
    }
  return EXIT_SUCCESS;
}

int GPU(vtkUnstructuredGrid* grid, vtkVolumeProperty* prop)
{
  vtkNew<vtkFaceLinkedEGLRenderWindow> win;
  if (!win->InitializeEGL())
  {
    std::cerr << "GPU half skipped: " << win->GetEGLError() << "\n";
    return 125;
  }
  win->SetSize(Size, Size);
  for (const Mode& m : Modes)
    {
      // Black and white backgrounds give the premultiplied colour and alpha.
      std::vector<double> rgba[2];
      vtkNew<vtkFaceLinkedVolumeMapper> mapper;
      Configure(mapper.Get(), grid, m);
      vtkNew<vtkVolume> vol;
      vol->SetMapper(mapper);
      vol->SetProperty(prop);
      vtkNew<vtkRenderer> ren;
      Camera(ren);
      ren->AddVolume(vol);
      win->AddRenderer(ren);
      for (int b = 0; b < 2; ++b)
      {
        ren->SetBackground(b, b, b);
        win->Render();
        CHECK(std::string(mapper->GetLastError()).empty());
        vtkNew<vtkWindowToImageFilter> grab;
        grab->SetInput(win);
        grab->ReadFrontBufferOff();
        grab->SetInputBufferTypeToRGB();
        grab->Update();
        auto* px = vtkUnsignedCharArray::SafeDownCast(grab->GetOutput()->GetPointData()->GetScalars());
        CHECK(px != nullptr && px->GetNumberOfTuples() == Size * Size);
        for (int i = 0; i < Size * Size; ++i)
          for (int c = 0; c < 3; ++c)
            rgba[b].push_back(px->GetTypedComponent(i, c) / 255.0);
      }
      CHECK(mapper->GetNumberOfIncompleteRays() == 0);
      const double err = InnerError(
        [&](int x, int y, double out[4])
        {
          const int i = 3 * (x + Size * y);
          out[3] = 1.0 - (rgba[1][i] - rgba[0][i] + rgba[1][i + 1] - rgba[0][i + 1] + rgba[1][i + 2] -
                           rgba[0][i + 2]) / 3.0;
          for (int c = 0; c < 3; ++c)
            out[c] = rgba[0][i + c];
        });
      std::cout << "GPU interpolation " << m.Interpolation << " integration " << m.Integration
                << ": largest error " << err << "\n";
      // 8-bit output: half a step per channel, one for the alpha (a
      // difference of two); measured 0.0019 in every mode.
      CHECK(err <= 1.0 / 255.0);
      win->RemoveRenderer(ren);
    }
  return EXIT_SUCCESS;
}

} // namespace

int main()
{
  auto grid = Block();
  CHECK(grid != nullptr);
  auto prop = Property();
  if (CPU(grid, prop) != EXIT_SUCCESS)
  {
    return EXIT_FAILURE;
  }
  return GPU(grid, prop);
}
