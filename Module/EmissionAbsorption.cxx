// EmissionAbsorption.cxx: transfer-function evaluation and segment
// integration for the reference renderer (see the header for the model).
#include "EmissionAbsorption.h"

#include <glm/common.hpp>

#include <algorithm>
#include <cmath>

namespace facelinked
{

namespace
{

template <typename T>
T Interpolate(const std::vector<double>& xs, const std::vector<T>& ys, double s, bool clamp)
{
  // NaN scalars (common in CFD output) are invisible, never an index.
  if (xs.empty() || std::isnan(s))
  {
    return T(0.0);
  }
  if (s <= xs.front())
  {
    return clamp || s == xs.front() ? ys.front() : T(0.0);
  }
  if (s >= xs.back())
  {
    return clamp || s == xs.back() ? ys.back() : T(0.0);
  }
  const auto it = std::upper_bound(xs.begin(), xs.end(), s);
  const std::size_t i = static_cast<std::size_t>(it - xs.begin());
  const double x0 = xs[i - 1], x1 = xs[i];
  const double w = x1 > x0 ? (s - x0) / (x1 - x0) : 0.0;
  return ys[i - 1] * (1.0 - w) + ys[i] * w;
}

} // namespace

glm::dvec3 TransferFunction::Color(double s) const
{
  if (std::isnan(s) || (!ClampColor && !ColorTable.empty() && (s < TableLo || s > TableHi)))
  {
    return glm::dvec3(0.0);
  }
  if (ColorTable.size() == 1)
  {
    return ColorTable.front();
  }
  if (ColorTable.size() > 1)
  {
    const double n = static_cast<double>(ColorTable.size() - 1);
    const double u = TableHi > TableLo ? (s - TableLo) / (TableHi - TableLo) * n : 0.0;
    const double c = std::clamp(u, 0.0, n);
    const std::size_t i = std::min(static_cast<std::size_t>(c), ColorTable.size() - 2);
    const double w = c - static_cast<double>(i);
    return ColorTable[i] * (1.0 - w) + ColorTable[i + 1] * w;
  }
  return Interpolate(ColorX, ColorY, s, ClampColor);
}

double TransferFunction::Opacity(double s) const
{
  return std::clamp(Interpolate(OpacityX, OpacityY, s, ClampOpacity), 0.0, 1.0);
}

void TransferFunction::Finalize()
{
  Breakpoints = OpacityX;
  Breakpoints.insert(Breakpoints.end(), ColorX.begin(), ColorX.end());
  std::sort(Breakpoints.begin(), Breakpoints.end());
  Breakpoints.erase(std::unique(Breakpoints.begin(), Breakpoints.end()), Breakpoints.end());
}

void Compositor::Add(const glm::dvec3& c, double a, double length, double unitDistance)
{
  if (length <= 0.0 || a <= 0.0)
  {
    return;
  }
  const double alpha = a >= 1.0 ? 1.0 : 1.0 - std::pow(1.0 - a, length / unitDistance);
  const double w = (1.0 - Alpha) * alpha;
  Color += w * c;
  Alpha += w;
}

void Compositor::AddSegment(const TransferFunction& tf, double s0, double s1, double length,
  double unitDistance, double maxStep)
{
  if (!(length > 0.0) || std::isnan(s0) || std::isnan(s1))
  {
    return; // a NaN end makes the whole segment transparent
  }
  if (s0 == s1)
  {
    Add(tf.Color(s0), tf.Opacity(s0), length, unitDistance);
    return;
  }
  // Pieces between breakpoints, in ray order.
  const double lo = std::min(s0, s1), hi = std::max(s0, s1);
  auto b = std::upper_bound(tf.Breakpoints.begin(), tf.Breakpoints.end(), lo);
  auto e = std::lower_bound(tf.Breakpoints.begin(), tf.Breakpoints.end(), hi);
  std::vector<double> cuts; // fractions of the segment
  cuts.reserve(static_cast<std::size_t>(e - b) + 2);
  cuts.push_back(0.0);
  for (auto it = b; it < e; ++it)
  {
    cuts.push_back((*it - s0) / (s1 - s0));
  }
  cuts.push_back(1.0);
  if (s1 < s0)
  {
    std::sort(cuts.begin(), cuts.end());
  }
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k)
  {
    const double f0 = cuts[k], f1 = cuts[k + 1];
    const double pieceLength = (f1 - f0) * length;
    if (pieceLength <= 0.0)
    {
      continue;
    }
    const int n = std::max(1, static_cast<int>(std::ceil(pieceLength / maxStep)));
    const double h = pieceLength / n;
    for (int i = 0; i < n; ++i)
    {
      const double f = f0 + (f1 - f0) * (i + 0.5) / n;
      const double s = s0 + (s1 - s0) * f;
      Add(tf.Color(s), tf.Opacity(s), h, unitDistance);
    }
  }
}

} // namespace facelinked
