// Watertight.h: the watertight ray/triangle test of Woop, Benthin and Wald
// (JCGT 2013), with every edge function computed in one fixed orientation
// so that two triangles sharing an edge can never both miss a ray: the
// traversal's answer on warped faces, which it intersects as fans of
// triangles (FaceLinkedConstants.h: FanNonPlanarity). Templated on the
// precision: double in the reference tracer, float in the GPU walk's CPU
// twin; the shader (vtkFaceLinkedWalkFS.glsl) mirrors it line by line.
//
// Why a fixed orientation: Woop et al.'s edge function of the edge (P, Q) is
// Px*Qy - Py*Qx in the ray's sheared frame. The triangle on the other side
// of the edge evaluates it for (Q, P). In IEEE arithmetic a*b - c*d and
// c*d - a*b are exact negatives, but a compiler that fuses a multiply into
// the subtraction (GPU shaders do) rounds the two differently, and a ray
// through the edge can then miss both triangles. Computing the function
// always from the edge's first point, in an order both triangles agree on,
// and negating it for the other direction makes the two triangles see the
// one value.
//
// The order: a fan's centre first (its spokes belong to its own triangles
// only), else the point whose coordinates in the ray's frame are
// lexicographically lower (x, then y, then z). Both triangles of an edge
// hold the same two points, transformed by the same ray, so they agree; and
// the order needs nothing but the points, so that the GPU's fan test can
// read a fan's points from records of their own without their ids
// (FaceLinkedGPULayout.h: uFanRecords). Only two distinct points that round
// to one point of the ray's frame (an edge shorter than the rounding, which
// the ray would have to pass exactly) tie; there neither comes first, and
// the two triangles may round that edge differently. (Until 2026-12-24 the
// order was that of the point ids: the same guarantee, but every fan vertex
// cost an id fetch on the GPU.)
#ifndef FaceLinkedWatertight_h
#define FaceLinkedWatertight_h

#include <glm/vec3.hpp>

#include <cmath>
#include <cstdint>

namespace facelinked
{

/// The ray in Woop et al.'s frame: the axis of the largest direction
/// component becomes z, and a shear maps the direction to (0, 0, 1).
template <typename Real>
struct WatertightRay
{
  using Vec3 = glm::vec<3, Real, glm::defaultp>;
  Vec3 Origin;
  int Kx = 0, Ky = 1, Kz = 2;
  Real Sx = 0, Sy = 0, Sz = 1;

  WatertightRay(const Vec3& o, const Vec3& d)
    : Origin(o)
  {
    const Real ax = std::abs(d.x), ay = std::abs(d.y), az = std::abs(d.z);
    Kz = ax > ay ? (ax > az ? 0 : 2) : (ay > az ? 1 : 2);
    Kx = (Kz + 1) % 3;
    Ky = (Kx + 1) % 3;
    if (d[Kz] < Real(0))
    {
      std::swap(Kx, Ky); // keep the frame right-handed (winding preserved)
    }
    Sx = d[Kx] / d[Kz];
    Sy = d[Ky] / d[Kz];
    Sz = Real(1) / d[Kz];
  }

  /// A point in the ray's frame: (x, y) across the ray, z along it (the
  /// ray parameter is z for a unit Sz scale, see Hit).
  Vec3 Transform(const Vec3& p) const
  {
    const Vec3 q = p - Origin;
    return Vec3(q[Kx] - Sx * q[Kz], q[Ky] - Sy * q[Kz], Sz * q[Kz]);
  }
};

/// A vertex of a triangle in the ray's frame. Centre: a fan's centre, which
/// orders first on each of its edges (the order needs nothing else).
template <typename Real>
struct WatertightVertex
{
  glm::vec<3, Real, glm::defaultp> P;
  bool Centre = false;
};

/// Whether a comes first on the edge (a, b): the order above.
template <typename Real>
bool EdgeFirst(const WatertightVertex<Real>& a, const WatertightVertex<Real>& b)
{
  if (a.Centre || b.Centre)
  {
    return a.Centre && !b.Centre;
  }
  return a.P.x < b.P.x || (a.P.x == b.P.x && (a.P.y < b.P.y || (a.P.y == b.P.y && a.P.z < b.P.z)));
}

/// The edge function of the directed edge a -> b, evaluated from the
/// edge's first point (EdgeFirst) and negated for the other direction.
template <typename Real>
Real EdgeFunction(const WatertightVertex<Real>& a, const WatertightVertex<Real>& b)
{
  if (EdgeFirst(a, b))
  {
    return b.P.x * a.P.y - b.P.y * a.P.x;
  }
  return -(a.P.x * b.P.y - a.P.y * b.P.x);
}

/// A ray/triangle intersection.
template <typename Real>
struct TriangleHit
{
  bool Hit = false;
  /// An edge function was exactly 0: the ray runs through an edge or a
  /// vertex (the triangles beside it may report the hit too).
  bool OnEdge = false;
  Real T = 0;
  /// +1 when the ray runs along the triangle's normal (b - a) x (c - a),
  /// -1 against it.
  int Sign = 0;
};

/// Woop et al.'s test of triangle (a, b, c) against the line of the ray
/// (any t). The parameter T is that of o + t d.
template <typename Real>
TriangleHit<Real> IntersectTriangle(
  const WatertightVertex<Real>& a, const WatertightVertex<Real>& b, const WatertightVertex<Real>& c)
{
  TriangleHit<Real> h;
  const Real u = EdgeFunction(b, c);
  const Real v = EdgeFunction(c, a);
  const Real w = EdgeFunction(a, b);
  if ((u < 0 || v < 0 || w < 0) && (u > 0 || v > 0 || w > 0))
  {
    return h;
  }
  const Real det = u + v + w;
  if (det == Real(0))
  {
    return h; // the ray lies in the triangle's plane
  }
  h.Hit = true;
  h.OnEdge = u == Real(0) || v == Real(0) || w == Real(0);
  h.T = (u * a.P.z + v * b.P.z + w * c.P.z) / det;
  // u + v + w is twice the area of the triangle projected along the ray
  // with the frame's handedness: positive when the triangle winds
  // counter-clockwise seen from the ray's origin, i.e. the ray runs against
  // its normal.
  h.Sign = det > 0 ? -1 : 1;
  return h;
}

} // namespace facelinked

#endif
