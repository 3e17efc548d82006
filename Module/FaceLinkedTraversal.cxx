// FaceLinkedTraversal.cxx: the double-precision view of the structure for
// the walk of FaceLinkedWalk.h, the boundary BVH, and the overlap check.
#include "FaceLinkedTraversal.h"

#include "BoundaryBVH.h"
#include "Parallel.h"
#include "PolygonGeometry.h"
#include "Watertight.h"

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace facelinked
{

const char* TraceStatusString(TraceStatus s)
{
  switch (s)
  {
    case TraceStatus::Ok:
      return "ok";
    case TraceStatus::InvalidRay:
      return "invalid ray (zero or non-finite direction, or non-finite origin)";
    case TraceStatus::NoExitFace:
      return "a cell has no face the ray can leave through";
    case TraceStatus::StepBound:
      return "step bound reached (the walk did not terminate)";
  }
  return "unknown";
}

/// The structure as the walk reads it, in double (FaceLinkedWalk.h lists
/// what a view provides; FaceLinkedFloatTracer's view is its float twin).
class FaceLinkedTracer::View
{
public:
  View(const FaceLinkedTracer& t)
    : T(t)
    , S(t.S)
  {
  }
  double Diagonal() const { return T.Diag; }
  std::int64_t MaxCrossings() const { return T.MaxSteps; }
  int MaxLoop() const { return static_cast<int>(T.MaxLoop); }
  bool PartsOverlap() const { return S.PartsOverlap; }
  void Next(FaceId& f, Side& s) const { S.Next(f, s); }
  bool IsBoundary(FaceId f) const { return S.IsBoundary(f); }
  bool CellIsNonConvex(FaceId f, Side s) const { return S.CellIsNonConvex(f, s); }
  bool IsFanned(FaceId f) const { return (S.Flags[f] & Fanned) != 0; }
  bool WindingAlongNormal(FaceId f) const { return (S.Flags[f] & facelinked::WindingAlongNormal) != 0; }
  glm::dvec4 PlaneTowards(FaceId f, Side s) const { return S.PlaneTowards(f, s); }
  std::int64_t VertexBegin(FaceId f) const { return S.VertexOffsets[f]; }
  std::int64_t VertexEnd(FaceId f) const { return S.VertexOffsets[f + 1]; }
  glm::dvec3 VertexPoint(std::int64_t k) const { return T.LocalPoints[static_cast<std::size_t>(S.VertexIds[k])]; }
  glm::dvec3 FanCentre(FaceId f) const { return T.FanCentre(f); }
  std::int64_t Cell(FaceId f, Side s) const { return S.Cell(f, s); }
  template <typename Visit>
  void QueryBoundary(const glm::dvec3& o, const glm::dvec3& v, Visit&& visit) const
  {
    T.BVH->Query(o, v, visit);
  }
  template <typename Visit>
  void QueryPoint(const glm::dvec3& x, double r, Visit&& visit) const
  {
    T.BVH->QueryPoint(x, r, visit);
  }

private:
  const FaceLinkedTracer& T;
  const FaceLinkedStructure& S;
};

FaceLinkedTracer::FaceLinkedTracer(
  const FaceLinkedStructure& s, const double* points, std::int64_t numPoints)
  : S(s)
  , BVH(std::make_unique<BoundaryBVH>())
{
  LocalPoints.resize(static_cast<std::size_t>(numPoints));
  for (std::int64_t i = 0; i < numPoints; ++i)
  {
    LocalPoints[i] = glm::dvec3(points[3 * i], points[3 * i + 1], points[3 * i + 2]) - s.Origin;
  }
  std::vector<glm::dvec3> lo, hi;
  std::vector<FaceId> boundary;
  glm::dvec3 gl(std::numeric_limits<double>::max()), gh(-std::numeric_limits<double>::max());
  for (FaceId f = 0; f < s.NumberOfFaces(); ++f)
  {
    glm::dvec3 fl(std::numeric_limits<double>::max()), fh(-std::numeric_limits<double>::max());
    for (std::int64_t k = s.VertexOffsets[f]; k < s.VertexOffsets[f + 1]; ++k)
    {
      const glm::dvec3& p = LocalPoints[s.VertexIds[k]];
      fl = glm::min(fl, p);
      fh = glm::max(fh, p);
    }
    gl = glm::min(gl, fl);
    gh = glm::max(gh, fh);
    if (s.IsBoundary(f))
    {
      boundary.push_back(f);
      lo.push_back(fl);
      hi.push_back(fh);
    }
  }
  Diag = s.NumberOfFaces() ? glm::length(gh - gl) : 0.0;
  BVH->Build(lo, hi);
  // Map BVH indices back to face ids once, so queries hand out face ids.
  for (auto& f : BVH->Faces)
  {
    f = boundary[f];
  }
  // A line crosses each face at most once or twice (a fan), so a walk that
  // crosses more than twice as many faces as the mesh has is cycling.
  // Counting crossings, not face visits, keeps a ray that enters one
  // non-convex cell many times (a comb) within the bound.
  MaxSteps = 2 * static_cast<std::int64_t>(s.NumberOfFaces()) + 64;
  // The longest cell loop bounds the inner loop (validated structures
  // always close their loops; this guards against corrupt ones).
  std::unordered_map<std::int64_t, std::int64_t> facesOf;
  for (FaceId f = 0; f < s.NumberOfFaces(); ++f)
  {
    MaxLoop = std::max(MaxLoop, ++facesOf[s.FrontCell[f]]);
    if (s.BackCell[f] != NoCell)
    {
      MaxLoop = std::max(MaxLoop, ++facesOf[s.BackCell[f]]);
    }
  }
  TheView = std::make_unique<View>(*this);
}

FaceLinkedTracer::~FaceLinkedTracer() = default;

void FaceLinkedTracer::BVHArrays(std::vector<double>& nodes, std::vector<FaceId>& faces) const
{
  nodes.clear();
  for (const BoundaryBVH::Node& n : BVH->Nodes)
  {
    nodes.insert(nodes.end(), { n.Lo.x, n.Lo.y, n.Lo.z, static_cast<double>(n.First), n.Hi.x,
                                n.Hi.y, n.Hi.z, static_cast<double>(n.Count) });
  }
  faces = BVH->Faces;
}

void FaceLinkedTracer::FacePolygon(FaceId f, std::vector<glm::dvec3>& poly) const
{
  for (std::int64_t k = S.VertexOffsets[f]; k < S.VertexOffsets[f + 1]; ++k)
  {
    poly.push_back(LocalPoints[S.VertexIds[k]]);
  }
}

glm::dvec3 FaceLinkedTracer::FanCentre(FaceId f) const
{
  glm::dvec3 c(0.0);
  const std::int64_t b = S.VertexOffsets[f], e = S.VertexOffsets[f + 1];
  for (std::int64_t k = b; k < e; ++k)
  {
    c += LocalPoints[S.VertexIds[k]];
  }
  return c / static_cast<double>(e - b);
}

double FaceLinkedTracer::FanValue(FaceId f, const glm::dvec3& o, const glm::dvec3& dir, double tFace,
  const std::vector<double>& values) const
{
  const WatertightRay<double> ray(o, dir);
  const double tol = WalkTolerances<double>::Tie * (Diag + glm::length(o)) / glm::length(dir);
  const auto up = walk::CrossFan(*TheView, ray, f, 1, tFace - tol, nullptr);
  const auto down = walk::CrossFan(*TheView, ray, f, -1, tFace - tol, nullptr);
  const auto& x = !down.Hit || (up.Hit && std::abs(up.T - tFace) <= std::abs(down.T - tFace)) ? up : down;
  return walk::FanScalar<double>(*TheView, f, x,
    [&](std::int64_t k) { return values[static_cast<std::size_t>(S.VertexIds[k])]; });
}

TraceStatus FaceLinkedTracer::Trace(const glm::dvec3& originWorld, const glm::dvec3& v,
  double tMin, double tMax, std::vector<RaySegment>& out, WalkCounters* counters) const
{
  const double vlen = glm::length(v);
  if (!(vlen > 0.0) || !std::isfinite(vlen) || !std::isfinite(originWorld.x) ||
    !std::isfinite(originWorld.y) || !std::isfinite(originWorld.z) || std::isnan(tMin) ||
    std::isnan(tMax))
  {
    return TraceStatus::InvalidRay;
  }
  walk::Walker<double, View> walker(*TheView, originWorld - S.Origin, v, counters);
  return walker.Trace(tMin, tMax, out);
}

int FaceLinkedTracer::BoundaryWinding(const glm::dvec3& p, const glm::dvec3& d) const
{
  const WatertightRay<double> ray(p, d);
  int winding = 0;
  bool ambiguous = false;
  std::vector<WatertightVertex<double>> verts;
  BVH->Query(p, d,
    [&](FaceId f)
    {
      if (ambiguous)
      {
        return;
      }
      // The face as a fan around its vertex average, in its stored winding;
      // inward = +1 when that winding's normal points into the mesh.
      const int inward = (S.Flags[f] & WindingAlongNormal) ? 1 : -1;
      const WatertightVertex<double> c{ ray.Transform(FanCentre(f)), true };
      verts.clear();
      for (std::int64_t k = S.VertexOffsets[f]; k < S.VertexOffsets[f + 1]; ++k)
      {
        verts.push_back({ ray.Transform(LocalPoints[S.VertexIds[k]]) });
      }
      for (std::size_t i = 0; i < verts.size(); ++i)
      {
        const TriangleHit<double> h = IntersectTriangle(c, verts[i], verts[(i + 1) % verts.size()]);
        if (!h.Hit || h.T < 0.0)
        {
          continue;
        }
        if (h.OnEdge || h.T == 0.0)
        {
          ambiguous = true;
          return;
        }
        // Entering the mesh (along the inward normal) counts -1, leaving +1:
        // the sum over t > 0 is the winding number at p.
        winding -= h.Sign * inward;
      }
    });
  return ambiguous ? INT_MIN : winding;
}

std::int64_t FaceLinkedTracer::CellAt(const glm::dvec3& p, const glm::dvec3& d, std::int64_t besides) const
{
  std::vector<walk::Entry<double>> entries;
  walk::FindEntries(*TheView, p, d, entries, nullptr);
  std::vector<RaySegment> segs;
  for (const walk::Entry<double>& e : entries)
  {
    if (e.T > 0.0)
    {
      break;
    }
    segs.clear();
    double tEnd = e.T;
    walk::Walker<double, View> walker(*TheView, p, d, nullptr);
    if (walker.Walk(e.Face, e.T, e.T, 0.0, tEnd, segs) != TraceStatus::Ok || tEnd < 0.0)
    {
      continue;
    }
    for (const RaySegment& s : segs)
    {
      if (s.TEnter <= 0.0 && s.TExit >= 0.0 && s.Cell != besides)
      {
        return s.Cell;
      }
    }
  }
  return NoCell;
}

std::vector<CellOverlap> FaceLinkedTracer::FindOverlappingCells(std::int64_t& count, std::size_t maxReports) const
{
  // Directions on a golden-angle spiral: fixed, spread, none axis-aligned.
  std::vector<glm::dvec3> dirs;
  for (int i = 0; i < 12; ++i)
  {
    const double z = 1.0 - (2.0 * i + 1.0) / 12.0;
    const double r = std::sqrt(1.0 - z * z), a = 2.399963229728653 * i + 0.3;
    dirs.emplace_back(r * std::cos(a), r * std::sin(a), z);
  }
  const std::vector<FaceId>& boundary = BVH->Faces;
  const std::int64_t n = static_cast<std::int64_t>(boundary.size());
  // Just inside boundary face f, on its cell's side.
  auto inside = [&](FaceId f)
  {
    std::vector<glm::dvec3> poly;
    FacePolygon(f, poly);
    return FanCentre(f) + 1e-4 * PolygonDiameter(poly.data(), poly.size()) * glm::dvec3(S.Planes[f]);
  };
  std::vector<std::uint8_t> covered(boundary.size(), 0);
  ParallelChunks(n, NumberOfChunks(n, 256),
    [&](int, std::int64_t begin, std::int64_t end)
    {
      for (std::int64_t i = begin; i < end; ++i)
      {
        const glm::dvec3 p = inside(boundary[i]);
        int agree = 0;
        for (std::size_t k = 0; k < dirs.size() && agree < 2; ++k)
        {
          const int w = BoundaryWinding(p, dirs[k]);
          if (w == INT_MIN)
          {
            continue; // ambiguous: another direction
          }
          if (w < 2)
          {
            break;
          }
          ++agree;
        }
        covered[i] = agree >= 2;
      }
    });
  std::vector<std::int64_t> cells;
  for (std::int64_t i = 0; i < n; ++i)
  {
    if (covered[i])
    {
      cells.push_back(S.FrontCell[boundary[i]]);
    }
  }
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  count = static_cast<std::int64_t>(cells.size());
  std::vector<CellOverlap> out;
  for (std::int64_t i = 0; i < n && out.size() < maxReports; ++i)
  {
    const FaceId f = boundary[i];
    if (!covered[i] || std::any_of(out.begin(), out.end(),
                         [&](const CellOverlap& o) { return o.Cell == S.FrontCell[f]; }))
    {
      continue;
    }
    out.push_back({ S.FrontCell[f], f, CellAt(inside(f), dirs[0], S.FrontCell[f]) });
  }
  return out;
}

} // namespace facelinked
