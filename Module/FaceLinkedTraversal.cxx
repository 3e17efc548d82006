// FaceLinkedTraversal.cxx: figure 6 of the paper on the CPU, plus the
// boundary-face BVH that finds every entry of a ray into a non-convex mesh.
#include "FaceLinkedTraversal.h"

#include "Parallel.h"
#include "PolygonGeometry.h"
#include "Watertight.h"

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>
#include <numeric>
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

// Bounding volume hierarchy over the boundary faces, in the local frame.
// Median split on the longest axis of the face centroids; leaves of <= 4.
class BoundaryBVH
{
public:
  struct Node
  {
    glm::dvec3 Lo, Hi;
    std::uint32_t First, Count; // leaf: range in Faces; inner: Count = 0, First = right child
  };
  std::vector<Node> Nodes;
  std::vector<FaceId> Faces;

  void Build(const std::vector<glm::dvec3>& lo, const std::vector<glm::dvec3>& hi)
  {
    Faces.resize(lo.size());
    std::iota(Faces.begin(), Faces.end(), 0u);
    Nodes.clear();
    if (!Faces.empty())
    {
      Nodes.reserve(2 * Faces.size());
      BuildRange(lo, hi, 0, static_cast<std::uint32_t>(Faces.size()));
    }
  }

  // Calls visit(index into the build arrays) for every face whose box the
  // ray o + t v, t in R, crosses.
  template <typename Visit>
  void Query(const glm::dvec3& o, const glm::dvec3& v, Visit&& visit) const
  {
    if (Nodes.empty())
    {
      return;
    }
    glm::dvec3 inv;
    for (int k = 0; k < 3; ++k)
    {
      inv[k] = v[k] != 0.0 ? 1.0 / v[k] : std::numeric_limits<double>::infinity();
    }
    std::uint32_t stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0)
    {
      const Node& n = Nodes[stack[--top]];
      if (!HitsBox(n, o, v, inv))
      {
        continue;
      }
      if (n.Count > 0)
      {
        for (std::uint32_t i = n.First; i < n.First + n.Count; ++i)
        {
          visit(Faces[i]);
        }
      }
      else if (top + 2 <= 128)
      {
        const std::uint32_t self = static_cast<std::uint32_t>(&n - Nodes.data());
        stack[top++] = self + 1;
        stack[top++] = n.First;
      }
    }
  }

private:
  static bool HitsBox(const Node& n, const glm::dvec3& o, const glm::dvec3& v, const glm::dvec3& inv)
  {
    // A whole line (t unbounded): entries behind the origin matter when the
    // camera is inside the mesh. Boxes are padded so that faces lying in an
    // axis plane are not lost to rounding.
    double t0 = -std::numeric_limits<double>::infinity();
    double t1 = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 3; ++k)
    {
      const double pad = 1e-9 * (n.Hi[k] - n.Lo[k]) + 1e-300;
      if (v[k] == 0.0)
      {
        if (o[k] < n.Lo[k] - pad || o[k] > n.Hi[k] + pad)
        {
          return false;
        }
        continue;
      }
      double a = (n.Lo[k] - pad - o[k]) * inv[k];
      double b = (n.Hi[k] + pad - o[k]) * inv[k];
      if (a > b)
      {
        std::swap(a, b);
      }
      t0 = std::max(t0, a);
      t1 = std::min(t1, b);
      if (t0 > t1)
      {
        return false;
      }
    }
    return true;
  }

  std::uint32_t BuildRange(const std::vector<glm::dvec3>& lo, const std::vector<glm::dvec3>& hi,
    std::uint32_t first, std::uint32_t count)
  {
    const std::uint32_t index = static_cast<std::uint32_t>(Nodes.size());
    Nodes.push_back({});
    glm::dvec3 bl(std::numeric_limits<double>::max()), bh(-std::numeric_limits<double>::max());
    glm::dvec3 cl = bl, ch = bh;
    for (std::uint32_t i = first; i < first + count; ++i)
    {
      const FaceId f = Faces[i];
      bl = glm::min(bl, lo[f]);
      bh = glm::max(bh, hi[f]);
      const glm::dvec3 c = 0.5 * (lo[f] + hi[f]);
      cl = glm::min(cl, c);
      ch = glm::max(ch, c);
    }
    Nodes[index].Lo = bl;
    Nodes[index].Hi = bh;
    if (count <= 4)
    {
      Nodes[index].First = first;
      Nodes[index].Count = count;
      return index;
    }
    const glm::dvec3 ext = ch - cl;
    const int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
    const std::uint32_t mid = first + count / 2;
    std::nth_element(Faces.begin() + first, Faces.begin() + mid, Faces.begin() + first + count,
      [&](FaceId a, FaceId b) { return lo[a][axis] + hi[a][axis] < lo[b][axis] + hi[b][axis]; });
    BuildRange(lo, hi, first, mid - first); // left child is index + 1
    const std::uint32_t right = BuildRange(lo, hi, mid, first + count - mid);
    Nodes[index].First = right;
    Nodes[index].Count = 0;
    return index;
  }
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
  // A line crosses each (planar) face at most once, so a walk that crosses
  // more than twice as many faces as the mesh has is cycling. Counting
  // crossings, not face visits, keeps a ray that enters one non-convex cell
  // many times (a comb) within the bound.
  MaxCrossings = 2 * static_cast<std::int64_t>(s.NumberOfFaces()) + 64;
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
      verts.clear();
      glm::dvec3 centre(0.0), newell(0.0);
      const std::int64_t vb = S.VertexOffsets[f], ve = S.VertexOffsets[f + 1];
      for (std::int64_t k = vb; k < ve; ++k)
      {
        centre += LocalPoints[S.VertexIds[k]];
      }
      centre /= static_cast<double>(ve - vb);
      std::vector<glm::dvec3> poly;
      FacePolygon(f, poly);
      const int inward = glm::dot(NewellNormal(poly.data(), poly.size()), glm::dvec3(S.Planes[f])) > 0 ? 1 : -1;
      const WatertightVertex<double> c{ ray.Transform(centre), -1 };
      for (std::int64_t k = vb; k < ve; ++k)
      {
        verts.push_back({ ray.Transform(LocalPoints[S.VertexIds[k]]), S.VertexIds[k] });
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
  std::vector<Entry> entries;
  FindEntries(p, d, entries);
  std::vector<RaySegment> segs;
  for (const Entry& e : entries)
  {
    if (e.T > 0.0)
    {
      break;
    }
    segs.clear();
    std::int64_t steps = 0;
    double tEnd = e.T;
    const double tol = 1e-10 * (Diag + glm::length(p)) / glm::length(d);
    if (Walk(p, d, e.Face, e.T, e.T, 0.0, tol, steps, tEnd, segs) != TraceStatus::Ok || tEnd < 0.0)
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
  std::vector<std::uint8_t> covered(boundary.size(), 0);
  ParallelChunks(n, NumberOfChunks(n, 256),
    [&](int, std::int64_t begin, std::int64_t end)
    {
      std::vector<glm::dvec3> poly;
      for (std::int64_t i = begin; i < end; ++i)
      {
        const FaceId f = boundary[i];
        poly.clear();
        FacePolygon(f, poly);
        glm::dvec3 centre(0.0);
        for (const auto& q : poly)
        {
          centre += q;
        }
        centre /= static_cast<double>(poly.size());
        // Just inside the face, on its cell's side.
        const glm::dvec3 p = centre + 1e-4 * PolygonDiameter(poly.data(), poly.size()) * glm::dvec3(S.Planes[f]);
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
  std::vector<CellOverlap> out;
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
  for (std::int64_t i = 0; i < n && out.size() < maxReports; ++i)
  {
    const FaceId f = boundary[i];
    if (!covered[i] || std::any_of(out.begin(), out.end(),
                         [&](const CellOverlap& o) { return o.Cell == S.FrontCell[f]; }))
    {
      continue;
    }
    std::vector<glm::dvec3> poly;
    FacePolygon(f, poly);
    glm::dvec3 centre(0.0);
    for (const auto& q : poly)
    {
      centre += q;
    }
    centre /= static_cast<double>(poly.size());
    const glm::dvec3 p = centre + 1e-4 * PolygonDiameter(poly.data(), poly.size()) * glm::dvec3(S.Planes[f]);
    out.push_back({ S.FrontCell[f], f, CellAt(p, dirs[0], S.FrontCell[f]) });
  }
  return out;
}

void FaceLinkedTracer::FacePolygon(FaceId f, std::vector<glm::dvec3>& poly) const
{
  for (std::int64_t k = S.VertexOffsets[f]; k < S.VertexOffsets[f + 1]; ++k)
  {
    poly.push_back(LocalPoints[S.VertexIds[k]]);
  }
}

void FaceLinkedTracer::FindEntries(
  const glm::dvec3& o, const glm::dvec3& v, std::vector<Entry>& entries) const
{
  std::vector<glm::dvec3> poly;
  BVH->Query(o, v,
    [&](FaceId f)
    {
      // Boundary faces face their only cell, so a ray enters through one
      // exactly when it runs along the plane normal.
      const glm::dvec3 n(S.Planes[f]);
      const double denom = glm::dot(n, v);
      if (!(denom > 0.0))
      {
        return;
      }
      const double t = (S.Planes[f].w - glm::dot(n, o)) / denom;
      poly.clear();
      FacePolygon(f, poly);
      const double size = PolygonDiameter(poly.data(), poly.size());
      if (DistanceOutsidePolygon(o + t * v, poly.data(), poly.size(), n) <= 1e-9 * size)
      {
        entries.push_back({ t, f });
      }
    });
  std::sort(entries.begin(), entries.end(),
    [](const Entry& a, const Entry& b) { return a.T < b.T || (a.T == b.T && a.Face < b.Face); });
}

TraceStatus FaceLinkedTracer::Trace(const glm::dvec3& originWorld, const glm::dvec3& v,
  double tMin, double tMax, std::vector<RaySegment>& out) const
{
  const double vlen = glm::length(v);
  if (!(vlen > 0.0) || !std::isfinite(vlen) || !std::isfinite(originWorld.x) ||
    !std::isfinite(originWorld.y) || !std::isfinite(originWorld.z) || std::isnan(tMin) ||
    std::isnan(tMax))
  {
    return TraceStatus::InvalidRay;
  }
  const glm::dvec3 o = originWorld - S.Origin;
  // Exit distances closer than this (in t units) are ties, decided by the
  // face polygons. It covers the rounding of planes computed from different
  // vertices of one geometric plane (hanging nodes), not real distances.
  const double tol = 1e-10 * (Diag + glm::length(o)) / vlen;
  std::vector<Entry> entries;
  FindEntries(o, v, entries);
  double tEnd = -std::numeric_limits<double>::infinity();
  std::int64_t steps = 0;
  for (const Entry& e : entries)
  {
    if (e.T > tMax)
    {
      break;
    }
    if (e.T < tEnd - tol)
    {
      continue; // an entry the last walk already covered (edge or vertex hit)
    }
    double runEnd = e.T;
    const TraceStatus st = Walk(o, v, e.Face, e.T, tMin, tMax, tol, steps, runEnd, out);
    if (st != TraceStatus::Ok)
    {
      return st;
    }
    tEnd = std::max(tEnd, runEnd);
    if (tEnd >= tMax)
    {
      break;
    }
  }
  return TraceStatus::Ok;
}

const FaceLinkedTracer::Candidate* FaceLinkedTracer::ConvexExit(const glm::dvec3& o,
  const glm::dvec3& v, double t, double minT, double tol, const std::vector<Candidate>& candidates,
  std::vector<glm::dvec3>& poly) const
{
  // Figure 6: the nearest plane. Near-ties are decided by the polygons.
  const Candidate* exit = nullptr;
  int tied = 0;
  for (const Candidate& c : candidates)
  {
    if (c.T <= minT + tol)
    {
      ++tied;
      exit = exit == nullptr || c.T < exit->T ? &c : exit;
    }
  }
  if (tied < 2)
  {
    return exit;
  }
  const glm::dvec3 x = o + std::max(t, minT) * v;
  const double inside = 1e-12 * Diag;
  double bestKey = std::numeric_limits<double>::infinity();
  const Candidate* best = nullptr;
  for (const Candidate& c : candidates)
  {
    if (c.T > minT + tol)
    {
      continue;
    }
    poly.clear();
    FacePolygon(c.Face, poly);
    const double outside =
      DistanceOutsidePolygon(x, poly.data(), poly.size(), glm::dvec3(S.Planes[c.Face]));
    // Prefer the polygon that holds x (coplanar faces at a hanging node).
    // Among faces that all hold it (x on a shared edge), prefer an interior
    // face: wrongly stepping into a neighbour costs a zero-length segment,
    // wrongly leaving the mesh loses the rest of the ray. Then the nearest
    // plane, as figure 6 would choose.
    const double key = (outside <= inside ? 0.0 : outside) + (S.IsBoundary(c.Face) ? inside : 0.0);
    if (best == nullptr || key < bestKey || (key == bestKey && c.T < best->T))
    {
      best = &c;
      bestKey = key;
    }
  }
  return best;
}

const FaceLinkedTracer::Candidate* FaceLinkedTracer::NonConvexExit(const glm::dvec3& o,
  const glm::dvec3& v, double t, double tol, const std::vector<Candidate>& candidates,
  std::vector<glm::dvec3>& poly) const
{
  // A plane crossing is a face crossing only in a convex cell. Here the exit
  // is the nearest crossing ahead whose polygon holds the hit point.
  const double vlen = glm::length(v);
  const Candidate* best = nullptr;
  const Candidate* closest = nullptr; // smallest relative miss of its polygon
  double closestMiss = std::numeric_limits<double>::infinity();
  const Candidate* nearest = nullptr;
  for (const Candidate& c : candidates)
  {
    nearest = nearest == nullptr || c.T < nearest->T ? &c : nearest;
    poly.clear();
    FacePolygon(c.Face, poly);
    const double size = PolygonDiameter(poly.data(), poly.size());
    // Warped faces make neighbouring planes disagree by a fraction of a
    // face: a crossing slightly behind the ray's position still counts.
    if (c.T < t - tol - 0.05 * size / vlen)
    {
      continue;
    }
    const glm::dvec3 x = o + std::max(t, c.T) * v;
    const double miss =
      DistanceOutsidePolygon(x, poly.data(), poly.size(), glm::dvec3(S.Planes[c.Face])) / size;
    if (miss <= 1e-9 && c.T >= t - tol && (best == nullptr || c.T < best->T))
    {
      best = &c;
    }
    if (miss < closestMiss || (miss == closestMiss && c.T < closest->T))
    {
      closest = &c;
      closestMiss = miss;
    }
  }
  // No polygon holds its hit point ahead (rays along faces, warped faces,
  // corners): the face the ray comes closest to crossing.
  return best ? best : (closest ? closest : nearest);
}

TraceStatus FaceLinkedTracer::Walk(const glm::dvec3& o, const glm::dvec3& v, FaceId startFace,
  double tStart, double tMin, double tMax, double tol, std::int64_t& steps, double& tEnd,
  std::vector<RaySegment>& out) const
{
  std::vector<Candidate> candidates;
  std::vector<glm::dvec3> poly;
  std::vector<FaceId> zeroSteps; // faces crossed since t last advanced

  FaceId entryFace = startFace;
  Side entrySide = Side::Front; // side of entryFace the current cell is on
  double t = tStart;
  for (;;)
  {
    // Lines 7-23 of figure 6: visit the faces of the current cell.
    candidates.clear();
    double minT = std::numeric_limits<double>::infinity();
    FaceId currentFace = entryFace;
    Side currentFlag = entrySide;
    if (++steps > MaxCrossings)
    {
      return TraceStatus::StepBound;
    }
    for (std::int64_t visits = 0;;)
    {
      S.Next(currentFace, currentFlag);
      if (++visits > MaxLoop)
      {
        return TraceStatus::StepBound;
      }
      if (currentFace == entryFace)
      {
        break;
      }
      const glm::dvec4 pl = S.PlaneTowards(currentFace, currentFlag);
      const glm::dvec3 n(pl);
      const double denom = glm::dot(n, v);
      if (denom < 0.0)
      {
        const double s = (pl.w - glm::dot(n, o)) / denom;
        candidates.push_back({ currentFace, currentFlag, s, denom });
        minT = std::min(minT, s);
      }
    }
    if (candidates.empty())
    {
      return TraceStatus::NoExitFace;
    }
    // Lines 24-34: the exit face.
    const Candidate* exit = S.CellIsNonConvex(entryFace, entrySide)
      ? NonConvexExit(o, v, t, tol, candidates, poly)
      : ConvexExit(o, v, t, minT, tol, candidates, poly);
    // Zero-length steps can cycle where warped faces make neighbouring
    // cells overlap or leave slivers of space (no convex cell holds the
    // point): never cross a face twice at the same t; take the nearest
    // other face instead.
    if (std::find(zeroSteps.begin(), zeroSteps.end(), exit->Face) != zeroSteps.end())
    {
      const Candidate* other = nullptr;
      for (const Candidate& c : candidates)
      {
        if (std::find(zeroSteps.begin(), zeroSteps.end(), c.Face) == zeroSteps.end() &&
          (other == nullptr || std::max(c.T, t) < std::max(other->T, t)))
        {
          other = &c;
        }
      }
      if (other == nullptr)
      {
        return TraceStatus::NoExitFace;
      }
      exit = other;
    }
    const double tExit = std::max(t, exit->T);
    if (tExit > t + tol)
    {
      zeroSteps.clear();
    }
    else
    {
      zeroSteps.push_back(exit->Face);
    }
    const std::int64_t cell = S.Cell(entryFace, entrySide);
    const double a = std::max(t, tMin), b = std::min(tExit, tMax);
    if (b > a)
    {
      out.push_back({ cell, a, b, entryFace, exit->Face, t, tExit });
    }
    t = tExit;
    tEnd = tExit;
    if (S.IsBoundary(exit->Face) || tExit >= tMax)
    {
      return TraceStatus::Ok;
    }
    // Continue in the cell on the other side of the exit face.
    entryFace = exit->Face;
    entrySide = Opposite(exit->FaceSide);
  }
}

} // namespace facelinked
