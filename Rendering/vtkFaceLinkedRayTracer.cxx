#include "vtkFaceLinkedRayTracer.h"

#include "FaceLinkedConstants.h"
#include "FaceLinkedFloatTracer.h"
#include "FaceLinkedGPULayout.h"
#include "FaceLinkedTraversal.h"
#include "vtkFaceLinkedStructureArrays.h"

#include "vtkDoubleArray.h"
#include "vtkIdList.h"
#include "vtkObjectFactory.h"
#include "vtkSmartPointer.h"
#include "vtkUnstructuredGrid.h"

#include <algorithm>
#include <limits>

vtkStandardNewMacro(vtkFaceLinkedRayTracer);

struct vtkFaceLinkedRayTracer::vtkInternals
{
  vtkSmartPointer<vtkUnstructuredGrid> Input;
  vtkMTimeType PreparedTime = 0;
  vtkUnstructuredGrid* PreparedFor = nullptr;
  const void* PreparedPoints = nullptr; // identity only, never dereferenced
  const void* PreparedCells = nullptr;
  facelinked::FaceLinkedStructure Structure;
  std::vector<double> Points;
  std::unique_ptr<facelinked::FaceLinkedTracer> Tracer;
  // Float precision: the GPU records and the walk's twin over them.
  facelinked::GPUStructure Packed;
  std::unique_ptr<facelinked::FaceLinkedFloatTracer> FloatTracer;
  std::vector<facelinked::RaySegment> Segments;
};

vtkFaceLinkedRayTracer::vtkFaceLinkedRayTracer()
  : Internals(new vtkInternals)
{
}

vtkFaceLinkedRayTracer::~vtkFaceLinkedRayTracer() = default;

void vtkFaceLinkedRayTracer::SetInputData(vtkUnstructuredGrid* grid)
{
  if (this->Internals->Input != grid)
  {
    this->Internals->Input = grid;
    this->Modified();
  }
}

vtkUnstructuredGrid* vtkFaceLinkedRayTracer::GetInput()
{
  return this->Internals->Input;
}

bool vtkFaceLinkedRayTracer::Prepare()
{
  vtkInternals& in = *this->Internals;
  if (in.Input == nullptr)
  {
    this->LastError = "no input grid";
    return false;
  }
  // The mesh's time: new scalar values need no new structure. (New points
  // or cell objects may carry older times: compare them too.)
  if (in.Tracer && in.PreparedFor == in.Input && in.PreparedTime >= in.Input->GetMeshMTime() &&
    in.PreparedPoints == in.Input->GetPoints() && in.PreparedCells == in.Input->GetCells())
  {
    return true;
  }
  in.FloatTracer.reset();
  in.Tracer.reset();
  std::string why, warnings;
  if (!vtkFaceLinkedStructureArrays::Obtain(
        in.Input, in.Structure, in.Points, why, warnings, {}, &this->UsedAttachedStructure))
  {
    this->LastError = "cannot build the face-linked structure: " + why;
    vtkErrorMacro(<< this->LastError);
    return false;
  }
  if (!warnings.empty())
  {
    vtkWarningMacro(<< warnings);
  }
  in.Tracer = std::make_unique<facelinked::FaceLinkedTracer>(
    in.Structure, in.Points.data(), static_cast<std::int64_t>(in.Points.size() / 3));
  in.PreparedFor = in.Input;
  in.PreparedTime = in.Input->GetMeshMTime();
  in.PreparedPoints = in.Input->GetPoints();
  in.PreparedCells = in.Input->GetCells();
  return true;
}

int vtkFaceLinkedRayTracer::TraceRay(
  const double origin[3], const double direction[3], vtkIdList* cells, vtkDoubleArray* t)
{
  if (cells)
  {
    cells->Reset();
  }
  if (t)
  {
    t->SetNumberOfComponents(2);
    t->SetNumberOfTuples(0);
  }
  if (!this->Prepare())
  {
    return -1;
  }
  vtkInternals& in = *this->Internals;
  in.Segments.clear();
  const glm::dvec3 o(origin[0], origin[1], origin[2]), v(direction[0], direction[1], direction[2]);
  facelinked::TraceStatus st;
  if (this->Precision == 1)
  {
    if (!in.FloatTracer)
    {
      std::string why;
      if (!facelinked::PackForGPU(*in.Tracer, true, in.Packed, &why))
      {
        this->LastError = why;
        return -1;
      }
      in.FloatTracer = std::make_unique<facelinked::FaceLinkedFloatTracer>(*in.Tracer, in.Packed,
        std::min<std::int64_t>(in.Tracer->MaxCrossings(), facelinked::DefaultMaximumCrossings));
    }
    st = in.FloatTracer->Trace(o, v, 0.0, std::numeric_limits<double>::infinity(), in.Segments);
  }
  else
  {
    st = in.Tracer->Trace(o, v, 0.0, std::numeric_limits<double>::infinity(), in.Segments);
  }
  if (st != facelinked::TraceStatus::Ok)
  {
    this->LastError = facelinked::TraceStatusString(st);
    return -1;
  }
  this->LastError.clear();
  for (const facelinked::RaySegment& s : in.Segments)
  {
    if (cells)
    {
      cells->InsertNextId(s.Cell);
    }
    if (t)
    {
      t->InsertNextTuple2(s.TEnter, s.TExit);
    }
  }
  return static_cast<int>(in.Segments.size());
}

const facelinked::FaceLinkedTracer* vtkFaceLinkedRayTracer::GetCoreTracer() const
{
  return this->Internals->Tracer.get();
}

void vtkFaceLinkedRayTracer::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Input: " << this->Internals->Input.Get() << "\n";
  os << indent << "LastError: " << this->LastError << "\n";
}
