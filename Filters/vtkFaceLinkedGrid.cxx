#include "vtkFaceLinkedGrid.h"

#include "vtkFaceLinkedStructureArrays.h"


#include "vtkCellData.h"
#include "vtkFieldData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkUnstructuredGrid.h"

#include <sstream>
#include <utility>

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
  std::vector<double> points = fla::PointsAsDouble(input);
  facelinked::FaceLinkedStructure structure;
  fla::BuildReport report;
  fla::Build(input, points, structure, report,
    [this](double f) { this->UpdateProgress(0.2 + 0.7 * f); }, this->CheckOverlaps);
  std::vector<double>().swap(points); // the builder's copy; freed before Store's arrays
  this->UpdateProgress(0.9);
  if (!report.Warnings.empty())
  {
    vtkWarningMacro(<< report.Warnings);
  }
  const facelinked::BuildResult& result = report.Result;
  const facelinked::Statistics& st = result.Stats;
  this->NumberOfGhostCells = report.Counts.Ghosts;
  const vtkIdType unsupported = report.Counts.Unsupported + report.Counts.BrokenFaceStreams;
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
  this->NumberOfFannedFaces = st.FannedFaces;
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
  fla::Store(std::move(structure), st, fingerprint, fd);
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
