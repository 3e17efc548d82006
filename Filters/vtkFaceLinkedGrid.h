/**
 * @class   vtkFaceLinkedGrid
 * @brief   convert the 3D cells of an unstructured grid to the face-linked
 *          representation used for raycasting
 *
 * vtkFaceLinkedGrid builds the face-centred grid structure of Muigg, Hadwiger
 * and Doleisch ("A Flexible and Memory Efficient Data Structure for GPU-based
 * Polyhedral Grid Raycasting", section 4.1): per face a plane equation, a
 * front and a back link to the next face of the cell on either side, the two
 * flags phi and beta, and the face's vertices. Cells are not stored: a cell
 * is the circular list of its faces. No cell is tetrahedralized.
 *
 * The output is the input grid (shallow copy) with the structure attached as
 * field data, so it flows through pipelines, survives a .vtu round trip and
 * is picked up by vtkFaceLinkedRayTracer and the face-linked volume mapper.
 * The arrays (F = number of faces, V = face-vertex references):
 *
 * | name                        | type         | tuples x comps | content |
 * |-----------------------------|--------------|----------------|---------|
 * | FaceLinked.Planes           | double       | F x 4 | n.x n.y n.z d: n.(x - Origin) - d = 0, unit n into the front cell |
 * | FaceLinked.Links            | unsigned int | F x 2 | front link, back link; 4294967295 = none (boundary faces have no back link) |
 * | FaceLinked.Flags            | uchar        | F x 1 | bit 0 phi, bit 1 beta: 1 = the linked face has this cell in front ("F"); bit 2 / 3: the front / back cell is not convex |
 * | FaceLinked.VertexOffsets    | vtkIdType    | (F+1) x 1 | face f has vertices VertexIds[VertexOffsets[f] .. VertexOffsets[f+1]) |
 * | FaceLinked.VertexIds        | vtkIdType    | V x 1 | point ids of the output grid |
 * | FaceLinked.Cells            | vtkIdType    | F x 2 | front cell id, back cell id (-1 = none); attribution, not topology |
 * | FaceLinked.Origin           | double       | 1 x 3 | frame origin of the planes (centre of the bounds) |
 * | FaceLinked.Fingerprint      | unsigned long long | 1 x 3 | points, cells, hash of points and cells: detects a stale structure |
 * | FaceLinked.Statistics       | double       | 1 x 18 | the statistics below, named components |
 *
 * Supported cells: VTK_TETRA, VTK_HEXAHEDRON, VTK_VOXEL, VTK_WEDGE,
 * VTK_PYRAMID, VTK_PENTAGONAL_PRISM, VTK_HEXAGONAL_PRISM and VTK_POLYHEDRON.
 * Other cells (2D, quadratic, ...) are skipped with one warning that counts
 * them; so are 3D cells that are not closed or have NaN points (each named).
 * Ghost cells (vtkGhostType DUPLICATECELL or HIDDENCELL) are left out: in a
 * distributed grid another piece owns them.
 * Planes are oriented with the centroid of the cell that first names a face
 * (not with the input's vertex winding), so inconsistently wound polyhedra
 * work. Non-convex cells are counted and their faces flagged (Flags bits 2
 * and 3): the tracers then test face polygons instead of planes alone.
 * Flat (zero-volume) cells are skipped with a warning. Repeated consecutive
 * vertices of a face are collapsed (degenerate hexahedra are fine).
 *
 * @warning Faces shared by more than two cells (non-manifold input) make the
 * build fail: an error names the face and its cells and the output is empty.
 *
 * @sa vtkFaceLinkedRayTracer vtkFaceLinkedReferenceRenderer
 */
#ifndef vtkFaceLinkedGrid_h
#define vtkFaceLinkedGrid_h

#include "FaceLinkedVTKModule.h" // for export macro
#include "vtkUnstructuredGridAlgorithm.h"

#include <string> // for std::string

class FACELINKEDVTK_EXPORT vtkFaceLinkedGrid : public vtkUnstructuredGridAlgorithm
{
public:
  static vtkFaceLinkedGrid* New();
  vtkTypeMacro(vtkFaceLinkedGrid, vtkUnstructuredGridAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /**
   * Statistics of the last build.
   */
  vtkGetMacro(BuildSucceeded, bool);
  vtkGetMacro(NumberOfCells, vtkIdType);
  vtkGetMacro(NumberOfSkippedCells, vtkIdType);
  /**
   * Ghost cells left out (vtkGhostType DUPLICATECELL or HIDDENCELL): another
   * piece of a distributed grid owns them.
   */
  vtkGetMacro(NumberOfGhostCells, vtkIdType);
  vtkGetMacro(NumberOfFaces, vtkIdType);
  vtkGetMacro(NumberOfBoundaryFaces, vtkIdType);
  vtkGetMacro(MinimumFacesPerCell, vtkIdType);
  vtkGetMacro(AverageFacesPerCell, double);
  vtkGetMacro(MaximumFacesPerCell, vtkIdType);
  vtkGetMacro(MaximumVerticesPerFace, vtkIdType);
  vtkGetMacro(MaximumFaceNonPlanarity, double);
  vtkGetMacro(NumberOfNonConvexCells, vtkIdType);
  /**
   * Faces named by a third cell (non-manifold input); that cell is skipped.
   */
  vtkGetMacro(NumberOfNonManifoldFaces, vtkIdType);
  /**
   * Cells identical to an earlier one (same points and faces): skipped.
   */
  vtkGetMacro(NumberOfDuplicateCells, vtkIdType);
  /**
   * Faces listed with 0, 1 or 2 vertices: dropped from their cells.
   */
  vtkGetMacro(NumberOfDegenerateFaces, vtkIdType);
  /**
   * Shared faces whose two cells lie on the same side (folded cells).
   */
  vtkGetMacro(NumberOfOverlappingFaces, vtkIdType);
  /**
   * Cells lying inside another part of the mesh without sharing a face
   * with it (overset grids, appended blocks): found after the build by a
   * winding-number test at every boundary face, warned about with the cells
   * named. Rays there render the union of the parts: each point once, with
   * the scalar of the part the ray entered first.
   */
  vtkGetMacro(NumberOfOverlappingCells, vtkIdType);
  /**
   * Faces whose non-planarity exceeds FanNonPlanarity (1e-10 of their size):
   * the walk crosses them as fans of triangles around their vertex average,
   * watertight (FaceLinkedConstants.h).
   */
  vtkGetMacro(NumberOfFannedFaces, vtkIdType);
  vtkGetMacro(BytesPerFace, double);
  vtkGetMacro(BuildTime, double);
  ///@}

  ///@{
  /**
   * Look for cells that overlap another part of the mesh without sharing a
   * face with it (default on; see GetNumberOfOverlappingCells). It costs a
   * few ray queries per boundary face; off skips it.
   */
  vtkSetMacro(CheckOverlaps, bool);
  vtkGetMacro(CheckOverlaps, bool);
  vtkBooleanMacro(CheckOverlaps, bool);
  ///@}

  /**
   * The first error of the last build, empty when it succeeded.
   */
  const char* GetLastError() const { return this->LastError.c_str(); }

  /**
   * Names of the components of FaceLinked.Statistics, in order.
   */
  static const char* GetStatisticName(int i);
  static int GetNumberOfStatistics();

protected:
  vtkFaceLinkedGrid();
  ~vtkFaceLinkedGrid() override;

  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  bool CheckOverlaps = true;
  bool BuildSucceeded = false;
  vtkIdType NumberOfCells = 0;
  vtkIdType NumberOfSkippedCells = 0;
  vtkIdType NumberOfGhostCells = 0;
  vtkIdType NumberOfFaces = 0;
  vtkIdType NumberOfBoundaryFaces = 0;
  vtkIdType MinimumFacesPerCell = 0;
  double AverageFacesPerCell = 0.0;
  vtkIdType MaximumFacesPerCell = 0;
  vtkIdType MaximumVerticesPerFace = 0;
  double MaximumFaceNonPlanarity = 0.0;
  vtkIdType NumberOfNonConvexCells = 0;
  vtkIdType NumberOfNonManifoldFaces = 0;
  vtkIdType NumberOfDuplicateCells = 0;
  vtkIdType NumberOfDegenerateFaces = 0;
  vtkIdType NumberOfOverlappingFaces = 0;
  vtkIdType NumberOfOverlappingCells = 0;
  vtkIdType NumberOfFannedFaces = 0;
  double BytesPerFace = 0.0;
  double BuildTime = 0.0;
  std::string LastError;

private:
  vtkFaceLinkedGrid(const vtkFaceLinkedGrid&) = delete;
  void operator=(const vtkFaceLinkedGrid&) = delete;
};

#endif
