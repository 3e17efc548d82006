// vtkFaceLinkedStructureArrays.h (private): the bridge between
// vtkUnstructuredGrid and the VTK-free core. Converts cells to face lists,
// and the core structure to and from the field-data arrays documented in
// vtkFaceLinkedGrid.h. Used by vtkFaceLinkedGrid, vtkFaceLinkedRayTracer and
// the renderers, so that every consumer reads the layout the same way.
#ifndef vtkFaceLinkedStructureArrays_h
#define vtkFaceLinkedStructureArrays_h

#include "FaceLinkedStructure.h"

#include "vtkType.h"

#include <functional>
#include <string>
#include <vector>

class vtkFieldData;
class vtkUnstructuredGrid;

namespace vtkFaceLinkedStructureArrays
{

/// Field-data array names (layout: vtkFaceLinkedGrid.h).
extern const char* const PlanesName;
extern const char* const LinksName;
extern const char* const FlagsName;
extern const char* const VertexOffsetsName;
extern const char* const VertexIdsName;
extern const char* const CellsName;
extern const char* const OriginName;
extern const char* const FingerprintName;
extern const char* const StatisticsName;
extern const char* const StatisticNames[];
extern const int NumberOfStatistics;

/// The grid's points as doubles (the core's input).
std::vector<double> PointsAsDouble(vtkUnstructuredGrid* grid);

/// What ExtractCellFaces left out.
struct ExtractCounts
{
  vtkIdType Unsupported = 0; ///< not linear 3D cells (2D, quadratic, ...): skipped
  /// Ghost cells (vtkGhostType DUPLICATECELL or HIDDENCELL): another piece
  /// owns them, so drawing them would count them twice.
  vtkIdType Ghosts = 0;
  /// Polyhedra whose face stream is missing or runs outside the grid's
  /// Faces array (inconsistent FaceLocations / Faces arrays): handed to the
  /// builder without faces, which skips them.
  vtkIdType BrokenFaceStreams = 0;
  vtkIdType FaceLocations = 0, FacesValues = 0; ///< the arrays' sizes, for the message
};

/// The grid's supported 3D cells as the builder's input, served one cell at
/// a time straight from the grid's arrays (nothing is copied). Ghost cells,
/// unsupported cells and polyhedra with broken face streams are left out
/// and counted. Never reads outside the grid's arrays, however inconsistent
/// they are. The grid and points must outlive it.
class GridCells : public facelinked::CellSource
{
public:
  GridCells(vtkUnstructuredGrid* grid, const std::vector<double>& points);
  std::int64_t NumberOfCells() const override { return static_cast<std::int64_t>(this->Ids.size()); }
  std::int64_t CellId(std::int64_t c) const override { return this->Ids[static_cast<std::size_t>(c)]; }
  void GetCell(std::int64_t c, facelinked::CellBuffer& out) const override;

  ExtractCounts Counts;

private:
  vtkIdType CellSize(vtkIdType c) const;
  bool IntactFaceStream(vtkIdType c) const;

  vtkUnstructuredGrid* Grid;
  std::vector<vtkIdType> Ids; ///< grid cell ids of the cells served
  const vtkTypeInt64* Offsets64 = nullptr;
  const vtkTypeInt64* Connectivity64 = nullptr;
  const vtkTypeInt32* Offsets32 = nullptr;
  const vtkTypeInt32* Connectivity32 = nullptr;
  const vtkIdType* FaceLocationValues = nullptr;
  const vtkIdType* FaceValues = nullptr;
};

/// One warning sentence per kind of cell ExtractCellFaces left out (ghost
/// cells excepted: they are expected), or "".
std::string ExtractWarnings(const ExtractCounts& counts, vtkIdType numberOfCells);

/// What Build reports besides the structure.
struct BuildReport
{
  ExtractCounts Counts;
  facelinked::BuildResult Result;
  std::string Warnings; ///< the sentences to warn with, or ""
  std::string Error;    ///< the first error when the build failed
};

/// Builds the structure of `grid` (its points as doubles in `points`) and,
/// with checkOverlaps, looks for parts that overlap without sharing faces
/// (FaceLinkedTracer::FindOverlappingCells; sets s.PartsOverlap). The one
/// build of vtkFaceLinkedGrid and of every consumer that builds its own.
bool Build(vtkUnstructuredGrid* grid, const std::vector<double>& points,
  facelinked::FaceLinkedStructure& s, BuildReport& report,
  const std::function<void(double)>& progress = {}, bool checkOverlaps = true);

/// A hash of the grid's points and cells (3 numbers: points, cells, hash).
void Fingerprint(vtkUnstructuredGrid* grid, unsigned long long out[3]);

/// Writes the structure and its statistics into fd, consuming the structure:
/// its vectors are freed one by one as their arrays are filled.
void Store(facelinked::FaceLinkedStructure&& s, const facelinked::Statistics& st,
  const unsigned long long fingerprint[3], vtkFieldData* fd);

/// Reads the structure from the grid's field data. Returns false, with the
/// reason in `why`, when the arrays are missing, malformed or describe
/// another grid (fingerprint mismatch).
bool Load(vtkUnstructuredGrid* grid, facelinked::FaceLinkedStructure& s, std::string& why);

/// The structure of `grid`: loaded from its field data when present and
/// current, else built. `points` receives the grid's points as doubles.
/// Returns false with the errors in `why`; warnings go to `warnings`.
bool Obtain(vtkUnstructuredGrid* grid, facelinked::FaceLinkedStructure& s,
  std::vector<double>& points, std::string& why, std::string& warnings,
  const std::function<void(double)>& progress = {}, bool* loaded = nullptr);

} // namespace vtkFaceLinkedStructureArrays

#endif
