//VTK::FaceLinked::Structure::Dec
// vtkFaceLinkedStructureFS.glsl: access to the face-linked structure's GPU
// records (Module/FaceLinkedGPULayout.h documents them), as GPUStructure's
// accessors read them in C++ for FaceLinkedFloatTracer's view
// (Module/FaceLinkedFloatTracer.cxx). Part of vtkFaceLinkedVolumeMapperFS.glsl.

uniform samplerBuffer uFacePlanes;     // plane (n, d); a fanned face: its fan's centre (w: FanCode)
uniform usamplerBuffer uFaceLinks;     // front word, back word: link and flags
uniform usamplerBuffer uVertexIds;     // point ids, 16 or 32 bits, FL_IDS_PER_TEXEL (1 or 4) per texel
uniform samplerBuffer uPoints;          // (x, y, z, normalised point scalar)
#if FL_FAN_RECORDS == 1
uniform samplerBuffer uFanRecords;     // per fanned face reference, its uPoints texel
#endif
// The layout's variants are #defines (GPUStructure::ShaderDefines):
// FL_FACE_SIZE, the vertices of every face (0: they differ, and offsets are
// stored), FL_BRICK_SHIFT (0: 32-bit ids; 31: 16-bit ids in one brick
// based at 0; otherwise 16-bit ids in bricks of 2^FL_BRICK_SHIFT), and
// FL_HAS_FANS and FL_HAS_NON_CONVEX (0: no face of the grid is fanned, no
// cell non-convex; then the flags read as constants and the compiler drops
// the fan tests and the non-convex exit); and the mapper's FL_IDS_PER_TEXEL
// (1, or 4 where the ids exceed the texture buffer's texels).
#if FL_FACE_SIZE == 0
uniform usamplerBuffer uVertexOffsets; // first vertex reference of each face
#endif
#if FL_BRICK_SHIFT > 0 && FL_BRICK_SHIFT < 31
uniform usamplerBuffer uBrickBases;    // the lowest point id of each brick
#endif
uniform int uMaxLoop;                   // faces of the largest cell
uniform float uDiagonal;                // of the grid, local units

const uint NoFace = 0xFFFFFFFFu;
const float Infinity = 3.0e38;

uvec2 Links(uint f) { return texelFetch(uFaceLinks, int(f)).xy; }

// The paper's TRAVERSEFACES step: the next face of the cell on side
// `front` of f, and the side of it that cell is on, from one word.
void Next(inout uint f, inout bool front)
{
  uvec2 l = Links(f);
  uint w = front ? l.x : l.y;
  front = (w & FL_LINK_SIDE_IS_FRONT) != 0u;
  f = w & FL_LINK_MASK;
}

// The same from a face's link words already fetched: a loop over a cell's
// faces carries the current face's words, so that each visit fetches one
// texel of links (on llvmpipe a fetch is a call of about 40 instructions).
void NextFromLinks(inout uint f, inout bool front, uvec2 l)
{
  uint w = front ? l.x : l.y;
  front = (w & FL_LINK_SIDE_IS_FRONT) != 0u;
  f = w & FL_LINK_MASK;
}
bool LinksBoundary(uvec2 l) { return (l.y & FL_LINK_MASK) == FL_LINK_NONE; }
bool LinksFanned(uvec2 l) { return FL_HAS_FANS == 1 && (l.x & FL_LINK_FANNED) != 0u; }
bool LinksWindingAlongNormal(uvec2 l) { return (l.y & FL_LINK_WINDING_ALONG_NORMAL) != 0u; }

bool IsBoundary(uint f) { return (Links(f).y & FL_LINK_MASK) == FL_LINK_NONE; }
bool CellIsNonConvex(uint f, bool front)
{
#if FL_HAS_NON_CONVEX == 0
  return false;
#else
  uvec2 l = Links(f);
  return ((front ? l.x : l.y) & FL_LINK_CELL_NON_CONVEX) != 0u;
#endif
}
bool IsFanned(uint f) { return FL_HAS_FANS == 1 && (Links(f).x & FL_LINK_FANNED) != 0u; }
bool WindingAlongNormal(uint f) { return (Links(f).y & FL_LINK_WINDING_ALONG_NORMAL) != 0u; }

vec4 PlaneTowards(uint f, bool front)
{
  vec4 p = texelFetch(uFacePlanes, int(f));
  return front ? p : -p;
}

vec3 FanCentre(uint f) { return texelFetch(uFacePlanes, int(f)).xyz; }

#if FL_FAN_RECORDS == 1
// A fanned face's first fan record and its vertex count, from the w of its
// plane record (GPUStructure::FanCode).
uint FanCode(vec4 record) { return floatBitsToUint(record.w) - uint(FL_FAN_RECORD_BIAS); }
uint FanRecordBegin(vec4 record) { return FanCode(record) >> uint(FL_FAN_COUNT_BITS); }
uint FanRecordCount(vec4 record) { return (FanCode(record) & ((1u << uint(FL_FAN_COUNT_BITS)) - 1u)) + 3u; }
vec4 FanRecord(uint r) { return texelFetch(uFanRecords, int(r)); }
#endif

#if FL_FACE_SIZE > 0
uint VertexBegin(uint f) { return uint(FL_FACE_SIZE) * f; }
#else
uint VertexBegin(uint f) { return texelFetch(uVertexOffsets, int(f)).x; }
#endif
uint VertexEnd(uint f) { return VertexBegin(f + 1u); }
uint VertexPointId(uint k)
{
#if FL_IDS_PER_TEXEL == 1
  uint id = texelFetch(uVertexIds, int(k)).x;
#else
  uint id = texelFetch(uVertexIds, int(k >> 2u))[k & 3u];
#endif
#if FL_BRICK_SHIFT > 0 && FL_BRICK_SHIFT < 31
  id += texelFetch(uBrickBases, int(k >> uint(FL_BRICK_SHIFT))).x;
#endif
  return id;
}
vec4 VertexPointAndScalar(uint k) { return texelFetch(uPoints, int(VertexPointId(k))); }
vec3 VertexPoint(uint k) { return VertexPointAndScalar(k).xyz; }
