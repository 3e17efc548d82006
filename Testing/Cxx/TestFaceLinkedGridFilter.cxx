// TestFaceLinkedGridFilter: vtkFaceLinkedGrid and vtkFaceLinkedRayTracer on
// the public classic meshes, the .vtu round trip of the field-data arrays,
// stale-structure detection, and bad input (empty grid, 2D cells only, a
// polyhedron with an open face stream).
//
// Usage: TestFaceLinkedGridFilter <directory of the public meshes>
#include "TestCheck.h"
#include "vtkFaceLinkedGrid.h"
#include "vtkFaceLinkedRayTracer.h"

#include "vtkCellArray.h"
#include "vtkCellType.h"
#include "vtkCommand.h"
#include "vtkDataSetSurfaceFilter.h"
#include "vtkDoubleArray.h"
#include "vtkFieldData.h"
#include "vtkIdList.h"
#include "vtkMath.h"
#include "vtkMinimalStandardRandomSequence.h"
#include "vtkNew.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkTriangleFilter.h"
#include "vtkUnstructuredGrid.h"
#include "vtkUnstructuredGridReader.h"
#include "vtkFaceLinkedXMLUnstructuredGridReader.h"
#include "vtkXMLUnstructuredGridWriter.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include "TestCheck.h"

#include <iostream>
#include <string>
#include <vector>


namespace
{

// Counts error and warning events instead of printing them.
class MessageCounter : public vtkCommand
{
public:
  static MessageCounter* New() { return new MessageCounter; }
  void Execute(vtkObject*, unsigned long event, void* data) override
  {
    (event == vtkCommand::ErrorEvent ? Errors : Warnings)++;
    Last = data ? static_cast<const char*>(data) : "";
  }
  int Errors = 0, Warnings = 0;
  std::string Last;
};

// Chord of a line through a closed triangulated surface, by brute force:
// every triangle is intersected (Moller-Trumbore, double precision), hits
// closer than tol (edge hits) are merged and the rest paired in/out.
// vtkOBBTree is not used: it misses intersections on the torus. Returns -1
// when the count is odd (a tangent hit).
double SurfaceChord(vtkPolyData* surface, const double o[3], const double v[3], double tol)
{
  std::vector<double> t;
  vtkCellArray* polys = surface->GetPolys();
  vtkIdType npts;
  const vtkIdType* tri;
  for (polys->InitTraversal(); polys->GetNextCell(npts, tri);)
  {
    double a[3], b[3], c[3], e1[3], e2[3], pv[3], tv[3], qv[3];
    surface->GetPoint(tri[0], a);
    surface->GetPoint(tri[1], b);
    surface->GetPoint(tri[2], c);
    for (int k = 0; k < 3; ++k)
    {
      e1[k] = b[k] - a[k];
      e2[k] = c[k] - a[k];
      tv[k] = o[k] - a[k];
    }
    vtkMath::Cross(v, e2, pv);
    const double det = vtkMath::Dot(e1, pv);
    if (det == 0.0)
    {
      continue;
    }
    const double u = vtkMath::Dot(tv, pv) / det;
    vtkMath::Cross(tv, e1, qv);
    const double w = vtkMath::Dot(v, qv) / det;
    if (u >= -1e-12 && w >= -1e-12 && u + w <= 1.0 + 1e-12)
    {
      t.push_back(vtkMath::Dot(e2, qv) / det);
    }
  }
  std::sort(t.begin(), t.end());
  std::vector<double> merged;
  for (double v : t)
  {
    if (merged.empty() || v - merged.back() > tol)
    {
      merged.push_back(v);
    }
  }
  if (merged.size() % 2)
  {
    return -1.0;
  }
  double chord = 0.0;
  for (std::size_t i = 0; i + 1 < merged.size(); i += 2)
  {
    chord += merged[i + 1] - merged[i];
  }
  return chord;
}

vtkSmartPointer<vtkUnstructuredGrid> ReadLegacy(const std::string& path)
{
  vtkNew<vtkUnstructuredGridReader> r;
  r->SetFileName(path.c_str());
  r->Update();
  return r->GetOutput();
}

int TestPublicMesh(const std::string& path, int expectedCells, int expectedSkipped)
{
  vtkSmartPointer<vtkUnstructuredGrid> grid = ReadLegacy(path);
  CHECK(grid->GetNumberOfCells() == expectedCells);
  vtkNew<vtkFaceLinkedGrid> filter;
  filter->SetInputData(grid);
  filter->Update();
  CHECK(filter->GetBuildSucceeded());
  // Skipped: flat (zero-volume) cells, which the torus has.
  CHECK(filter->GetNumberOfSkippedCells() == expectedSkipped);
  CHECK(filter->GetNumberOfCells() == expectedCells - expectedSkipped);
  // Every interior face is counted by two cells, boundary faces by one.
  const double refs = filter->GetAverageFacesPerCell() * filter->GetNumberOfCells();
  CHECK(std::abs(refs - (2.0 * filter->GetNumberOfFaces() - filter->GetNumberOfBoundaryFaces())) < 0.5);
  CHECK(filter->GetNumberOfNonManifoldFaces() == 0);

  // Random rays: the traced chord equals the chord through the boundary
  // surface (triangulated by VTK, intersected by brute force: independent code).
  vtkUnstructuredGrid* out = filter->GetOutput();
  vtkNew<vtkDataSetSurfaceFilter> surface;
  surface->SetInputData(out);
  vtkNew<vtkTriangleFilter> tri;
  tri->SetInputConnection(surface->GetOutputPort());
  tri->Update();
  vtkNew<vtkFaceLinkedRayTracer> tracer;
  tracer->SetInputData(out);
  double b[6];
  out->GetBounds(b);
  const double diag = std::sqrt((b[1] - b[0]) * (b[1] - b[0]) + (b[3] - b[2]) * (b[3] - b[2]) +
    (b[5] - b[4]) * (b[5] - b[4]));
  vtkNew<vtkMinimalStandardRandomSequence> rng;
  rng->SetSeed(7);
  auto uniform = [&rng]()
  {
    rng->Next();
    return 2.0 * rng->GetValue() - 1.0;
  };
  int compared = 0;
  double maxErr = 0.0;
  vtkNew<vtkIdList> cells;
  vtkNew<vtkDoubleArray> t;
  for (int i = 0; i < 500; ++i)
  {
    double dir[3] = { uniform(), uniform(), uniform() };
    vtkMath::Normalize(dir);
    double target[3];
    for (int k = 0; k < 3; ++k)
    {
      target[k] = 0.5 * (b[2 * k] + b[2 * k + 1]) + 0.4 * (b[2 * k + 1] - b[2 * k]) * uniform();
    }
    double p0[3];
    for (int k = 0; k < 3; ++k)
    {
      p0[k] = target[k] - 2.0 * diag * dir[k];
    }
    const int n = tracer->TraceRay(p0, dir, cells, t);
    CHECK(n >= 0);
    double sum = 0.0;
    for (int s = 0; s < n; ++s)
    {
      sum += t->GetComponent(s, 1) - t->GetComponent(s, 0);
    }
    const double chord = SurfaceChord(tri->GetOutput(), p0, dir, 1e-9 * diag);
    if (chord >= 0.0)
    {
      ++compared;
      maxErr = std::max(maxErr, std::abs(sum - chord) / diag);
    }
  }
  std::cout << path << ": " << filter->GetNumberOfFaces() << " faces, " << compared
            << " rays compared, max chord error / diagonal " << maxErr << "\n";
  CHECK(compared > 450);
  CHECK(maxErr < 1e-9);
  return 0;
}

int TestRoundTrip(const std::string& dir)
{
  vtkSmartPointer<vtkUnstructuredGrid> grid = ReadLegacy(dir + "/hexa.vtk");
  vtkNew<vtkFaceLinkedGrid> filter;
  filter->SetInputData(grid);
  filter->Update();
  CHECK(filter->GetBuildSucceeded());
  const std::string file = "TestFaceLinkedGridFilter_roundtrip.vtu";
  vtkNew<vtkXMLUnstructuredGridWriter> writer;
  writer->SetFileName(file.c_str());
  writer->SetInputConnection(filter->GetOutputPort());
  CHECK(writer->Write() == 1);
  // Appended data (the writer's default): VTK 9.2's own reader reads no
  // cells from it with a current libexpat; FaceLinked's does.
  vtkNew<vtkFaceLinkedXMLUnstructuredGridReader> reader;
  reader->SetFileName(file.c_str());
  reader->Update();
  vtkUnstructuredGrid* back = reader->GetOutput();
  // Left behind, the file lands in whichever folder the test ran from.
  std::remove(file.c_str());
  CHECK(back->GetFieldData()->GetArray("FaceLinked.Planes") != nullptr);
  CHECK(back->GetFieldData()->GetArray("FaceLinked.Planes")->GetNumberOfTuples() ==
    filter->GetNumberOfFaces());

  // The tracer uses the attached structure and gets the same answer.
  vtkNew<vtkFaceLinkedRayTracer> fromFile, fromFilter;
  fromFile->SetInputData(back);
  fromFilter->SetInputData(filter->GetOutput());
  const double o[3] = { -100, 0.31, 0.47 }, d[3] = { 1, 0.001, 0.002 };
  vtkNew<vtkIdList> c1, c2;
  vtkNew<vtkDoubleArray> t1, t2;
  const int n1 = fromFile->TraceRay(o, d, c1, t1);
  const int n2 = fromFilter->TraceRay(o, d, c2, t2);
  CHECK(fromFile->GetUsedAttachedStructure());
  CHECK(fromFilter->GetUsedAttachedStructure());
  CHECK(n1 > 0 && n1 == n2);
  for (int i = 0; i < n1; ++i)
  {
    CHECK(c1->GetId(i) == c2->GetId(i));
    CHECK(t1->GetComponent(i, 1) == t2->GetComponent(i, 1));
  }

  // Moving a point makes the attached structure stale: the tracer notices,
  // warns and rebuilds instead of tracing wrong planes.
  vtkNew<vtkUnstructuredGrid> moved;
  moved->DeepCopy(back);
  double p[3];
  moved->GetPoint(0, p);
  p[0] -= 0.1;
  moved->GetPoints()->SetPoint(0, p);
  vtkNew<vtkFaceLinkedRayTracer> stale;
  vtkNew<MessageCounter> counter;
  stale->AddObserver(vtkCommand::WarningEvent, counter);
  stale->SetInputData(moved);
  CHECK(stale->TraceRay(o, d, c1, t1) > 0);
  CHECK(!stale->GetUsedAttachedStructure());
  CHECK(counter->Warnings == 1);
  CHECK(counter->Last.find("another grid") != std::string::npos);
  return 0;
}

int TestBadInput()
{
  // Empty grid: an error, no crash, empty output.
  {
    vtkNew<vtkUnstructuredGrid> empty;
    vtkNew<vtkFaceLinkedGrid> filter;
    vtkNew<MessageCounter> counter;
    filter->AddObserver(vtkCommand::ErrorEvent, counter);
    filter->SetInputData(empty);
    filter->Update();
    CHECK(!filter->GetBuildSucceeded());
    CHECK(counter->Errors == 1);
    CHECK(std::string(filter->GetLastError()).find("no usable") != std::string::npos);
  }
  // Only 2D cells: one warning counting them, then the error.
  {
    vtkNew<vtkUnstructuredGrid> flat;
    vtkNew<vtkPoints> pts;
    pts->InsertNextPoint(0, 0, 0);
    pts->InsertNextPoint(1, 0, 0);
    pts->InsertNextPoint(0, 1, 0);
    pts->InsertNextPoint(1, 1, 0);
    flat->SetPoints(pts);
    const vtkIdType tri[3] = { 0, 1, 2 }, quad[4] = { 0, 1, 3, 2 };
    flat->InsertNextCell(VTK_TRIANGLE, 3, tri);
    flat->InsertNextCell(VTK_QUAD, 4, quad);
    vtkNew<vtkFaceLinkedGrid> filter;
    vtkNew<MessageCounter> counter;
    filter->AddObserver(vtkCommand::ErrorEvent, counter);
    filter->AddObserver(vtkCommand::WarningEvent, counter);
    filter->SetInputData(flat);
    filter->Update();
    CHECK(!filter->GetBuildSucceeded());
    CHECK(counter->Warnings == 1 && counter->Errors == 1);
    CHECK(filter->GetNumberOfSkippedCells() == 2);
  }
  // A polyhedron whose face stream misses a face: skipped and named.
  {
    vtkNew<vtkUnstructuredGrid> grid;
    vtkNew<vtkPoints> pts;
    for (int i = 0; i < 8; ++i)
    {
      pts->InsertNextPoint(i & 1, (i >> 1) & 1, (i >> 2) & 1);
    }
    grid->SetPoints(pts);
    // A closed cube (voxel order points) ...
    const vtkIdType ids[8] = { 0, 1, 2, 3, 4, 5, 6, 7 };
    grid->InsertNextCell(VTK_VOXEL, 8, ids);
    // ... and a polyhedron with five of its six faces.
    vtkNew<vtkIdList> stream;
    const vtkIdType faces[] = { 5, 4, 0, 2, 3, 1, 4, 4, 5, 7, 6, 4, 0, 1, 5, 4, 4, 2, 6, 7, 3,
      4, 0, 4, 6, 2 };
    for (vtkIdType v : faces)
    {
      stream->InsertNextId(v);
    }
    grid->InsertNextCell(VTK_POLYHEDRON, stream);
    vtkNew<vtkFaceLinkedGrid> filter;
    vtkNew<MessageCounter> counter;
    filter->AddObserver(vtkCommand::WarningEvent, counter);
    filter->SetInputData(grid);
    filter->Update();
    CHECK(filter->GetBuildSucceeded());
    CHECK(filter->GetNumberOfCells() == 1);
    CHECK(filter->GetNumberOfSkippedCells() == 1);
    CHECK(counter->Warnings == 1);
    CHECK(counter->Last.find("cell 1 skipped") != std::string::npos);
    CHECK(counter->Last.find("not closed") != std::string::npos);
  }
  return 0;
}

} // namespace

int main(int argc, char* argv[])
{
  if (argc < 2)
  {
    std::cerr << "usage: TestFaceLinkedGridFilter <public data directory>\n";
    return 1;
  }
  const std::string dir = argv[1];
  int failures = 0;
  failures += TestPublicMesh(dir + "/spx.vtk", 12936, 0);
  failures += TestPublicMesh(dir + "/torus.vtk", 9216, 30);
  failures += TestPublicMesh(dir + "/hexa.vtk", 10648, 0);
  failures += TestRoundTrip(dir);
  failures += TestBadInput();
  return failures ? EXIT_FAILURE : EXIT_SUCCESS;
}
