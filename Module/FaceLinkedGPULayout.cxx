// FaceLinkedGPULayout.cxx: packing of the structure into the GPU records.
#include "FaceLinkedGPULayout.h"

#include "FaceLinkedTraversal.h"

namespace facelinked
{

std::size_t GPUStructure::Bytes() const
{
  return Planes.size() * sizeof(GPUFacePlane) + Topology.size() * sizeof(GPUFaceTopology) +
    VertexIds.size() * sizeof(std::uint32_t) + Points.size() * sizeof(GPUPoint) +
    BVHNodes.size() * sizeof(GPUBVHNode) + BVHFaces.size() * sizeof(std::uint32_t);
}

bool PackForGPU(const FaceLinkedTracer& tracer, GPUStructure& out)
{
  const FaceLinkedStructure& s = tracer.Structure();
  const std::size_t nf = s.NumberOfFaces();
  out = GPUStructure();
  out.Planes.resize(nf);
  out.Topology.resize(nf + 1);
  for (std::size_t f = 0; f < nf; ++f)
  {
    const glm::dvec4& p = s.Planes[f];
    out.Planes[f] = { static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z),
      static_cast<float>(p.w) };
    out.Topology[f] = { s.FrontLink[f], s.BackLink[f], s.Flags[f],
      static_cast<std::uint32_t>(s.VertexOffsets[f]) };
  }
  out.Topology[nf] = { NoFace, NoFace, 0u, static_cast<std::uint32_t>(s.VertexIds.size()) };
  out.VertexIds.reserve(s.VertexIds.size());
  for (std::int64_t id : s.VertexIds)
  {
    out.VertexIds.push_back(static_cast<std::uint32_t>(id));
  }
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
