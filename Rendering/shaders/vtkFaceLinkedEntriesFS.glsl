//VTK::FaceLinked::Entries::Dec
// vtkFaceLinkedEntriesFS.glsl: the ray's entries into the mesh, from a BVH
// over the boundary faces (walk::FindEntries in Module/FaceLinkedWalk.h
// finds them all and sorts them; here they are enumerated in the same
// (t, face) order, one at a time). Part of vtkFaceLinkedVolumeMapperFS.glsl.

uniform samplerBuffer uBVHNodes;
uniform usamplerBuffer uBVHFaces;

// The first crossing of fanned boundary face f with orientation
// `direction` that comes after (prevT, prevFace) in (t, face) order, at or
// after tMin (Infinity if none): every triangle of the fan counts, as
// walk::FanCrossings lists them (a folded fan is entered twice).
float FanEntryAfter(uint f, int direction, float tMin, float prevT, uint prevFace)
{
  float best = Infinity;
  gCrossingOnEdge = false;
  uint b = VertexBegin(f), e = VertexEnd(f);
  vec3 c = WatertightTransform(FanCentre(f));
  vec3 p = WatertightTransform(VertexPoint(b));
  for (uint k = b; k < e; ++k)
  {
    ++gLoopIterations;
    uint k1 = k + 1u < e ? k + 1u : b;
    vec3 q = WatertightTransform(VertexPoint(k1));
    float u = EdgeFunction(p, q);
    float v = -Spoke(c, q);
    float w = Spoke(c, p);
    bool inside = !((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0));
    float det = u + v + w;
    if (inside && det != 0.0 && (det > 0.0 ? -1 : 1) == direction)
    {
      float T = (u * c.z + v * p.z + w * q.z) / det;
      bool after = T > prevT || (T == prevT && f > prevFace);
      if (after && T >= tMin && T < best)
      {
        best = T;
        gCrossingOnEdge = u == 0.0 || v == 0.0 || w == 0.0;
      }
    }
    p = q;
  }
  return best;
}

// Twice FanNonPlanarity of face f's size plus the Tie length: how near an
// edge of f a point lies on it (Walker::EdgeSlack).
float EdgeSlack(uint f, vec3 v, float tol)
{
  return 2.0 * FL_FAN_NON_PLANARITY * FaceSize(f) + tol * length(v);
}

// Whether point x lies in BVH node's box padded by slack (and the float
// boxes' own pad), and the node's children or faces as NodeInterval gives
// them: the point queries' node test (NearReentry, OnMeshBoundaryEdge).
bool NodeNearPoint(int node, vec3 x, float slack, out int first, out int count)
{
  vec4 lo = texelFetch(uBVHNodes, 2 * node);
  vec4 hi = texelFetch(uBVHNodes, 2 * node + 1);
  vec3 pad = FL_BOX_PAD * (hi.xyz - lo.xyz) + vec3(1e-6 * uDiagonal + slack);
  first = int(lo.w);
  count = int(hi.w);
  return !(any(lessThan(x, lo.xyz - pad)) || any(greaterThan(x, hi.xyz + pad)));
}

// The boundary face through which a run that left the mesh through boundary
// face x at t re-enters it at once (Walker::NearReentry: a concave boundary
// edge passed within rounding), NoFace if none; the lowest id among several.
// The faces near the point come from the BVH, each box padded by x's slack.
uint NearReentry(vec3 o, vec3 v, uint x, float t, float tol)
{
  vec3 p = o + t * v;
  float dx;
  uint kx = NearestPolygonEdge(x, p, dx);
  float slack = EdgeSlack(x, v, tol);
  if (dx > slack)
  {
    return NoFace;
  }
  vec3 nx = InwardNormalNear(x, kx);
  uint best = NoFace;
  int stack[64];
  int top = 0;
  stack[top++] = 0;
  while (top > 0 && !OverBudget())
  {
    ++gLoopIterations;
    int node = stack[--top];
    int first, count;
    if (!NodeNearPoint(node, p, slack, first, count))
    {
      continue;
    }
    if (count == 0)
    {
      if (top + 2 <= 64)
      {
        stack[top++] = first;    // right child
        stack[top++] = node + 1; // left child
      }
      continue;
    }
    for (int i = first; i < first + count; ++i)
    {
      ++gLoopIterations;
      uint g = texelFetch(uBVHFaces, i).x;
      if (g == x || (best != NoFace && g > best))
      {
        continue;
      }
      float dg;
      uint kg = NearestPolygonEdge(g, p, dg);
      if (dg > EdgeSlack(g, v, tol) || !(dot(InwardNormalNear(g, kg), v) > 0.0))
      {
        continue;
      }
      // g's vertex mean outside x: the two meet concavely.
      uint b = VertexBegin(g), e = VertexEnd(g);
      vec3 mean = vec3(0.0);
      for (uint k = b; k < e; ++k)
      {
        ++gLoopIterations;
        mean += VertexPoint(k);
      }
      mean /= float(e - b);
      if (dot(nx, mean - p) < 0.0)
      {
        best = g;
      }
    }
  }
  return best;
}

// Whether x lies on an edge of any boundary face, within that face's
// EdgeSlack (Walker::OnMeshBoundaryEdge): the faces near x from the BVH,
// each box padded by the slack of a face as large as the mesh. With
// `sumOutward`, all such faces are visited, and `outward` is the sum of
// their unit outward normals near x.
bool OnMeshBoundaryEdge(vec3 x, vec3 v, float tol, bool sumOutward, out vec3 outward)
{
  outward = vec3(0.0);
  bool on = false;
  float slack = 2.0 * FL_FAN_NON_PLANARITY * uDiagonal + tol * length(v);
  int stack[64];
  int top = 0;
  stack[top++] = 0;
  while (top > 0 && !OverBudget())
  {
    ++gLoopIterations;
    int node = stack[--top];
    int first, count;
    if (!NodeNearPoint(node, x, slack, first, count))
    {
      continue;
    }
    if (count == 0)
    {
      if (top + 2 <= 64)
      {
        stack[top++] = first;    // right child
        stack[top++] = node + 1; // left child
      }
      continue;
    }
    for (int i = first; i < first + count; ++i)
    {
      ++gLoopIterations;
      uint g = texelFetch(uBVHFaces, i).x;
      float dg;
      uint kg = NearestPolygonEdge(g, x, dg);
      if (dg <= EdgeSlack(g, v, tol))
      {
        on = true;
        if (!sumOutward)
        {
          return true;
        }
        outward -= normalize(InwardNormalNear(g, kg));
      }
    }
  }
  return on;
}

bool OnMeshBoundaryEdge(vec3 x, vec3 v, float tol)
{
  vec3 outward;
  return OnMeshBoundaryEdge(x, v, tol, false, outward);
}

vec3 InverseDirection(vec3 v)
{
  return vec3(v.x != 0.0 ? 1.0 / v.x : Infinity, v.y != 0.0 ? 1.0 / v.y : Infinity,
    v.z != 0.0 ? 1.0 / v.z : Infinity);
}

// The interval [t0, t1] of the line o + t v in BVH node's padded box (empty
// where t0 > t1), and the node's children or faces (count 0: an inner node,
// its children first and node + 1).
void NodeInterval(int node, vec3 o, vec3 v, vec3 inv, out float t0, out float t1, out int first, out int count)
{
  vec4 lo = texelFetch(uBVHNodes, 2 * node);
  vec4 hi = texelFetch(uBVHNodes, 2 * node + 1);
  // Slab test on the padded box (float boxes from double ones).
  vec3 pad = FL_BOX_PAD * (hi.xyz - lo.xyz) + vec3(1e-6 * uDiagonal);
  vec3 ta = (lo.xyz - pad - o) * inv, tb = (hi.xyz + pad - o) * inv;
  vec3 tlo = min(ta, tb), thi = max(ta, tb);
  for (int k = 0; k < 3; ++k)
  {
    if (v[k] == 0.0)
    {
      bool outside = o[k] < lo[k] - pad[k] || o[k] > hi[k] + pad[k];
      tlo[k] = outside ? Infinity : -Infinity;
      thi[k] = outside ? -Infinity : Infinity;
    }
  }
  t0 = max(max(tlo.x, tlo.y), tlo.z);
  t1 = min(min(thi.x, thi.y), thi.z);
  count = int(hi.w);
  first = int(lo.w);
}

// Where the line enters the mesh through boundary face f (walk::FindEntries)
// after (prevT, prevFace) in (t, face) order, at or after tMin; Infinity if
// it does not. Boundary faces face their cell, so along the stored
// winding's normal when that runs along the plane normal; the watertight
// test of a fanned face's fan or a planar face's triangles.
float EntryThrough(uint f, vec3 o, vec3 v, float tMin, float prevT, uint prevFace)
{
  int direction = WindingAlongNormal(f) ? 1 : -1;
  if (IsFanned(f))
  {
    return FanEntryAfter(f, direction, tMin, prevT, prevFace);
  }
  float t;
  return CrossPlanarFace(f, o, v, direction, t) ? t : Infinity;
}

// The entry (t, face) after (prevT, prevFace) in (t, face) order, with
// t >= tMin: the next boundary face the line o + t v enters through.
void NextEntry(vec3 o, vec3 v, float tMin, float prevT, uint prevFace, out float entryT, out uint entryFace)
{
  entryT = Infinity;
  entryFace = NoFace;
  vec3 inv = InverseDirection(v);
  int stack[64];
  int top = 0;
  stack[top++] = 0;
  while (top > 0 && !OverBudget())
  {
    ++gLoopIterations;
    int node = stack[--top];
    float t0, t1;
    int first, count;
    NodeInterval(node, o, v, inv, t0, t1, first, count);
    if (t0 > t1 || t1 < tMin || t0 > entryT)
    {
      continue;
    }
    if (count == 0)
    {
      if (top + 2 <= 64)
      {
        stack[top++] = first;    // right child
        stack[top++] = node + 1; // left child
      }
      continue;
    }
    for (int i = first; i < first + count; ++i)
    {
      ++gLoopIterations;
      uint f = texelFetch(uBVHFaces, i).x;
      float t = EntryThrough(f, o, v, tMin, prevT, prevFace);
      bool after = t > prevT || (t == prevT && f > prevFace);
      bool better = t < entryT || (t == entryT && f < entryFace);
      if (t < Infinity && t >= tMin && after && better)
      {
        entryT = t;
        entryFace = f;
      }
    }
  }
}

// Rasterized entries (the paper's section 4.2): the boundary triangles
// nearest and farthest along each pixel's ray, drawn before the first pass
// (vtkFaceLinkedVolumeMapper: EntryHints) and read here as hints. They stand
// for a BVH query only where nothing can come before them: the line meets
// the mesh's box at t >= 0 only (no entry behind the near plane, the camera
// outside), and (the caller's part) the parts do not overlap. The nearest
// is the first entry if the exact test through that face says so, off its
// triangles' edges (else: the BVH, whose (t, face) order decides between
// faces that share the crossing); a run that leaves the mesh through the
// farthest has no entry after it.
uint gNearHint = NoFace, gFarHint = NoFace;
void SetEntryHints(vec3 o, vec3 v, uvec2 hints)
{
  float t0, t1;
  int first, count;
  NodeInterval(0, o, v, InverseDirection(v), t0, t1, first, count);
  if (t0 >= 0.0)
  {
    gNearHint = hints.x > 0u ? hints.x - 1u : NoFace;
    gFarHint = hints.y > 0u ? hints.y - 1u : NoFace;
  }
}
