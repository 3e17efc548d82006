// EmissionAbsorption.h: the optical model shared by the CPU reference
// renderer and (mirrored in GLSL) the GPU mapper.
//
// Semantics follow vtkVolumeProperty / vtkOpenGLGPUVolumeRayCastMapper: the
// scalar-opacity transfer function gives an opacity a accumulated over the
// ScalarOpacityUnitDistance u, so a length L of constant a has
// alpha = 1 - (1 - a)^(L / u) (extinction -ln(1 - a) / u), and colour is
// composited front to back with premultiplied alpha.
//
// Reference integration of one cell segment: the scalar is linear along the
// segment (between its values at the entry and exit points, or constant for
// cell data). The segment is cut where the scalar crosses a transfer-function
// node, so that both functions are smooth on every piece, and each piece is
// integrated with the composite midpoint rule on steps no longer than
// MaxStep. A constant-scalar piece is integrated exactly in one step. The
// error is O(MaxStep^2) per unit length on the smooth pieces; the tests
// measure it by halving MaxStep.
#ifndef EmissionAbsorption_h
#define EmissionAbsorption_h

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include <vector>

namespace facelinked
{

/// A transfer function: colour (RGB) and opacity against the scalar value.
/// Outside their node range both hold their end values (clamping, VTK's
/// default) or are zero (clamping off). NaN scalars give zero.
struct TransferFunction
{
  /// Piecewise-linear colour nodes (used when ColorTable is empty).
  std::vector<double> ColorX;
  std::vector<glm::dvec3> ColorY;
  /// Dense colour table over [TableLo, TableHi], linearly interpolated; used
  /// for colour spaces other than linear RGB (Lab, diverging, ...).
  std::vector<glm::dvec3> ColorTable;
  double TableLo = 0.0, TableHi = 1.0;
  /// Piecewise-linear opacity nodes.
  std::vector<double> OpacityX, OpacityY;
  bool ClampColor = true, ClampOpacity = true;
  /// Scalar values where either function has a node (sorted, unique).
  std::vector<double> Breakpoints;

  glm::dvec3 Color(double s) const;
  double Opacity(double s) const;
  /// Call after filling the nodes.
  void Finalize();
};

/// Front-to-back compositing state: premultiplied colour and alpha.
struct Compositor
{
  glm::dvec3 Color{ 0.0 };
  double Alpha = 0.0;

  /// Adds a piece of length `length` with constant colour c and opacity a.
  void Add(const glm::dvec3& c, double a, double length, double unitDistance);
  /// Integrates a segment of length `length` whose scalar runs linearly from
  /// s0 to s1 (see the file comment for the method).
  void AddSegment(const TransferFunction& tf, double s0, double s1, double length,
    double unitDistance, double maxStep);
  glm::dvec4 RGBA() const { return { Color, Alpha }; }
};

} // namespace facelinked

#endif
