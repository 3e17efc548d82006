// FaceLinkedGPULayout.h: the GPU record layout of the face-linked structure,
// mirrored field by field in Rendering/shaders/vtkFaceLinkedVolumeMapperFS.glsl
// (the names below are the shader's). All buffers are texture buffers
// (samplerBuffer / usamplerBuffer, texelFetch). Coordinates are float32 in
// the structure's local frame (world minus FaceLinkedStructure::Origin).
//
// Per face f, always (32 bytes):
//   uFacePlanes    RGBA32F   (n.x, n.y, n.z, d)     plane towards the front cell;
//                            for a fanned face (flag FL_FANNED) instead its
//                            fan's centre (x, y, z, 0): a fan needs no plane
//   uFaceTopology  RGBA32UI  (front link, back link, flags, first vertex)
//                  back link 0xFFFFFFFF on boundary faces; flags as in
//                  FlagBits (FaceLinkedConstants.h names them for the
//                  shaders); the face's vertex ids are uVertexIds[first ..
//                  first of f+1): the record array has one sentinel record
//                  at index F holding the end offset.
// Per vertex reference (4 bytes) and per point (16 bytes), for the polygon
// tests (ties, non-convex cells, boundary entry) and point scalars; with cell
// scalars only for the faces that need a polygon test (PackForGPU):
//   uVertexIds     RGBA32UI  point ids, four per texel: id k is component
//                            k % 4 of texel k / 4 (so that 4 x
//                            GL_MAX_TEXTURE_BUFFER_SIZE ids fit; the list is
//                            padded with zeros to a multiple of 4)
//   uPoints        RGBA32F   (x, y, z, point scalar or 0)
// Per face, only for cell scalars (8 bytes):
//   uFaceCellValues RG32F    (front cell's value, back cell's value)
// Boundary BVH, per node (32 bytes) and per boundary face (4 bytes):
//   uBVHNodes      RGBA32F x 2  (lo.xyz, first), (hi.xyz, count): a leaf has
//                  count > 0 faces at uBVHFaces[first ..]; an inner node has
//                  count = 0, its left child next to it and its right child
//                  at first. Indices are stored as floats: exact below 2^24.
//   uBVHFaces      R32UI     face id
//
// The paper packs a face into 30 bytes (table 1: 20-bit links, four 16-bit
// vertex ids, a float plane). Here the always-present part is 32 bytes: full
// 32-bit links (no 1M-face bricks), the flags and a vertex offset instead of
// four fixed vertex ids, because faces have any number of vertices.
#ifndef FaceLinkedGPULayout_h
#define FaceLinkedGPULayout_h

#include "FaceLinkedStructure.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace facelinked
{

struct GPUFacePlane
{
  float Nx, Ny, Nz, D;
};
struct GPUFaceTopology
{
  std::uint32_t FrontLink, BackLink, Flags, FirstVertex;
};
struct GPUPoint
{
  float X, Y, Z, Scalar;
};
struct GPUBVHNode
{
  float LoX, LoY, LoZ, First;
  float HiX, HiY, HiZ, Count;
};

static_assert(sizeof(GPUFacePlane) == 16, "one RGBA32F texel");
static_assert(sizeof(GPUFaceTopology) == 16, "one RGBA32UI texel");
static_assert(offsetof(GPUFaceTopology, FirstVertex) == 12, "w channel");
static_assert(sizeof(GPUPoint) == 16, "one RGBA32F texel");
static_assert(sizeof(GPUBVHNode) == 32, "two RGBA32F texels");

/// The packed arrays, ready for upload.
struct GPUStructure
{
  std::vector<GPUFacePlane> Planes;      ///< F
  std::vector<GPUFaceTopology> Topology; ///< F + 1 (sentinel)
  std::vector<std::uint32_t> VertexIds;  ///< padded to a multiple of 4
  std::vector<GPUPoint> Points;
  std::vector<GPUBVHNode> BVHNodes;
  std::vector<std::uint32_t> BVHFaces;
  std::uint32_t MaxFacesPerCell = 0;

  /// Bytes of the arrays that are always uploaded, per face.
  static constexpr std::size_t FaceBytes = sizeof(GPUFacePlane) + sizeof(GPUFaceTopology);
  std::size_t Bytes() const;
};

class FaceLinkedTracer;

/// Packs the structure (and the tracer's boundary BVH) for the GPU.
/// allPolygons: every face keeps its vertices (point scalars: mean value
/// coordinates on every face). Otherwise (cell scalars) only the faces that
/// may need a polygon test keep them: boundary faces, faces of non-convex
/// cells, faces coplanar with another face of their cell, and fanned faces
/// (their fans are their vertices); the others get an empty vertex range,
/// and only the points those faces use are uploaded.
/// Returns false when an index would not fit the float-encoded BVH (2^24).
bool PackForGPU(const FaceLinkedTracer& tracer, bool allPolygons, GPUStructure& out);

} // namespace facelinked

#endif
