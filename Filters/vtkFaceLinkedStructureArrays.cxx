// vtkFaceLinkedStructureArrays.cxx: see the header.
#include "vtkFaceLinkedStructureArrays.h"

#include "FaceLinkedTraversal.h"

#include "vtkCellArray.h"
#include "vtkCellType.h"
#include "vtkDataArray.h"
#include "vtkDataSetAttributes.h"
#include "vtkDoubleArray.h"
#include "vtkFieldData.h"
#include "vtkIdTypeArray.h"
#include "vtkNew.h"
#include "vtkPoints.h"
#include "vtkTypeUInt32Array.h"
#include "vtkTypeUInt64Array.h"
#include "vtkUnsignedCharArray.h"
#include "vtkUnstructuredGrid.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <sstream>

namespace vtkFaceLinkedStructureArrays
{

const char* const PlanesName = "FaceLinked.Planes";
const char* const LinksName = "FaceLinked.Links";
const char* const FlagsName = "FaceLinked.Flags";
const char* const VertexOffsetsName = "FaceLinked.VertexOffsets";
const char* const VertexIdsName = "FaceLinked.VertexIds";
const char* const CellsName = "FaceLinked.Cells";
const char* const OriginName = "FaceLinked.Origin";
const char* const FingerprintName = "FaceLinked.Fingerprint";
const char* const StatisticsName = "FaceLinked.Statistics";
const char* const StatisticNames[] = { "Cells", "SkippedCells", "Faces", "BoundaryFaces",
  "MinFacesPerCell", "AverageFacesPerCell", "MaxFacesPerCell", "MaxVerticesPerFace",
  "MaxFaceNonPlanarity", "NonConvexCells", "NonManifoldFaces", "BytesPerFace",
  "BuildSeconds", "DuplicateCells", "DegenerateFaces", "OverlappingFaces", "OverlappingCells",
  "FannedFaces" };
const int NumberOfStatistics = 18;

namespace
{

// Face tables of the fixed-topology cells, in VTK's point order. Winding is
// irrelevant: the builder orients planes with the cell centroid.
const vtkIdType TetraFaces[] = { 3, 0, 1, 3, 3, 1, 2, 3, 3, 2, 0, 3, 3, 0, 2, 1, -1 };
const vtkIdType HexFaces[] = { 4, 0, 4, 7, 3, 4, 1, 2, 6, 5, 4, 0, 1, 5, 4, 4, 3, 7, 6, 2, 4, 0,
  3, 2, 1, 4, 4, 5, 6, 7, -1 };
// Voxel points are in x-fastest lattice order, not hexahedron order.
const vtkIdType VoxelFaces[] = { 4, 0, 2, 6, 4, 4, 1, 5, 7, 3, 4, 0, 4, 5, 1, 4, 2, 3, 7, 6, 4,
  0, 1, 3, 2, 4, 4, 6, 7, 5, -1 };
const vtkIdType WedgeFaces[] = { 3, 0, 1, 2, 3, 3, 5, 4, 4, 0, 3, 4, 1, 4, 1, 4, 5, 2, 4, 2, 5,
  3, 0, -1 };
const vtkIdType PyramidFaces[] = { 4, 0, 3, 2, 1, 3, 0, 1, 4, 3, 1, 2, 4, 3, 2, 3, 4, 3, 3, 0, 4,
  -1 };

void AddTable(facelinked::CellBuffer& cell, const vtkIdType* table, const std::int64_t* pts)
{
  std::int64_t ids[16];
  for (const vtkIdType* t = table; *t > 0; t += *t + 1)
  {
    for (vtkIdType k = 0; k < *t; ++k)
    {
      ids[k] = pts[t[k + 1]];
    }
    cell.AddFace(ids, *t);
  }
}

// An n-gonal prism: bottom 0..n-1, top n..2n-1.
void AddPrism(facelinked::CellBuffer& cell, int n, const std::int64_t* pts)
{
  std::int64_t ids[8];
  for (int k = 0; k < n; ++k)
  {
    ids[k] = pts[n - 1 - k];
  }
  cell.AddFace(ids, n);
  for (int k = 0; k < n; ++k)
  {
    ids[k] = pts[n + k];
  }
  cell.AddFace(ids, n);
  for (int k = 0; k < n; ++k)
  {
    const int k1 = (k + 1) % n;
    const std::int64_t quad[4] = { pts[k], pts[k1], pts[n + k1], pts[n + k] };
    cell.AddFace(quad, 4);
  }
}

// Face table (or prism size) and point count of a fixed-topology cell type;
// false for types the builder does not take.
bool CellTable(int type, const vtkIdType*& table, int& prism, int& points)
{
  table = nullptr;
  prism = 0;
  switch (type)
  {
    case VTK_TETRA:
      table = TetraFaces;
      points = 4;
      return true;
    case VTK_HEXAHEDRON:
      table = HexFaces;
      points = 8;
      return true;
    case VTK_VOXEL:
      table = VoxelFaces;
      points = 8;
      return true;
    case VTK_WEDGE:
      table = WedgeFaces;
      points = 6;
      return true;
    case VTK_PYRAMID:
      table = PyramidFaces;
      points = 5;
      return true;
    case VTK_PENTAGONAL_PRISM:
      prism = 5;
      points = 10;
      return true;
    case VTK_HEXAGONAL_PRISM:
      prism = 6;
      points = 12;
      return true;
    default:
      return false;
  }
}

std::uint64_t HashBytes(std::uint64_t h, const void* data, std::size_t n)
{
  const unsigned char* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i)
  {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  return h;
}

std::uint64_t HashArray(std::uint64_t h, vtkDataArray* a)
{
  if (a == nullptr)
  {
    return HashBytes(h, "none", 4);
  }
  const std::size_t bytes = static_cast<std::size_t>(a->GetNumberOfValues()) *
    static_cast<std::size_t>(a->GetDataTypeSize());
  return HashBytes(h, a->GetVoidPointer(0), bytes);
}

template <typename ArrayT>
ArrayT* Get(vtkFieldData* fd, const char* name, int comps, vtkIdType tuples, std::string& why)
{
  vtkAbstractArray* a = fd ? fd->GetAbstractArray(name) : nullptr;
  if (a == nullptr)
  {
    why = std::string("no ") + name + " array";
    return nullptr;
  }
  ArrayT* typed = ArrayT::FastDownCast(a);
  if (typed == nullptr)
  {
    vtkNew<ArrayT> expected;
    why = std::string(name) + " has type " + a->GetDataTypeAsString() + ", expected " +
      expected->GetDataTypeAsString();
    return nullptr;
  }
  if (typed->GetNumberOfComponents() != comps || (tuples >= 0 && typed->GetNumberOfTuples() != tuples))
  {
    why = std::string(name) + " has the wrong shape";
    return nullptr;
  }
  return typed;
}

} // namespace

std::vector<double> PointsAsDouble(vtkUnstructuredGrid* grid)
{
  std::vector<double> pts;
  vtkPoints* p = grid ? grid->GetPoints() : nullptr;
  if (p == nullptr)
  {
    return pts;
  }
  const vtkIdType n = p->GetNumberOfPoints();
  pts.resize(static_cast<std::size_t>(3 * n));
  for (vtkIdType i = 0; i < n; ++i)
  {
    p->GetPoint(i, &pts[3 * i]);
  }
  return pts;
}

GridCells::GridCells(vtkUnstructuredGrid* grid, const std::vector<double>& points)
  : Grid(grid)
{
  this->Points = points.data();
  this->NumberOfPoints = static_cast<std::int64_t>(points.size() / 3);
  const vtkIdType numCells = grid->GetNumberOfCells();
  vtkCellArray* ca = grid->GetCells();
  if (ca && ca->IsStorage64Bit())
  {
    this->Offsets64 = ca->GetOffsetsArray64()->GetPointer(0);
    this->Connectivity64 = ca->GetConnectivityArray64()->GetPointer(0);
  }
  else if (ca)
  {
    this->Offsets32 = ca->GetOffsetsArray32()->GetPointer(0);
    this->Connectivity32 = ca->GetConnectivityArray32()->GetPointer(0);
  }
  // Polyhedra are read from the Faces / FaceLocations arrays directly, with
  // every index checked: vtkUnstructuredGrid::GetFaceStream trusts them, and
  // readers can leave them inconsistent (VTK 9.2's .pvtu reader keeps one
  // piece's FaceLocations for all pieces' cells).
  vtkIdTypeArray* faceLocations = grid->GetFaceLocations();
  vtkIdTypeArray* faceArray = grid->GetFaces();
  this->Counts.FaceLocations = faceLocations ? faceLocations->GetNumberOfValues() : 0;
  this->Counts.FacesValues = faceArray ? faceArray->GetNumberOfValues() : 0;
  this->FaceLocationValues = faceLocations ? faceLocations->GetPointer(0) : nullptr;
  this->FaceValues = faceArray ? faceArray->GetPointer(0) : nullptr;
  vtkUnsignedCharArray* ghost = grid->GetCellGhostArray();
  const unsigned char notOurs = vtkDataSetAttributes::DUPLICATECELL | vtkDataSetAttributes::HIDDENCELL;
  this->Ids.reserve(static_cast<std::size_t>(numCells));
  for (vtkIdType c = 0; c < numCells; ++c)
  {
    if (ghost && (ghost->GetValue(c) & notOurs))
    {
      ++this->Counts.Ghosts;
      continue;
    }
    const int type = grid->GetCellType(c);
    const vtkIdType* table;
    int prism, npts;
    if (type == VTK_POLYHEDRON)
    {
      if (!this->IntactFaceStream(c))
      {
        ++this->Counts.BrokenFaceStreams;
        continue;
      }
    }
    else if (!CellTable(type, table, prism, npts) || this->CellSize(c) != npts)
    {
      ++this->Counts.Unsupported;
      continue;
    }
    this->Ids.push_back(c);
  }
}

vtkIdType GridCells::CellSize(vtkIdType c) const
{
  return this->Offsets64 ? this->Offsets64[c + 1] - this->Offsets64[c]
                         : this->Offsets32[c + 1] - this->Offsets32[c];
}

bool GridCells::IntactFaceStream(vtkIdType c) const
{
  const vtkIdType end = this->Counts.FacesValues;
  vtkIdType at = c < this->Counts.FaceLocations ? this->FaceLocationValues[c] : -1;
  const vtkIdType nfaces = at >= 0 && at < end ? this->FaceValues[at++] : -1;
  bool intact = nfaces > 0;
  for (vtkIdType f = 0; intact && f < nfaces; ++f)
  {
    intact = at < end && this->FaceValues[at] >= 0 && this->FaceValues[at] < end - at;
    at += intact ? this->FaceValues[at] + 1 : 0;
  }
  return intact;
}

void GridCells::GetCell(std::int64_t i, facelinked::CellBuffer& out) const
{
  out.Clear();
  const vtkIdType c = this->Ids[static_cast<std::size_t>(i)];
  const int type = this->Grid->GetCellType(c);
  if (type == VTK_POLYHEDRON)
  {
    // Checked by the constructor (IntactFaceStream).
    vtkIdType at = this->FaceLocationValues[c];
    const vtkIdType nfaces = this->FaceValues[at++];
    for (vtkIdType f = 0; f < nfaces; ++f)
    {
      const vtkIdType n = this->FaceValues[at++];
      static_assert(sizeof(vtkIdType) == sizeof(std::int64_t), "vtkIdType is 64-bit here");
      out.AddFace(reinterpret_cast<const std::int64_t*>(this->FaceValues + at), n);
      at += n;
    }
    return;
  }
  const vtkIdType* table;
  int prism, npts;
  CellTable(type, table, prism, npts);
  std::int64_t pts[12];
  const vtkIdType begin = this->Offsets64 ? this->Offsets64[c] : this->Offsets32[c];
  for (int k = 0; k < npts; ++k)
  {
    pts[k] = this->Offsets64 ? this->Connectivity64[begin + k] : this->Connectivity32[begin + k];
  }
  if (table)
  {
    AddTable(out, table, pts);
  }
  else
  {
    AddPrism(out, prism, pts);
  }
}

std::string ExtractWarnings(const ExtractCounts& counts, vtkIdType numberOfCells)
{
  std::string text;
  if (counts.Unsupported > 0)
  {
    text += std::to_string(counts.Unsupported) +
      " cells are not linear 3D cells (2D, quadratic, ...) and were skipped. ";
  }
  if (counts.BrokenFaceStreams > 0)
  {
    text += std::to_string(counts.BrokenFaceStreams) +
      " polyhedra were skipped: their face streams are missing or run outside the grid's Faces "
      "array (FaceLocations has " +
      std::to_string(counts.FaceLocations) + " entries for " + std::to_string(numberOfCells) +
      " cells, Faces " + std::to_string(counts.FacesValues) +
      " values; VTK 9.2's .pvtu reader leaves polyhedra so: read the pieces with "
      "facelinked.read_mesh). ";
  }
  return text;
}

void Fingerprint(vtkUnstructuredGrid* grid, unsigned long long out[3])
{
  std::uint64_t h = 1469598103934665603ull;
  vtkPoints* p = grid->GetPoints();
  h = HashArray(h, p ? p->GetData() : nullptr);
  vtkCellArray* ca = grid->GetCells();
  h = HashArray(h, ca ? ca->GetOffsetsArray() : nullptr);
  h = HashArray(h, ca ? ca->GetConnectivityArray() : nullptr);
  h = HashArray(h, grid->GetCellTypesArray());
  h = HashArray(h, grid->GetFaces());
  out[0] = static_cast<unsigned long long>(grid->GetNumberOfPoints());
  out[1] = static_cast<unsigned long long>(grid->GetNumberOfCells());
  out[2] = h;
}

namespace
{
// Frees a vector's memory now (clear() keeps the capacity).
template <typename T>
void Release(std::vector<T>& v)
{
  std::vector<T>().swap(v);
}
} // namespace

void Store(facelinked::FaceLinkedStructure&& s, const facelinked::Statistics& st,
  const unsigned long long fingerprint[3], vtkFieldData* fd)
{
  // Each core vector is freed as soon as its array is filled, so that the
  // peak is the structure plus its largest array, not twice the structure
  // (issue 12: a 4M-cell build within 3 GB).
  const vtkIdType nf = static_cast<vtkIdType>(s.NumberOfFaces());
  vtkNew<vtkDoubleArray> planes;
  planes->SetName(PlanesName);
  planes->SetNumberOfComponents(4);
  planes->SetNumberOfTuples(nf);
  for (vtkIdType f = 0; f < nf; ++f)
  {
    for (int k = 0; k < 4; ++k)
    {
      planes->SetTypedComponent(f, k, s.Planes[f][k]);
    }
  }
  Release(s.Planes);
  vtkNew<vtkTypeUInt32Array> links;
  links->SetName(LinksName);
  links->SetNumberOfComponents(2);
  links->SetNumberOfTuples(nf);
  for (vtkIdType f = 0; f < nf; ++f)
  {
    links->SetTypedComponent(f, 0, s.FrontLink[f]);
    links->SetTypedComponent(f, 1, s.BackLink[f]);
  }
  Release(s.FrontLink);
  Release(s.BackLink);
  vtkNew<vtkUnsignedCharArray> flags;
  flags->SetName(FlagsName);
  flags->SetNumberOfTuples(nf);
  std::copy(s.Flags.begin(), s.Flags.end(), flags->GetPointer(0));
  Release(s.Flags);
  vtkNew<vtkIdTypeArray> cellsArray;
  cellsArray->SetName(CellsName);
  cellsArray->SetNumberOfComponents(2);
  cellsArray->SetNumberOfTuples(nf);
  for (vtkIdType f = 0; f < nf; ++f)
  {
    cellsArray->SetTypedComponent(f, 0, s.FrontCell[f]);
    cellsArray->SetTypedComponent(f, 1, s.BackCell[f]);
  }
  Release(s.FrontCell);
  Release(s.BackCell);
  vtkNew<vtkIdTypeArray> offsets;
  offsets->SetName(VertexOffsetsName);
  offsets->SetNumberOfTuples(static_cast<vtkIdType>(s.VertexOffsets.size()));
  std::copy(s.VertexOffsets.begin(), s.VertexOffsets.end(), offsets->GetPointer(0));
  Release(s.VertexOffsets);
  vtkNew<vtkIdTypeArray> vids;
  vids->SetName(VertexIdsName);
  vids->SetNumberOfTuples(static_cast<vtkIdType>(s.VertexIds.size()));
  std::copy(s.VertexIds.begin(), s.VertexIds.end(), vids->GetPointer(0));
  Release(s.VertexIds);
  vtkNew<vtkDoubleArray> origin;
  origin->SetName(OriginName);
  origin->SetNumberOfComponents(3);
  origin->InsertNextTuple3(s.Origin.x, s.Origin.y, s.Origin.z);
  vtkNew<vtkTypeUInt64Array> fp;
  fp->SetName(FingerprintName);
  fp->SetNumberOfComponents(3);
  fp->SetNumberOfTuples(1);
  for (int k = 0; k < 3; ++k)
  {
    fp->SetTypedComponent(0, k, fingerprint[k]);
  }
  vtkNew<vtkDoubleArray> stats;
  stats->SetName(StatisticsName);
  stats->SetNumberOfComponents(NumberOfStatistics);
  stats->SetNumberOfTuples(1);
  const double values[] = { double(st.Cells), double(st.SkippedCells), double(st.Faces),
    double(st.BoundaryFaces), double(st.MinFacesPerCell), st.AverageFacesPerCell,
    double(st.MaxFacesPerCell), double(st.MaxVerticesPerFace), st.MaxFaceNonPlanarity,
    double(st.NonConvexCells), double(st.NonManifoldFaces), st.BytesPerFace, st.BuildSeconds,
    double(st.DuplicateCells), double(st.DegenerateFaces), double(st.OverlappingFaces),
    double(st.OverlappingCells), double(st.FannedFaces) };
  static_assert(sizeof(values) / sizeof(values[0]) == 18, "one value per statistic name");
  for (int k = 0; k < NumberOfStatistics; ++k)
  {
    stats->SetComponentName(k, StatisticNames[k]);
    stats->SetTypedComponent(0, k, values[k]);
  }
  for (vtkAbstractArray* a : std::initializer_list<vtkAbstractArray*>{ planes, links, flags,
         offsets, vids, cellsArray, origin, fp, stats })
  {
    fd->AddArray(a);
  }
}

bool Load(vtkUnstructuredGrid* grid, facelinked::FaceLinkedStructure& s, std::string& why)
{
  vtkFieldData* fd = grid->GetFieldData();
  auto* planes = Get<vtkDoubleArray>(fd, PlanesName, 4, -1, why);
  if (!planes)
  {
    return false;
  }
  const vtkIdType nf = planes->GetNumberOfTuples();
  auto* links = Get<vtkTypeUInt32Array>(fd, LinksName, 2, nf, why);
  auto* flags = links ? Get<vtkUnsignedCharArray>(fd, FlagsName, 1, nf, why) : nullptr;
  auto* offsets = flags ? Get<vtkIdTypeArray>(fd, VertexOffsetsName, 1, nf + 1, why) : nullptr;
  auto* vids = offsets ? Get<vtkIdTypeArray>(fd, VertexIdsName, 1, -1, why) : nullptr;
  auto* cellsArray = vids ? Get<vtkIdTypeArray>(fd, CellsName, 2, nf, why) : nullptr;
  auto* origin = cellsArray ? Get<vtkDoubleArray>(fd, OriginName, 3, 1, why) : nullptr;
  auto* fp = origin ? Get<vtkTypeUInt64Array>(fd, FingerprintName, 3, 1, why) : nullptr;
  // The statistics also say which FaceLinked wrote the arrays: flags of
  // other versions mean other things (fans, winding), so take only ours.
  auto* stats = fp ? Get<vtkDoubleArray>(fd, StatisticsName, NumberOfStatistics, 1, why) : nullptr;
  if (!stats)
  {
    if (fp && fd->GetAbstractArray(StatisticsName))
    {
      why = "it was written by another version of FaceLinked";
    }
    return false;
  }
  unsigned long long current[3];
  Fingerprint(grid, current);
  for (int k = 0; k < 3; ++k)
  {
    if (fp->GetTypedComponent(0, k) != current[k])
    {
      why = "the FaceLinked arrays describe another grid (points or cells changed since "
            "vtkFaceLinkedGrid ran)";
      return false;
    }
  }
  s = facelinked::FaceLinkedStructure();
  s.Origin = { origin->GetTypedComponent(0, 0), origin->GetTypedComponent(0, 1),
    origin->GetTypedComponent(0, 2) };
  s.PartsOverlap = stats->GetTypedComponent(0, 16) > 0.0; // OverlappingCells
  s.Planes.resize(static_cast<std::size_t>(nf));
  s.FrontLink.resize(nf);
  s.BackLink.resize(nf);
  s.Flags.resize(nf);
  s.FrontCell.resize(nf);
  s.BackCell.resize(nf);
  for (vtkIdType f = 0; f < nf; ++f)
  {
    for (int k = 0; k < 4; ++k)
    {
      s.Planes[f][k] = planes->GetTypedComponent(f, k);
    }
    s.FrontLink[f] = links->GetTypedComponent(f, 0);
    s.BackLink[f] = links->GetTypedComponent(f, 1);
    s.Flags[f] = flags->GetValue(f);
    s.FrontCell[f] = cellsArray->GetTypedComponent(f, 0);
    s.BackCell[f] = cellsArray->GetTypedComponent(f, 1);
  }
  s.VertexOffsets.assign(offsets->GetPointer(0), offsets->GetPointer(0) + nf + 1);
  s.VertexIds.assign(vids->GetPointer(0), vids->GetPointer(0) + vids->GetNumberOfTuples());
  // Malformed arrays must not crash the tracer: check every index.
  const vtkIdType numPoints = grid->GetNumberOfPoints();
  const vtkIdType numCells = grid->GetNumberOfCells();
  if (s.VertexOffsets.front() != 0 ||
    s.VertexOffsets.back() != static_cast<std::int64_t>(s.VertexIds.size()))
  {
    why = "FaceLinked.VertexOffsets does not match FaceLinked.VertexIds";
    return false;
  }
  for (vtkIdType f = 0; f < nf; ++f)
  {
    if (s.VertexOffsets[f + 1] - s.VertexOffsets[f] < 3 ||
      s.FrontCell[f] < 0 || s.FrontCell[f] >= numCells || s.BackCell[f] < facelinked::NoCell ||
      s.BackCell[f] >= numCells)
    {
      why = "FaceLinked arrays are malformed at face " + std::to_string(f);
      return false;
    }
  }
  for (std::int64_t id : s.VertexIds)
  {
    if (id < 0 || id >= numPoints)
    {
      why = "FaceLinked.VertexIds names a point the grid does not have";
      return false;
    }
  }
  const std::vector<double> pts = PointsAsDouble(grid);
  const std::string problem = facelinked::ValidateFaceLinkedStructure(s, pts.data());
  if (!problem.empty())
  {
    why = "FaceLinked arrays are inconsistent: " + problem;
    return false;
  }
  return true;
}

bool Build(vtkUnstructuredGrid* grid, const std::vector<double>& points,
  facelinked::FaceLinkedStructure& s, BuildReport& report,
  const std::function<void(double)>& progress, bool checkOverlaps)
{
  const GridCells cells(grid, points);
  report.Counts = cells.Counts;
  report.Result = facelinked::BuildFaceLinkedStructure(cells, s, progress);
  facelinked::Statistics& st = report.Result.Stats;
  std::ostringstream msg;
  msg << ExtractWarnings(cells.Counts, grid->GetNumberOfCells());
  if (!report.Result.Warnings.empty())
  {
    msg << "the input has problems (" << st.SkippedCells << " 3D cells skipped";
    if (st.DegenerateFaces > 0)
    {
      msg << ", " << st.DegenerateFaces << " faces with fewer than 3 vertices dropped";
    }
    if (st.OverlappingFaces > 0)
    {
      msg << ", " << st.OverlappingFaces << " shared faces with both cells on one side";
    }
    msg << "):";
    for (const std::string& w : report.Result.Warnings)
    {
      msg << "\n  " << w;
    }
    if (report.Result.Warnings.size() >= 20)
    {
      msg << "\n  ... (the first 20 shown)";
    }
    msg << "\n";
  }
  if (report.Result.Ok && checkOverlaps)
  {
    // Parts of the mesh that overlap without sharing faces (overset grids,
    // appended blocks): a winding-number test at every boundary face.
    const facelinked::FaceLinkedTracer tracer(s, points.data(), static_cast<std::int64_t>(points.size() / 3));
    std::int64_t overlapping = 0;
    const std::vector<facelinked::CellOverlap> overlaps = tracer.FindOverlappingCells(overlapping);
    st.OverlappingCells = overlapping;
    s.PartsOverlap = overlapping > 0;
    if (overlapping > 0)
    {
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
      msg << "\n";
    }
  }
  report.Warnings = msg.str();
  if (!report.Result.Ok)
  {
    report.Error = report.Result.Errors.empty() ? "build failed" : report.Result.Errors.front();
  }
  return report.Result.Ok;
}

bool Obtain(vtkUnstructuredGrid* grid, facelinked::FaceLinkedStructure& s,
  std::vector<double>& points, std::string& why, std::string& warnings,
  const std::function<void(double)>& progress, bool* loaded)
{
  points = PointsAsDouble(grid);
  if (loaded)
  {
    *loaded = false;
  }
  std::string loadWhy;
  if (grid->GetFieldData() && grid->GetFieldData()->GetAbstractArray(PlanesName))
  {
    if (Load(grid, s, loadWhy))
    {
      if (loaded)
      {
        *loaded = true;
      }
      return true;
    }
    warnings += "ignoring the attached face-linked structure (" + loadWhy + "); rebuilding it. ";
  }
  BuildReport report;
  const bool ok = Build(grid, points, s, report, progress, true);
  warnings += report.Warnings;
  if (!ok)
  {
    std::ostringstream msg;
    for (const std::string& e : report.Result.Errors)
    {
      msg << e << "; ";
    }
    why = msg.str();
  }
  return ok;
}

} // namespace vtkFaceLinkedStructureArrays
