#include "vtkFaceLinkedGrid.h"

#include "vtkFaceLinkedStructureArrays.h"

#include "FaceLinkedTraversal.h"

#include "vtkCellData.h"
#include "vtkFieldData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkUnstructuredGrid.h"

#include <sstream>

vtkStandardNewMacro(vtkFaceLinkedGrid);

namespace fla = vtkFaceLinkedStructureArrays;

vtkFaceLinkedGrid::vtkFaceLinkedGrid() = default;
vtkFaceLinkedGrid::~vtkFaceLinkedGrid() = default;

const char* vtkFaceLinkedGrid::GetStatisticName(int i)
{
  return i >= 0 && i < fla::NumberOfStatistics ? fla::StatisticNames[i] : nullptr;
}

int vtkFaceLinkedGrid::GetNumberOfStatistics()
{
  return fla::NumberOfStatistics;
}

int vtkFaceLinkedGrid::RequestData(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  vtkUnstructuredGrid* input = vtkUnstructuredGrid::GetData(inputVector[0], 0);
  vtkUnstructuredGrid* output = vtkUnstructuredGrid::GetData(outputVector, 0);
  this->BuildSucceeded = false;
  this->LastError.clear();
  if (input == nullptr || output == nullptr)
  {
    return 0;
  }
  // An empty piece of a distributed grid is normal: pass it on quietly. A
  // serial empty input is reported below ("no usable 3D cell").
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  const int pieces = outInfo->Has(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_PIECES())
    ? outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_PIECES())
    : 1;
  if (input->GetNumberOfCells() == 0 && pieces > 1)
  {
    output->ShallowCopy(input);
    return 1;
  }

  this->UpdateProgress(0.0);
  const std::vector<double> points = fla::PointsAsDouble(input);
  const fla::GridCells cells(input, points);
  this->NumberOfGhostCells = cells.Counts.Ghosts;
  const vtkIdType unsupported = cells.Counts.Unsupported + cells.Counts.BrokenFaceStreams;
  const std::string left = fla::ExtractWarnings(cells.Counts, input->GetNumberOfCells());
  if (!left.empty())
  {
    vtkWarningMacro(<< left);
  }
  this->UpdateProgress(0.2);

  facelinked::FaceLinkedStructure structure;
  const facelinked::BuildResult result = facelinked::BuildFaceLinkedStructure(
    cells, structure, [this](double f) { this->UpdateProgress(0.2 + 0.7 * f); });
  if (!result.Warnings.empty())
  {
    std::ostringstream msg;
    msg << "the input has problems (" << result.Stats.SkippedCells << " 3D cells skipped";
    if (result.Stats.DegenerateFaces > 0)
    {
      msg << ", " << result.Stats.DegenerateFaces << " faces with fewer than 3 vertices dropped";
    }
    if (result.Stats.OverlappingFaces > 0)
    {
      msg << ", " << result.Stats.OverlappingFaces << " shared faces with both cells on one side";
    }
    msg << "):";
    for (const std::string& w : result.Warnings)
    {
      msg << "\n  " << w;
    }
    if (result.Warnings.size() >= 20)
    {
      msg << "\n  ... (the first 20 shown)";
    }
    vtkWarningMacro(<< msg.str());
  }

  facelinked::Statistics st = result.Stats;
  if (result.Ok && this->CheckOverlaps)
  {
    // Parts of the mesh that overlap without sharing faces (overset grids,
    // appended blocks): a winding-number test at every boundary face.
    const facelinked::FaceLinkedTracer tracer(
      structure, points.data(), static_cast<std::int64_t>(points.size() / 3));
    std::int64_t overlapping = 0;
    const std::vector<facelinked::CellOverlap> overlaps = tracer.FindOverlappingCells(overlapping);
    st.OverlappingCells = overlapping;
    if (overlapping > 0)
    {
      std::ostringstream msg;
      msg << overlapping
          << " cells lie inside another part of the mesh without sharing a face with it "
             "(overlapping or appended blocks); rays there render each point once, with the "
             "scalar of the part they enter first:";
      for (const facelinked::CellOverlap& o : overlaps)
      {
        msg << "\n  cell " << o.Cell << " (its boundary face " << o.BoundaryFace << ")";
        if (o.Other != facelinked::NoCell)
        {
          msg << " lies inside cell " << o.Other;
        }
      }
      if (overlapping > static_cast<std::int64_t>(overlaps.size()))
      {
        msg << "\n  ...";
      }
      vtkWarningMacro(<< msg.str());
    }
  }
  this->NumberOfCells = st.Cells;
  this->NumberOfSkippedCells = st.SkippedCells + unsupported;
  this->NumberOfFaces = st.Faces;
  this->NumberOfBoundaryFaces = st.BoundaryFaces;
  this->MinimumFacesPerCell = st.MinFacesPerCell;
  this->AverageFacesPerCell = st.AverageFacesPerCell;
  this->MaximumFacesPerCell = st.MaxFacesPerCell;
  this->MaximumVerticesPerFace = st.MaxVerticesPerFace;
  this->MaximumFaceNonPlanarity = st.MaxFaceNonPlanarity;
  this->NumberOfNonConvexCells = st.NonConvexCells;
  this->NumberOfNonManifoldFaces = st.NonManifoldFaces;
  this->NumberOfDuplicateCells = st.DuplicateCells;
  this->NumberOfDegenerateFaces = st.DegenerateFaces;
  this->NumberOfOverlappingFaces = st.OverlappingFaces;
  this->NumberOfOverlappingCells = st.OverlappingCells;
  this->BytesPerFace = st.BytesPerFace;
  this->BuildTime = st.BuildSeconds;

  if (!result.Ok)
  {
    std::ostringstream msg;
    for (const std::string& e : result.Errors)
    {
      msg << e << "\n";
    }
    this->LastError = result.Errors.empty() ? "build failed" : result.Errors.front();
    vtkErrorMacro(<< "cannot build the face-linked structure: " << msg.str());
    output->Initialize();
    return 1;
  }
  // Non-convex cells are not an error: their faces are flagged and the
  // tracers test face polygons there. They show in the statistics.
  vtkDebugMacro(<< st.NonConvexCells << " cells are not convex.");

  output->ShallowCopy(input);
  // The structure's arrays are new; the input's field data is shared, so
  // give the output a field data of its own first.
  vtkNew<vtkFieldData> fd;
  fd->PassData(input->GetFieldData());
  for (const char* name : { fla::PlanesName, fla::LinksName, fla::FlagsName, fla::VertexOffsetsName,
         fla::VertexIdsName, fla::CellsName, fla::OriginName, fla::FingerprintName,
         fla::StatisticsName })
  {
    fd->RemoveArray(name);
  }
  unsigned long long fingerprint[3];
  fla::Fingerprint(output, fingerprint);
  fla::Store(structure, st, fingerprint, fd);
  output->SetFieldData(fd);
  this->BuildSucceeded = true;
  this->UpdateProgress(1.0);
  return 1;
}

void vtkFaceLinkedGrid::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "BuildSucceeded: " << this->BuildSucceeded << "\n";
  os << indent << "NumberOfCells: " << this->NumberOfCells << "\n";
  os << indent << "NumberOfSkippedCells: " << this->NumberOfSkippedCells << "\n";
  os << indent << "NumberOfFaces: " << this->NumberOfFaces << "\n";
  os << indent << "NumberOfBoundaryFaces: " << this->NumberOfBoundaryFaces << "\n";
  os << indent << "FacesPerCell (min/avg/max): " << this->MinimumFacesPerCell << " / "
     << this->AverageFacesPerCell << " / " << this->MaximumFacesPerCell << "\n";
  os << indent << "MaximumVerticesPerFace: " << this->MaximumVerticesPerFace << "\n";
  os << indent << "MaximumFaceNonPlanarity: " << this->MaximumFaceNonPlanarity << "\n";
  os << indent << "NumberOfNonConvexCells: " << this->NumberOfNonConvexCells << "\n";
  os << indent << "NumberOfNonManifoldFaces: " << this->NumberOfNonManifoldFaces << "\n";
  os << indent << "BytesPerFace: " << this->BytesPerFace << "\n";
  os << indent << "BuildTime: " << this->BuildTime << " s\n";
  os << indent << "LastError: " << this->LastError << "\n";
}
