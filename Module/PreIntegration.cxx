// PreIntegration.cxx: psi, its table, the (colour, extinction) node list and
// segment compositing (see the header for the method).
#include "PreIntegration.h"

#include <algorithm>
#include <cmath>

namespace facelinked
{

namespace
{

// 8-point Gauss-Legendre on [-1, 1].
constexpr double GLNodes[8] = { -0.9602898564975363, -0.7966664774136267, -0.5255324099163290,
  -0.1834346424956498, 0.1834346424956498, 0.5255324099163290, 0.7966664774136267,
  0.9602898564975363 };
constexpr double GLWeights[8] = { 0.1012285362903763, 0.2223810344533745, 0.3137066458778873,
  0.3626837833783620, 0.3626837833783620, 0.3137066458778873, 0.2223810344533745,
  0.1012285362903763 };

} // namespace

double Psi(double a, double b)
{
  a = std::max(a, 0.0);
  b = std::max(b, 0.0);
  if (std::isinf(a) || std::isinf(b))
  {
    return 0.0;
  }
  if (a + b < 1e-7)
  {
    return 1.0 - (2.0 * a + b) / 6.0; // next term is O((a + b)^2)
  }
  // E(u) = a u + k u^2 grows monotonically on [0, 1] (E' >= min(a, b)).
  // Past E = 46 the integrand is below 1e-20: integrate up to there only, so
  // that the quadrature resolves the scale 1/a of a thick opaque piece.
  const double k = 0.5 * (b - a);
  const double emax = 46.0;
  double uEnd = 1.0;
  if (a + k > emax)
  {
    const double disc = a * a + 4.0 * k * emax;
    uEnd = std::min(1.0, 2.0 * emax / (a + std::sqrt(std::max(disc, 0.0))));
  }
  const int m = 16;
  const double h = uEnd / m;
  double sum = 0.0;
  for (int i = 0; i < m; ++i)
  {
    const double mid = (i + 0.5) * h;
    for (int g = 0; g < 8; ++g)
    {
      const double u = mid + 0.5 * h * GLNodes[g];
      sum += GLWeights[g] * std::exp(-(a * u + k * u * u));
    }
  }
  return 0.5 * h * sum;
}

std::vector<float> PsiTable(int n)
{
  n = std::max(n, 2);
  std::vector<float> table(static_cast<std::size_t>(n) * n);
  auto depth = [n](int i)
  {
    const double g = static_cast<double>(i) / (n - 1);
    const double r = g / (1.0 - g);
    return i == n - 1 ? HUGE_VAL : r * r;
  };
  for (int j = 0; j < n; ++j)
  {
    for (int i = 0; i < n; ++i)
    {
      table[static_cast<std::size_t>(j) * n + i] = static_cast<float>(Psi(depth(i), depth(j)));
    }
  }
  return table;
}

std::ptrdiff_t OpticalNodes::Interval(double s) const
{
  const auto it = std::upper_bound(X.begin(), X.end(), s);
  return static_cast<std::ptrdiff_t>(it - X.begin()) - 1;
}

glm::dvec4 OpticalNodes::At(std::ptrdiff_t k, double s) const
{
  const std::ptrdiff_t last = static_cast<std::ptrdiff_t>(X.size()) - 1;
  if (k < 0)
  {
    return Below;
  }
  if (k >= last)
  {
    return Above;
  }
  const double x0 = X[static_cast<std::size_t>(k)], x1 = X[static_cast<std::size_t>(k) + 1];
  const double w = (s - x0) / (x1 - x0);
  return Y[static_cast<std::size_t>(k)] * (1.0 - w) + Y[static_cast<std::size_t>(k) + 1] * w;
}

OpticalNodes BuildOpticalNodes(
  const TransferFunction& tf, double unitDistance, double tolerance, int samples)
{
  const double u = unitDistance > 0.0 ? unitDistance : 1.0;
  auto value = [&](double s)
  {
    const double a = std::min(tf.Opacity(s), 1.0 - 1e-6);
    return glm::dvec4(tf.Color(s), -std::log1p(-a) / u);
  };
  double lo = tf.Breakpoints.empty() ? 0.0 : tf.Breakpoints.front();
  double hi = tf.Breakpoints.empty() ? 1.0 : tf.Breakpoints.back();
  if (!tf.ColorTable.empty())
  {
    lo = std::min(lo, tf.TableLo);
    hi = std::max(hi, tf.TableHi);
  }
  if (!(hi > lo))
  {
    hi = lo + 1.0;
  }
  // The sampling grid, with every transfer-function node on it exactly.
  samples = std::max(samples, 2);
  std::vector<double> xs(static_cast<std::size_t>(samples));
  for (int i = 0; i < samples; ++i)
  {
    xs[static_cast<std::size_t>(i)] = lo + (hi - lo) * i / (samples - 1);
  }
  xs.insert(xs.end(), tf.Breakpoints.begin(), tf.Breakpoints.end());
  std::sort(xs.begin(), xs.end());
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
  std::vector<glm::dvec4> ys(xs.size());
  std::vector<bool> mandatory(xs.size(), false);
  for (std::size_t i = 0; i < xs.size(); ++i)
  {
    ys[i] = value(xs[i]);
    mandatory[i] = std::binary_search(tf.Breakpoints.begin(), tf.Breakpoints.end(), xs[i]);
  }
  mandatory.front() = mandatory.back() = true;

  // Deviation of the chord i -> j at sample k, in colour and in opacity over
  // one unit distance.
  auto deviation = [&](std::size_t i, std::size_t j, std::size_t k)
  {
    const double w = (xs[k] - xs[i]) / (xs[j] - xs[i]);
    const glm::dvec4 c = ys[i] * (1.0 - w) + ys[j] * w;
    double d = std::abs(std::exp(-c.w * u) - std::exp(-ys[k].w * u));
    for (int ch = 0; ch < 3; ++ch)
    {
      d = std::max(d, std::abs(c[ch] - ys[k][ch]));
    }
    return d;
  };
  OpticalNodes out;
  std::size_t start = 0;
  out.X.push_back(xs[0]);
  out.Y.push_back(ys[0]);
  while (start + 1 < xs.size())
  {
    // Extend the chord from `start` while it stays within the tolerance and
    // passes no mandatory node.
    std::size_t end = start + 1;
    while (!mandatory[end] && end + 1 < xs.size())
    {
      bool ok = true;
      for (std::size_t k = start + 1; k <= end && ok; ++k)
      {
        ok = deviation(start, end + 1, k) <= tolerance;
      }
      if (!ok)
      {
        break;
      }
      ++end;
    }
    for (std::size_t k = start + 1; k < end; ++k)
    {
      out.MaxDeviation = std::max(out.MaxDeviation, deviation(start, end, k));
    }
    out.X.push_back(xs[end]);
    out.Y.push_back(ys[end]);
    start = end;
  }
  // Outside the node range: the transfer function's own behaviour there
  // (end values when clamping, zero when not).
  const double below = lo - (hi - lo), above = hi + (hi - lo);
  out.Below = value(below);
  out.Above = value(above);
  return out;
}

void AddLinearPiece(Compositor& c, const glm::dvec4& front, const glm::dvec4& back, double length)
{
  if (!(length > 0.0))
  {
    return;
  }
  const double a = front.w * length, b = back.w * length;
  if (a <= 0.0 && b <= 0.0)
  {
    return;
  }
  const double zeta = std::exp(-0.5 * (a + b));
  const double psi = Psi(a, b);
  const glm::dvec3 light =
    glm::dvec3(front) * (1.0 - psi) + glm::dvec3(back) * std::max(psi - zeta, 0.0);
  c.Color += (1.0 - c.Alpha) * light;
  c.Alpha += (1.0 - c.Alpha) * (1.0 - zeta);
}

void AddSegmentPreIntegrated(
  Compositor& c, const OpticalNodes& nodes, double s0, double s1, double length)
{
  if (!(length > 0.0) || std::isnan(s0) || std::isnan(s1) || nodes.X.empty())
  {
    return;
  }
  if (s0 == s1)
  {
    const glm::dvec4 y = nodes.At(nodes.Interval(s0), s0);
    AddLinearPiece(c, y, y, length);
    return;
  }
  // Pieces between the nodes strictly inside (s0, s1), in ray order.
  const double lo = std::min(s0, s1), hi = std::max(s0, s1);
  const auto b = std::upper_bound(nodes.X.begin(), nodes.X.end(), lo);
  const auto e = std::lower_bound(nodes.X.begin(), nodes.X.end(), hi);
  const std::ptrdiff_t count = e - b;
  double sa = s0;
  for (std::ptrdiff_t i = 0; i <= count; ++i)
  {
    double sb = s1;
    if (i < count)
    {
      sb = s1 > s0 ? *(b + i) : *(e - 1 - i);
    }
    const double pieceLength = (sb - sa) / (s1 - s0) * length;
    if (pieceLength > 0.0)
    {
      const std::ptrdiff_t k = nodes.Interval(0.5 * (sa + sb));
      AddLinearPiece(c, nodes.At(k, sa), nodes.At(k, sb), pieceLength);
    }
    sa = sb;
  }
}

} // namespace facelinked
