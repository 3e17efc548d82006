/**
 * @class   vtkFaceLinkedRayTracer
 * @brief   trace rays cell by cell through a polyhedral grid on the CPU
 *
 * vtkFaceLinkedRayTracer walks rays through the face-linked structure of an
 * unstructured grid with the single loop of Muigg et al. (figure 6), in double
 * precision. It uses the structure attached by vtkFaceLinkedGrid when it is
 * present and current, and builds it otherwise. Rays that leave a non-convex
 * mesh and enter it again are followed through every entry.
 *
 * It is the geometric reference of the face-linked renderers: the GPU shader
 * implements the same loop.
 *
 * @sa vtkFaceLinkedGrid vtkFaceLinkedReferenceRenderer
 */
#ifndef vtkFaceLinkedRayTracer_h
#define vtkFaceLinkedRayTracer_h

#include "FaceLinkedVTKModule.h" // for export macro
#include "vtkObject.h"

#include <memory> // for std::unique_ptr
#include <string> // for std::string

namespace facelinked
{
class FaceLinkedTracer;
}
class vtkDoubleArray;
class vtkIdList;
class vtkUnstructuredGrid;

class FACELINKEDVTK_EXPORT vtkFaceLinkedRayTracer : public vtkObject
{
public:
  static vtkFaceLinkedRayTracer* New();
  vtkTypeMacro(vtkFaceLinkedRayTracer, vtkObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /**
   * The grid to trace. The structure is (re)obtained on the next TraceRay
   * when the grid or its modification time changes.
   */
  void SetInputData(vtkUnstructuredGrid* grid);
  vtkUnstructuredGrid* GetInput();

  /**
   * Traces the ray origin + t * direction, t >= 0. Fills `cells` with the id
   * of every cell the ray crosses, in order, and `t` (2 components) with the
   * (t_enter, t_exit) of each segment; t is in units of |direction|. Segments
   * of zero length are left out. Returns the number of segments, or -1 when
   * the structure cannot be built or a ray could not be completed (see
   * GetLastError()). Never loops forever: the walk is bounded.
   */
  int TraceRay(const double origin[3], const double direction[3], vtkIdList* cells, vtkDoubleArray* t);

  ///@{
  /**
   * The precision of the walk. Double (default): the reference, in double
   * over the structure itself. Float: the GPU walk's twin, in float over
   * the records the GPU mapper uploads (point-scalar packing), with the
   * shader's tolerances and crossing bound (FaceLinkedFloatTracer.h); it
   * shows ray by ray what the GPU's geometry does.
   */
  vtkSetClampMacro(Precision, int, 0, 1);
  vtkGetMacro(Precision, int);
  void SetPrecisionToDouble() { this->SetPrecision(0); }
  void SetPrecisionToFloat() { this->SetPrecision(1); }
  ///@}

  /**
   * Why the last TraceRay returned -1 (empty after a success).
   */
  const char* GetLastError() const { return this->LastError.c_str(); }

  /**
   * Builds (or loads) the structure now. Returns false on failure.
   */
  bool Prepare();

  /**
   * Whether the last Prepare used the structure attached by
   * vtkFaceLinkedGrid (true) or had to build one (false).
   */
  bool GetUsedAttachedStructure() const { return this->UsedAttachedStructure; }

#if !defined(__VTK_WRAP__)
  /**
   * The core tracer (valid after a successful Prepare, until the input
   * changes). For the renderers of this module; not wrapped.
   */
  const facelinked::FaceLinkedTracer* GetCoreTracer() const;
#endif

protected:
  vtkFaceLinkedRayTracer();
  ~vtkFaceLinkedRayTracer() override;

private:
  vtkFaceLinkedRayTracer(const vtkFaceLinkedRayTracer&) = delete;
  void operator=(const vtkFaceLinkedRayTracer&) = delete;

  struct vtkInternals;
  std::unique_ptr<vtkInternals> Internals;
  std::string LastError;
  bool UsedAttachedStructure = false;
  int Precision = 0;
};

#endif
