#include "vtkFaceLinkedVolumeRepresentation.h"

#include "vtkFaceLinkedVolumeMapper.h"

#include "vtkAppendFilter.h"
#include "vtkCompositeDataIterator.h"
#include "vtkCompositeDataSet.h"
#include "vtkDataSet.h"
#include "vtkSmartPointer.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkMath.h"
#include "vtkMatrix4x4.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPVLODVolume.h"
#include "vtkPVRenderView.h"
#include "vtkUnstructuredGrid.h"

vtkStandardNewMacro(vtkFaceLinkedVolumeRepresentation);

namespace
{
const char* const MapperName = "Face-Linked";
}

vtkFaceLinkedVolumeRepresentation::vtkFaceLinkedVolumeRepresentation()
  : FaceLinkedMapper(vtkFaceLinkedVolumeMapper::New())
  , Grid(vtkUnstructuredGrid::New())
{
  this->AddVolumeMapper(MapperName, this->FaceLinkedMapper);
  this->Superclass::SetActiveVolumeMapper(MapperName);
}

vtkFaceLinkedVolumeRepresentation::~vtkFaceLinkedVolumeRepresentation()
{
  this->FaceLinkedMapper->Delete();
  this->Grid->Delete();
}

int vtkFaceLinkedVolumeRepresentation::RequestData(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  // Not the superclass's: its preprocessor would tetrahedralize. Keep the
  // grid as it is (ranks without data keep an empty one).
  vtkMath::UninitializeBounds(this->DataBounds);
  this->Grid->Initialize();
  if (inputVector[0]->GetNumberOfInformationObjects() == 1)
  {
    vtkDataObject* input = vtkDataObject::GetData(inputVector[0], 0);
    bool unstructured = false;
    vtkIdType otherCells = 0; // cells of inputs or blocks that are not unstructured grids
    if (auto* grid = vtkUnstructuredGrid::SafeDownCast(input))
    {
      this->Grid->ShallowCopy(grid);
      unstructured = true;
    }
    else if (auto* composite = vtkCompositeDataSet::SafeDownCast(input))
    {
      // Multiblock input (the OpenFOAM reader's internal mesh and patches):
      // the volume is the union of its unstructured-grid blocks; polygonal
      // blocks (boundary patches) have no volume and are left out.
      vtkNew<vtkAppendFilter> append;
      append->MergePointsOn();
      vtkSmartPointer<vtkCompositeDataIterator> it;
      it.TakeReference(composite->NewIterator());
      int blocks = 0;
      for (it->InitTraversal(); !it->IsDoneWithTraversal(); it->GoToNextItem())
      {
        if (auto* block = vtkUnstructuredGrid::SafeDownCast(it->GetCurrentDataObject()))
        {
          append->AddInputData(block);
          ++blocks;
        }
        else if (auto* other = vtkDataSet::SafeDownCast(it->GetCurrentDataObject()))
        {
          otherCells += other->GetNumberOfCells();
        }
      }
      if (blocks > 0)
      {
        append->Update();
        this->Grid->ShallowCopy(append->GetOutput());
      }
      unstructured = blocks > 0;
    }
    // ParaView offers the representation for any input of its Geometry
    // representation (a multiblock with polygonal patches needs that): say
    // why nothing is drawn for one without an unstructured grid. An empty
    // piece of a distributed grid is normal and says nothing.
    if (auto* ds = vtkDataSet::SafeDownCast(input))
    {
      otherCells += unstructured ? 0 : ds->GetNumberOfCells();
    }
    if (input && !unstructured && otherCells > 0)
    {
      vtkWarningMacro(<< "Face-Linked Volume draws unstructured grids (3D cells and polyhedra); "
                      << "this input is a " << input->GetClassName() << ", which has none: "
                      << "nothing is drawn");
    }
    if (this->Grid->GetNumberOfCells() > 0)
    {
      this->Grid->GetBounds(this->DataBounds);
    }
  }
  return this->vtkVolumeRepresentation::RequestData(request, inputVector, outputVector);
}

int vtkFaceLinkedVolumeRepresentation::ProcessViewRequest(
  vtkInformationRequestKey* request, vtkInformation* inInfo, vtkInformation* outInfo)
{
  if (!this->vtkVolumeRepresentation::ProcessViewRequest(request, inInfo, outInfo))
  {
    return 0;
  }
  if (request == vtkPVView::REQUEST_UPDATE())
  {
    // Deliver the grid itself; let the view redistribute it for ordered
    // compositing, assigning each cell on a partition boundary to one rank
    // (so no cell is drawn twice).
    outInfo->Set(vtkPVRenderView::NEED_ORDERED_COMPOSITING(), 1);
    vtkPVRenderView::SetPiece(inInfo, this, this->Grid);
    vtkPVRenderView::SetOrderedCompositingConfiguration(inInfo, this,
      vtkPVRenderView::DATA_IS_REDISTRIBUTABLE | vtkPVRenderView::USE_DATA_FOR_LOAD_BALANCING);
    vtkPVRenderView::SetRedistributionModeToUniquelyAssignBoundaryCells(inInfo, this);
    vtkPVRenderView::SetRequiresDistributedRendering(inInfo, this, true);
    vtkNew<vtkMatrix4x4> matrix;
    this->Actor->GetMatrix(matrix);
    vtkPVRenderView::SetGeometryBounds(inInfo, this, this->DataBounds, matrix);
    this->Actor->SetMapper(nullptr);
  }
  else if (request == vtkPVView::REQUEST_RENDER())
  {
    // Array, association and the mapper on the actor, as the superclass
    // does for its mappers; then this rank's delivered piece.
    this->UpdateMapperParameters();
    this->Actor->SetEnableLOD(0);
    if (vtkAlgorithmOutput* piece = vtkPVRenderView::GetPieceProducer(inInfo, this))
    {
      this->FaceLinkedMapper->SetInputConnection(piece);
    }
  }
  return 1;
}

void vtkFaceLinkedVolumeRepresentation::SetActiveVolumeMapper(const char*)
{
  this->Superclass::SetActiveVolumeMapper(MapperName);
}

void vtkFaceLinkedVolumeRepresentation::SetSampleDistance(double d)
{
  this->FaceLinkedMapper->SetSampleDistance(d);
  this->MarkModified();
}

void vtkFaceLinkedVolumeRepresentation::SetMaximumNumberOfCrossings(int n)
{
  this->FaceLinkedMapper->SetMaximumNumberOfCrossings(n);
  this->MarkModified();
}

void vtkFaceLinkedVolumeRepresentation::SetInterpolationMode(int mode)
{
  this->FaceLinkedMapper->SetInterpolationMode(mode);
  this->MarkModified();
}

void vtkFaceLinkedVolumeRepresentation::SetIntegrationMode(int mode)
{
  this->FaceLinkedMapper->SetIntegrationMode(mode);
  this->MarkModified();
}

void vtkFaceLinkedVolumeRepresentation::SetAutoAdjustSampleDistances(int on)
{
  this->FaceLinkedMapper->SetAutoAdjustSampleDistances(on);
  this->MarkModified();
}

void vtkFaceLinkedVolumeRepresentation::SetImageSampleDistance(double d)
{
  this->FaceLinkedMapper->SetImageSampleDistance(static_cast<float>(d));
  this->MarkModified();
}

void vtkFaceLinkedVolumeRepresentation::SetMaximumImageSampleDistance(double d)
{
  this->FaceLinkedMapper->SetMaximumImageSampleDistance(static_cast<float>(d));
  this->MarkModified();
}

void vtkFaceLinkedVolumeRepresentation::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
}
