#include "vtkFaceLinkedReferenceRenderer.h"

#include "EmissionAbsorption.h"
#include "FaceLinkedConstants.h"
#include "FaceLinkedTraversal.h"
#include "MeanValueCoordinates3D.h"
#include "PolygonGeometry.h"
#include "PreIntegration.h"
#include "RenderModes.h"
#include "vtkFaceLinkedRayTracer.h"
#include "vtkFaceLinkedRenderChecks.h"
#include "vtkFaceLinkedTransferFunction.h"

#include "vtkAbstractMapper.h"
#include "vtkCamera.h"
#include "vtkCellData.h"
#include "vtkColorTransferFunction.h"
#include "vtkDataArray.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkMatrix4x4.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPlane.h"
#include "vtkPlaneCollection.h"
#include "vtkPointData.h"
#include "vtkRenderer.h"
#include "vtkSmartPointer.h"
#include "vtkUnstructuredGrid.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>

vtkStandardNewMacro(vtkFaceLinkedReferenceRenderer);

struct vtkFaceLinkedReferenceRenderer::vtkInternals
{
  vtkNew<vtkFaceLinkedRayTracer> RayTracer;
  vtkSmartPointer<vtkFloatArray> OpaqueDepth;
  vtkSmartPointer<vtkPlaneCollection> ClippingPlanes;
};

void vtkFaceLinkedReferenceRenderer::SetClippingPlanes(vtkPlaneCollection* planes)
{
  this->Internals->ClippingPlanes = planes;
  this->Modified();
}

void vtkFaceLinkedReferenceRenderer::SetOpaqueDepth(vtkFloatArray* depth)
{
  this->Internals->OpaqueDepth = depth;
  this->Modified();
}

namespace
{

// The array the scalar mode selects, and whether it lives on points.
vtkDataArray* SelectScalars(vtkUnstructuredGrid* grid, int mode, const std::string& name, bool& onPoints)
{
  vtkPointData* pd = grid->GetPointData();
  vtkCellData* cd = grid->GetCellData();
  switch (mode)
  {
    case VTK_SCALAR_MODE_USE_POINT_DATA:
      onPoints = true;
      return pd->GetScalars();
    case VTK_SCALAR_MODE_USE_CELL_DATA:
      onPoints = false;
      return cd->GetScalars();
    case VTK_SCALAR_MODE_USE_POINT_FIELD_DATA:
      onPoints = true;
      return pd->GetArray(name.c_str());
    case VTK_SCALAR_MODE_USE_CELL_FIELD_DATA:
      onPoints = false;
      return cd->GetArray(name.c_str());
    default:
      onPoints = pd->GetScalars() != nullptr;
      return onPoints ? pd->GetScalars() : cd->GetScalars();
  }
}

} // namespace

vtkFaceLinkedReferenceRenderer::vtkFaceLinkedReferenceRenderer()
  : Internals(new vtkInternals)
{
}

vtkFaceLinkedReferenceRenderer::~vtkFaceLinkedReferenceRenderer() = default;

void vtkFaceLinkedReferenceRenderer::SetInputData(vtkUnstructuredGrid* grid)
{
  if (this->Internals->RayTracer->GetInput() != grid)
  {
    this->Internals->RayTracer->SetInputData(grid);
    this->Modified();
  }
}

vtkUnstructuredGrid* vtkFaceLinkedReferenceRenderer::GetInput()
{
  return this->Internals->RayTracer->GetInput();
}

void vtkFaceLinkedReferenceRenderer::SelectScalarArray(const char* name)
{
  const std::string n = name ? name : "";
  if (n != this->ArrayName)
  {
    this->ArrayName = n;
    this->Modified();
  }
}

bool vtkFaceLinkedReferenceRenderer::Render(
  vtkRenderer* renderer, vtkVolume* volume, int width, int height, vtkImageData* image)
{
  vtkInternals& in = *this->Internals;
  this->NumberOfIncompleteRays = 0;
  this->NumberOfSegments = 0;
  if (!renderer || !volume || !volume->GetProperty() || !image || width <= 0 || height <= 0)
  {
    vtkErrorMacro(<< "Render needs a renderer, a volume with a property, an image and a size > 0.");
    return false;
  }
  vtkUnstructuredGrid* input = in.RayTracer->GetInput();
  if (!input || input->GetNumberOfCells() == 0)
  {
    vtkErrorMacro(<< "no input grid, or it has no cells");
    return false;
  }
  bool onPoints = true;
  vtkDataArray* scalars = SelectScalars(input, this->ScalarMode, this->ArrayName, onPoints);
  if (!scalars)
  {
    vtkErrorMacro(<< "the input has no scalars for the chosen scalar mode"
                  << (this->ArrayName.empty() ? "" : " and array ") << this->ArrayName);
    return false;
  }
  // Checks the GPU mapper makes too (vtkFaceLinkedRenderChecks.h).
  std::string error, warnings;
  vtkFaceLinkedRenderChecks::Optics optics;
  if (!vtkFaceLinkedRenderChecks::CheckProperty(volume->GetProperty(), optics, error, warnings) ||
    !vtkFaceLinkedRenderChecks::CheckCamera(renderer->GetActiveCamera(), error))
  {
    vtkErrorMacro(<< error);
    return false;
  }
  if (!in.RayTracer->Prepare())
  {
    vtkErrorMacro(<< in.RayTracer->GetLastError());
    return false;
  }
  const facelinked::FaceLinkedTracer& tracer = *in.RayTracer->GetCoreTracer();
  const facelinked::FaceLinkedStructure& S = tracer.Structure();

  const facelinked::TransferFunction& tf = optics.Function;
  const double unitDistance = optics.UnitDistance;
  // The step is in world units; the tracer's diagonal is in model units.
  const double maxStep =
    this->SampleDistance > 0.0 ? this->SampleDistance : tracer.Diagonal() / 1000.0;
  std::string modeWarning;
  const facelinked::InterpolationMode mode =
    facelinked::ResolveInterpolation(this->InterpolationMode, onPoints, modeWarning);
  if (!modeWarning.empty())
  {
    vtkWarningMacro(<< modeWarning);
  }
  this->LastInterpolationMode = mode;
  const bool preIntegrated = this->IntegrationMode == facelinked::IntegrationPreIntegrated;
  facelinked::OpticalNodes nodes;
  if (preIntegrated)
  {
    nodes = facelinked::BuildOpticalNodes(tf, unitDistance);
  }
  const vtkIdType expected = onPoints ? input->GetNumberOfPoints() : input->GetNumberOfCells();
  if (scalars->GetNumberOfTuples() != expected)
  {
    vtkErrorMacro(<< "the scalar array " << (scalars->GetName() ? scalars->GetName() : "")
                  << " has " << scalars->GetNumberOfTuples() << " tuples, the grid has "
                  << expected << (onPoints ? " points" : " cells"));
    return false;
  }
  // Infinite values are drawn as NaN ones are (transparent), as on the GPU.
  warnings += vtkFaceLinkedRenderChecks::ScalarWarnings(
    vtkFaceLinkedRenderChecks::FiniteRange(scalars), scalars);
  std::vector<double> values(static_cast<std::size_t>(scalars->GetNumberOfTuples()));
  for (vtkIdType i = 0; i < scalars->GetNumberOfTuples(); ++i)
  {
    values[i] = vtkFaceLinkedRenderChecks::Usable(scalars->GetComponent(i, 0));
  }
  if (!warnings.empty())
  {
    vtkWarningMacro(<< warnings);
  }

  // Pixel rays: unproject each pixel centre at the near and far planes
  // (NDC z = -1, +1) through the inverse of projection * view * model.
  vtkCamera* camera = renderer->GetActiveCamera();
  vtkNew<vtkMatrix4x4> worldToNdc, modelToNdc, ndcToModel;
  worldToNdc->DeepCopy(camera->GetCompositeProjectionTransformMatrix(
    static_cast<double>(width) / height, -1.0, 1.0));
  vtkMatrix4x4::Multiply4x4(worldToNdc, volume->GetMatrix(), modelToNdc);
  vtkMatrix4x4::Invert(modelToNdc, ndcToModel);
  vtkNew<vtkMatrix4x4> ndcToWorld;
  vtkMatrix4x4::Invert(worldToNdc, ndcToWorld);
  double m[16], mw[16];
  vtkMatrix4x4::DeepCopy(m, ndcToModel);
  vtkMatrix4x4::DeepCopy(mw, ndcToWorld);
  auto unprojectWith = [](const double* mat, double x, double y, double z)
  {
    double p[4];
    for (int r = 0; r < 4; ++r)
    {
      p[r] = mat[4 * r] * x + mat[4 * r + 1] * y + mat[4 * r + 2] * z + mat[4 * r + 3];
    }
    return glm::dvec3(p[0], p[1], p[2]) / p[3];
  };
  auto unproject = [&](double x, double y, double z) { return unprojectWith(m, x, y, z); };

  image->SetDimensions(width, height, 1);
  vtkNew<vtkFloatArray> rgba;
  rgba->SetName("RGBA");
  rgba->SetNumberOfComponents(4);
  rgba->SetNumberOfTuples(static_cast<vtkIdType>(width) * height);
  image->GetPointData()->SetScalars(rgba);
  float* out = rgba->GetPointer(0);

  // Clipping planes in the volume's model frame: keep nm.x + dm >= 0
  // (world n.(M x - p) >= 0).
  std::vector<glm::dvec4> clipPlanes;
  if (in.ClippingPlanes)
  {
    vtkMatrix4x4* mm = volume->GetMatrix();
    for (int i = 0; i < in.ClippingPlanes->GetNumberOfItems(); ++i)
    {
      double n[3], p[3];
      in.ClippingPlanes->GetItem(i)->GetNormal(n);
      in.ClippingPlanes->GetItem(i)->GetOrigin(p);
      glm::dvec4 plane(0.0);
      for (int c = 0; c < 3; ++c)
      {
        for (int r = 0; r < 3; ++r)
        {
          plane[c] += mm->GetElement(r, c) * n[r];
        }
      }
      for (int r = 0; r < 3; ++r)
      {
        plane.w += n[r] * (mm->GetElement(r, 3) - p[r]);
      }
      clipPlanes.push_back(plane);
    }
  }
  const float* depth = nullptr;
  if (in.OpaqueDepth)
  {
    if (in.OpaqueDepth->GetNumberOfTuples() != static_cast<vtkIdType>(width) * height ||
      in.OpaqueDepth->GetNumberOfComponents() != 1)
    {
      vtkErrorMacro(<< "the opaque depth has " << in.OpaqueDepth->GetNumberOfTuples()
                    << " values, the image " << static_cast<vtkIdType>(width) * height);
      return false;
    }
    depth = in.OpaqueDepth->GetPointer(0);
  }
  std::atomic<vtkIdType> incomplete{ 0 }, segmentsTotal{ 0 };
  // A segment longer than MaxSamplesPerSegment steps is sampled with that
  // many, as on the GPU (a tiny SampleDistance would otherwise run for hours).
  std::atomic<bool> stepCapped{ false };
  auto stepFor = [&](double segLength)
  {
    const double capped = segLength / facelinked::MaxSamplesPerSegment;
    if (capped > maxStep)
    {
      stepCapped = true;
      return capped;
    }
    return maxStep;
  };
  std::atomic<int> nextRow{ 0 };
  auto worker = [&]()
  {
    std::vector<facelinked::RaySegment> segments;
    std::vector<glm::dvec3> poly;
    std::vector<double> w;
    // Point scalar where the ray o + t dir crosses face f at tFace (local
    // frame): on a fanned face barycentric on the crossed fan triangle, the
    // walk's geometry; on a planar face by polygon mean value coordinates.
    auto faceValue = [&](facelinked::FaceId f, const glm::dvec3& o, const glm::dvec3& dir, double tFace)
    {
      if (S.Flags[f] & facelinked::Fanned)
      {
        return tracer.FanValue(f, o, dir, tFace, values);
      }
      const glm::dvec3 x = o + tFace * dir;
      poly.clear();
      tracer.FacePolygon(f, poly);
      w.resize(poly.size());
      facelinked::MeanValueCoordinates(x, poly.data(), poly.size(), glm::dvec3(S.Planes[f]), w.data());
      double v = 0.0;
      for (std::size_t k = 0; k < poly.size(); ++k)
      {
        v += w[k] * values[static_cast<std::size_t>(S.VertexIds[S.VertexOffsets[f] + k])];
      }
      return v;
    };
    // MeanValue: the cell's triangles (walked once per segment), the scalar
    // by Ju et al.'s coordinates at the midpoints of n equal steps; Sampled
    // composites those as constant steps, PreIntegrated the linear pieces
    // between consecutive midpoints (constant over the half steps at the
    // ends, so that no sample lies on a face).
    facelinked::CellTriangles cellTris;
    std::vector<glm::dvec4> mvcScratch;
    std::vector<double> samples;
    auto localPoint = [&](std::int64_t id) { return tracer.LocalPoint(id); };
    auto AddMeanValueSegment = [&](facelinked::Compositor& comp, const facelinked::RaySegment& seg,
                                 const glm::dvec3& o, const glm::dvec3& dir, double segLength,
                                 double step)
    {
      if (!(segLength > 0.0))
      {
        return;
      }
      const facelinked::Side side = S.FrontCell[seg.EntryFace] == seg.Cell
        ? facelinked::Side::Front
        : facelinked::Side::Back;
      facelinked::GatherCellTriangles(S, seg.EntryFace, side, localPoint, values,
        static_cast<std::size_t>(tracer.MaxFacesPerCell()), cellTris);
      const int n = std::max(1, static_cast<int>(std::ceil(segLength / step)));
      const double h = segLength / n;
      samples.resize(static_cast<std::size_t>(n));
      for (int i = 0; i < n; ++i)
      {
        const double tt = seg.TEnter + (seg.TExit - seg.TEnter) * (i + 0.5) / n;
        samples[static_cast<std::size_t>(i)] =
          facelinked::MeanValueInterpolate(cellTris, o + tt * dir, mvcScratch);
      }
      if (!preIntegrated)
      {
        for (int i = 0; i < n; ++i)
        {
          const double v = samples[static_cast<std::size_t>(i)];
          comp.Add(tf.Color(v), tf.Opacity(v), h, unitDistance);
        }
        return;
      }
      facelinked::AddSegmentPreIntegrated(comp, nodes, samples.front(), samples.front(), 0.5 * h);
      for (int i = 0; i + 1 < n; ++i)
      {
        facelinked::AddSegmentPreIntegrated(
          comp, nodes, samples[static_cast<std::size_t>(i)], samples[static_cast<std::size_t>(i) + 1], h);
      }
      facelinked::AddSegmentPreIntegrated(comp, nodes, samples.back(), samples.back(), 0.5 * h);
    };
    for (int row = nextRow++; row < height; row = nextRow++)
    {
      for (int col = 0; col < width; ++col)
      {
        const double x = 2.0 * (col + 0.5) / width - 1.0;
        const double y = 2.0 * (row + 0.5) / height - 1.0;
        const glm::dvec3 nearP = unproject(x, y, -1.0);
        const glm::dvec3 farP = unproject(x, y, 1.0);
        const glm::dvec3 dir = farP - nearP;
        // Opacity accumulates over world lengths (ScalarOpacityUnitDistance
        // is in world units): measure the ray in the world, not in the
        // volume's model frame. The model/world map is affine, so t is
        // shared.
        const double len =
          glm::length(unprojectWith(mw, x, y, 1.0) - unprojectWith(mw, x, y, -1.0));
        // Rays end at the far plane, or at opaque geometry: the depth's
        // point on this pixel's ray, as a fraction of near -> far.
        double tMax = 1.0;
        if (depth && depth[static_cast<std::size_t>(row) * width + col] < 1.0f)
        {
          const double z = 2.0 * depth[static_cast<std::size_t>(row) * width + col] - 1.0;
          const glm::dvec3 hit = unproject(x, y, z);
          tMax = std::clamp(glm::dot(hit - nearP, dir) / glm::dot(dir, dir), 0.0, 1.0);
        }
        double tMin = 0.0;
        for (const glm::dvec4& plane : clipPlanes)
        {
          const double at0 = glm::dot(glm::dvec3(plane), nearP) + plane.w;
          const double slope = glm::dot(glm::dvec3(plane), dir);
          if (slope > 0.0)
          {
            tMin = std::max(tMin, -at0 / slope);
          }
          else if (slope < 0.0)
          {
            tMax = std::min(tMax, -at0 / slope);
          }
          else if (at0 < 0.0)
          {
            tMax = -1.0;
          }
        }
        segments.clear();
        const facelinked::TraceStatus st = tMax > tMin
          ? tracer.Trace(nearP, dir, tMin, tMax, segments)
          : facelinked::TraceStatus::Ok;
        float* px = out + 4 * (static_cast<std::size_t>(row) * width + col);
        if (st != facelinked::TraceStatus::Ok)
        {
          ++incomplete;
          px[0] = 1.0f;
          px[1] = 0.0f;
          px[2] = 1.0f;
          px[3] = 1.0f;
          continue;
        }
        segmentsTotal += static_cast<vtkIdType>(segments.size());
        facelinked::Compositor comp;
        const glm::dvec3 o = nearP - S.Origin;
        for (const facelinked::RaySegment& seg : segments)
        {
          const double segLength = (seg.TExit - seg.TEnter) * len;
          if (mode == facelinked::InterpolationMeanValue)
          {
            AddMeanValueSegment(comp, seg, o, dir, segLength, stepFor(segLength));
          }
          else
          {
            double s0, s1;
            if (mode == facelinked::InterpolationSegmentLinear)
            {
              // Values where the ray crosses the faces, then linear along
              // the segment to its (possibly clipped) ends.
              const double fa = faceValue(seg.EntryFace, o, dir, seg.TEntryFace);
              const double fb = faceValue(seg.ExitFace, o, dir, seg.TExitFace);
              const double span = seg.TExitFace - seg.TEntryFace;
              auto at = [&](double tt)
              { return span > 0.0 ? fa + (fb - fa) * (tt - seg.TEntryFace) / span : fa; };
              s0 = at(seg.TEnter);
              s1 = at(seg.TExit);
            }
            else
            {
              s0 = s1 = values[static_cast<std::size_t>(seg.Cell)];
            }
            if (preIntegrated)
            {
              facelinked::AddSegmentPreIntegrated(comp, nodes, s0, s1, segLength);
            }
            else
            {
              comp.AddSegment(tf, s0, s1, segLength, unitDistance, stepFor(segLength));
            }
          }
          if (comp.Alpha >= facelinked::TerminationAlpha)
          {
            break; // as the GPU stops
          }
        }
        px[0] = static_cast<float>(comp.Color.r);
        px[1] = static_cast<float>(comp.Color.g);
        px[2] = static_cast<float>(comp.Color.b);
        px[3] = static_cast<float>(comp.Alpha);
      }
    }
  };
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const unsigned nthreads = this->NumberOfThreads > 0 ? static_cast<unsigned>(this->NumberOfThreads) : hw;
  std::vector<std::thread> pool;
  for (unsigned i = 1; i < nthreads; ++i)
  {
    pool.emplace_back(worker);
  }
  worker();
  for (auto& t : pool)
  {
    t.join();
  }
  this->NumberOfIncompleteRays = incomplete;
  this->NumberOfSegments = segmentsTotal;
  if (stepCapped && (mode == facelinked::InterpolationMeanValue || !preIntegrated))
  {
    vtkWarningMacro(<< "SampleDistance " << maxStep << " asks for more than "
                    << facelinked::MaxSamplesPerSegment
                    << " samples in some cell segments; those were sampled "
                    << facelinked::MaxSamplesPerSegment << " times, as on the GPU");
  }
  if (this->NumberOfIncompleteRays > 0)
  {
    vtkWarningMacro(<< this->NumberOfIncompleteRays
                    << " rays could not be completed; their pixels are magenta.");
  }
  return true;
}

void vtkFaceLinkedReferenceRenderer::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "ScalarMode: " << this->ScalarMode << "\n";
  os << indent << "ArrayName: " << this->ArrayName << "\n";
  os << indent << "InterpolationMode: " << facelinked::InterpolationModeName(this->InterpolationMode)
     << "\n";
  os << indent << "IntegrationMode: " << facelinked::IntegrationModeName(this->IntegrationMode)
     << "\n";
  os << indent << "SampleDistance: " << this->SampleDistance << "\n";
  os << indent << "NumberOfThreads: " << this->NumberOfThreads << "\n";
  os << indent << "NumberOfIncompleteRays: " << this->NumberOfIncompleteRays << "\n";
}
