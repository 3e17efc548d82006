// FaceLinkedGPULayout.cxx: packing of the structure into the GPU records.
#include "FaceLinkedGPULayout.h"

#include "FaceLinkedTraversal.h"
#include "PolygonGeometry.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <unordered_map>

namespace facelinked
{

std::size_t GPUStructure::Bytes() const
{
  return Planes.size() * sizeof(GPUFacePlane) + Links.size() * sizeof(GPUFaceLinks) +
    VertexOffsets.size() * sizeof(std::uint32_t) + VertexIds16.size() * sizeof(std::uint16_t) +
    VertexIds32.size() * sizeof(std::uint32_t) + BrickBases.size() * sizeof(std::uint32_t) +
    Points.size() * sizeof(GPUPoint) + BVHNodes.size() * sizeof(GPUBVHNode) +
    BVHFaces.size() * sizeof(std::uint32_t) + FanRecordPoints.size() * sizeof(GPUPoint);
}

std::uint32_t GPUStructure::FanCode(std::size_t f) const
{
  std::uint32_t bits;
  std::memcpy(&bits, &Planes[f].D, sizeof bits);
  return bits - FanRecordBias;
}

bool AddFanRecords(GPUStructure& g, std::size_t maxBytes)
{
  g.FanRecordPoints.clear();
  g.FanCountBits = 0;
  std::size_t records = 0;
  std::uint32_t maxExtra = 0; // vertex count - 3
  for (std::size_t f = 0; f < g.Links.size(); ++f)
  {
    if (g.Links[f].Front & LinkFanned)
    {
      const std::uint32_t n = g.VertexEnd(f) - g.VertexBegin(f);
      if (n < 3u)
      {
        return false; // a fan has three vertices at least (not reached: a warp needs four)
      }
      records += n;
      maxExtra = std::max(maxExtra, n - 3u);
    }
  }
  std::uint32_t countBits = 1;
  while ((1u << countBits) <= maxExtra)
  {
    ++countBits;
  }
  if (records == 0 || records * sizeof(GPUPoint) > maxBytes ||
    (static_cast<std::uint64_t>(records) << countBits) >= GPUStructure::FanRecordCodeLimit)
  {
    return false;
  }
  g.FanRecordPoints.reserve(records);
  for (std::size_t f = 0; f < g.Links.size(); ++f)
  {
    if (g.Links[f].Front & LinkFanned)
    {
      const std::uint32_t b = g.VertexBegin(f), e = g.VertexEnd(f);
      const std::uint32_t code = (static_cast<std::uint32_t>(g.FanRecordPoints.size()) << countBits) | (e - b - 3u);
      const std::uint32_t bits = code + GPUStructure::FanRecordBias;
      std::memcpy(&g.Planes[f].D, &bits, sizeof bits);
      for (std::uint32_t k = b; k < e; ++k)
      {
        g.FanRecordPoints.push_back(g.VertexPointId(k));
      }
    }
  }
  g.FanCountBits = countBits;
  return true;
}

std::string GPUStructure::ShaderDefines() const
{
  bool nonConvex = false;
  std::size_t fanned = 0;
  for (const GPUFaceLinks& l : Links)
  {
    fanned += (l.Front & LinkFanned) != 0 ? 1 : 0;
    nonConvex = nonConvex || ((l.Front | l.Back) & LinkCellNonConvex) != 0;
  }
  const bool planarLoop = fanned > 0 && static_cast<double>(fanned) <= PlanarLoopMaxFannedShare * Links.size();
  return "#define FL_FACE_SIZE " + std::to_string(FaceSize) +
    "\n#define FL_BRICK_SHIFT " + std::to_string(BrickShift) +
    "\n#define FL_HAS_FANS " + std::string(fanned > 0 ? "1" : "0") +
    "\n#define FL_HAS_NON_CONVEX " + std::string(nonConvex ? "1" : "0") +
    "\n#define FL_PLANAR_LOOP " + std::string(planarLoop ? "1" : "0") +
    "\n#define FL_FAN_RECORDS " + std::string(FanRecords() ? "1" : "0") +
    "\n#define FL_FAN_COUNT_BITS " + std::to_string(FanCountBits) +
    "\n#define FL_FAN_RECORD_BIAS " + std::to_string(FanRecordBias) + "\n";
}

std::uint32_t GPUStructure::Flags(std::size_t f) const
{
  const GPUFaceLinks& l = Links[f];
  std::uint32_t flags = 0;
  flags |= (l.Front & LinkSideIsFront) ? std::uint32_t(PhiIsFront) : 0u;
  flags |= (l.Back & LinkSideIsFront) ? std::uint32_t(BetaIsFront) : 0u;
  flags |= (l.Front & LinkCellNonConvex) ? std::uint32_t(FrontCellNonConvex) : 0u;
  flags |= (l.Back & LinkCellNonConvex) ? std::uint32_t(BackCellNonConvex) : 0u;
  flags |= (l.Front & LinkFanned) ? std::uint32_t(Fanned) : 0u;
  flags |= (l.Back & LinkWindingAlongNormal) ? std::uint32_t(WindingAlongNormal) : 0u;
  return flags;
}

void BoundaryTriangles(const GPUStructure& g, std::vector<float>& xyz, std::vector<std::uint32_t>& faces)
{
  xyz.clear();
  faces.clear();
  auto point = [&g](std::uint32_t k)
  {
    const GPUPoint& p = g.Points[g.VertexPointId(k)];
    return std::array<float, 3>{ p.X, p.Y, p.Z };
  };
  for (std::size_t f = 0; f < g.Links.size(); ++f)
  {
    const std::uint32_t b = g.VertexBegin(f), e = g.VertexEnd(f);
    if (!g.IsBoundary(f) || e < b + 3u)
    {
      continue;
    }
    const bool fanned = (g.Links[f].Front & LinkFanned) != 0;
    const GPUFacePlane& c = g.Planes[f]; // a fanned face's record holds its centre
    const std::array<float, 3> centre{ c.Nx, c.Ny, c.Nz };
    // A fan: (centre, k, k + 1) for every edge; a planar face: (first, k, k + 1).
    for (std::uint32_t k = fanned ? b : b + 1u; k < (fanned ? e : e - 1u); ++k)
    {
      const std::uint32_t k1 = k + 1u < e ? k + 1u : b;
      for (const std::array<float, 3>& q : { fanned ? centre : point(b), point(k), point(k1) })
      {
        xyz.insert(xyz.end(), q.begin(), q.end());
      }
      faces.push_back(static_cast<std::uint32_t>(f));
    }
  }
}

namespace
{

// Faces whose polygon a walk with cell scalars may need (FaceLinkedWalk.h's
// rules): boundary faces (entry tests), faces of non-convex cells, fanned
// faces and every face of a cell with one (the holder rule tests planar
// faces' polygons beside a fan), and faces coplanar with another face of
// one of their cells (hanging-node ties). Other faces carry no vertices on
// the GPU. TestFaceLinkedTraversal checks that the float walk is the same
// with and without them.
std::vector<char> FacesNeedingPolygons(const FaceLinkedStructure& s, double diag)
{
  const std::size_t nf = s.NumberOfFaces();
  std::vector<char> need(nf, 0);
  std::unordered_map<std::int64_t, std::vector<FaceId>> facesOf;
  for (FaceId f = 0; f < nf; ++f)
  {
    need[f] = s.IsBoundary(f) || (s.Flags[f] & (FrontCellNonConvex | BackCellNonConvex | Fanned)) != 0;
    facesOf[s.FrontCell[f]].push_back(f);
    if (!s.IsBoundary(f))
    {
      facesOf[s.BackCell[f]].push_back(f);
    }
  }
  for (const auto& [cell, faces] : facesOf)
  {
    const bool fanned = std::any_of(faces.begin(), faces.end(),
      [&](FaceId f) { return (s.Flags[f] & Fanned) != 0; });
    for (FaceId f : faces)
    {
      need[f] = need[f] || fanned;
    }
    for (std::size_t i = 0; i < faces.size(); ++i)
    {
      for (std::size_t j = i + 1; j < faces.size(); ++j)
      {
        const glm::dvec4& a = s.Planes[faces[i]];
        const glm::dvec4& b = s.Planes[faces[j]];
        const double c = glm::dot(glm::dvec3(a), glm::dvec3(b));
        if (std::abs(c) > 1.0 - 1e-6 && std::abs(a.w - (c > 0 ? b.w : -b.w)) < 1e-6 * diag)
        {
          need[faces[i]] = need[faces[j]] = 1;
        }
      }
    }
  }
  return need;
}

// The link words of face f (FaceLinkedGPULayout.h).
GPUFaceLinks PackLinks(const FaceLinkedStructure& s, std::size_t f)
{
  const std::uint32_t flags = s.Flags[f];
  GPUFaceLinks l;
  l.Front = s.FrontLink[f] | ((flags & PhiIsFront) ? LinkSideIsFront : 0u) |
    ((flags & FrontCellNonConvex) ? LinkCellNonConvex : 0u) | ((flags & Fanned) ? LinkFanned : 0u);
  l.Back = (s.BackLink[f] == NoFace ? LinkNone : s.BackLink[f]) |
    ((flags & BetaIsFront) ? LinkSideIsFront : 0u) |
    ((flags & BackCellNonConvex) ? LinkCellNonConvex : 0u) |
    ((flags & WindingAlongNormal) ? LinkWindingAlongNormal : 0u);
  return l;
}

// Narrows the global ids to brick-local 16-bit ones where the numbering
// allows it (FaceLinkedGPULayout.h): the bricks are the largest power of
// two of references, from 2^8 up, in which every brick's ids lie within
// BrickSpan of its lowest. Spans only grow with the brick, so the levels
// are tried upwards from per-2^8 minima and maxima until one fails.
// Per brick of 2^8 references, the lowest and highest id.
void SmallBrickRanges(const std::vector<std::uint32_t>& ids, std::vector<std::uint32_t>& lo,
  std::vector<std::uint32_t>& hi)
{
  lo.assign((ids.size() + 255) >> 8, 0xFFFFFFFFu);
  hi.assign(lo.size(), 0u);
  for (std::size_t k = 0; k < ids.size(); ++k)
  {
    lo[k >> 8] = std::min(lo[k >> 8], ids[k]);
    hi[k >> 8] = std::max(hi[k >> 8], ids[k]);
  }
}

bool SpansFit(const std::vector<std::uint32_t>& lo, const std::vector<std::uint32_t>& hi)
{
  for (std::size_t i = 0; i < lo.size(); ++i)
  {
    if (hi[i] - lo[i] >= BrickSpan)
    {
      return false;
    }
  }
  return true;
}

void NarrowIds(GPUStructure& g)
{
  const std::size_t n = g.VertexIds32.size();
  std::vector<std::uint32_t> lo, hi;
  SmallBrickRanges(g.VertexIds32, lo, hi);
  if (n == 0 || !SpansFit(lo, hi))
  {
    return; // nothing to narrow, or no locality: 32-bit ids
  }
  std::uint32_t shift = 8;
  while (shift < 31 && lo.size() > 1)
  {
    std::vector<std::uint32_t> lo2((lo.size() + 1) / 2), hi2(lo2.size());
    for (std::size_t i = 0; i < lo2.size(); ++i)
    {
      const std::size_t j = std::min(2 * i + 1, lo.size() - 1);
      lo2[i] = std::min(lo[2 * i], lo[j]);
      hi2[i] = std::max(hi[2 * i], hi[j]);
    }
    if (!SpansFit(lo2, hi2))
    {
      break;
    }
    lo.swap(lo2);
    hi.swap(hi2);
    ++shift;
  }
  if (lo.size() == 1 && hi[0] < BrickSpan)
  {
    // One brick whose ids fit 16 bits as they are (NumberPoints numbers
    // the GPU's points from 0): no base and no table (FL_BRICK_SHIFT 31).
    shift = 31;
    lo.clear();
  }
  g.BrickShift = shift;
  g.BrickBases = std::move(lo);
  g.VertexIds16.resize(n);
  for (std::size_t k = 0; k < n; ++k)
  {
    g.VertexIds16[k] = static_cast<std::uint16_t>(g.VertexIds32[k] - g.BrickBase(k));
  }
  std::vector<std::uint32_t>().swap(g.VertexIds32);
}

// Renumbers the input point ids in g.VertexIds32 to the GPU's points, and
// fills g.Points and g.PointIds: only the points the faces name, in input
// order (which keeps whatever locality the input numbering has, as a
// block's lattice order), or, where that order has too little locality for
// 16-bit ids, in the order the faces first name them. OpenFOAM's
// polyDualMesh, for example, numbers the dual points by kind (cell
// centres, then face centres, then points); the faces' order has locality,
// as a cell's faces are stored together and neighbouring cells share
// points. First-naming order is not always better: in a lattice it numbers
// the first two layers of points together, and on the 16M-cell block the
// second layer's cells then span more than 65,536 ids.
void NumberPoints(const FaceLinkedTracer& tracer, GPUStructure& g)
{
  std::uint32_t numPoints = 0;
  for (std::uint32_t id : g.VertexIds32)
  {
    numPoints = std::max(numPoints, id + 1);
  }
  constexpr std::uint32_t unset = 0xFFFFFFFFu;
  std::vector<std::uint32_t> index(numPoints, unset);
  for (std::uint32_t id : g.VertexIds32)
  {
    index[id] = 0;
  }
  std::uint32_t next = 0;
  for (std::uint32_t& i : index)
  {
    i = i == unset ? unset : next++;
  }
  std::vector<std::uint32_t> ids(g.VertexIds32.size());
  for (std::size_t k = 0; k < ids.size(); ++k)
  {
    ids[k] = index[g.VertexIds32[k]];
  }
  std::vector<std::uint32_t> lo, hi;
  SmallBrickRanges(ids, lo, hi);
  if (!SpansFit(lo, hi))
  {
    std::fill(index.begin(), index.end(), unset);
    next = 0;
    for (std::size_t k = 0; k < ids.size(); ++k)
    {
      std::uint32_t& i = index[g.VertexIds32[k]];
      i = i == unset ? next++ : i;
      ids[k] = i;
    }
  }
  g.Points.resize(next);
  g.PointIds.resize(next);
  for (std::uint32_t id = 0; id < numPoints; ++id)
  {
    if (index[id] != unset)
    {
      const glm::dvec3 p = tracer.LocalPoint(id);
      g.Points[index[id]] = { static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z), 0.f };
      g.PointIds[index[id]] = id;
    }
  }
  g.VertexIds32.swap(ids);
}

} // namespace

bool PackForGPU(const FaceLinkedTracer& tracer, bool allPolygons, GPUStructure& out, std::string* why)
{
  const FaceLinkedStructure& s = tracer.Structure();
  const std::size_t nf = s.NumberOfFaces();
  out = GPUStructure();
  if (nf >= LinkNone)
  {
    if (why)
    {
      *why = "the grid has " + std::to_string(nf) + " faces, more than the GPU links address (2^29 - 1)";
    }
    return false;
  }
  out.Planes.resize(nf);
  out.Links.resize(nf);
  out.VertexOffsets.resize(nf + 1);
  const std::vector<char> need =
    allPolygons ? std::vector<char>(nf, 1) : FacesNeedingPolygons(s, tracer.Diagonal());
  for (std::size_t f = 0; f < nf; ++f)
  {
    // A fanned face's record holds its fan's centre (computed in double,
    // as the reference's fan): the walk never needs its plane.
    const glm::dvec4 p = (s.Flags[f] & Fanned)
      ? glm::dvec4(tracer.FanCentre(static_cast<FaceId>(f)), 0.0)
      : s.Planes[f];
    out.Planes[f] = { static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z),
      static_cast<float>(p.w) };
    out.Links[f] = PackLinks(s, f);
    out.VertexOffsets[f] = static_cast<std::uint32_t>(out.VertexIds32.size());
    if (need[f])
    {
      for (std::int64_t k = s.VertexOffsets[f]; k < s.VertexOffsets[f + 1]; ++k)
      {
        if (s.VertexIds[k] >= 0xFFFFFFFFll)
        {
          if (why)
          {
            *why = "face " + std::to_string(f) + " names point " + std::to_string(s.VertexIds[k]) +
              ", beyond the GPU's 32-bit point ids";
          }
          return false;
        }
        out.VertexIds32.push_back(static_cast<std::uint32_t>(s.VertexIds[k]));
      }
    }
  }
  NumberPoints(tracer, out);
  out.VertexOffsets[nf] = static_cast<std::uint32_t>(out.VertexIds32.size());
  // Faces of one size need no offsets (FaceSize n: face f starts at n f).
  const std::uint32_t size0 = nf ? out.VertexOffsets[1] : 0u;
  bool uniform = size0 > 0;
  for (std::size_t f = 0; uniform && f <= nf; ++f) // the end too: the last face counts
  {
    uniform = out.VertexOffsets[f] == size0 * static_cast<std::uint32_t>(f);
  }
  if (uniform)
  {
    out.FaceSize = size0;
    std::vector<std::uint32_t>().swap(out.VertexOffsets);
  }
  // Four ids per texel: the id list may be four times
  // GL_MAX_TEXTURE_BUFFER_SIZE long (2^27 texels on llvmpipe;
  // a 16M-cell hexahedral block has 194M face-vertex ids).
  // The padding repeats the last id, so that it cannot widen the last
  // brick's span.
  out.VertexIds32.resize(
    (out.VertexIds32.size() + 3) / 4 * 4, out.VertexIds32.empty() ? 0u : out.VertexIds32.back());
  NarrowIds(out);
  std::vector<double> nodes;
  std::vector<FaceId> faces;
  tracer.BVHArrays(nodes, faces);
  if (nodes.size() / 8 >= (1u << 24) || faces.size() >= (1u << 24))
  {
    if (why)
    {
      *why = "the boundary has more faces than the GPU BVH can address (2^24)";
    }
    return false;
  }
  for (std::size_t i = 0; i + 7 < nodes.size(); i += 8)
  {
    out.BVHNodes.push_back({ static_cast<float>(nodes[i]), static_cast<float>(nodes[i + 1]),
      static_cast<float>(nodes[i + 2]), static_cast<float>(nodes[i + 3]),
      static_cast<float>(nodes[i + 4]), static_cast<float>(nodes[i + 5]),
      static_cast<float>(nodes[i + 6]), static_cast<float>(nodes[i + 7]) });
  }
  out.BVHFaces.assign(faces.begin(), faces.end());
  out.MaxFacesPerCell = static_cast<std::uint32_t>(tracer.MaxFacesPerCell());
  return true;
}

} // namespace facelinked
