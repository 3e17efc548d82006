// MeanValueCoordinates3D.h: mean value coordinates inside a polyhedral cell
// (Ju, Schaefer and Warren, "Mean Value Coordinates for Closed Triangular
// Meshes", SIGGRAPH 2005, figure 4's pseudocode), the interpolation Muigg et
// al. use inside the cells. Mirrored in GLSL (CellMeanValue in
// Rendering/shaders/vtkFaceLinkedVolumeMapperFS.glsl).
//
// The cell's faces are fan-triangulated: a planar face from its first
// stored vertex, a fanned (warped) face around its vertex average, the
// geometry the walk crosses it by (FlagBits::Fanned), the centre taking the
// mean of the face's values. The two cells of a face use the same
// triangles, so the interpolant is continuous across faces (on a face it is
// linear on each fan triangle; it is not the polygon mean value
// interpolation the segment-linear mode uses on planar faces). Ju et al.'s coordinates reproduce linear functions exactly and
// are positive inside convex cells; inside non-convex cells they stay smooth
// but may be negative.
#ifndef MeanValueCoordinates3D_h
#define MeanValueCoordinates3D_h

#include "FaceLinkedStructure.h"
#include "PolygonGeometry.h"

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include <cmath>
#include <cstdint>
#include <vector>

namespace facelinked
{

/// One cell as a closed triangle mesh with a value per vertex.
struct CellTriangles
{
  std::vector<glm::dvec3> Points; ///< distinct vertices of the cell
  std::vector<double> Values;     ///< the scalar at each
  std::vector<std::int64_t> Ids;  ///< their point ids (to merge duplicates)
  std::vector<int> Triangles;     ///< 3 indices per triangle, outward-facing
  double Size = 0.0;              ///< largest vertex distance from the first

  void Clear()
  {
    Points.clear();
    Values.clear();
    Ids.clear();
    Triangles.clear();
    Size = 0.0;
  }
};

/// Collects the cell on side `side` of face `face` by walking its face loop
/// (the paper's TRAVERSEFACES): every face fan-triangulated and oriented
/// away from the cell. `points` are local-frame coordinates by point id,
/// `values` the point scalars.
template <typename PointFn>
void GatherCellTriangles(const FaceLinkedStructure& s, FaceId face, Side side, PointFn&& point,
  const std::vector<double>& values, std::size_t maxLoop, CellTriangles& out)
{
  out.Clear();
  std::vector<int> local;
  FaceId f = face;
  Side sd = side;
  for (std::size_t visit = 0; visit <= maxLoop; ++visit)
  {
    const std::int64_t b = s.VertexOffsets[f], e = s.VertexOffsets[f + 1];
    local.clear();
    for (std::int64_t k = b; k < e; ++k)
    {
      const std::int64_t id = s.VertexIds[static_cast<std::size_t>(k)];
      int idx = -1;
      for (std::size_t q = 0; q < out.Ids.size(); ++q)
      {
        if (out.Ids[q] == id)
        {
          idx = static_cast<int>(q);
          break;
        }
      }
      if (idx < 0)
      {
        idx = static_cast<int>(out.Ids.size());
        out.Ids.push_back(id);
        out.Points.push_back(point(id));
        out.Values.push_back(values[static_cast<std::size_t>(id)]);
      }
      local.push_back(idx);
    }
    // Outward: against the plane normal towards this cell. The stored
    // winding's Newell normal decides, not one fan triangle (a non-convex
    // polygon has triangles of both orientations).
    std::vector<glm::dvec3> poly;
    for (int idx : local)
    {
      poly.push_back(out.Points[static_cast<std::size_t>(idx)]);
    }
    const glm::dvec3 inward = glm::dvec3(s.PlaneTowards(f, sd));
    const bool reverse = glm::dot(NewellNormal(poly.data(), poly.size()), inward) > 0.0;
    if (s.Flags[f] & Fanned)
    {
      // Its fan around its vertex average: one centre point of its own.
      glm::dvec3 centre(0.0);
      double mean = 0.0;
      for (int idx : local)
      {
        centre += out.Points[static_cast<std::size_t>(idx)];
        mean += out.Values[static_cast<std::size_t>(idx)];
      }
      const int c = static_cast<int>(out.Ids.size());
      out.Ids.push_back(-2 - static_cast<std::int64_t>(f)); // no point id: a face's centre
      out.Points.push_back(centre / static_cast<double>(local.size()));
      out.Values.push_back(mean / static_cast<double>(local.size()));
      for (std::size_t k = 0; k < local.size(); ++k)
      {
        const int p = local[k], q = local[(k + 1) % local.size()];
        out.Triangles.push_back(c);
        out.Triangles.push_back(reverse ? q : p);
        out.Triangles.push_back(reverse ? p : q);
      }
    }
    else
    {
      for (std::size_t k = 1; k + 1 < local.size(); ++k)
      {
        const int a = local[0], p = local[k], q = local[k + 1];
        out.Triangles.push_back(a);
        out.Triangles.push_back(reverse ? q : p);
        out.Triangles.push_back(reverse ? p : q);
      }
    }
    s.Next(f, sd);
    if (f == face || f == NoFace)
    {
      break;
    }
  }
  for (const glm::dvec3& p : out.Points)
  {
    out.Size = std::max(out.Size, glm::length(p - out.Points.front()));
  }
}

/// The mean-value interpolated scalar at x (Ju et al. 2005). `scratch`
/// avoids allocation in the caller's loop.
inline double MeanValueInterpolate(
  const CellTriangles& cell, const glm::dvec3& x, std::vector<glm::dvec4>& scratch)
{
  const std::size_t n = cell.Points.size();
  if (n == 0)
  {
    return 0.0;
  }
  const double eps = 1e-12 * (cell.Size > 0.0 ? cell.Size : 1.0);
  scratch.resize(n); // (unit vector to the vertex, distance)
  for (std::size_t j = 0; j < n; ++j)
  {
    const glm::dvec3 d = cell.Points[j] - x;
    const double r = glm::length(d);
    if (r < eps)
    {
      return cell.Values[j]; // at a vertex
    }
    scratch[j] = glm::dvec4(d / r, r);
  }
  double sumWF = 0.0, sumW = 0.0;
  const double pi = 3.14159265358979323846;
  for (std::size_t t = 0; t + 2 < cell.Triangles.size(); t += 3)
  {
    const int id[3] = { cell.Triangles[t], cell.Triangles[t + 1], cell.Triangles[t + 2] };
    glm::dvec3 u[3];
    double d[3], f[3], theta[3];
    for (int i = 0; i < 3; ++i)
    {
      u[i] = glm::dvec3(scratch[static_cast<std::size_t>(id[i])]);
      d[i] = scratch[static_cast<std::size_t>(id[i])].w;
      f[i] = cell.Values[static_cast<std::size_t>(id[i])];
    }
    // Ju et al. write the weights with c_i = cos and s_i = sin of the
    // spherical triangle's angle at u_i, s_i = sign(det) sqrt(1 - c_i^2).
    // That square root of a cancelled difference (and the asin angles) lose
    // digits as x nears the plane of a triangle: on a unit cube the
    // published form errs by 8.8e-7 at 1e-6 from a face, 1.8e-5 at 1e-7 and
    // 0.67 from 1e-10 on (TestFaceLinkedOptics prints it). The same
    // quantities straight from cross products stay below 5e-16 there: with
    // e_k = u_k x u_(k+1),
    //   sin theta_(k+2) = |e_k|,  theta_(k+2) = atan2(|e_k|, u_k . u_(k+1)),
    //   c_i = -e_i . e_(i-1) / (|e_i| |e_(i-1)|),
    //   s_i = D / (sin theta_(i+1) sin theta_(i-1)),  D = det[u_0, u_1, u_2],
    // so that Ju's w_i = (theta_i - c_(i+1) theta_(i-1) - c_(i-1) theta_(i+1))
    // / (d_i sin theta_(i+1) s_(i-1)) becomes (...) sin theta_i / (d_i D).
    glm::dvec3 e[3];
    double st[3];
    for (int k = 0; k < 3; ++k)
    {
      e[k] = glm::cross(u[k], u[(k + 1) % 3]);
      st[(k + 2) % 3] = glm::length(e[k]);
      theta[(k + 2) % 3] = std::atan2(st[(k + 2) % 3], glm::dot(u[k], u[(k + 1) % 3]));
    }
    // x in the triangle's plane (D = 0): on the triangle when the arcs span
    // the great circle (h = pi): barycentric coordinates; outside it: no
    // contribution. (Ju et al. test pi - h < eps alone, but pi - h falls
    // faster than the distance to the plane: with eps = 1e-9 it returned the
    // face's value 1e-6 of the cell size away, an error of 2.2e-6 in a
    // linear field, measured.)
    const double h = 0.5 * (theta[0] + theta[1] + theta[2]);
    const double D = glm::dot(u[0], e[1]);
    if (std::abs(D) <= 1e-13 || st[0] <= 0.0 || st[1] <= 0.0 || st[2] <= 0.0)
    {
      if (pi - h < 1e-6)
      {
        double w[3], sw = 0.0;
        for (int i = 0; i < 3; ++i)
        {
          w[i] = st[i] * d[(i + 2) % 3] * d[(i + 1) % 3];
          sw += w[i];
        }
        if (sw > 0.0)
        {
          return (w[0] * f[0] + w[1] * f[1] + w[2] * f[2]) / sw;
        }
      }
      continue;
    }
    double c[3];
    for (int i = 0; i < 3; ++i)
    {
      const int im = (i + 2) % 3;
      c[i] = -glm::dot(e[i], e[im]) / (st[(i + 2) % 3] * st[(im + 2) % 3]);
    }
    for (int i = 0; i < 3; ++i)
    {
      const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
      const double w = (theta[i] - c[i1] * theta[i2] - c[i2] * theta[i1]) * st[i] / (d[i] * D);
      sumWF += w * f[i];
      sumW += w;
    }
  }
  if (!(std::abs(sumW) > 0.0))
  {
    double mean = 0.0;
    for (double v : cell.Values)
    {
      mean += v;
    }
    return mean / static_cast<double>(n);
  }
  return sumWF / sumW;
}

} // namespace facelinked

#endif
