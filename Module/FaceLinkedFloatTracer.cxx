// FaceLinkedFloatTracer.cxx: the float view of the packed GPU records, read
// as Rendering/shaders/vtkFaceLinkedStructureFS.glsl reads them.
#include "FaceLinkedFloatTracer.h"

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/vector_relational.hpp>

#include <cmath>
#include <limits>

namespace facelinked
{

class FaceLinkedFloatTracer::View
{
public:
  View(const FaceLinkedTracer& reference, const GPUStructure& g, std::int64_t maxCrossings)
    : S(reference.Structure())
    , G(g)
    , Diag(static_cast<float>(reference.Diagonal()))
    , Crossings(maxCrossings)
    , Loop(static_cast<int>(g.MaxFacesPerCell))
  {
  }
  float Diagonal() const { return Diag; }
  std::int64_t MaxCrossings() const { return Crossings; }
  int MaxLoop() const { return Loop; }
  bool PartsOverlap() const { return S.PartsOverlap; }
  // The paper's TRAVERSEFACES step on the link words, as the shader's Next.
  void Next(FaceId& f, Side& s) const
  {
    const GPUFaceLinks& l = G.Links[f];
    const std::uint32_t w = s == Side::Front ? l.Front : l.Back;
    s = (w & LinkSideIsFront) ? Side::Front : Side::Back;
    f = w & LinkMask;
  }
  bool IsBoundary(FaceId f) const { return G.IsBoundary(f); }
  bool CellIsNonConvex(FaceId f, Side s) const
  {
    const GPUFaceLinks& l = G.Links[f];
    return ((s == Side::Front ? l.Front : l.Back) & LinkCellNonConvex) != 0;
  }
  bool IsFanned(FaceId f) const { return (G.Links[f].Front & LinkFanned) != 0; }
  bool WindingAlongNormal(FaceId f) const { return (G.Links[f].Back & LinkWindingAlongNormal) != 0; }
  glm::vec4 PlaneTowards(FaceId f, Side s) const
  {
    const GPUFacePlane& p = G.Planes[f];
    const glm::vec4 v(p.Nx, p.Ny, p.Nz, p.D);
    return s == Side::Front ? v : -v;
  }
  std::int64_t VertexBegin(FaceId f) const { return G.VertexBegin(f); }
  std::int64_t VertexEnd(FaceId f) const { return G.VertexEnd(f); }
  glm::vec3 VertexPoint(std::int64_t k) const
  {
    const GPUPoint& p = G.Points[G.VertexPointId(static_cast<std::size_t>(k))];
    return { p.X, p.Y, p.Z };
  }
  glm::vec3 FanCentre(FaceId f) const { return { G.Planes[f].Nx, G.Planes[f].Ny, G.Planes[f].Nz }; }
  std::int64_t Cell(FaceId f, Side s) const { return S.Cell(f, s); }
  // The float BVH, its boxes padded as the shader pads them.
  template <typename Visit>
  void QueryBoundary(const glm::vec3& o, const glm::vec3& v, Visit&& visit) const
  {
    const float inf = std::numeric_limits<float>::infinity();
    const glm::vec3 inv(v.x != 0.f ? 1.f / v.x : inf, v.y != 0.f ? 1.f / v.y : inf,
      v.z != 0.f ? 1.f / v.z : inf);
    Traverse(0.f,
      [&](const glm::vec3& lo, const glm::vec3& hi, const glm::vec3& pad)
      {
        float t0 = -inf, t1 = inf;
        for (int k = 0; k < 3; ++k)
        {
          if (v[k] == 0.f)
          {
            if (o[k] < lo[k] - pad[k] || o[k] > hi[k] + pad[k])
            {
              return false;
            }
            continue;
          }
          float a = (lo[k] - pad[k] - o[k]) * inv[k], b = (hi[k] + pad[k] - o[k]) * inv[k];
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
      },
      visit);
  }
  // The boundary faces whose float box, padded as above and by r more,
  // holds point x (the shader's NearReentry).
  template <typename Visit>
  void QueryPoint(const glm::vec3& x, float r, Visit&& visit) const
  {
    Traverse(r,
      [&](const glm::vec3& lo, const glm::vec3& hi, const glm::vec3& pad)
      { return !(glm::any(glm::lessThan(x, lo - pad)) || glm::any(glm::greaterThan(x, hi + pad))); },
      visit);
  }

private:
  // Depth first over the nodes whose box, padded as the shader pads it and
  // by `extra` more, `enter(lo, hi, pad)` accepts; visit(face) at accepted
  // leaves.
  template <typename Enter, typename Visit>
  void Traverse(float extra, Enter&& enter, Visit&& visit) const
  {
    if (G.BVHNodes.empty())
    {
      return;
    }
    int stack[64];
    int top = 0;
    stack[top++] = 0;
    while (top > 0)
    {
      const GPUBVHNode& n = G.BVHNodes[static_cast<std::size_t>(stack[--top])];
      const glm::vec3 lo(n.LoX, n.LoY, n.LoZ), hi(n.HiX, n.HiY, n.HiZ);
      const glm::vec3 pad = WalkTolerances<float>::BoxPad * (hi - lo) + glm::vec3(1e-6f * Diag + extra);
      if (!enter(lo, hi, pad))
      {
        continue;
      }
      const int count = static_cast<int>(n.Count), first = static_cast<int>(n.First);
      if (count == 0)
      {
        if (top + 2 <= 64)
        {
          const int self = static_cast<int>(&n - G.BVHNodes.data());
          stack[top++] = first;
          stack[top++] = self + 1;
        }
        continue;
      }
      for (int i = first; i < first + count; ++i)
      {
        visit(G.BVHFaces[static_cast<std::size_t>(i)]);
      }
    }
  }

  const FaceLinkedStructure& S;
  const GPUStructure& G;
  float Diag;
  std::int64_t Crossings;
  int Loop;
};

FaceLinkedFloatTracer::FaceLinkedFloatTracer(
  const FaceLinkedTracer& reference, const GPUStructure& packed, std::int64_t maxCrossings)
  : Reference(reference)
  , TheView(std::make_unique<View>(reference, packed, maxCrossings))
{
}

FaceLinkedFloatTracer::~FaceLinkedFloatTracer() = default;

TraceStatus FaceLinkedFloatTracer::Trace(const glm::dvec3& originWorld, const glm::dvec3& direction,
  double tMin, double tMax, std::vector<RaySegment>& out, WalkCounters* counters) const
{
  const double vlen = glm::length(direction);
  if (!(vlen > 0.0) || !std::isfinite(vlen) || !std::isfinite(originWorld.x) ||
    !std::isfinite(originWorld.y) || !std::isfinite(originWorld.z) || std::isnan(tMin) ||
    std::isnan(tMax))
  {
    return TraceStatus::InvalidRay;
  }
  const glm::vec3 o(originWorld - Reference.Structure().Origin);
  const glm::vec3 v(direction);
  walk::Walker<float, View> walker(*TheView, o, v, counters);
  return walker.Trace(static_cast<float>(tMin), static_cast<float>(std::min(tMax, 3.0e38)), out);
}

} // namespace facelinked
