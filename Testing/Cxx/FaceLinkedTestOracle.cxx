// FaceLinkedTestOracle: chords of rays through a closed triangulated
// surface by brute force, for the tests and the stability report (Python
// calls it through ctypes: fltest.SurfaceChords.chords). It is an oracle for
// the walk, so it shares nothing with it: no FaceLinked header, no GLM, no
// watertight test, no BVH; every ray is tested against every triangle with
// Moller and Trumbore's test in double, barycentric coordinates inclusive
// by 1e-12, so that a ray through a shared edge hits both triangles rather
// than neither. Hits within mergeTolerance of each other are one crossing
// (the two triangles of an edge); an odd number of crossings (a ray that
// touches the surface at an edge or a silhouette) gives NaN: no chord.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <thread>
#include <vector>

namespace
{

struct V3
{
  double x, y, z;
};

V3 Sub(const V3& a, const V3& b)
{
  return { a.x - b.x, a.y - b.y, a.z - b.z };
}

V3 Cross(const V3& a, const V3& b)
{
  return { a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x };
}

double Dot(const V3& a, const V3& b)
{
  return a.x * b.x + a.y * b.y + a.z * b.z;
}

void RayChord(const double* tris, std::int64_t numTris, const double* ray, double mergeTolerance,
  std::vector<double>& hits, double* chord)
{
  const V3 o{ ray[0], ray[1], ray[2] }, d{ ray[3], ray[4], ray[5] };
  const double eps = 1e-12;
  hits.clear();
  for (std::int64_t i = 0; i < numTris; ++i)
  {
    const double* t = tris + 9 * i;
    const V3 a{ t[0], t[1], t[2] };
    const V3 e1 = Sub({ t[3], t[4], t[5] }, a), e2 = Sub({ t[6], t[7], t[8] }, a);
    const V3 p = Cross(d, e2);
    const double det = Dot(e1, p);
    if (det == 0.0)
    {
      continue;
    }
    const double inv = 1.0 / det;
    const V3 s = Sub(o, a);
    const double u = Dot(s, p) * inv;
    if (u < -eps || u > 1.0 + eps)
    {
      continue;
    }
    const V3 q = Cross(s, e1);
    const double v = Dot(d, q) * inv;
    if (v < -eps || u + v > 1.0 + eps)
    {
      continue;
    }
    const double th = Dot(e2, q) * inv;
    if (th >= 0.0)
    {
      hits.push_back(th);
    }
  }
  std::sort(hits.begin(), hits.end());
  std::vector<double> merged;
  for (double h : hits)
  {
    if (merged.empty() || h - merged.back() > mergeTolerance)
    {
      merged.push_back(h);
    }
  }
  if (merged.size() % 2)
  {
    *chord = std::numeric_limits<double>::quiet_NaN();
    return;
  }
  double sum = 0.0;
  for (std::size_t k = 0; k < merged.size(); k += 2)
  {
    sum += merged[k + 1] - merged[k];
  }
  // Ray-parameter units: lengths when the directions have unit length.
  *chord = sum;
}

} // namespace

extern "C"
{
  /// tris: numTris x 9 doubles (three corners); rays: numRays x 6 doubles
  /// (origin, direction), t >= 0 only. chords: numRays doubles out. Returns 0.
  int facelinked_oracle_chords(const double* tris, std::int64_t numTris, const double* rays,
    std::int64_t numRays, double mergeTolerance, double* chords, int threads)
  {
    threads = std::max(1, threads);
    std::vector<std::thread> pool;
    for (int w = 0; w < threads; ++w)
    {
      pool.emplace_back(
        [=]()
        {
          std::vector<double> hits;
          for (std::int64_t r = w; r < numRays; r += threads)
          {
            RayChord(tris, numTris, rays + 6 * r, mergeTolerance, hits, chords + r);
          }
        });
    }
    for (std::thread& t : pool)
    {
      t.join();
    }
    return 0;
  }
}
