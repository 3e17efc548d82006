// FaceLinkedGPULayout.cxx: packing of the structure into the GPU records.
#include "FaceLinkedGPULayout.h"

#include "FaceLinkedTraversal.h"
#include "PolygonGeometry.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace facelinked
{

std::size_t GPUStructure::Bytes() const
{
  return Planes.size() * sizeof(GPUFacePlane) + Topology.size() * sizeof(GPUFaceTopology) +
    VertexIds.size() * sizeof(std::uint32_t) + Points.size() * sizeof(GPUPoint) +
    BVHNodes.size() * sizeof(GPUBVHNode) + BVHFaces.size() * sizeof(std::uint32_t);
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

} // namespace

bool PackForGPU(const FaceLinkedTracer& tracer, bool allPolygons, GPUStructure& out)
{
  const FaceLinkedStructure& s = tracer.Structure();
  const std::size_t nf = s.NumberOfFaces();
  out = GPUStructure();
  out.Planes.resize(nf);
  out.Topology.resize(nf + 1);
  const std::vector<char> need =
    allPolygons ? std::vector<char>(nf, 1) : FacesNeedingPolygons(s, tracer.Diagonal());
  // Points: all of them (point scalars index them), or only those of the
  // faces that keep their polygons, renumbered.
  std::unordered_map<std::int64_t, std::uint32_t> compact;
  auto pointIndex = [&](std::int64_t id) -> std::uint32_t
  {
    if (allPolygons)
    {
      return static_cast<std::uint32_t>(id);
    }
    auto [it, inserted] = compact.try_emplace(id, static_cast<std::uint32_t>(out.Points.size()));
    if (inserted)
    {
      const glm::dvec3 p = tracer.LocalPoint(id);
      out.Points.push_back(
        { static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z), 0.f });
    }
    return it->second;
  };
  if (allPolygons)
  {
    std::int64_t numPoints = 0;
    for (std::int64_t id : s.VertexIds)
    {
      numPoints = std::max(numPoints, id + 1);
    }
    out.Points.resize(static_cast<std::size_t>(numPoints));
    for (std::int64_t i = 0; i < numPoints; ++i)
    {
      const glm::dvec3 p = tracer.LocalPoint(i);
      out.Points[i] = { static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z), 0.f };
    }
  }
  for (std::size_t f = 0; f < nf; ++f)
  {
    // A fanned face's record holds its fan's centre (computed in double,
    // as the reference's fan): the walk never needs its plane.
    const glm::dvec4 p = (s.Flags[f] & Fanned)
      ? glm::dvec4(tracer.FanCentre(static_cast<FaceId>(f)), 0.0)
      : s.Planes[f];
    out.Planes[f] = { static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z),
      static_cast<float>(p.w) };
    out.Topology[f] = { s.FrontLink[f], s.BackLink[f], s.Flags[f],
      static_cast<std::uint32_t>(out.VertexIds.size()) };
    if (need[f])
    {
      for (std::int64_t k = s.VertexOffsets[f]; k < s.VertexOffsets[f + 1]; ++k)
      {
        out.VertexIds.push_back(pointIndex(s.VertexIds[k]));
      }
    }
  }
  out.Topology[nf] = { NoFace, NoFace, 0u, static_cast<std::uint32_t>(out.VertexIds.size()) };
  // Four ids per RGBA32UI texel: the id list may be four times
  // GL_MAX_TEXTURE_BUFFER_SIZE long (2^27 texels on llvmpipe;
  // a 16M-cell hexahedral block has 194M face-vertex ids).
  out.VertexIds.resize((out.VertexIds.size() + 3) / 4 * 4, 0u);
  std::vector<double> nodes;
  std::vector<FaceId> faces;
  tracer.BVHArrays(nodes, faces);
  if (nodes.size() / 8 >= (1u << 24) || faces.size() >= (1u << 24))
  {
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
