// TestFaceLinkedOptics: the optical core without VTK.
//  - psi (partial pre-integration) against an independent quadrature, and the
//    GPU's psi table against psi;
//  - a linear piece pre-integrated in closed form against a fine midpoint
//    integration of the same linear colour and extinction;
//  - the (colour, extinction) node list: its deviation bound, its nodes;
//  - segment pre-integration against fine sampling of the transfer function;
//  - 3D mean value coordinates: linear precision in hexahedra with warped
//    faces (from both sides of their shared face), vertex interpolation,
//    values on and near faces, positivity in a convex cell.
#include "CoreTestMeshes.h"
#include "EmissionAbsorption.h"
#include "FaceLinkedTraversal.h"
#include "MeanValueCoordinates3D.h"
#include "PreIntegration.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>

using namespace facelinked;

namespace
{

// Composite Simpson on 200,000 intervals: an independent psi.
double PsiBySimpson(double a, double b)
{
  const int n = 200000;
  double sum = 0.0;
  for (int i = 0; i <= n; ++i)
  {
    const double u = static_cast<double>(i) / n;
    const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    sum += w * std::exp(-(a * u + 0.5 * (b - a) * u * u));
  }
  return sum / (3.0 * n);
}

int TestPsi()
{
  const double values[] = { 0.0, 1e-9, 1e-4, 0.1, 0.7, 2.0, 9.0, 40.0, 300.0, 5000.0 };
  double worst = 0.0;
  for (double a : values)
  {
    for (double b : values)
    {
      const double p = Psi(a, b);
      CHECK(std::isfinite(p) && p >= 0.0 && p <= 1.0);
      // Simpson resolves the scale 1/a only up to a few hundred.
      if (a <= 300.0 && b <= 300.0)
      {
        worst = std::max(worst, std::abs(p - PsiBySimpson(a, b)));
      }
    }
    // Constant extinction: psi = (1 - e^-a) / a.
    const double exact = a > 0.0 ? -std::expm1(-a) / a : 1.0;
    CHECK(std::abs(Psi(a, a) - exact) < 1e-12);
  }
  std::cout << "psi: max deviation from Simpson " << worst << "\n";
  CHECK(worst < 1e-9);

  // The GPU table: bilinear in g = sqrt(x) / (1 + sqrt(x)), as the shader
  // reads it.
  const int n = 512;
  const std::vector<float> table = PsiTable(n);
  auto lookup = [&](double a, double b)
  {
    const double ra = std::sqrt(a), rb = std::sqrt(b);
    const double ga = ra / (1.0 + ra) * (n - 1), gb = rb / (1.0 + rb) * (n - 1);
    const int i = std::min(static_cast<int>(ga), n - 2), j = std::min(static_cast<int>(gb), n - 2);
    const double fa = ga - i, fb = gb - j;
    auto at = [&](int ii, int jj) { return static_cast<double>(table[jj * n + ii]); };
    return (1 - fa) * (1 - fb) * at(i, j) + fa * (1 - fb) * at(i + 1, j) +
      (1 - fa) * fb * at(i, j + 1) + fa * fb * at(i + 1, j + 1);
  };
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> exponent(-4.0, 3.0);
  double tableWorst = 0.0;
  for (int k = 0; k < 20000; ++k)
  {
    const double a = std::pow(10.0, exponent(rng)), b = std::pow(10.0, exponent(rng));
    tableWorst = std::max(tableWorst, std::abs(lookup(a, b) - Psi(a, b)));
  }
  std::cout << "psi table 512^2: max bilinear error " << tableWorst << "\n";
  CHECK(tableWorst < 2e-5); // 8.1e-6 measured
  return 0;
}

// A piece with colour and extinction linear along it: the closed form
// against 400,000 midpoint steps of the same linear functions.
int TestLinearPiece()
{
  const glm::dvec4 cases[][2] = {
    { { 1.0, 0.2, 0.0, 0.5 }, { 0.0, 0.4, 1.0, 3.0 } },
    { { 0.3, 0.3, 0.3, 0.0 }, { 0.9, 0.1, 0.5, 8.0 } },
    { { 0.5, 0.5, 0.5, 20.0 }, { 0.1, 0.9, 0.2, 0.0 } },
    { { 0.2, 0.7, 0.1, 1e-3 }, { 0.6, 0.2, 0.8, 2e-3 } },
  };
  for (const auto& c : cases)
  {
    const double length = 0.8;
    Compositor exact;
    exact.Color = glm::dvec3(0.05); // a partly filled pixel
    exact.Alpha = 0.1;
    Compositor sampled = exact;
    AddLinearPiece(exact, c[0], c[1], length);
    const int n = 400000;
    const double h = length / n;
    for (int i = 0; i < n; ++i)
    {
      const double w = (i + 0.5) / n;
      const glm::dvec4 y = c[0] * (1.0 - w) + c[1] * w;
      const double alpha = -std::expm1(-y.w * h);
      sampled.Color += (1.0 - sampled.Alpha) * alpha * glm::dvec3(y);
      sampled.Alpha += (1.0 - sampled.Alpha) * alpha;
    }
    CHECK(std::abs(exact.Alpha - sampled.Alpha) < 1e-9);
    for (int ch = 0; ch < 3; ++ch)
    {
      CHECK(std::abs(exact.Color[ch] - sampled.Color[ch]) < 1e-8);
    }
  }
  return 0;
}

TransferFunction ThreeNodeFunction(double maxOpacity)
{
  TransferFunction tf;
  tf.ColorX = { 0.0, 0.5, 1.0 };
  tf.ColorY = { { 0.23, 0.30, 0.75 }, { 0.87, 0.87, 0.87 }, { 0.71, 0.02, 0.15 } };
  tf.OpacityX = { 0.0, 0.3, 1.0 };
  tf.OpacityY = { 0.0, 0.05, maxOpacity };
  tf.Finalize();
  return tf;
}

int TestOpticalNodes()
{
  for (double maxOpacity : { 0.6, 0.99, 1.0 })
  {
    const TransferFunction tf = ThreeNodeFunction(maxOpacity);
    const double u = 0.25;
    const OpticalNodes nodes = BuildOpticalNodes(tf, u, 1e-3);
    std::cout << "nodes for opacity up to " << maxOpacity << ": " << nodes.X.size()
              << ", max deviation " << nodes.MaxDeviation << "\n";
    CHECK(nodes.MaxDeviation <= 1e-3);
    for (double x : tf.Breakpoints)
    {
      CHECK(std::binary_search(nodes.X.begin(), nodes.X.end(), x));
    }
    CHECK(nodes.X.size() < 200);
    // Independent check on a finer grid than the build's.
    for (int i = 0; i <= 100000; ++i)
    {
      const double s = i / 100000.0;
      const glm::dvec4 y = nodes.At(nodes.Interval(s), s);
      const double a = std::min(tf.Opacity(s), 1.0 - 1e-6);
      CHECK(std::abs(std::exp(-y.w * u) - (1.0 - a)) < 1.5e-3);
      CHECK(glm::length(glm::dvec3(y) - tf.Color(s)) < 1.5e-3 * std::sqrt(3.0));
    }
    // Clamped ends.
    CHECK(nodes.At(nodes.Interval(-5.0), -5.0) == nodes.Below);
    CHECK(std::abs(nodes.Below.w) < 1e-15 && std::abs(nodes.Below.r - 0.23) < 1e-15);
  }
  // Clamping off: zero outside the node range.
  TransferFunction tf = ThreeNodeFunction(0.6);
  tf.ClampColor = tf.ClampOpacity = false;
  const OpticalNodes nodes = BuildOpticalNodes(tf, 1.0);
  CHECK(nodes.Below == glm::dvec4(0.0) && nodes.Above == glm::dvec4(0.0));
  return 0;
}

// Whole segments: pre-integration against fine sampling of the transfer
// function itself (VTK's opacity-linear function), so the difference is the
// node approximation's, bounded by its tolerance.
int TestSegments()
{
  const TransferFunction tf = ThreeNodeFunction(0.8);
  const double u = 0.25;
  const OpticalNodes nodes = BuildOpticalNodes(tf, u, 1e-4, 8192);
  const double cases[][3] = { { 0.1, 0.9, 1.0 }, { 0.95, 0.05, 0.3 }, { 0.2, 0.25, 2.0 },
    { -0.5, 1.5, 1.0 }, { 0.4, 0.4, 0.7 }, { 0.5, 0.55, 1e-4 } };
  for (const auto& c : cases)
  {
    Compositor pre, fine;
    AddSegmentPreIntegrated(pre, nodes, c[0], c[1], c[2]);
    fine.AddSegment(tf, c[0], c[1], c[2], u, c[2] * 1e-5);
    CHECK(std::abs(pre.Alpha - fine.Alpha) < 5e-4);
    CHECK(glm::length(pre.Color - fine.Color) < 5e-4);
  }
  // A NaN end: transparent.
  Compositor nan;
  AddSegmentPreIntegrated(nan, nodes, std::nan(""), 0.5, 1.0);
  CHECK(nan.Alpha == 0.0);
  return 0;
}

// Ju et al.'s published form (angles by 2 asin(|a - b| / 2), sines by
// sign(det) sqrt(1 - c^2)), with the same plane test as the library: kept
// here only to measure what the cross-product form buys near a face (the
// README quotes the numbers this prints).
double PublishedMeanValue(const CellTriangles& cell, const glm::dvec3& x)
{
  const double pi = 3.14159265358979323846;
  std::vector<glm::dvec3> u(cell.Points.size());
  std::vector<double> d(u.size());
  for (std::size_t j = 0; j < u.size(); ++j)
  {
    const glm::dvec3 v = cell.Points[j] - x;
    d[j] = glm::length(v);
    u[j] = v / d[j];
  }
  double sw = 0.0, swf = 0.0;
  for (std::size_t t = 0; t + 2 < cell.Triangles.size(); t += 3)
  {
    const int id[3] = { cell.Triangles[t], cell.Triangles[t + 1], cell.Triangles[t + 2] };
    double th[3], c[3], sn[3];
    for (int i = 0; i < 3; ++i)
    {
      const glm::dvec3 a = u[id[(i + 1) % 3]], b = u[id[(i + 2) % 3]];
      th[i] = 2.0 * std::asin(std::min(1.0, glm::length(a - b) / 2.0));
    }
    const double h = 0.5 * (th[0] + th[1] + th[2]);
    const double det = glm::dot(glm::cross(u[id[0]], u[id[1]]), u[id[2]]);
    if (std::abs(det) <= 1e-13)
    {
      if (pi - h < 1e-6)
      {
        double w[3], ws = 0.0;
        for (int i = 0; i < 3; ++i)
        {
          w[i] = std::sin(th[i]) * d[id[(i + 2) % 3]] * d[id[(i + 1) % 3]];
          ws += w[i];
        }
        return (w[0] * cell.Values[id[0]] + w[1] * cell.Values[id[1]] + w[2] * cell.Values[id[2]]) / ws;
      }
      continue;
    }
    bool skip = false;
    for (int i = 0; i < 3; ++i)
    {
      c[i] = 2.0 * std::sin(h) * std::sin(h - th[i]) / (std::sin(th[(i + 1) % 3]) * std::sin(th[(i + 2) % 3])) - 1.0;
      c[i] = std::max(-1.0, std::min(1.0, c[i]));
      sn[i] = (det < 0.0 ? -1.0 : 1.0) * std::sqrt(1.0 - c[i] * c[i]);
      skip = skip || std::abs(sn[i]) <= 1e-9;
    }
    if (skip)
    {
      continue;
    }
    for (int i = 0; i < 3; ++i)
    {
      const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
      const double w = (th[i] - c[i1] * th[i2] - c[i2] * th[i1]) / (d[id[i]] * std::sin(th[i1]) * sn[i2]);
      sw += w;
      swf += w * cell.Values[id[i]];
    }
  }
  return swf / sw;
}

double Linear(const glm::dvec3& p)
{
  return 0.3 + 1.7 * p.x - 0.6 * p.y + 2.2 * p.z;
}

// Mean value coordinates inside a cell of a built structure.
int CheckCell(const FaceLinkedStructure& s, const std::vector<glm::dvec3>& points, FaceId face,
  Side side, std::mt19937& rng, bool convex)
{
  std::vector<double> values(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
  {
    values[i] = Linear(points[i]);
  }
  CellTriangles cell;
  GatherCellTriangles(
    s, face, side, [&](std::int64_t id) { return points[static_cast<std::size_t>(id)]; }, values,
    64, cell);
  CHECK(cell.Triangles.size() >= 12);
  std::vector<glm::dvec4> scratch;
  // At the vertices: the vertex value.
  for (std::size_t j = 0; j < cell.Points.size(); ++j)
  {
    CHECK(std::abs(MeanValueInterpolate(cell, cell.Points[j], scratch) - cell.Values[j]) < 1e-12);
  }
  // Inside: a linear function exactly (linear precision). Points are random
  // convex combinations of the vertices (inside a convex cell), or of
  // the points in a small ball around a vertex-cloud centre for the
  // non-convex one.
  glm::dvec3 centre(0.0);
  for (const glm::dvec3& p : cell.Points)
  {
    centre += p / static_cast<double>(cell.Points.size());
  }
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  double worst = 0.0;
  for (int k = 0; k < 500; ++k)
  {
    glm::dvec3 x(0.0);
    if (convex)
    {
      double sum = 0.0;
      for (const glm::dvec3& p : cell.Points)
      {
        const double w = std::pow(uni(rng), 4.0);
        x += w * p;
        sum += w;
      }
      x /= sum;
    }
    else
    {
      x = centre + 0.1 * cell.Size * glm::dvec3(uni(rng) - 0.5, uni(rng) - 0.5, uni(rng) - 0.5);
    }
    const double v = MeanValueInterpolate(cell, x, scratch);
    worst = std::max(worst, std::abs(v - Linear(x)));
  }
  CHECK(worst < 1e-9);
  // Close to a face (1e-9 of the cell size inside), and exactly on one.
  const glm::dvec3 a = cell.Points[static_cast<std::size_t>(cell.Triangles[0])];
  const glm::dvec3 b = cell.Points[static_cast<std::size_t>(cell.Triangles[1])];
  const glm::dvec3 c = cell.Points[static_cast<std::size_t>(cell.Triangles[2])];
  const glm::dvec3 onFace = (a + b + c) / 3.0;
  CHECK(std::abs(MeanValueInterpolate(cell, onFace, scratch) - Linear(onFace)) < 1e-9);
  const glm::dvec3 inward = glm::normalize(centre - onFace);
  for (double eps : { 1e-9, 1e-6, 1e-3 })
  {
    const glm::dvec3 x = onFace + eps * cell.Size * inward;
    const double v = MeanValueInterpolate(cell, x, scratch);
    CHECK(std::isfinite(v) && std::abs(v - Linear(x)) < 1e-12);
  }
  return 0;
}

int TestMeanValue3D()
{
  std::mt19937 rng(11);
  // A hexahedron with a warped top (non-planar quads): convex hull-ish cell.
  HexBlock block(2, 1, 1, 1.0);
  block.Points[3 * block.Id(1, 1, 1) + 2] += 0.2; // lifts a shared top vertex: warped faces
  FaceLinkedStructure s;
  BuildResult r = BuildFaceLinkedStructure(block.Cells, s);
  CHECK(r.Ok);
  std::vector<glm::dvec3> points;
  for (std::size_t i = 0; i + 2 < block.Points.size(); i += 3)
  {
    points.emplace_back(block.Points[i], block.Points[i + 1], block.Points[i + 2]);
  }
  int failures = 0;
  for (FaceId f = 0; f < s.NumberOfFaces(); ++f)
  {
    if (s.IsBoundary(f))
    {
      failures += CheckCell(s, points, f, Side::Front, rng, true);
      break;
    }
  }
  // The interior face, from both sides (its cells walk it in opposite
  // senses: the fan must come out oriented the same way relative to each).
  for (FaceId f = 0; f < s.NumberOfFaces(); ++f)
  {
    if (!s.IsBoundary(f))
    {
      failures += CheckCell(s, points, f, Side::Front, rng, true);
      failures += CheckCell(s, points, f, Side::Back, rng, true);
    }
  }
  CHECK(failures == 0);

  // Positivity in a convex cell: a non-linear field stays within the
  // vertex range.
  HexBlock cube(1, 1, 1, 1.0);
  FaceLinkedStructure sc;
  CHECK(BuildFaceLinkedStructure(cube.Cells, sc).Ok);
  std::vector<glm::dvec3> cp;
  std::vector<double> values;
  for (std::size_t i = 0; i + 2 < cube.Points.size(); i += 3)
  {
    cp.emplace_back(cube.Points[i], cube.Points[i + 1], cube.Points[i + 2]);
    values.push_back(std::sin(7.0 * static_cast<double>(i)));
  }
  CellTriangles cell;
  GatherCellTriangles(
    sc, 0, Side::Front, [&](std::int64_t id) { return cp[static_cast<std::size_t>(id)]; }, values,
    64, cell);
  const double lo = *std::min_element(values.begin(), values.end());
  const double hi = *std::max_element(values.begin(), values.end());
  std::vector<glm::dvec4> scratch;
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (int k = 0; k < 2000; ++k)
  {
    const glm::dvec3 x(uni(rng), uni(rng), uni(rng));
    const double v = MeanValueInterpolate(cell, x, scratch);
    CHECK(v >= lo - 1e-12 && v <= hi + 1e-12);
  }
  // Near a face: the library's form against the published one, at points
  // 1e-3 .. 1e-12 of the cell size above the cube's bottom face.
  for (std::size_t j = 0; j < cell.Points.size(); ++j)
  {
    cell.Values[j] = Linear(cell.Points[j]);
  }
  for (double dist : { 1e-3, 1e-6, 1e-7, 1e-8, 1e-10, 1e-12 })
  {
    const glm::dvec3 x(0.3, 0.45, dist);
    const double ours = std::abs(MeanValueInterpolate(cell, x, scratch) - Linear(x));
    const double published = std::abs(PublishedMeanValue(cell, x) - Linear(x));
    std::cout << "mean value at " << dist << " from a face: error " << ours
              << " (published sqrt(1 - c^2) form: " << published << ")\n";
    CHECK(ours < 1e-12);
  }
  return 0;
}

} // namespace

int main()
{
  int failures = 0;
  failures += TestPsi();
  failures += TestLinearPiece();
  failures += TestOpticalNodes();
  failures += TestSegments();
  failures += TestMeanValue3D();
  if (failures)
  {
    std::cerr << failures << " test groups failed\n";
    return 1;
  }
  std::cout << "all optics tests passed\n";
  return 0;
}
