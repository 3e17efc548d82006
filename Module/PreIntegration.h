// PreIntegration.h: exact integration of a cell segment along which the
// scalar varies linearly: partial pre-integration (Moreland and Angel, "A
// Fast High Accuracy Volume Renderer for Unstructured Data", VolVis 2004).
//
// Why this method (and not a front/back/length table, Engel et al. 2001):
//   - Its only table, psi below, does not depend on the transfer function: a
//     transfer-function edit rebuilds a small node list, not a 3D table.
//   - It is exact for colour and extinction that are linear along the
//     segment. Cutting the segment where the scalar crosses a node of a
//     piecewise-linear (colour, extinction) function makes every piece so.
//     A front/back/length table quantizes all three parameters and would be
//     recomputed for every transfer function.
//   - VTK's projected tetrahedra use the same integral
//     (vtkUnstructuredGridPartialPreIntegration), so the comparison with that
//     mapper isolates geometry, not the optical model.
//
// The integral: on a piece of length D with colour C and extinction tau both
// linear from the front (C0, tau0) to the back (C1, tau1), emission C tau
// (VTK's model, EmissionAbsorption.h) gives, with a = tau0 D, b = tau1 D,
//   T(u)  = exp(-(a u + (b - a) u^2 / 2))      transmittance at u in [0, 1]
//   zeta  = T(1) = exp(-(a + b) / 2)            transmittance of the piece
//   psi   = integral_0^1 T(u) du
//   light = C0 (1 - psi) + C1 (psi - zeta)      (integration by parts, exact)
//   alpha = 1 - zeta.
//
// The transfer function itself is piecewise linear in opacity a (VTK), not in
// extinction -ln(1 - a) / u. OpticalNodes approximates it by a piecewise
// linear (colour, extinction) function with nodes at every transfer-function
// node plus as many as needed for a stated tolerance (see
// BuildOpticalNodes): pre-integration is exact for that approximation.
#ifndef PreIntegration_h
#define PreIntegration_h

#include "EmissionAbsorption.h"

#include <glm/vec4.hpp>

#include <cstddef>
#include <vector>

namespace facelinked
{

/// psi(a, b) = integral_0^1 exp(-(a u + (b - a) u^2 / 2)) du for a, b >= 0,
/// to about 1e-13 (Gauss-Legendre on the range where the integrand matters).
double Psi(double a, double b);

/// The psi table of the GPU: n x n floats, entry [j * n + i] = psi(x_i, x_j)
/// with x = (g / (1 - g))^2 at g = i / (n - 1) (x = infinity, psi = 0, on the
/// last row and column); lookups are bilinear at g = sqrt(x) / (1 + sqrt(x)).
/// Moreland and Angel map g = x / (1 + x); but psi(0, b) falls like
/// 1 / sqrt(b), a square-root cusp at g = 1 in their variable (bilinear
/// error 0.011 at n = 512, measured) and linear in this one. The core test
/// measures the table's error: 8.1e-6 at n = 512.
std::vector<float> PsiTable(int n);

/// Extinction is capped where the opacity reaches 1: a = 1 would make it
/// infinite. The cap is -ln(1e-6) per unit distance (opacity 1 - 1e-6).
inline constexpr double MaximumOpticalDepthPerUnitDistance = 13.815510557964274;

/// A piecewise-linear (colour, extinction) function of the scalar. Inside
/// [X.front(), X.back()] it is linear between nodes, outside it is constant
/// (Below, Above): the clamped end values, or zero with clamping off.
struct OpticalNodes
{
  std::vector<double> X;     ///< node scalars, strictly increasing, size >= 2
  std::vector<glm::dvec4> Y; ///< (r, g, b, extinction per world unit)
  glm::dvec4 Below{ 0.0 }, Above{ 0.0 };
  /// Largest deviation of the approximation from the transfer function found
  /// on the build's sampling grid: in colour, and in opacity over one unit
  /// distance (1 - exp(-tau u)).
  double MaxDeviation = 0.0;

  /// Index of the interval holding s: -1 below X.front(), X.size() - 1 at or
  /// above X.back(), else k with X[k] <= s < X[k + 1].
  std::ptrdiff_t Interval(double s) const;
  /// The value at s on interval k (extrapolating the interval's line, so that
  /// a piece's two ends use the same line even at a discontinuity).
  glm::dvec4 At(std::ptrdiff_t k, double s) const;
};

/// Approximates the transfer function (colour, and opacity per unitDistance
/// as extinction) by OpticalNodes: nodes at every transfer-function node, and
/// between them greedily as few as keep every one of `samples` uniformly
/// spaced test points within `tolerance` in colour and in unit-distance
/// opacity.
OpticalNodes BuildOpticalNodes(const TransferFunction& tf, double unitDistance,
  double tolerance = 1e-3, int samples = 4096);

/// Composites a piece whose colour and extinction run linearly from front to
/// back (see the file comment).
void AddLinearPiece(Compositor& c, const glm::dvec4& front, const glm::dvec4& back, double length);

/// Composites a segment of world length `length` whose scalar runs linearly
/// from s0 (front) to s1 (back), cut at the nodes, each piece exactly.
/// A NaN end makes the segment transparent, as in Compositor::AddSegment.
void AddSegmentPreIntegrated(
  Compositor& c, const OpticalNodes& nodes, double s0, double s1, double length);

} // namespace facelinked

#endif
