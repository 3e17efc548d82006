//VTK::FaceLinked::Structure::Dec
// vtkFaceLinkedStructureFS.glsl: access to the face-linked structure's GPU
// records (Module/FaceLinkedGPULayout.h documents them), as
// FaceLinkedFloatTracer's view (Module/FaceLinkedFloatTracer.cxx) reads
// them in C++. Part of vtkFaceLinkedVolumeMapperFS.glsl.

uniform samplerBuffer uFacePlanes;   // plane (n, d); a fanned face: its fan's centre
uniform usamplerBuffer uFaceTopology; // front link, back link, flags, first vertex
uniform usamplerBuffer uVertexIds;   // four point ids per texel
uniform samplerBuffer uPoints;        // (x, y, z, normalised point scalar)
uniform int uMaxLoop;                 // faces of the largest cell
uniform float uDiagonal;              // of the grid, local units

const uint NoFace = 0xFFFFFFFFu;
const float Infinity = 3.0e38;

uvec4 Topology(uint f) { return texelFetch(uFaceTopology, int(f)); }

// The paper's TRAVERSEFACES step: the next face of the cell on side
// `front` of f, and the side of it that cell is on.
void Next(inout uint f, inout bool front)
{
  uvec4 t = Topology(f);
  uint next = front ? t.x : t.y;
  front = (t.z & (front ? FL_FLAG_PHI_IS_FRONT : FL_FLAG_BETA_IS_FRONT)) != 0u;
  f = next;
}

bool IsBoundary(uint f) { return Topology(f).y == NoFace; }
bool CellIsNonConvex(uint f, bool front)
{
  return (Topology(f).z & (front ? FL_FLAG_FRONT_CELL_NON_CONVEX : FL_FLAG_BACK_CELL_NON_CONVEX)) != 0u;
}
bool IsFanned(uint f) { return (Topology(f).z & FL_FLAG_FANNED) != 0u; }
bool WindingAlongNormal(uint f) { return (Topology(f).z & FL_FLAG_WINDING_ALONG_NORMAL) != 0u; }

vec4 PlaneTowards(uint f, bool front)
{
  vec4 p = texelFetch(uFacePlanes, int(f));
  return front ? p : -p;
}

vec3 FanCentre(uint f) { return texelFetch(uFacePlanes, int(f)).xyz; }

uint VertexBegin(uint f) { return Topology(f).w; }
uint VertexEnd(uint f) { return Topology(f + 1u).w; }
uint VertexPointId(uint k) { return texelFetch(uVertexIds, int(k >> 2u))[k & 3u]; }
vec4 VertexPointAndScalar(uint k) { return texelFetch(uPoints, int(VertexPointId(k))); }
vec3 VertexPoint(uint k) { return VertexPointAndScalar(k).xyz; }
