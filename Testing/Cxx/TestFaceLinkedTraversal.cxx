// TestFaceLinkedTraversal: the CPU walk (figure 6) on hexahedral blocks,
// where chords and cells are known in closed form. Random rays, rays along
// lattice edges and through lattice vertices, rays starting inside, and the
// same block far from the origin and at tiny and huge scales.
#include "CoreTestMeshes.h"
#include "FaceLinkedTraversal.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <random>

using namespace facelinked;

namespace
{

// Exact chord of the ray o + t v (t >= 0) through the box [lo, hi].
double BoxChord(const glm::dvec3& o, const glm::dvec3& v, const glm::dvec3& lo, const glm::dvec3& hi)
{
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k)
  {
    if (v[k] == 0.0)
    {
      if (o[k] < lo[k] || o[k] > hi[k])
        return 0.0;
      continue;
    }
    double a = (lo[k] - o[k]) / v[k], b = (hi[k] - o[k]) / v[k];
    if (a > b)
      std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  return t1 > t0 ? (t1 - t0) * glm::length(v) : 0.0;
}

struct Stats
{
  int Rays = 0, Failed = 0, WrongCell = 0, Gaps = 0;
  double MaxRelError = 0.0;
};

// Traces one ray and checks chord, continuity and cell ids.
void CheckRay(const FaceLinkedTracer& tracer, const HexBlock& b, double h, const glm::dvec3& lo,
  const glm::dvec3& o, const glm::dvec3& v, Stats& st, bool checkCells = true)
{
  std::vector<RaySegment> segs;
  ++st.Rays;
  if (tracer.Trace(o, v, 0.0, std::numeric_limits<double>::infinity(), segs) != TraceStatus::Ok)
  {
    ++st.Failed;
    return;
  }
  const glm::dvec3 hi = lo + h * glm::dvec3(b.NX, b.NY, b.NZ);
  const double exact = BoxChord(o, v, lo, hi);
  double sum = 0.0;
  const double vlen = glm::length(v);
  for (std::size_t i = 0; i < segs.size(); ++i)
  {
    sum += (segs[i].TExit - segs[i].TEnter) * vlen;
    if (i > 0 && std::abs(segs[i].TEnter - segs[i - 1].TExit) * vlen > 1e-9 * h * b.NX)
    {
      ++st.Gaps;
    }
    if (checkCells)
    {
      const glm::dvec3 mid = o + 0.5 * (segs[i].TEnter + segs[i].TExit) * v;
      const glm::dvec3 q = (mid - lo) / h;
      const int ci = std::clamp(static_cast<int>(std::floor(q.x)), 0, b.NX - 1);
      const int cj = std::clamp(static_cast<int>(std::floor(q.y)), 0, b.NY - 1);
      const int ck = std::clamp(static_cast<int>(std::floor(q.z)), 0, b.NZ - 1);
      // Midpoints on a lattice plane belong to either side: skip those.
      const double fx = q.x - std::floor(q.x), fy = q.y - std::floor(q.y), fz = q.z - std::floor(q.z);
      const bool onPlane = std::min({ fx, 1 - fx, fy, 1 - fy, fz, 1 - fz }) < 1e-7;
      if (!onPlane && segs[i].Cell != b.CellId(ci, cj, ck))
      {
        ++st.WrongCell;
      }
    }
  }
  const double scale = h * b.NX;
  st.MaxRelError = std::max(st.MaxRelError, std::abs(sum - exact) / scale);
}

int RunBlock(double h, const glm::dvec3& lo, std::uint32_t seed, const char* name)
{
  HexBlock block(6, 5, 4, h, lo.x, lo.y, lo.z);
  FaceLinkedStructure s;
  const BuildResult res = BuildFaceLinkedStructure(block.Cells, s);
  CHECK(res.Ok);
  FaceLinkedTracer tracer(s, block.Points.data(), block.Cells.NumberOfPoints);
  const glm::dvec3 size = h * glm::dvec3(6, 5, 4);
  const glm::dvec3 centre = lo + 0.5 * size;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Stats st;
  // Random rays from outside towards random points in (and around) the box.
  for (int i = 0; i < 3000; ++i)
  {
    const glm::dvec3 dir = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)));
    const glm::dvec3 target = centre + 0.6 * size * glm::dvec3(u(rng), u(rng), u(rng));
    const glm::dvec3 o = target - 3.0 * glm::length(size) * dir;
    CheckRay(tracer, block, h, lo, o, dir, st);
  }
  // Rays starting inside the block (camera inside).
  for (int i = 0; i < 1000; ++i)
  {
    const glm::dvec3 dir = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)));
    const glm::dvec3 o = centre + 0.45 * size * glm::dvec3(u(rng), u(rng), u(rng));
    CheckRay(tracer, block, h, lo, o, dir, st);
  }
  // Axis-aligned rays exactly along lattice edges and through faces' centres.
  for (int j = 0; j <= 5; ++j)
    for (int k = 0; k <= 4; ++k)
    {
      const glm::dvec3 o = lo + h * glm::dvec3(-2.0, j, k);
      CheckRay(tracer, block, h, lo, o, glm::dvec3(1, 0, 0), st, false);
      const glm::dvec3 o2 = lo + h * glm::dvec3(-2.0, j + 0.5, k + 0.5);
      CheckRay(tracer, block, h, lo, o2, glm::dvec3(1, 0, 0), st, false);
    }
  // Diagonal rays through lattice vertices: (i, j, k) + t (1, 1, 1).
  for (int j = -2; j <= 2; ++j)
    for (int k = -2; k <= 2; ++k)
    {
      const glm::dvec3 o = lo + h * glm::dvec3(-1.0, j - 1.0, k - 1.0);
      CheckRay(tracer, block, h, lo, o, glm::dvec3(1, 1, 1), st, false);
    }
  std::cout << name << ": rays " << st.Rays << ", failed " << st.Failed << ", wrong cells "
            << st.WrongCell << ", gaps " << st.Gaps << ", max chord error / size "
            << st.MaxRelError << "\n";
  CHECK(st.Failed == 0);
  CHECK(st.WrongCell == 0);
  CHECK(st.Gaps == 0);
  CHECK(st.MaxRelError < 1e-9);
  return 0;
}

} // namespace

int main()
{
  int failures = 0;
  failures += RunBlock(1.0, glm::dvec3(0.0), 1, "unit block");
  failures += RunBlock(0.25, glm::dvec3(1e6, -1e6, 1e6), 2, "block offset by 1e6");
  failures += RunBlock(1e-6, glm::dvec3(0.0), 3, "block scaled by 1e-6");
  failures += RunBlock(1e6, glm::dvec3(0.0), 4, "block scaled by 1e6");
  return failures ? 1 : 0;
}
