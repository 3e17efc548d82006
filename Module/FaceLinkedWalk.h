// FaceLinkedWalk.h: the walk of a ray through the face-linked structure
// (paper section 4.2, figure 6), once, as a template on the precision and on
// the view of the structure it reads:
//   - double over FaceLinkedStructure (FaceLinkedTracer, the reference);
//   - float over the packed GPU records (FaceLinkedFloatTracer, the CPU twin
//     of the shader, Rendering/shaders/vtkFaceLinkedWalkFS.glsl, which
//     follows this file rule for rule with the same names; it takes the
//     crossings where only the nearest candidate applies in a loop of its
//     own, a schedule for drivers that run every branch, not a rule).
// Its constants are FaceLinkedConstants.h's.
//
// The rules, in order:
//   Entries. Every boundary face the line o + t v enters the mesh through,
//     in (t, face) order, by the watertight triangle test (Watertight.h):
//     a fanned face through each of its fan's triangles (a folded fan can
//     be entered twice), a planar face
//     through its triangles (first vertex, k, k + 1), whose signed hits sum
//     to the polygon's winding number about the point (CrossPlanarFace).
//     Both are crossed along the face's normal (boundary faces face their
//     cell). No tolerance: a ray through an edge enters by one of its two
//     faces or by both, never by neither, and never before the boundary.
//     A walk starts at each entry at or past the end of the last walk
//     (minus Tie); an entry within Tie of the last one is the same entry
//     through a neighbouring face. In the first cell of a run past the
//     last one, a boundary face crossed at or before the last run's end is
//     no exit (in float a ray that leaves and re-enters the mesh within Tie
//     would take that exit again). Such a run, begun within Tie of the last
//     run's end (the ray re-enters where it left, at an edge), only
//     touches the mesh when its first cell is convex, the midpoint of its
//     first segment lies outside the cell's planes, beyond Tie (the planes
//     of a non-convex cell do not bound it), and the segment is longer than
//     StepBackSlack of its exit face's size: the run ends at its entry (the
//     entry test of the edge's other face can pass by rounding where the
//     last exit was found by a plane).
//     In a mesh whose parts overlap without
//     sharing faces (PartsOverlap) a walk also starts at entries inside the
//     last one and keeps only what lies past its end, so that each point
//     is drawn once (the union). A walk that only touches the mesh (it ends
//     within Tie of its entry) does not count as one.
//   Re-entry at a concave boundary edge (NearReentry). A run that leaves
//     the mesh through boundary face X within EdgeSlack of an edge of X
//     (twice FanNonPlanarity of its size plus the Tie length, as below) goes
//     on at once, at the same t, through boundary face G when: the exit
//     point lies within G's EdgeSlack of an edge of G, the ray heads into
//     G's cell there, and G's vertex mean lies outside X (X and G meet
//     concavely, so the ray leaves and re-enters through the edge). Such a
//     ray passes the edge within rounding: in float the exit found by X's
//     plane and the entry test of G's triangles can disagree on its side,
//     and the watertight entries alone would then lose the rest of the
//     chord. A run so begun skips boundary exits as a run past the last one.
//   Re-entry after grazing (MoveOff). A run that leaves the mesh through a
//     planar boundary face X whose plane it crossed more than Tie before
//     the current t (the ray runs in X's plane, and rounding put it
//     outside), where NearReentry finds nothing, makes the ray, from then
//     on, the one moved off X's plane to its outside by a quarter of the
//     Tie length (once per ray), and the entries those of the moved ray
//     after the last one taken. Else a ray along a straight line of
//     boundary vertices (the flange has such lines) misses its re-entry: the
//     watertight tests of the faces in whose planes it runs see no area,
//     and so decide as for a ray on the inside. The same, once per ray,
//     where a run ends at an edge of the boundary without leaving through a
//     boundary face (a cell with no exit, or stuck, there: LeftAtBoundaryEdge
//     below): the ray is moved off the boundary there, along the sum of the
//     unit outward normals of the boundary faces with the point on an edge
//     (OnMeshBoundaryEdge). Else a ray along a line of boundary vertices
//     that leaves the mesh at one of them, where the mesh goes on, finds no
//     entry there (the entry tests of the faces at a vertex it passes
//     exactly are degenerate) and loses the rest of its chord.
//   Exit of a cell. The candidates are the cell's faces but the one the ray
//     entered by: a planar face whose plane the ray leaves through (it runs
//     against the plane's normal towards the cell), at its plane crossing; a
//     fanned face one of whose triangles the ray leaves through at t - Tie
//     or later, at the nearest such crossing.
//     A fanned entry face is a candidate too where a later triangle of its
//     fan is left through at least Tie after t (a folded fan).
//   Convex cells (ConvexExit), in order: (1) where the nearest candidate is
//     crossed through an edge or a vertex of a fan's triangle at the
//     current t, the nearest fanned candidate crossed cleanly further on
//     is the exit (the ray may only touch the cell at t; a line meets a
//     convex cell's fans twice at most); (2) a nearest candidate with no
//     other within Tie of it is the exit (figure 6), except beside a fan:
//     there a planar nearest candidate must hold its crossing in its
//     polygon (within PolygonMiss of its size plus the Tie length), else
//     the nearest candidate that does is the exit, and if none does the
//     cell has no exit (a fan stands off its
//     plane, so the nearest plane can be crossed outside its face); (3)
//     candidates within Tie of the nearest are ties, decided by the polygon
//     that holds the point (a fanned candidate holds it), then an interior
//     face before a boundary face, then the nearest; failing all, the one
//     that misses least. The cell entered by an interior face that won
//     such a tie over a boundary face that holds the point too is only
//     touched where the midpoint of its segment lies outside one of its
//     boundary faces that has an edge within the segment's length of it,
//     beyond InsideBoundary (a planar face's plane, a fanned face's
//     triangle at its edge nearest the point; near the edge the ray passed,
//     so that this holds in a non-convex cell too), and the segment is
//     longer than StepBackSlack of its exit face's size: the ray steps back
//     as from a cell with no exit (at the boundary edge the ray passed,
//     rounding can miss the fan beyond it).
//   Non-convex cells (the builder's flag; NonConvexExit): the nearest
//     candidate ahead whose polygon holds the hit point (as above); a
//     candidate up to NonConvexBehind of its face's size
//     behind counts; failing all, the candidate closest to holding its
//     point.
//   A cell with no exit. The ray only touches it (a vertex or an edge, which
//     the exact fans tell apart from its inside): entered from outside, the run
//     ends there; else the ray steps back at the same t into the cell it came
//     from (bypassing the rule below), where the face is then remembered and
//     that cell's next candidate is taken: there the nearest candidate is the
//     exit even where none holds its crossing (unless the point lies on an edge
//     of the mesh's boundary, OnMeshBoundaryEdge below: a ray along a boundary
//     edge, in the plane of a face kept planar, crosses that plane far off its
//     polygon; then that cell has no exit either), but a segment to an exit
//     ahead must lie inside the cell's planes (its midpoint is tested) unless it
//     is shorter than StepBackSlack of the exit face's size, else that cell is
//     only touched too, and the ray steps back once more, through the face it
//     entered that cell by at this t, if any, else it is stuck as below. Where
//     the cell stepped back into has no exit at all, the two cells only touch
//     the ray there: on an edge of any boundary face of the mesh
//     (OnMeshBoundaryEdge, the BVH's faces near the point, within their
//     EdgeSlack) the ray leaves the mesh there (before, it stepped back and
//     forth, in double until the crossing bound); elsewhere it steps back, and
//     the zero-step nudges below move it on.
//   Zero-length steps. The last ZeroStepMemory faces crossed since t last
//     advanced are not crossed again at the same t, within Tie, and the face by
//     which t advanced (a run's entry face at its start) only where no other
//     candidate is left (a cycle of zero-length steps around an edge came back
//     across it); the nearest other candidate is taken, but in a cell with a fan
//     not a planar one ahead whose polygon misses its crossing (with none left,
//     the ray is stuck: on an edge of one of the cell's boundary faces, within
//     twice FanNonPlanarity of its size plus Tie, it leaves the mesh there; else
//     it steps back into the cell before, which may have another way on: through
//     the face this cell was entered by, or where this cell was itself stepped
//     back into, through the face the cell before was entered by at this t;
//     failing that it is given up. Several cells meet at an edge the ray runs
//     along, and a cycle around it took every way on of one of them); after
//     ZeroStepNudgeAfter zero-length steps in a row t moves on by ZeroStepNudge
//     tolerances (a cycle longer than the memory; FaceLinkedConstants.h says why
//     not sooner).
//   Bounds. At most MaxCrossings cell crossings per ray, at most MaxLoop
//     faces per cell loop: past either the ray is given up (StepBound), as
//     is a cell with no candidate (NoExitFace). A ray never hangs.
#ifndef FaceLinkedWalk_h
#define FaceLinkedWalk_h

#include "FaceLinkedConstants.h"
#include "FaceLinkedStructure.h"
#include "Watertight.h"

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace facelinked
{

/// One cell crossed by a ray: t in ray-parameter units (world length when the
/// direction has unit length).
struct RaySegment
{
  std::int64_t Cell;
  double TEnter, TExit; ///< clipped to the traced range [tMin, tMax]
  FaceId EntryFace, ExitFace;
  /// Where the ray crosses EntryFace and ExitFace: equal to TEnter / TExit
  /// unless the segment was clipped (camera inside, far plane, overlap).
  double TEntryFace, TExitFace;
};

enum class TraceStatus
{
  Ok,
  InvalidRay, ///< zero or non-finite direction, non-finite origin
  NoExitFace, ///< a cell had no face the ray could leave through
  StepBound,  ///< more steps than the mesh can need: a cycle
};

const char* TraceStatusString(TraceStatus s);

/// What a walk did beyond its segments (tests and the stability report).
struct WalkCounters
{
  std::int64_t Crossings = 0;
  std::int64_t ZeroSteps = 0;
  std::int64_t Nudges = 0;
  std::int64_t Bounces = 0; ///< steps back out of a cell the ray only touched
  std::int64_t LeftAtBoundaryEdge = 0; ///< runs ended stuck on a boundary edge
  std::int64_t Reentries = 0; ///< runs begun at a concave boundary edge (NearReentry)
  std::int64_t FanTests = 0;
};

namespace walk
{

template <typename Real>
using Vec2 = glm::vec<2, Real, glm::defaultp>;
template <typename Real>
using Vec3 = glm::vec<3, Real, glm::defaultp>;
template <typename Real>
using Vec4 = glm::vec<4, Real, glm::defaultp>;

/// A 2D frame in the plane of normal n (the polygon tests work in it).
template <typename Real>
void PlaneFrame(const Vec3<Real>& n, Vec3<Real>& u, Vec3<Real>& w)
{
  const Vec3<Real> a = std::abs(n.x) < Real(0.6) ? Vec3<Real>(1, 0, 0) : Vec3<Real>(0, 1, 0);
  u = glm::normalize(glm::cross(n, a));
  w = glm::cross(n, u);
}

/// A face's size: the largest distance of a vertex from its first vertex.
template <typename Real, typename View>
Real FaceSize(const View& view, FaceId f)
{
  const std::int64_t b = view.VertexBegin(f), e = view.VertexEnd(f);
  const Vec3<Real> p0 = view.VertexPoint(b);
  Real size = 0;
  for (std::int64_t k = b + 1; k < e; ++k)
  {
    size = std::max(size, glm::length(view.VertexPoint(k) - p0));
  }
  return size;
}

/// The polygon edge of face f nearest to x (k: the edge from vertex k to
/// the next) and its distance to it (3D segments: the same for planar and
/// fanned faces).
template <typename Real, typename View>
std::int64_t NearestPolygonEdge(const View& view, FaceId f, const Vec3<Real>& x, Real& distance)
{
  const std::int64_t b = view.VertexBegin(f), e = view.VertexEnd(f);
  distance = std::numeric_limits<Real>::max();
  std::int64_t nearest = b;
  for (std::int64_t k = b; k < e; ++k)
  {
    const Vec3<Real> p = view.VertexPoint(k), q = view.VertexPoint(k + 1 < e ? k + 1 : b);
    const Vec3<Real> pq = q - p;
    const Real len2 = glm::dot(pq, pq);
    const Real s = len2 > Real(0) ? std::clamp(glm::dot(x - p, pq) / len2, Real(0), Real(1)) : Real(0);
    const Real d = glm::length(x - (p + s * pq));
    if (d < distance)
    {
      distance = d;
      nearest = k;
    }
  }
  return nearest;
}

/// Distance from x to the nearest edge of face f's polygon.
template <typename Real, typename View>
Real DistanceToPolygonEdges(const View& view, FaceId f, const Vec3<Real>& x)
{
  Real distance;
  NearestPolygonEdge(view, f, x, distance);
  return distance;
}

/// Distance from x to planar face f measured in its plane (normal n): 0 when
/// the projection of x lies inside or on the polygon (even-odd rule), else
/// the distance to the nearest edge.
template <typename Real, typename View>
Real DistanceOutsidePolygon(const View& view, FaceId f, const Vec3<Real>& n, const Vec3<Real>& x)
{
  const std::int64_t b = view.VertexBegin(f), e = view.VertexEnd(f);
  Vec3<Real> U, W;
  PlaneFrame(n, U, W);
  const Vec2<Real> q(glm::dot(x, U), glm::dot(x, W));
  bool inside = false;
  Real best = std::numeric_limits<Real>::max();
  Vec3<Real> prev = view.VertexPoint(e - 1);
  Vec2<Real> pb(glm::dot(prev, U), glm::dot(prev, W));
  for (std::int64_t k = b; k < e; ++k)
  {
    const Vec3<Real> p = view.VertexPoint(k);
    const Vec2<Real> pa(glm::dot(p, U), glm::dot(p, W));
    if ((pa.y > q.y) != (pb.y > q.y) && q.x < (pb.x - pa.x) * (q.y - pa.y) / (pb.y - pa.y) + pa.x)
    {
      inside = !inside;
    }
    const Vec2<Real> edge = pb - pa;
    const Real len2 = glm::dot(edge, edge);
    const Real s = len2 > Real(0) ? std::clamp(glm::dot(q - pa, edge) / len2, Real(0), Real(1)) : Real(0);
    best = std::min(best, glm::length(pa + s * edge - q));
    pb = pa;
  }
  return inside ? Real(0) : best;
}

/// The crossing of the ray with a fanned face: the fan's triangle (centre,
/// vertex k, vertex k + 1) in the stored winding, its parameter and its
/// barycentric weights (centre, vertex k, vertex k + 1).
template <typename Real>
struct FanCrossing
{
  bool Hit = false;
  bool OnEdge = false;
  Real T = 0;
  std::int64_t Vertex = 0; ///< k: the triangle's first polygon vertex (a reference index)
  Real Weights[3] = { 0, 0, 0 };
};

/// Calls hit(k, centre, p, q, h) for each triangle (centre, vertex k, vertex k + 1)
/// of fanned face f that the ray crosses with orientation `direction` (+1:
/// along the stored winding's normal, -1: against it).
template <typename Real, typename View, typename Hit>
void ForEachFanCrossing(const View& view, const WatertightRay<Real>& ray, FaceId f, int direction,
  WalkCounters* counters, Hit&& hit)
{
  const std::int64_t b = view.VertexBegin(f), e = view.VertexEnd(f);
  const WatertightVertex<Real> c{ ray.Transform(view.FanCentre(f)), true };
  WatertightVertex<Real> p{ ray.Transform(view.VertexPoint(b)) };
  for (std::int64_t k = b; k < e; ++k)
  {
    const std::int64_t k1 = k + 1 < e ? k + 1 : b;
    const WatertightVertex<Real> q{ ray.Transform(view.VertexPoint(k1)) };
    const TriangleHit<Real> h = IntersectTriangle(c, p, q);
    if (counters)
    {
      ++counters->FanTests;
    }
    if (h.Hit && h.Sign == direction)
    {
      hit(k, c, p, q, h);
    }
    p = q;
  }
}

/// Crossings of fanned face f by the ray whose orientation `direction` is
/// wanted: the nearest at or after tFrom, else the farthest before it.
template <typename Real, typename View>
FanCrossing<Real> CrossFan(const View& view, const WatertightRay<Real>& ray, FaceId f, int direction,
  Real tFrom, WalkCounters* counters)
{
  FanCrossing<Real> ahead, behind;
  ForEachFanCrossing<Real>(view, ray, f, direction, counters,
    [&](std::int64_t k, const WatertightVertex<Real>& c, const WatertightVertex<Real>& p,
      const WatertightVertex<Real>& q, const TriangleHit<Real>& h)
    {
      FanCrossing<Real>& slot = h.T >= tFrom ? ahead : behind;
      const bool better = h.T >= tFrom ? (!slot.Hit || h.T < slot.T) : (!slot.Hit || h.T > slot.T);
      if (better)
      {
        slot.Hit = true;
        slot.OnEdge = h.OnEdge;
        slot.T = h.T;
        slot.Vertex = k;
        // Woop et al.'s u, v, w weigh the vertex opposite their edge.
        const Real u = EdgeFunction(p, q), v = EdgeFunction(q, c), w = EdgeFunction(c, p);
        const Real det = u + v + w;
        slot.Weights[0] = u / det;
        slot.Weights[1] = v / det;
        slot.Weights[2] = w / det;
      }
    });
  return ahead.Hit ? ahead : behind;
}

/// Every crossing of fanned face f with orientation `direction`, appended
/// to ts: a ray can enter the mesh twice through one warped boundary face
/// (its fan folds), and CrossFan keeps one crossing only.
template <typename Real, typename View>
void FanCrossings(const View& view, const WatertightRay<Real>& ray, FaceId f, int direction,
  std::vector<Real>& ts, WalkCounters* counters)
{
  ForEachFanCrossing<Real>(view, ray, f, direction, counters,
    [&](std::int64_t, const WatertightVertex<Real>&, const WatertightVertex<Real>&,
      const WatertightVertex<Real>&, const TriangleHit<Real>& h) { ts.push_back(h.T); });
}

/// Whether the ray crosses planar face f with orientation `direction` (as
/// CrossFan), and where: the watertight test of the triangles (first
/// vertex, k, k + 1), whose signed hits sum to the polygon's winding number
/// about the crossing, so that a non-convex polygon is handled as well (a
/// triangle reversed by a reflex vertex subtracts what it covers outside).
/// Watertight along every polygon edge and with no tolerance to enter early
/// by: entries test planar faces so. t is the plane's crossing, not the
/// triangle's: coplanar faces then agree on it to the last bit, and a ray
/// through their shared vertex enters by the lowest face id in every
/// precision.
template <typename Real, typename View>
bool CrossPlanarFace(const View& view, const Vec3<Real>& o, const Vec3<Real>& v,
  const WatertightRay<Real>& ray, FaceId f, int direction, Real& t, WalkCounters* counters)
{
  const std::int64_t b = view.VertexBegin(f), e = view.VertexEnd(f);
  if (e - b < 3)
  {
    return false; // no polygon (a layout without it never asks)
  }
  const WatertightVertex<Real> a{ ray.Transform(view.VertexPoint(b)) };
  WatertightVertex<Real> p{ ray.Transform(view.VertexPoint(b + 1)) };
  int winding = 0;
  // The range of the vertices' t (z in the ray's frame), see below.
  Real zLo = std::min(a.P.z, p.P.z), zHi = std::max(a.P.z, p.P.z);
  for (std::int64_t k = b + 1; k + 1 < e; ++k)
  {
    const WatertightVertex<Real> q{ ray.Transform(view.VertexPoint(k + 1)) };
    zLo = std::min(zLo, q.P.z);
    zHi = std::max(zHi, q.P.z);
    const TriangleHit<Real> h = IntersectTriangle(a, p, q);
    if (counters)
    {
      ++counters->FanTests;
    }
    if (h.Hit)
    {
      winding += h.Sign;
    }
    p = q;
  }
  if (winding * direction <= 0)
  {
    return false;
  }
  const Vec4<Real> pl = view.PlaneTowards(f, Side::Front);
  const Real denom = glm::dot(Vec3<Real>(pl), v);
  if (denom == Real(0))
  {
    return false;
  }
  t = (pl.w - glm::dot(Vec3<Real>(pl), o)) / denom;
  // A ray in the face's plane within Tie (along a boundary edge) that
  // rounding put inside its triangles has a plane crossing anywhere along
  // it: there the crossing is kept within the range of the vertices' t,
  // where a point of the polygon lies. Only there: clamping every crossing
  // gave a squareBend ray through a boundary edge, at a steep angle, an
  // entry it has not (test_rays_through_boundary_edges; the cause was not
  // found).
  if (std::abs(denom) < WalkTolerances<Real>::Tie * glm::length(Vec3<Real>(pl)) * glm::length(v))
  {
    t = std::min(std::max(t, zLo), zHi);
  }
  return true;
}

/// The point scalar where a ray crosses fanned face f through the triangle
/// of `x`: barycentric on that triangle, the centre taking the mean of the
/// face's vertex values (exact for a field linear in space). `value(k)`
/// gives the scalar of vertex reference k.
template <typename Real, typename View, typename Value>
Real FanScalar(const View& view, FaceId f, const FanCrossing<Real>& x, Value&& value)
{
  const std::int64_t b = view.VertexBegin(f), e = view.VertexEnd(f);
  Real mean = 0;
  for (std::int64_t k = b; k < e; ++k)
  {
    mean += value(k);
  }
  mean /= static_cast<Real>(e - b);
  const std::int64_t k1 = x.Vertex + 1 < e ? x.Vertex + 1 : b;
  return x.Weights[0] * mean + x.Weights[1] * value(x.Vertex) + x.Weights[2] * value(k1);
}

/// The normal of boundary face f towards its cell, near its edge k: a
/// planar face's plane normal; a fanned face's (a GPU record keeps no
/// plane for it) that of the fan triangle (centre, k, k + 1), oriented as
/// FindEntries crosses it (unnormalized).
template <typename Real, typename View>
Vec3<Real> InwardNormalNear(const View& view, FaceId f, std::int64_t k)
{
  if (!view.IsFanned(f))
  {
    return Vec3<Real>(view.PlaneTowards(f, Side::Front));
  }
  const std::int64_t b = view.VertexBegin(f), e = view.VertexEnd(f);
  const Vec3<Real> c = view.FanCentre(f);
  const Vec3<Real> n = glm::cross(view.VertexPoint(k) - c, view.VertexPoint(k + 1 < e ? k + 1 : b) - c);
  return view.WindingAlongNormal(f) ? n : -n;
}

/// An entry of the ray into the mesh.
template <typename Real>
struct Entry
{
  Real T;
  FaceId Face;
};

/// Every boundary face the line enters the mesh through, sorted by (t, face).
template <typename Real, typename View>
void FindEntries(const View& view, const Vec3<Real>& o, const Vec3<Real>& v,
  std::vector<Entry<Real>>& entries, WalkCounters* counters)
{
  const WatertightRay<Real> ray(o, v);
  std::vector<Real> fanTs;
  view.QueryBoundary(o, v,
    [&](FaceId f)
    {
      // Boundary faces face their only cell: entering is along the plane
      // normal, so along the stored winding's normal when that runs along
      // the plane normal. Watertight tests of triangles, fanned faces' fans
      // and planar faces' triangles alike: a ray through an edge enters by
      // one of its two faces or both, never by neither.
      const int direction = view.WindingAlongNormal(f) ? 1 : -1;
      if (view.IsFanned(f))
      {
        fanTs.clear();
        FanCrossings(view, ray, f, direction, fanTs, counters);
        for (Real t : fanTs)
        {
          entries.push_back({ t, f });
        }
        return;
      }
      Real t = 0;
      if (CrossPlanarFace(view, o, v, ray, f, direction, t, counters))
      {
        entries.push_back({ t, f });
      }
    });
  std::sort(entries.begin(), entries.end(),
    [](const Entry<Real>& a, const Entry<Real>& b) { return a.T < b.T || (a.T == b.T && a.Face < b.Face); });
  // One entry per (t, face): two triangles of a fan report a ray through
  // their shared edge twice (the shader's enumeration sees it once).
  entries.erase(std::unique(entries.begin(), entries.end(),
                  [](const Entry<Real>& a, const Entry<Real>& b) { return a.T == b.T && a.Face == b.Face; }),
    entries.end());
}

/// A face of the current cell the ray could leave through.
template <typename Real>
struct Candidate
{
  FaceId Face;
  Side FaceSide; ///< the current cell's side of Face
  Real T;
  bool Fanned;
  /// A fan crossed exactly through an edge or vertex of its triangle.
  bool OnEdge = false;
};

/// The walk of one ray, state and rules (see the file comment).
template <typename Real, typename View>
class Walker
{
public:
  using V3 = Vec3<Real>;
  using Tol = WalkTolerances<Real>;

  Walker(const View& view, const V3& o, const V3& v, WalkCounters* counters)
    : S(view)
    , O(o)
    , V(v)
    , Ray(o, v)
    , Counters(counters)
  {
    Tolerance = Tol::Tie * (view.Diagonal() + glm::length(o)) / glm::length(v);
  }

  /// All runs from all entries, segments clipped to [tMin, tMax].
  TraceStatus Trace(Real tMin, Real tMax, std::vector<RaySegment>& out)
  {
    std::vector<Entry<Real>> entries;
    FindEntries(S, O, V, entries, Counters);
    Real tEnd = -std::numeric_limits<Real>::max();
    Real lastEntry = -std::numeric_limits<Real>::max();
    std::size_t next = 0;
    Entry<Real> reentry{ 0, NoFace }; // a run to begin at once (NearReentry)
    for (;;)
    {
      Entry<Real> e = reentry;
      const bool resumed = reentry.Face != NoFace;
      reentry.Face = NoFace;
      if (!resumed)
      {
        if (next == entries.size())
        {
          break;
        }
        e = entries[next++];
      }
      if (e.T > tMax)
      {
        break;
      }
      const bool inside = !resumed && e.T < tEnd - Tolerance;
      if (!resumed && (e.T <= lastEntry + Tolerance || (inside && !S.PartsOverlap())))
      {
        continue; // the same entry through a neighbouring face, or one the last walk covered
      }
      Real runEnd = e.T;
      SkipBoundaryUntil = inside ? -std::numeric_limits<Real>::max() : tEnd;
      CheckFirstSegment = !inside && e.T <= tEnd + Tolerance;
      // Inside the last walk (overlapping parts): only what lies past it.
      const TraceStatus st = Walk(e.Face, e.T, std::max(tMin, inside ? tEnd : tMin), tMax, runEnd, out);
      if (st != TraceStatus::Ok)
      {
        return st;
      }
      if (runEnd <= e.T + Tolerance)
      {
        continue; // the ray only touched the mesh there: the next entry at this t may enter it
      }
      lastEntry = e.T;
      tEnd = std::max(tEnd, runEnd);
      if (tEnd >= tMax)
      {
        break;
      }
      if (EndFace == NoFace && EndAtEdge && !Moved && !S.PartsOverlap())
      {
        // Left at an edge of the boundary, inside no boundary face: from
        // here on the ray is the one moved off the boundary there.
        V3 outward;
        if (OnMeshBoundaryEdge(O + runEnd * V, &outward) && glm::length(outward) > Real(0))
        {
          MoveBy(outward);
          RefindEntries(entries, next);
        }
      }
      if (EndFace != NoFace && !S.PartsOverlap())
      {
        reentry = { runEnd, NearReentry(EndFace, runEnd) };
        if (reentry.Face == NoFace && EndGrazing && !Moved)
        {
          // Left along a boundary face's plane: from here on the ray is the
          // one moved off it to its outside.
          MoveBy(-V3(S.PlaneTowards(EndFace, Side::Front))); // against the normal towards its cell
          RefindEntries(entries, next);
        }
      }
    }
    return TraceStatus::Ok;
  }

  /// The length within which a point lies on an edge of face f: twice
  /// FanNonPlanarity of its size (how far a face kept planar departs from
  /// its polygon) plus the Tie length.
  Real EdgeSlack(FaceId f) const
  {
    return Real(2 * FanNonPlanarity) * FaceSize<Real>(S, f) + Tolerance * glm::length(V);
  }

  /// The boundary face through which a run that left the mesh through
  /// boundary face x at t re-enters it at once, NoFace if none (see the
  /// file comment: re-entry at a concave boundary edge); the lowest id
  /// where several qualify.
  FaceId NearReentry(FaceId x, Real t) const
  {
    const V3 p = O + t * V;
    Real dx;
    const std::int64_t kx = NearestPolygonEdge(S, x, p, dx);
    if (dx > EdgeSlack(x))
    {
      return NoFace;
    }
    const V3 nx = InwardNormalNear<Real>(S, x, kx);
    FaceId best = NoFace;
    S.QueryPoint(p, EdgeSlack(x),
      [&](FaceId g)
      {
        if (g == x || (best != NoFace && g > best))
        {
          return;
        }
        Real dg;
        const std::int64_t kg = NearestPolygonEdge(S, g, p, dg);
        if (dg > EdgeSlack(g) || !(glm::dot(InwardNormalNear<Real>(S, g, kg), V) > Real(0)))
        {
          return;
        }
        const std::int64_t b = S.VertexBegin(g), e = S.VertexEnd(g);
        V3 mean(0);
        for (std::int64_t k = b; k < e; ++k)
        {
          mean += S.VertexPoint(k);
        }
        mean /= Real(e - b);
        if (glm::dot(nx, mean - p) < Real(0))
        {
          best = g;
        }
      });
    if (best != NoFace && Counters)
    {
      ++Counters->Reentries;
    }
    return best;
  }

  /// Moves the ray by a quarter of the Tie length along `direction` (off
  /// the boundary, see the file comment: MoveOff), once per ray.
  void MoveBy(const V3& direction)
  {
    O += Real(0.25) * Tolerance * glm::length(V) * glm::normalize(direction);
    Ray = WatertightRay<Real>(O, V);
    Moved = true;
  }

  /// The moved ray's entries, from the first after entries[next - 1] (the
  /// last one taken) on.
  void RefindEntries(std::vector<Entry<Real>>& entries, std::size_t& next) const
  {
    const Entry<Real> last = next > 0 ? entries[next - 1] : Entry<Real>{ -std::numeric_limits<Real>::max(), NoFace };
    entries.clear();
    FindEntries(S, O, V, entries, Counters);
    next = static_cast<std::size_t>(std::upper_bound(entries.begin(), entries.end(), last,
      [](const Entry<Real>& a, const Entry<Real>& b) { return a.T < b.T || (a.T == b.T && a.Face < b.Face); }) -
      entries.begin());
  }

  /// One run from a boundary entry; segments clipped to [tLow, tMax].
  TraceStatus Walk(FaceId startFace, Real tStart, Real tLow, Real tMax, Real& tEnd, std::vector<RaySegment>& out)
  {
    FaceId entryFace = startFace;
    Side entrySide = Side::Front;
    Real t = tStart;
    EndFace = NoFace;
    EndGrazing = false;
    EndAtEdge = false;
    FaceId zero[ZeroStepMemory];
    std::fill(zero, zero + ZeroStepMemory, NoFace);
    FaceId arrived = startFace; // the face by which t was last reached
    int zeroSteps = 0;
    bool bounced = false; // the last cell had no exit: the ray steps back
    // The face and side by which the previous cell was entered, and when:
    // where the cell stepped back into is only touched too, the ray steps
    // back once more through it.
    FaceId backFace = NoFace;
    Side backSide = Side::Front;
    Real backT = 0;
    // This cell was entered by an interior face that won a tie over a
    // boundary face (see the file comment).
    bool tieEntered = false;
    for (;;)
    {
      if (++Crossings > S.MaxCrossings())
      {
        return TraceStatus::StepBound;
      }
      if (Counters)
      {
        ++Counters->Crossings;
      }
      const bool steppedBack = bounced; // this cell was entered by stepping back
      // Lines 7-23 of figure 6: the candidates among the cell's faces.
      Candidates.clear();
      FaceId f = entryFace;
      Side side = entrySide;
      bool cellFanned = S.IsFanned(entryFace);
      for (int visits = 0;;)
      {
        S.Next(f, side);
        if (++visits > S.MaxLoop())
        {
          return TraceStatus::StepBound;
        }
        if (f == entryFace)
        {
          break;
        }
        cellFanned = cellFanned || S.IsFanned(f);
        Real s;
        bool onEdge;
        if (Exit(f, side, t - Tolerance, s, onEdge) && !(S.IsBoundary(f) && s <= SkipBoundaryUntil))
        {
          Candidates.push_back({ f, side, s, S.IsFanned(f), onEdge });
        }
      }
      SkipBoundaryUntil = -std::numeric_limits<Real>::max(); // the first cell only
      // A fan can fold: the ray may leave through a later triangle of the
      // fanned face it entered by (strictly later, so the walk advances).
      // (The shader skips this test where the last cell's test of the same
      // fan, from before t, saw no triangle crossed this way: the same
      // triangles give the same answer, none. Not a rule, a saving.)
      if (S.IsFanned(entryFace))
      {
        Real s;
        bool onEdge;
        if (Exit(entryFace, entrySide, t + Tolerance, s, onEdge) && s >= t + Tolerance)
        {
          Candidates.push_back({ entryFace, entrySide, s, true, onEdge });
        }
      }
      // Lines 24-34: the exit face.
      TieOverBoundary = false;
      const Candidate<Real>* exit = Candidates.empty() ? nullptr
        : S.CellIsNonConvex(entryFace, entrySide) ? NonConvexExit(t)
                                                  : ConvexExit(t, cellFanned, steppedBack);
      const FaceId chosen = exit != nullptr ? exit->Face : NoFace;
      const bool tieChosen = TieOverBoundary;
      // Entered by a tie over a boundary face: a segment outside the
      // cell's boundary means the ray only touches it; step back.
      if (tieEntered && exit != nullptr && exit->T > t + Tolerance &&
        exit->T - t > Real(Tol::StepBackSlack) * FaceSize<Real>(S, exit->Face) / glm::length(V) &&
        !InsideBoundary(entryFace, entrySide, O + Real(0.5) * (t + exit->T) * V, (exit->T - t) * glm::length(V)))
      {
        exit = nullptr;
      }
      tieEntered = false;
      const bool bounce = exit == nullptr;
      bounced = bounce;
      const bool firstChecked = CheckFirstSegment;
      CheckFirstSegment = false;
      // A run begun where the last one ended, at an edge: a first segment
      // outside the cell means the ray only touches the mesh here.
      if (firstChecked && !bounce && !S.CellIsNonConvex(entryFace, entrySide) && exit->T > t + Tolerance &&
        exit->T - t > Real(Tol::StepBackSlack) * FaceSize<Real>(S, exit->Face) / glm::length(V) &&
        !InsidePlanes(entryFace, entrySide, O + Real(0.5) * (t + exit->T) * V))
      {
        tEnd = t;
        return TraceStatus::Ok;
      }
      if (bounce)
      {
        // No face to leave by: the ray only touches this cell (passes a
        // vertex or an edge of it, which the exact fans tell apart from
        // its inside). Entered from outside, the ray just touched the mesh:
        // the run ends here. Else step back into the cell it came from at
        // the same t, where the face it came by is then remembered, so that
        // cell's next candidate is taken.
        if (Counters)
        {
          ++Counters->Bounces;
        }
        if (S.IsBoundary(entryFace))
        {
          tEnd = t;
          return TraceStatus::Ok;
        }
        if (steppedBack && OnMeshBoundaryEdge(O + t * V))
        {
          // The cell stepped back into has no exit either: the two only
          // touch the ray here. On an edge of the mesh's boundary the ray
          // leaves it there (stepping back and forth, it would move on only
          // by the zero-step nudges: in double, not before the crossing
          // bound). Elsewhere the nudges move it on (in float they do).
          if (Counters)
          {
            ++Counters->LeftAtBoundaryEdge;
          }
          EndAtEdge = true;
          tEnd = t;
          return TraceStatus::Ok;
        }
        Candidates.assign(1, { entryFace, entrySide, t, S.IsFanned(entryFace) });
        exit = &Candidates.front();
      }
      // Zero-length steps can cycle where warped faces leave slivers of
      // space: never cross a remembered face again at the same t (a later
      // crossing of it, through a folded fan, is no cycle).
      const bool remembered = std::find(zero, zero + ZeroStepMemory, exit->Face) != zero + ZeroStepMemory;
      bool retraced = false; // stepped back once more, out of a stuck cell
      if (!bounce && exit->T <= t + Tolerance && (remembered || exit->Face == arrived))
      {
        const Candidate<Real>* other = nullptr;
        for (const Candidate<Real>& c : Candidates)
        {
          if (std::find(zero, zero + ZeroStepMemory, c.Face) == zero + ZeroStepMemory && c.Face != arrived &&
            (other == nullptr || std::max(c.T, t) < std::max(other->T, t)))
          {
            other = &c;
          }
        }
        // Beside a fan, a plane ahead is the way on only where its polygon
        // holds the crossing (as ConvexExit's nearest): a ray in the plane of
        // a face kept planar crosses the others' planes far off their
        // polygons. (Tested on the nearest only, as the shader does: there
        // a test per candidate cost 0.1 % more of the flange's shader
        // instructions, docs/gpu.md.)
        Real miss;
        if (other != nullptr && cellFanned && !other->Fanned && other->T > t + Tolerance && !Holds(*other, t, miss))
        {
          other = nullptr;
        }
        if (other == nullptr && !remembered)
        {
          other = exit; // back across the face t was reached by: no other way on
        }
        if (other == nullptr)
        {
          // Stuck at a point: every face to leave by at this t was crossed
          // at it already. On an edge of the mesh's boundary (a ray through
          // a boundary vertex, where faces kept planar and a neighbouring fan
          // disagree by their warp) the ray leaves the mesh there.
          if (OnBoundaryEdge(entryFace, entrySide, O + t * V))
          {
            if (Counters)
            {
              ++Counters->LeftAtBoundaryEdge;
            }
            EndAtEdge = true;
            tEnd = t;
            return TraceStatus::Ok;
          }
          // Cells meet at an edge the ray runs along, and a cycle of zero
          // steps around it took this cell's every way on: step back into
          // the cell before, which may have another, through the face this
          // cell was entered by (where this cell was itself stepped back
          // into, the one the cell before it was entered by, at this t).
          const FaceId back = steppedBack ? backFace : entryFace;
          const Side backSideNow = steppedBack ? backSide : entrySide;
          if (back == NoFace || S.IsBoundary(back) || (steppedBack && backT < t - Tolerance))
          {
            return TraceStatus::NoExitFace;
          }
          Candidates.assign(1, { back, backSideNow, t, S.IsFanned(back) });
          other = &Candidates.front();
          bounced = true;
          if (steppedBack)
          {
            backFace = NoFace;
          }
          retraced = true;
        }
        exit = other;
      }
      // Stepped back into a cell that the ray, too, may only touch here: a
      // segment to an exit ahead must lie inside the cell's planes, unless
      // it is within StepBackSlack of the exit face's size (next to a
      // sliver face; its length still belongs to the chord).
      if (steppedBack && !bounce && !retraced && exit->T > t + Tolerance &&
        exit->T - t > Real(Tol::StepBackSlack) * FaceSize<Real>(S, exit->Face) / glm::length(V) &&
        !InsidePlanes(entryFace, entrySide, O + Real(0.5) * (t + exit->T) * V))
      {
        if (OnBoundaryEdge(entryFace, entrySide, O + t * V))
        {
          if (Counters)
          {
            ++Counters->LeftAtBoundaryEdge;
          }
          EndAtEdge = true;
          tEnd = t;
          return TraceStatus::Ok;
        }
        if (backFace == NoFace || S.IsBoundary(backFace) || backT < t - Tolerance)
        {
          return TraceStatus::NoExitFace;
        }
        // This cell too is only touched (a tie through an edge took the
        // wrong side of it): step back once more, through the face it was
        // entered by at this t, into the cell before it.
        Candidates.assign(1, { backFace, backSide, t, S.IsFanned(backFace) });
        exit = &Candidates.front();
        bounced = true;
        backFace = NoFace;
      }
      else if (!bounce && !retraced)
      {
        backFace = entryFace;
        backSide = entrySide;
        backT = t;
      }
      Real tExit = std::max(t, exit->T);
      if (tExit > t + Tolerance)
      {
        std::fill(zero, zero + ZeroStepMemory, NoFace);
        zeroSteps = 0;
        arrived = exit->Face;
      }
      else
      {
        std::copy_backward(zero, zero + ZeroStepMemory - 1, zero + ZeroStepMemory);
        zero[0] = exit->Face;
        if (Counters)
        {
          ++Counters->ZeroSteps;
        }
        // A cycle of three or more cells around a point: move on.
        if (++zeroSteps > ZeroStepNudgeAfter)
        {
          tExit += ZeroStepNudge * Tolerance;
          zeroSteps = 0;
          if (Counters)
          {
            ++Counters->Nudges;
          }
        }
      }
      const Real a = std::max(t, tLow), b = std::min(tExit, tMax);
      if (b > a)
      {
        out.push_back({ S.Cell(entryFace, entrySide), double(a), double(b), entryFace, exit->Face,
          double(t), double(tExit) });
      }
      // A planar exit crossed behind t: the ray runs in its plane (or
      // outside it), on the rounding's side of it.
      const bool grazing = !exit->Fanned && exit->T < t - Tolerance;
      t = tExit;
      tEnd = tExit;
      if (S.IsBoundary(exit->Face) || tExit >= tMax)
      {
        EndFace = S.IsBoundary(exit->Face) && tExit < tMax ? exit->Face : NoFace;
        EndGrazing = EndFace != NoFace && grazing;
        return TraceStatus::Ok;
      }
      tieEntered = tieChosen && !bounced && exit->Face == chosen;
      // Continue in the cell on the other side of the exit face.
      entryFace = exit->Face;
      entrySide = Opposite(exit->FaceSide);
    }
  }

  /// Whether x lies on an edge of a boundary face of the cell on side
  /// `side` of face `entry`: within twice FanNonPlanarity of the face's
  /// size (how far a face kept planar departs from its polygon) plus Tie.
  bool OnBoundaryEdge(FaceId entry, Side side, const V3& x) const
  {
    FaceId f = entry;
    Side s = side;
    for (int visits = 0; visits < S.MaxLoop(); ++visits)
    {
      if (S.IsBoundary(f) &&
        DistanceToPolygonEdges(S, f, x) <=
          Real(2 * FanNonPlanarity) * FaceSize<Real>(S, f) + Tolerance * glm::length(V))
      {
        return true;
      }
      S.Next(f, s);
      if (f == entry)
      {
        break;
      }
    }
    return false;
  }

  /// Whether x lies on an edge of any boundary face of the mesh, within
  /// that face's EdgeSlack (the faces near x from the BVH, whose boxes are
  /// padded by the largest slack: that of a face as large as the mesh).
  /// With `outward`, all such faces are visited, and it is the sum of their
  /// unit outward normals near x (a fan's: its triangle at the nearest
  /// polygon edge), which points off the boundary at a convex edge and at
  /// a concave one alike.
  bool OnMeshBoundaryEdge(const V3& x, V3* outward = nullptr) const
  {
    bool on = false;
    if (outward)
    {
      *outward = V3(0);
    }
    S.QueryPoint(x, Real(2 * FanNonPlanarity) * Real(S.Diagonal()) + Tolerance * glm::length(V),
      [&](FaceId g)
      {
        Real d;
        if (!on || outward)
        {
          const std::int64_t k = NearestPolygonEdge(S, g, x, d);
          if (d <= EdgeSlack(g))
          {
            on = true;
            if (outward)
            {
              *outward -= glm::normalize(InwardNormalNear<Real>(S, g, k));
            }
          }
        }
      });
    return on;
  }

  /// Whether x lies on the cell's side of the plane of each of its planar
  /// faces, within Tie (fanned faces are not tested: their planes are not
  /// their surfaces).
  bool InsidePlanes(FaceId entry, Side side, const V3& x) const
  {
    const Real slack = Tolerance * glm::length(V);
    FaceId f = entry;
    Side s = side;
    for (int visits = 0; visits < S.MaxLoop(); ++visits)
    {
      if (!S.IsFanned(f))
      {
        const Vec4<Real> pl = S.PlaneTowards(f, s);
        if (glm::dot(V3(pl), x) - pl.w < -slack)
        {
          return false;
        }
      }
      S.Next(f, s);
      if (f == entry)
      {
        break;
      }
    }
    return true;
  }

  /// Whether the ray can leave the cell on side `side` of face f, where,
  /// and whether through an edge or vertex of a fan's triangle. A fan only
  /// at or after tFrom: its crossings are exact, so one behind says that
  /// the ray left through it before, not that it leaves now (a plane is
  /// infinite, and its crossing behind is clamped to t as in figure 6).
  bool Exit(FaceId f, Side side, Real tFrom, Real& s, bool& onEdge) const
  {
    onEdge = false;
    if (S.IsFanned(f))
    {
      // Leaving the cell: against the normal towards it. The stored
      // winding's normal runs along the plane normal (towards the front
      // cell) or against it.
      const int towardsCell = (S.WindingAlongNormal(f) ? 1 : -1) * (side == Side::Front ? 1 : -1);
      const FanCrossing<Real> x = CrossFan(S, Ray, f, -towardsCell, tFrom, Counters);
      s = x.T;
      onEdge = x.OnEdge;
      return x.Hit && x.T >= tFrom;
    }
    const Vec4<Real> pl = S.PlaneTowards(f, side);
    const V3 n(pl);
    const Real denom = glm::dot(n, V);
    if (!(denom < Real(0)))
    {
      return false;
    }
    s = (pl.w - glm::dot(n, O)) / denom;
    return true;
  }

  /// Distance by which candidate c's polygon misses x (0 when it holds it;
  /// a fanned candidate's triangle holds its own crossing).
  Real Miss(const Candidate<Real>& c, const V3& x) const
  {
    if (c.Fanned)
    {
      return Real(0);
    }
    return DistanceOutsidePolygon(S, c.Face, V3(S.PlaneTowards(c.Face, Side::Front)), x);
  }

  /// Whether candidate c's polygon holds its own crossing, within
  /// PolygonMiss of its size plus the Tie length (the ray's own position is
  /// uncertain by that much: in float, a ray 2 diagonals long misses a
  /// small face's vertex by 2e-5 of the face), a fanned candidate's
  /// triangle always does; and by how much it misses, relative to its size.
  bool Holds(const Candidate<Real>& c, Real t, Real& miss) const
  {
    const Real size = std::max(FaceSize<Real>(S, c.Face), std::numeric_limits<Real>::min());
    miss = c.Fanned ? Real(0) : Miss(c, O + std::max(t, c.T) * V) / size;
    return miss <= Tol::PolygonMiss + Tolerance * glm::length(V) / size;
  }

  /// Figure 6: the nearest plane; near-ties decided by the polygons. In a
  /// cell with a fanned face, nullptr where no candidate holds its crossing
  /// (the ray only touches the cell), unless `stepBack`: the ray came back
  /// into this cell from one it only touched, so it is inside, and the
  /// nearest candidate is the exit (else it would step back and forth).
  const Candidate<Real>* ConvexExit(Real t, bool cellFanned, bool stepBack)
  {
    // The nearest candidate and the next nearest: a tie is the second
    // within Tie of the first (the shader's one pass over the cell).
    Real minT = std::numeric_limits<Real>::max(), secondT = minT;
    const Candidate<Real>* nearest = nullptr;
    for (const Candidate<Real>& c : Candidates)
    {
      if (c.T < minT)
      {
        secondT = minT;
        minT = c.T;
        nearest = &c;
      }
      else if (c.T < secondT)
      {
        secondT = c.T;
      }
    }
    const bool tie = secondT <= minT + Tolerance;
    // A ray exactly through a vertex or an edge of a fan's triangle, at the
    // current t, may only touch the cell's boundary there: where a fan is
    // crossed cleanly further on, the ray is inside this convex cell until
    // then (a line meets a convex cell's fans twice at most), so that
    // crossing is the exit. (A plane crossed further on proves nothing: it
    // is infinite.)
    if (nearest->OnEdge && nearest->T <= t + Tolerance)
    {
      const Candidate<Real>* clean = nullptr;
      for (const Candidate<Real>& c : Candidates)
      {
        if (c.Fanned && !c.OnEdge && c.T > t + Tolerance && (clean == nullptr || c.T < clean->T))
        {
          clean = &c;
        }
      }
      if (clean)
      {
        return clean;
      }
    }
    if (!tie && (!cellFanned || nearest->Fanned))
    {
      return nearest; // the common case: one nearest plane
    }
    Real miss;
    if (!tie)
    {
      // The nearest plane is the exit of a convex cell of planes only. Beside
      // a fan, whose triangles stand off its plane, a planar face's plane
      // can be crossed first outside its polygon: then the nearest candidate
      // whose polygon holds its crossing (a fan's always does) is the exit;
      // if none does, the ray does not pass through the cell.
      if (Holds(*nearest, t, miss))
      {
        return nearest;
      }
      const Candidate<Real>* holder = nullptr;
      for (const Candidate<Real>& c : Candidates)
      {
        if ((holder == nullptr || c.T < holder->T) && Holds(c, t, miss))
        {
          holder = &c;
        }
      }
      // Stepped back into the cell, the nearest candidate is the exit,
      // unless the ray lies on an edge of the mesh's boundary: then it only
      // touches this cell too (it runs along the edge, in the plane of a
      // face kept planar), and the run ends there (Walk).
      return holder != nullptr ? holder : stepBack && !OnMeshBoundaryEdge(O + t * V) ? nearest : nullptr;
    }
    // Ties: the polygon that holds its crossing (coplanar faces at a hanging
    // node); among those that all hold it (a shared edge), an interior face:
    // wrongly stepping into a neighbour costs a zero-length segment, wrongly
    // leaving the mesh loses the rest of the ray; then the nearest. Failing
    // all, the candidate that misses least.
    const Candidate<Real>* best = nullptr;
    bool bestHolds = false, bestInterior = false;
    Real bestMiss = std::numeric_limits<Real>::max();
    bool boundaryHolds = false;
    for (const Candidate<Real>& c : Candidates)
    {
      if (c.T > minT + Tolerance)
      {
        continue;
      }
      const bool holds = Holds(c, t, miss);
      const bool interior = !S.IsBoundary(c.Face);
      boundaryHolds = boundaryHolds || (holds && !interior);
      const bool better = best == nullptr || (holds != bestHolds ? holds
          : holds ? (interior != bestInterior ? interior : c.T < best->T)
                  : (miss != bestMiss ? miss < bestMiss : c.T < best->T));
      if (better)
      {
        best = &c;
        bestHolds = holds;
        bestInterior = interior;
        bestMiss = miss;
      }
    }
    TieOverBoundary = best != nullptr && bestHolds && bestInterior && boundaryHolds;
    return best;
  }

  /// Whether x lies on the cell's side of each of its boundary faces with
  /// an edge within `radius` of x, within InsideBoundary: a planar face's
  /// plane; a fanned face's triangle at its polygon edge nearest x.
  bool InsideBoundary(FaceId entry, Side side, const V3& x, Real radius) const
  {
    const Real slack = Real(Tol::InsideBoundary) * (S.Diagonal() + glm::length(O));
    FaceId f = entry;
    Side s = side;
    for (int visits = 0; visits < S.MaxLoop(); ++visits)
    {
      if (S.IsBoundary(f))
      {
        Real d;
        const std::int64_t k = NearestPolygonEdge(S, f, x, d);
        if (d > radius)
        {
          S.Next(f, s);
          if (f == entry)
          {
            break;
          }
          continue;
        }
        const V3 n = glm::normalize(InwardNormalNear<Real>(S, f, k)); // boundary faces face their cell
        const Real h = S.IsFanned(f) ? glm::dot(n, x - S.VertexPoint(k))
                                     : glm::dot(n, x) - S.PlaneTowards(f, Side::Front).w;
        if (h < -slack)
        {
          return false;
        }
      }
      S.Next(f, s);
      if (f == entry)
      {
        break;
      }
    }
    return true;
  }

  /// A plane crossing is a face crossing only in a convex cell: here the
  /// exit is the nearest crossing ahead whose polygon holds the hit point.
  const Candidate<Real>* NonConvexExit(Real t) const
  {
    const Real vlen = glm::length(V);
    const Candidate<Real>* best = nullptr;
    const Candidate<Real>* closest = nullptr; // smallest relative miss of its polygon
    Real closestMiss = std::numeric_limits<Real>::max();
    const Candidate<Real>* nearest = nullptr;
    for (const Candidate<Real>& c : Candidates)
    {
      nearest = nearest == nullptr || c.T < nearest->T ? &c : nearest;
      const Real size = FaceSize<Real>(S, c.Face);
      if (c.T < t - Tolerance - Tol::NonConvexBehind * size / vlen)
      {
        continue;
      }
      const Real miss = Miss(c, O + std::max(t, c.T) * V) / std::max(size, std::numeric_limits<Real>::min());
      const bool holds =
        miss <= Tol::PolygonMiss + Tolerance * vlen / std::max(size, std::numeric_limits<Real>::min());
      if (holds && c.T >= t - Tolerance && (best == nullptr || c.T < best->T))
      {
        best = &c;
      }
      if (closest == nullptr || miss < closestMiss || (miss == closestMiss && c.T < closest->T))
      {
        closest = &c;
        closestMiss = miss;
      }
    }
    // No polygon holds its hit point ahead (rays along faces, corners): the
    // face the ray comes closest to crossing.
    return best ? best : (closest ? closest : nearest);
  }

private:
  const View& S;
  V3 O, V;
  WatertightRay<Real> Ray;
  WalkCounters* Counters;
  Real Tolerance = 0;
  /// In a run's first cell, boundary faces crossed at or before this t
  /// (the end of the last run) are not exits: in float a ray that leaves
  /// the mesh and re-enters it within Tie would take its last exit again.
  Real SkipBoundaryUntil = -std::numeric_limits<Real>::max();
  /// The run begins within Tie of the last run's end: its first segment
  /// must lie inside its cell (see the file comment).
  bool CheckFirstSegment = false;
  /// ConvexExit's last choice was an interior face that won a tie over a
  /// boundary face holding the point too.
  bool TieOverBoundary = false;
  /// The boundary face the last run left the mesh through (NoFace where it
  /// ended otherwise).
  FaceId EndFace = NoFace;
  /// The last run left through EndFace along its plane (MoveOff).
  bool EndGrazing = false;
  /// The last run ended at an edge of the boundary, inside no boundary face
  /// (MoveOff).
  bool EndAtEdge = false;
  /// The ray was moved off the boundary (MoveBy; once at most).
  bool Moved = false;
  std::int64_t Crossings = 0;
  std::vector<Candidate<Real>> Candidates;
};

} // namespace walk

} // namespace facelinked

#endif
