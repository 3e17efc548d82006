// BoundaryBVH.h: a bounding volume hierarchy over the boundary faces, in
// the structure's local frame: the walk's entries and re-entries come from
// it (FaceLinkedWalk.h), and its flattened nodes go to the GPU
// (FaceLinkedGPULayout.h). Median split on the longest axis of the face
// centroids; leaves of at most 4 faces. Private to the core.
#ifndef FaceLinkedBoundaryBVH_h
#define FaceLinkedBoundaryBVH_h

#include "FaceLinkedConstants.h"
#include "FaceLinkedStructure.h"

#include <glm/common.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <numeric>
#include <vector>

namespace facelinked
{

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
    Traverse([&](const Node& n) { return HitsBox(n, o, v, inv); }, visit);
  }

  // Calls visit(index) for every face whose box, padded as Query pads it
  // and by r more, holds point x.
  template <typename Visit>
  void QueryPoint(const glm::dvec3& x, double r, Visit&& visit) const
  {
    if (Nodes.empty())
    {
      return;
    }
    Traverse(
      [&](const Node& n)
      {
        for (int k = 0; k < 3; ++k)
        {
          const double pad = WalkTolerances<double>::BoxPad * (n.Hi[k] - n.Lo[k]) + r;
          if (x[k] < n.Lo[k] - pad || x[k] > n.Hi[k] + pad)
          {
            return false;
          }
        }
        return true;
      },
      visit);
  }

private:
  // Depth first over the nodes `enter` accepts; visit(index) for each face
  // of an accepted leaf.
  template <typename Enter, typename Visit>
  void Traverse(Enter&& enter, Visit&& visit) const
  {
    std::uint32_t stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0)
    {
      const Node& n = Nodes[stack[--top]];
      if (!enter(n))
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

  static bool HitsBox(const Node& n, const glm::dvec3& o, const glm::dvec3& v, const glm::dvec3& inv)
  {
    // A whole line (t unbounded): entries behind the origin matter when the
    // camera is inside the mesh. Boxes are padded so that faces lying in an
    // axis plane are not lost to rounding.
    double t0 = -std::numeric_limits<double>::infinity();
    double t1 = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 3; ++k)
    {
      const double pad = WalkTolerances<double>::BoxPad * (n.Hi[k] - n.Lo[k]) + 1e-300;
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


} // namespace facelinked

#endif
