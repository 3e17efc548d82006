// PolygonGeometry.h: small geometric helpers on face polygons (normals,
// containment, interpolation weights), shared by builder, tracer and
// integrator. Header-only; vertices are passed as contiguous dvec3.
#ifndef PolygonGeometry_h
#define PolygonGeometry_h

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

namespace facelinked
{

/// Newell's normal (twice the vector area). Well defined for non-planar and
/// non-convex polygons, unlike the cross product of two edges.
inline glm::dvec3 NewellNormal(const glm::dvec3* p, std::size_t n)
{
  glm::dvec3 nrm(0.0);
  for (std::size_t i = 0; i < n; ++i)
  {
    const glm::dvec3& a = p[i];
    const glm::dvec3& b = p[(i + 1) % n];
    nrm.x += (a.y - b.y) * (a.z + b.z);
    nrm.y += (a.z - b.z) * (a.x + b.x);
    nrm.z += (a.x - b.x) * (a.y + b.y);
  }
  return nrm;
}

inline double PolygonDiameter(const glm::dvec3* p, std::size_t n)
{
  double d2 = 0.0;
  for (std::size_t i = 0; i < n; ++i)
  {
    for (std::size_t j = i + 1; j < n; ++j)
    {
      const glm::dvec3 e = p[i] - p[j];
      d2 = std::max(d2, glm::dot(e, e));
    }
  }
  return std::sqrt(d2);
}

/// An orthonormal 2D frame in the plane with normal n, used to reduce
/// polygon queries to 2D.
struct PlaneFrame
{
  glm::dvec3 U, V;
  explicit PlaneFrame(const glm::dvec3& n)
  {
    const glm::dvec3 a = std::abs(n.x) < 0.6 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    U = glm::normalize(glm::cross(n, a));
    V = glm::cross(n, U);
  }
  glm::dvec2 Project(const glm::dvec3& p) const { return { glm::dot(p, U), glm::dot(p, V) }; }
};

/// Distance from x to the polygon, measured in the polygon's plane (normal n):
/// 0 when the projection of x lies inside or on the polygon (even-odd rule),
/// else the distance from the projection to the nearest edge.
inline double DistanceOutsidePolygon(
  const glm::dvec3& x, const glm::dvec3* p, std::size_t n, const glm::dvec3& normal)
{
  const PlaneFrame fr(normal);
  const glm::dvec2 q = fr.Project(x);
  bool inside = false;
  double best = std::numeric_limits<double>::max();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++)
  {
    const glm::dvec2 a = fr.Project(p[i]);
    const glm::dvec2 b = fr.Project(p[j]);
    if ((a.y > q.y) != (b.y > q.y) && q.x < (b.x - a.x) * (q.y - a.y) / (b.y - a.y) + a.x)
    {
      inside = !inside;
    }
    const glm::dvec2 e = b - a;
    const double len2 = glm::dot(e, e);
    const double t = len2 > 0.0 ? std::clamp(glm::dot(q - a, e) / len2, 0.0, 1.0) : 0.0;
    const glm::dvec2 c = a + t * e - q;
    best = std::min(best, std::sqrt(glm::dot(c, c)));
  }
  return inside ? 0.0 : best;
}

/// Mean value coordinates (Floater 2003; Hormann and Floater 2006) of x with
/// respect to a planar polygon, computed in the polygon's plane. They equal
/// barycentric coordinates on triangles, are smooth inside any polygon and
/// stay defined for points slightly outside it (rays through edges, faces
/// that are not exactly planar). Writes n weights summing to 1.
inline void MeanValueCoordinates(const glm::dvec3& x, const glm::dvec3* p, std::size_t n,
  const glm::dvec3& normal, double* w)
{
  const PlaneFrame fr(normal);
  const glm::dvec2 q = fr.Project(x);
  // Faces rarely exceed 64 vertices; larger ones use the heap.
  constexpr std::size_t maxN = 64;
  glm::dvec2 svBuf[maxN];
  double rBuf[maxN], tBuf[maxN];
  std::vector<glm::dvec2> svHeap;
  std::vector<double> rHeap, tHeap;
  glm::dvec2* sv = svBuf;
  double* r = rBuf;
  double* tanHalf = tBuf;
  if (n > maxN)
  {
    svHeap.resize(n);
    rHeap.resize(n);
    tHeap.resize(n);
    sv = svHeap.data();
    r = rHeap.data();
    tanHalf = tHeap.data();
  }
  const std::size_t m = n;
  double scale = 0.0;
  for (std::size_t i = 0; i < m; ++i)
  {
    sv[i] = fr.Project(p[i]) - q;
    r[i] = std::sqrt(glm::dot(sv[i], sv[i]));
    scale = std::max(scale, r[i]);
  }
  std::fill(w, w + n, 0.0);
  const double eps = 1e-12 * (scale > 0.0 ? scale : 1.0);
  for (std::size_t i = 0; i < m; ++i)
  {
    if (r[i] <= eps)
    {
      w[i] = 1.0; // at a vertex
      return;
    }
  }
  for (std::size_t i = 0; i < m; ++i)
  {
    const std::size_t j = (i + 1) % m;
    const double area2 = sv[i].x * sv[j].y - sv[i].y * sv[j].x;
    const double dotp = glm::dot(sv[i], sv[j]);
    if (std::abs(area2) <= eps * (r[i] + r[j]) && dotp < 0.0)
    {
      // On edge i-j: linear interpolation along it.
      w[i] = r[j] / (r[i] + r[j]);
      w[j] = r[i] / (r[i] + r[j]);
      return;
    }
    // tan(alpha/2) = area2 / (r_i r_j + dotp) = (r_i r_j - dotp) / area2.
    // The first form cancels catastrophically for alpha near pi (x close to
    // an edge), the second for alpha near 0: use each where it is stable.
    tanHalf[i] = dotp >= 0.0 ? area2 / (r[i] * r[j] + dotp) : (r[i] * r[j] - dotp) / area2;
  }
  double sum = 0.0;
  for (std::size_t i = 0; i < m; ++i)
  {
    const std::size_t h = (i + m - 1) % m;
    w[i] = (tanHalf[h] + tanHalf[i]) / r[i];
    sum += w[i];
  }
  if (std::abs(sum) < 1e-300)
  {
    std::fill(w, w + m, 1.0 / static_cast<double>(m));
    return;
  }
  for (std::size_t i = 0; i < m; ++i)
  {
    w[i] /= sum;
  }
}

} // namespace facelinked

#endif
