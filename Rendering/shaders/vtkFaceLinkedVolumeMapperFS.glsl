//VTK::System::Dec
// vtkFaceLinkedVolumeMapperFS.glsl: per pixel, the face-linked walk of
// Muigg et al. (figure 6) and emission-absorption compositing.
//
// The same algorithm as Module/FaceLinkedTraversal.cxx (FaceLinkedTracer)
// with the same names, in float32 in the structure's local frame. The
// buffers and their layout are documented in Module/FaceLinkedGPULayout.h.
// Rays run from the near plane (t = 0) to the far plane or the opaque depth
// (t = tFar); entries into the mesh, also behind the near plane (camera
// inside), come from a BVH over the boundary faces.
//VTK::Output::Dec

in vec2 texCoord;

uniform samplerBuffer uFacePlanes;
uniform usamplerBuffer uFaceTopology;
uniform usamplerBuffer uVertexIds;
uniform samplerBuffer uPoints;
uniform samplerBuffer uFaceCellValues;
uniform samplerBuffer uBVHNodes;
uniform usamplerBuffer uBVHFaces;
uniform sampler2D uTransferFunction; // RGBA over [uScalarRange.x, .y]
uniform sampler2D uOpaqueDepth;
// Interpolation and integration modes (Module/RenderModes.h).
uniform int uInterpolation;  // 1 CellConstant, 2 SegmentLinear, 3 MeanValue
uniform int uPreIntegrated;  // 1: partial pre-integration, 0: sampled
// Pre-integration (Module/PreIntegration.h): psi over (g_front, g_back),
// g = sqrt(x) / (1 + sqrt(x)); the piecewise-linear (r, g, b, extinction) nodes.
uniform sampler2D uPsiTable;
uniform samplerBuffer uOpticalX; // node scalars, increasing
uniform samplerBuffer uOpticalY; // (r, g, b, extinction per world unit)
uniform int uOpticalCount;
uniform vec4 uOpticalBelow, uOpticalAbove;
// Transparent-cell skipping: entry i counts the transfer-function table
// entries 0..i with opacity > 0.
uniform samplerBuffer uOpacityPrefix;
uniform int uSkipTransparent;

// The pixel's ray: its points on the near and far planes are affine in the
// pixel's NDC (x, y), computed in double on the CPU (a float unprojection
// through w cancels badly when far/near is large). Local frame.
uniform vec3 uNearOrigin, uNearDX, uNearDY; // near point = origin + x dx + y dy
uniform vec3 uFarOrigin, uFarDX, uFarDY;
uniform mat3 uLocalToWorldLinear; // world lengths of local vectors
// Opaque depth -> ray parameter: eye depths of the clipping planes.
uniform vec2 uClipRange;
uniform int uParallel;
uniform vec2 uScalarRange;
uniform float uUnitDistance;
uniform float uSampleDistance; // world units, point scalars
uniform int uMaxLoop;          // faces of the largest cell
uniform int uMaxCrossings;     // bound on face crossings per ray
uniform float uDiagonal;       // of the grid, local units
uniform int uUseDepth;
// Clipping planes (vtkAbstractMapper::AddClippingPlane) in the local frame:
// the half-space n.x + d >= 0 is kept.
uniform int uNumberOfClippingPlanes;
uniform vec4 uClippingPlanes[6];
uniform int uClampColor;   // 0: colour 0 outside the transfer function's range
uniform int uClampOpacity; // 0: opacity 0 outside it

// llvmpipe (Mesa's CPU driver, this project's CI) ends the loops of a shader
// invocation after 65535 iterations in all, shared by every loop
// (LP_MAX_TGSI_LOOP_ITERATIONS in Mesa's gallivm): a ray cut off there comes
// out silently wrong. Every loop below counts its iterations here; past
// uLoopBudget (set below that limit on llvmpipe, unbounded elsewhere) the ray
// is given up and drawn magenta like any ray that cannot be completed.
uniform int uLoopBudget;
int gLoopIterations = 0;
bool OverBudget() { return gLoopIterations > uLoopBudget; }

const uint NoFace = 0xFFFFFFFFu;
const float Infinity = 3.0e38;

// --- structure access ------------------------------------------------------

uvec4 Topology(uint f) { return texelFetch(uFaceTopology, int(f)); }

// The paper's TRAVERSEFACES step: the next face of the cell on side
// `front` of f, and the side of it that cell is on.
void Next(inout uint f, inout bool front)
{
  uvec4 t = Topology(f);
  uint next = front ? t.x : t.y;
  front = (t.z & (front ? 1u : 2u)) != 0u;
  f = next;
}

bool IsBoundary(uint f) { return Topology(f).y == NoFace; }
bool CellIsNonConvex(uint f, bool front) { return (Topology(f).z & (front ? 4u : 8u)) != 0u; }

vec4 PlaneTowards(uint f, bool front)
{
  vec4 p = texelFetch(uFacePlanes, int(f));
  return front ? p : -p;
}

vec3 FacePoint(uint k) { return texelFetch(uPoints, int(texelFetch(uVertexIds, int(k)).x)).xyz; }

// --- polygon geometry (PolygonGeometry.h) ------------------------------------

void PlaneFrame(vec3 n, out vec3 u, out vec3 v)
{
  vec3 a = abs(n.x) < 0.6 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
  u = normalize(cross(n, a));
  v = cross(n, u);
}

// Distance from x to face f in its plane: 0 inside (even-odd rule), else
// to the nearest edge. Also returns the face's diameter estimate (its
// largest edge-to-first-vertex distance) in `size`.
float DistanceOutsidePolygon(vec3 x, uint f, out float size)
{
  uvec4 t = Topology(f);
  uint first = t.w, end = Topology(f + 1u).w;
  size = 0.0;
  if (first == end)
  {
    return 0.0; // a face uploaded without its polygon: never tie-critical
  }
  vec3 n = texelFetch(uFacePlanes, int(f)).xyz;
  vec3 U, V;
  PlaneFrame(n, U, V);
  vec2 q = vec2(dot(x, U), dot(x, V));
  bool inside = false;
  float best = Infinity;
  vec3 p0 = FacePoint(first);
  vec3 prev3 = FacePoint(end - 1u);
  vec2 b = vec2(dot(prev3, U), dot(prev3, V));
  for (uint k = first; k < end; ++k)
  {
    ++gLoopIterations;
    vec3 p3 = FacePoint(k);
    size = max(size, length(p3 - p0));
    vec2 a = vec2(dot(p3, U), dot(p3, V));
    if ((a.y > q.y) != (b.y > q.y) && q.x < (b.x - a.x) * (q.y - a.y) / (b.y - a.y) + a.x)
    {
      inside = !inside;
    }
    vec2 e = b - a;
    float len2 = dot(e, e);
    float s = len2 > 0.0 ? clamp(dot(q - a, e) / len2, 0.0, 1.0) : 0.0;
    best = min(best, length(a + s * e - q));
    b = a;
  }
  return inside ? 0.0 : best;
}

// Mean value coordinates of x on face f applied to the point scalars
// (stable tan(alpha/2) on both sides of pi/2, as in PolygonGeometry.h).
float FaceScalar(uint f, vec3 x)
{
  uvec4 t = Topology(f);
  uint first = t.w, end = Topology(f + 1u).w;
  vec3 n = texelFetch(uFacePlanes, int(f)).xyz;
  vec3 U, V;
  PlaneFrame(n, U, V);
  vec2 q = vec2(dot(x, U), dot(x, V));
  float scale = 0.0;
  for (uint k = first; k < end; ++k)
  {
    ++gLoopIterations;
    vec3 p = FacePoint(k);
    scale = max(scale, length(vec2(dot(p, U), dot(p, V)) - q));
  }
  float eps = 1e-6 * max(scale, 1e-30);
  float sumW = 0.0, sumWF = 0.0;
  // tan of the half angle at the last edge (last vertex -> first vertex).
  vec4 pl = texelFetch(uPoints, int(texelFetch(uVertexIds, int(end - 1u)).x));
  vec4 pf = texelFetch(uPoints, int(texelFetch(uVertexIds, int(first)).x));
  vec2 sl = vec2(dot(pl.xyz, U), dot(pl.xyz, V)) - q;
  vec2 sf = vec2(dot(pf.xyz, U), dot(pf.xyz, V)) - q;
  float tPrev;
  {
    float rl = length(sl), rf = length(sf);
    float a2 = sl.x * sf.y - sl.y * sf.x, d = dot(sl, sf);
    tPrev = d >= 0.0 ? a2 / (rl * rf + d) : (rl * rf - d) / a2;
  }
  for (uint k = first; k < end; ++k)
  {
    ++gLoopIterations;
    uint k1 = k + 1u < end ? k + 1u : first;
    vec4 pi = texelFetch(uPoints, int(texelFetch(uVertexIds, int(k)).x));
    vec4 pj = texelFetch(uPoints, int(texelFetch(uVertexIds, int(k1)).x));
    vec2 si = vec2(dot(pi.xyz, U), dot(pi.xyz, V)) - q;
    vec2 sj = vec2(dot(pj.xyz, U), dot(pj.xyz, V)) - q;
    float ri = length(si), rj = length(sj);
    if (ri <= eps)
    {
      return pi.w; // at a vertex
    }
    float a2 = si.x * sj.y - si.y * sj.x, d = dot(si, sj);
    if (abs(a2) <= eps * (ri + rj) && d < 0.0)
    {
      return (rj * pi.w + ri * pj.w) / (ri + rj); // on an edge
    }
    float tCur = d >= 0.0 ? a2 / (ri * rj + d) : (ri * rj - d) / a2;
    float w = (tPrev + tCur) / ri;
    sumW += w;
    sumWF += w * pi.w;
    tPrev = tCur;
  }
  return abs(sumW) > 1e-30 ? sumWF / sumW : pf.w;
}

// --- boundary entries (FaceLinkedTracer::FindEntries) -----------------------

// The entry (t, face) after (prevT, prevFace) in (t, face) order, with
// t >= tMin: the next boundary face the line o + t v enters through.
void NextEntry(vec3 o, vec3 v, float tMin, float prevT, uint prevFace, out float entryT, out uint entryFace)
{
  entryT = Infinity;
  entryFace = NoFace;
  vec3 inv = vec3(v.x != 0.0 ? 1.0 / v.x : Infinity, v.y != 0.0 ? 1.0 / v.y : Infinity,
    v.z != 0.0 ? 1.0 / v.z : Infinity);
  int stack[48];
  int top = 0;
  stack[top++] = 0;
  while (top > 0 && !OverBudget())
  {
    ++gLoopIterations;
    int node = stack[--top];
    vec4 lo = texelFetch(uBVHNodes, 2 * node);
    vec4 hi = texelFetch(uBVHNodes, 2 * node + 1);
    // Slab test on the padded box (float boxes from double ones).
    vec3 pad = 1e-5 * (hi.xyz - lo.xyz) + vec3(1e-6 * uDiagonal);
    vec3 ta = (lo.xyz - pad - o) * inv, tb = (hi.xyz + pad - o) * inv;
    vec3 tlo = min(ta, tb), thi = max(ta, tb);
    for (int k = 0; k < 3; ++k)
    {
      ++gLoopIterations;
      if (v[k] == 0.0)
      {
        bool outside = o[k] < lo[k] - pad[k] || o[k] > hi[k] + pad[k];
        tlo[k] = outside ? Infinity : -Infinity;
        thi[k] = outside ? -Infinity : Infinity;
      }
    }
    float t0 = max(max(tlo.x, tlo.y), tlo.z), t1 = min(min(thi.x, thi.y), thi.z);
    if (t0 > t1 || t1 < tMin || t0 > entryT)
    {
      continue;
    }
    int count = int(hi.w), first = int(lo.w);
    if (count == 0)
    {
      if (top + 2 <= 48)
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
      vec4 p = texelFetch(uFacePlanes, int(f));
      float denom = dot(p.xyz, v);
      if (!(denom > 0.0))
      {
        continue; // only faces the ray enters by (they face their cell)
      }
      float t = (p.w - dot(p.xyz, o)) / denom;
      bool after = t > prevT || (t == prevT && f > prevFace);
      bool better = t < entryT || (t == entryT && f < entryFace);
      if (t < tMin || !after || !better)
      {
        continue;
      }
      float size;
      if (DistanceOutsidePolygon(o + t * v, f, size) <= 1e-5 * size)
      {
        entryT = t;
        entryFace = f;
      }
    }
  }
}

// --- compositing (EmissionAbsorption.h) -------------------------------------

vec4 Lookup(float s)
{
  if (isnan(s))
  {
    return vec4(0.0); // NaN (and infinite, uploaded as NaN) scalars are transparent
  }
  float u = (s - uScalarRange.x) / max(uScalarRange.y - uScalarRange.x, 1e-30);
  float n = float(textureSize(uTransferFunction, 0).x);
  vec4 c = texture(uTransferFunction, vec2((clamp(u, 0.0, 1.0) * (n - 1.0) + 0.5) / n, 0.5));
  if (u < 0.0 || u > 1.0)
  {
    // VTK's functions with clamping off are zero outside their range.
    c.rgb = uClampColor == 1 ? c.rgb : vec3(0.0);
    c.a = uClampOpacity == 1 ? c.a : 0.0;
  }
  return c;
}

void Add(inout vec4 acc, vec4 rgba, float len)
{
  if (rgba.a <= 0.0 || len <= 0.0)
  {
    return;
  }
  float alpha = rgba.a >= 1.0 ? 1.0 : 1.0 - pow(1.0 - rgba.a, len / uUnitDistance);
  float w = (1.0 - acc.a) * alpha;
  acc.rgb += w * rgba.rgb;
  acc.a += w;
}

void AddSegment(inout vec4 acc, float s0, float s1, float len)
{
  if (isnan(s0) || isnan(s1) || len <= 0.0)
  {
    return;
  }
  if (s0 == s1)
  {
    Add(acc, Lookup(s0), len);
    return;
  }
  int n = int(clamp(ceil(len / uSampleDistance), 1.0, 512.0));
  float h = len / float(n);
  for (int i = 0; i < n && acc.a < 0.995 && !OverBudget(); ++i)
  {
    ++gLoopIterations;
    Add(acc, Lookup(mix(s0, s1, (float(i) + 0.5) / float(n))), h);
  }
}

// True when the transfer function's opacity is zero on all of [lo, hi]
// (conservatively: on every table entry the lookups there can touch).
bool Transparent(float lo, float hi)
{
  if (uSkipTransparent == 0 || isnan(lo) || isnan(hi))
  {
    return false;
  }
  float n = float(textureSize(uTransferFunction, 0).x);
  float scale = (n - 1.0) / max(uScalarRange.y - uScalarRange.x, 1e-30);
  int i0 = int(floor(clamp((lo - uScalarRange.x) * scale, 0.0, n - 1.0)));
  int i1 = int(ceil(clamp((hi - uScalarRange.x) * scale, 0.0, n - 1.0)));
  float before = i0 > 0 ? texelFetch(uOpacityPrefix, i0 - 1).x : 0.0;
  return texelFetch(uOpacityPrefix, i1).x - before == 0.0;
}

// --- partial pre-integration (PreIntegration.h) -----------------------------

float OpticalX(int k) { return texelFetch(uOpticalX, k).x; }

// The first node with X > s (upper) or X >= s (!upper).
int NodeBound(float s, bool upper)
{
  int lo = 0, hi = uOpticalCount;
  while (lo < hi)
  {
    ++gLoopIterations;
    int mid = (lo + hi) / 2;
    float x = OpticalX(mid);
    if (upper ? x <= s : x < s)
    {
      lo = mid + 1;
    }
    else
    {
      hi = mid;
    }
  }
  return lo;
}

// (r, g, b, extinction) at s on node interval k (-1: below the nodes).
vec4 OpticalAt(int k, float s)
{
  if (k < 0)
  {
    return uOpticalBelow;
  }
  if (k >= uOpticalCount - 1)
  {
    return uOpticalAbove;
  }
  float x0 = OpticalX(k), x1 = OpticalX(k + 1);
  return mix(texelFetch(uOpticalY, k), texelFetch(uOpticalY, k + 1), (s - x0) / (x1 - x0));
}

float Psi(float a, float b)
{
  vec2 r = sqrt(vec2(a, b));
  vec2 g = r / (1.0 + r); // the table's variable (PreIntegration.h)
  float n = float(textureSize(uPsiTable, 0).x);
  return texture(uPsiTable, (g * (n - 1.0) + 0.5) / n).r;
}

void AddLinearPiece(inout vec4 acc, vec4 front, vec4 back, float len)
{
  float a = front.w * len, b = back.w * len;
  if (!(len > 0.0) || (a <= 0.0 && b <= 0.0))
  {
    return;
  }
  float zeta = exp(-0.5 * (a + b));
  float psi = Psi(a, b);
  vec3 light = front.rgb * (1.0 - psi) + back.rgb * max(psi - zeta, 0.0);
  acc.rgb += (1.0 - acc.a) * light;
  acc.a += (1.0 - acc.a) * (1.0 - zeta);
}

// A segment whose scalar runs linearly from s0 to s1, cut at the nodes.
void AddSegmentPreIntegrated(inout vec4 acc, float s0, float s1, float len)
{
  if (isnan(s0) || isnan(s1) || !(len > 0.0))
  {
    return;
  }
  if (s0 == s1)
  {
    vec4 y = OpticalAt(NodeBound(s0, true) - 1, s0);
    AddLinearPiece(acc, y, y, len);
    return;
  }
  int b = NodeBound(min(s0, s1), true);
  int e = NodeBound(max(s0, s1), false);
  int count = e - b;
  bool up = s1 > s0;
  float sa = s0;
  for (int i = 0; i <= count && acc.a < 0.995 && !OverBudget(); ++i)
  {
    ++gLoopIterations;
    float sb = i < count ? OpticalX(up ? b + i : e - 1 - i) : s1;
    // The piece lies on node interval b - 1 + i (rising) or e - 1 - i.
    int k = up ? b - 1 + i : e - 1 - i;
    AddLinearPiece(acc, OpticalAt(k, sa), OpticalAt(k, sb), (sb - sa) / (s1 - s0) * len);
    sa = sb;
  }
}

// --- 3D mean value coordinates (MeanValueCoordinates3D.h) -------------------

// One triangle's contribution to Ju et al.'s weights at x (vertices with
// their scalar in w). Returns true, with the interpolated value, where x is
// at a vertex or on the triangle. The angles and the spherical triangle's
// cosines come straight from cross products, e_k = u_k x u_(k+1)
// (MeanValueCoordinates3D.h says why: the published sqrt(1 - c^2) loses
// digits near a face). Written out per vertex: no loops (they would count
// against llvmpipe's loop budget) and no dynamically indexed arrays.
bool TriangleMeanValue(vec4 A, vec4 B, vec4 C, vec3 x, float eps, inout float sumW,
  inout float sumWF, out float value)
{
  vec3 da = A.xyz - x, db = B.xyz - x, dc = C.xyz - x;
  float ra = length(da), rb = length(db), rc = length(dc);
  bool exact = ra < eps || rb < eps || rc < eps;
  value = ra < eps ? A.w : (rb < eps ? B.w : C.w);
  if (!exact)
  {
    vec3 ua = da / ra, ub = db / rb, uc = dc / rc;
    vec3 eab = cross(ua, ub), ebc = cross(ub, uc), eca = cross(uc, ua);
    float sc = length(eab), sa = length(ebc), sb = length(eca); // sines of the angles
    float tc = atan(sc, dot(ua, ub)), ta = atan(sa, dot(ub, uc)), tb = atan(sb, dot(uc, ua));
    float h = 0.5 * (ta + tb + tc);
    float D = dot(ua, ebc);
    if (abs(D) <= 1e-6 || min(sa, min(sb, sc)) <= 0.0)
    {
      // In the triangle's plane: on it (h = pi), barycentric coordinates;
      // outside it, no contribution.
      vec3 w = vec3(sa * rb * rc, sb * rc * ra, sc * ra * rb);
      float sw = w.x + w.y + w.z;
      exact = 3.14159265 - h < 1e-3 && sw > 0.0;
      value = exact ? dot(w, vec3(A.w, B.w, C.w)) / sw : value;
    }
    else
    {
      float ca = -dot(eab, eca) / (sc * sb);
      float cb = -dot(ebc, eab) / (sa * sc);
      float cc = -dot(eca, ebc) / (sb * sa);
      float wa = (ta - cb * tc - cc * tb) * sa / (ra * D);
      float wb = (tb - cc * ta - ca * tc) * sb / (rb * D);
      float wc = (tc - ca * tb - cb * ta) * sc / (rc * D);
      sumW += wa + wb + wc;
      sumWF += wa * A.w + wb * B.w + wc * C.w;
    }
  }
  return exact;
}

// The scalar at x inside the cell on side `front` of face `face`, by Ju et
// al.'s coordinates over the cell's faces, fan-triangulated from their first
// vertex and oriented away from the cell.
float CellMeanValue(uint face, bool front, vec3 x, float size)
{
  float eps = 1e-6 * size;
  float sumW = 0.0, sumWF = 0.0, sumF = 0.0, count = 0.0;
  uint f = face;
  bool side = front;
  bool exact = false;
  float exactValue = 0.0;
  for (int visits = 0; visits < uMaxLoop && !exact; ++visits)
  {
    ++gLoopIterations;
    uvec4 t = Topology(f);
    uint first = t.w, end = Topology(f + 1u).w;
    // Outward: reverse the stored order when it winds about the normal
    // towards this cell.
    bool reverse = ((t.z & 16u) != 0u) == side;
    vec4 p0 = texelFetch(uPoints, int(texelFetch(uVertexIds, int(first)).x));
    vec4 pb = texelFetch(uPoints, int(texelFetch(uVertexIds, int(first + 1u)).x));
    for (uint k = first + 2u; k < end && !exact; ++k)
    {
      ++gLoopIterations;
      vec4 pc = texelFetch(uPoints, int(texelFetch(uVertexIds, int(k)).x));
      exact = TriangleMeanValue(p0, reverse ? pc : pb, reverse ? pb : pc, x, eps, sumW, sumWF,
        exactValue);
      pb = pc;
    }
    sumF += p0.w;
    count += 1.0;
    Next(f, side);
    if (f == face)
    {
      break;
    }
  }
  if (exact)
  {
    return exactValue;
  }
  return abs(sumW) > 0.0 ? sumWF / sumW : sumF / max(count, 1.0);
}

// Range of the point scalars over the cell's vertices, and the cell's size
// (largest vertex distance from the first vertex).
void CellScalarRange(uint face, bool front, out float lo, out float hi, out float size)
{
  lo = Infinity;
  hi = -Infinity;
  size = 0.0;
  uint f = face;
  bool side = front;
  vec3 origin = FacePoint(Topology(face).w);
  for (int visits = 0; visits < uMaxLoop; ++visits)
  {
    ++gLoopIterations;
    uint first = Topology(f).w, end = Topology(f + 1u).w;
    for (uint k = first; k < end; ++k)
    {
      ++gLoopIterations;
      vec4 p = texelFetch(uPoints, int(texelFetch(uVertexIds, int(k)).x));
      lo = min(lo, p.w);
      hi = max(hi, p.w);
      size = max(size, length(p.xyz - origin));
    }
    Next(f, side);
    if (f == face)
    {
      break;
    }
  }
}

// MeanValue: the scalar at the midpoints of n equal steps of [ta, tb];
// Sampled composites them as constant steps, PreIntegrated the linear pieces
// between consecutive midpoints (constant over the half steps at the ends).
// Convex cells whose vertex range is transparent are skipped: inside a
// convex cell the coordinates are positive, so the scalar stays in that
// range.
void AddMeanValueSegment(inout vec4 acc, uint face, bool front, vec3 o, vec3 v, float ta, float tb,
  float len)
{
  float lo, hi, size;
  CellScalarRange(face, front, lo, hi, size);
  if (len > 0.0 && (CellIsNonConvex(face, front) || !Transparent(lo, hi)))
  {
    int n = int(clamp(ceil(len / uSampleDistance), 1.0, 512.0));
    float h = len / float(n);
    float prev = 0.0;
    for (int i = 0; i < n && acc.a < 0.995 && !OverBudget(); ++i)
    {
      ++gLoopIterations;
      float s = CellMeanValue(face, front, o + mix(ta, tb, (float(i) + 0.5) / float(n)) * v, size);
      if (uPreIntegrated == 0)
      {
        Add(acc, Lookup(s), h);
      }
      else
      {
        AddSegmentPreIntegrated(acc, i == 0 ? s : prev, s, i == 0 ? 0.5 * h : h);
      }
      prev = s;
    }
    if (uPreIntegrated == 1)
    {
      AddSegmentPreIntegrated(acc, prev, prev, 0.5 * h);
    }
  }
}

// --- the walk (FaceLinkedTracer::Walk) --------------------------------------

// Lines 7-17 of figure 6: advances (f, side) to the next face of the cell
// entered through entryFace; false once the loop is back at entryFace. s is
// the distance at which the ray leaves through f, or Infinity where it
// cannot (it runs into the cell there, or f was just crossed at this t).
bool NextExitCandidate(inout uint f, inout bool side, uint entryFace, uint avoidA, uint avoidB,
  vec3 o, vec3 v, out float s)
{
  Next(f, side);
  s = Infinity;
  if (f == entryFace)
  {
    return false;
  }
  if (f != avoidA && f != avoidB)
  {
    vec4 pl = PlaneTowards(f, side);
    float denom = dot(pl.xyz, v);
    if (denom < 0.0)
    {
      s = (pl.w - dot(pl.xyz, o)) / denom;
    }
  }
  return true;
}

// Exit of the current cell: figure 6's nearest plane, near-ties decided by
// the polygons (interior before boundary), or in a non-convex cell the
// nearest crossing ahead whose polygon holds the point.
bool ChooseExit(vec3 o, vec3 v, uint entryFace, bool entrySide, float t, float tol,
  uint avoidA, uint avoidB, bool polygonExits, out uint exitFace, out bool exitSide, out float exitT)
{
  bool nonConvex = polygonExits || CellIsNonConvex(entryFace, entrySide);
  float minT = Infinity;
  float secondT = Infinity;
  uint f = entryFace;
  bool side = entrySide;
  exitFace = NoFace;
  float s;
  for (int visits = 0;
       visits < uMaxLoop && NextExitCandidate(f, side, entryFace, avoidA, avoidB, o, v, s); ++visits)
  {
    ++gLoopIterations;
    if (s < minT)
    {
      secondT = minT;
      minT = s;
      exitFace = f;
      exitSide = side;
    }
    else
    {
      secondT = min(secondT, s);
    }
  }
  if (exitFace == NoFace)
  {
    return false;
  }
  exitT = minT;
  if (!nonConvex && secondT > minT + tol)
  {
    return true; // the common case: one nearest plane
  }
  // Second pass over the faces.
  vec3 xTie = o + max(t, minT) * v;
  float bestKey = Infinity, bestT = Infinity, closestMiss = Infinity, closestT = Infinity;
  uint best = NoFace, closest = NoFace;
  bool bestSide = true, closestSide = true;
  float inside = 1e-6 * uDiagonal;
  f = entryFace;
  side = entrySide;
  for (int visits = 0;
       visits < uMaxLoop && NextExitCandidate(f, side, entryFace, avoidA, avoidB, o, v, s); ++visits)
  {
    ++gLoopIterations;
    if (s == Infinity)
    {
      continue;
    }
    float size;
    if (nonConvex)
    {
      float miss = DistanceOutsidePolygon(o + max(t, s) * v, f, size);
      if (s < t - tol - 0.05 * size / length(v))
      {
        continue;
      }
      miss /= max(size, 1e-30);
      if (miss <= 1e-5 && s >= t - tol && s < bestT)
      {
        best = f; bestSide = side; bestT = s;
      }
      if (miss < closestMiss || (miss == closestMiss && s < closestT))
      {
        closest = f; closestSide = side; closestMiss = miss; closestT = s;
      }
    }
    else if (s <= minT + tol)
    {
      float outside = DistanceOutsidePolygon(xTie, f, size);
      float key = (outside <= inside ? 0.0 : outside) + (IsBoundary(f) ? inside : 0.0);
      if (key < bestKey || (key == bestKey && s < bestT))
      {
        best = f; bestSide = side; bestKey = key; bestT = s;
      }
    }
  }
  if (best != NoFace)
  {
    exitFace = best; exitSide = bestSide; exitT = bestT;
  }
  else if (closest != NoFace)
  {
    exitFace = closest; exitSide = closestSide; exitT = closestT;
  }
  return true;
}

float CellValue(uint f, bool front)
{
  vec2 v = texelFetch(uFaceCellValues, int(f)).xy;
  return front ? v.x : v.y;
}

// Walks one run from a boundary entry; composites the parts in
// [tNear, tFar]. Returns false when the ray cannot be completed (pixel marked).
bool Walk(vec3 o, vec3 v, float lenScale, uint startFace, float tStart, float tNear, float tFar, float tol,
  inout int crossings, inout float tEnd, inout vec4 acc)
{
  uint entryFace = startFace;
  bool entrySide = true;
  float t = tStart;
  uint zeroA = NoFace, zeroB = NoFace; // faces crossed since t last advanced
  int zeroSteps = 0;
  // Cycles: in float32 the planes of warped faces need not agree where a
  // ray runs nearly along them, and the walk can zig-zag between the cells
  // around such a face, crossing their planes outside their polygons with t
  // creeping forward, until the crossing bound gives the ray up (seen: rays
  // parallel to the z axis in perturbed hexahedra, 10 of 25,600 at
  // perturbation 0.2). A face crossed again within four steps reveals it;
  // the next 16 exits are then chosen as in a non-convex cell: the nearest
  // crossing whose polygon holds the hit point.
  uint recent0 = NoFace, recent1 = NoFace, recent2 = NoFace, recent3 = NoFace;
  int polygonSteps = 0;
  // The exit scalar of one segment is the entry scalar of the next (same
  // face, same point): carried over so that each polygon interpolation runs
  // once per crossing, not twice.
  bool haveEntryScalar = false;
  float entryScalar = 0.0;
  while (true)
  {
    ++gLoopIterations;
    if (++crossings > uMaxCrossings || OverBudget())
    {
      return false;
    }
    uint exitFace;
    bool exitSide;
    float exitT;
    if (!ChooseExit(o, v, entryFace, entrySide, t, tol, zeroA, zeroB, polygonSteps > 0, exitFace,
          exitSide, exitT))
    {
      return false;
    }
    float tExit = max(t, exitT);
    float a = max(t, tNear), b = min(tExit, tFar);
    if (b > a && uInterpolation == 3)
    {
      AddMeanValueSegment(acc, entryFace, entrySide, o, v, a, b, (b - a) * lenScale);
    }
    else if (b > a)
    {
      float s0, s1;
      if (uInterpolation == 2)
      {
        float fa = haveEntryScalar ? entryScalar : FaceScalar(entryFace, o + t * v);
        float fb = FaceScalar(exitFace, o + tExit * v);
        entryScalar = fb;
        haveEntryScalar = true;
        float span = tExit - t;
        s0 = span > 0.0 ? mix(fa, fb, (a - t) / span) : fa;
        s1 = span > 0.0 ? mix(fa, fb, (b - t) / span) : fb;
      }
      else
      {
        s0 = s1 = CellValue(entryFace, entrySide);
      }
      if (s0 == s1)
      {
        Add(acc, Lookup(s0), (b - a) * lenScale); // exact in either mode
      }
      else if (Transparent(min(s0, s1), max(s0, s1)))
      {
        // adds nothing: skip the sampling
      }
      else if (uPreIntegrated == 1)
      {
        AddSegmentPreIntegrated(acc, s0, s1, (b - a) * lenScale);
      }
      else
      {
        AddSegment(acc, s0, s1, (b - a) * lenScale);
      }
    }
    else
    {
      haveEntryScalar = false;
    }
    if (tExit > t + tol)
    {
      zeroA = NoFace;
      zeroB = NoFace;
      zeroSteps = 0;
    }
    else
    {
      zeroB = zeroA;
      zeroA = exitFace;
      // In float32, warped faces can leave a cycle of three or more cells
      // meeting at a point; after a few zero-length steps nudge the ray
      // forward by a few tolerances (a negligible length) to leave it.
      if (++zeroSteps > 4)
      {
        tExit += 8.0 * tol;
        zeroSteps = 0;
        haveEntryScalar = false; // the next entry point moved
      }
    }
    if (exitFace == recent0 || exitFace == recent1 || exitFace == recent2 || exitFace == recent3)
    {
      polygonSteps = 16;
    }
    else if (polygonSteps > 0)
    {
      --polygonSteps;
    }
    recent3 = recent2;
    recent2 = recent1;
    recent1 = recent0;
    recent0 = exitFace;
    t = tExit;
    tEnd = tExit;
    if (IsBoundary(exitFace) || tExit >= tFar || acc.a >= 0.995)
    {
      return true;
    }
    entryFace = exitFace;
    entrySide = !exitSide;
  }
}

void main()
{
  vec2 ndc = 2.0 * texCoord - 1.0;
  vec3 o = uNearOrigin + ndc.x * uNearDX + ndc.y * uNearDY;
  vec3 v = uFarOrigin + ndc.x * uFarDX + ndc.y * uFarDY - o; // t in [0, 1]: near -> far
  float lenScale = length(uLocalToWorldLinear * v);
  float tFar = 1.0;
  if (uUseDepth == 1)
  {
    float depth = texture(uOpaqueDepth, texCoord).r;
    if (depth < 1.0)
    {
      // Eye depth is linear along the ray: t = (de - near) / (far - near).
      float n = uClipRange.x, f = uClipRange.y, z = 2.0 * depth - 1.0;
      float de = uParallel == 1 ? n + 0.5 * (z + 1.0) * (f - n) : 2.0 * f * n / ((f + n) - z * (f - n));
      tFar = clamp((de - n) / (f - n), 0.0, 1.0);
    }
  }
  // Clipping planes cut the ray's interval.
  float tNear = 0.0;
  for (int i = 0; i < uNumberOfClippingPlanes; ++i)
  {
    ++gLoopIterations;
    vec4 p = uClippingPlanes[i];
    float at0 = dot(p.xyz, o) + p.w, slope = dot(p.xyz, v);
    if (slope > 0.0)
    {
      tNear = max(tNear, -at0 / slope);
    }
    else if (slope < 0.0)
    {
      tFar = min(tFar, -at0 / slope);
    }
    else if (at0 < 0.0)
    {
      tFar = -1.0; // parallel to the plane, on the clipped side
    }
  }
  if (tFar <= tNear)
  {
    gl_FragData[0] = vec4(0.0);
    return;
  }
  float tol = 1e-5 * (uDiagonal + length(o)) / length(v);
  vec4 acc = vec4(0.0);
  float tEnd = -Infinity;
  float prevT = -Infinity;
  uint prevFace = NoFace;
  int crossings = 0;
  bool complete = true;
  // As many runs as the ray has entries; the crossings bound ends a
  // pathological ray (and marks it).
  for (int run = 0; run <= uMaxCrossings; ++run)
  {
    ++gLoopIterations;
    if (run == uMaxCrossings)
    {
      complete = false;
      break;
    }
    float entryT;
    uint entryFace;
    NextEntry(o, v, tEnd - tol, prevT, prevFace, entryT, entryFace);
    if (entryFace == NoFace || entryT > tFar)
    {
      break;
    }
    prevT = entryT;
    prevFace = entryFace;
    if (!Walk(o, v, lenScale, entryFace, entryT, tNear, tFar, tol, crossings, tEnd, acc))
    {
      complete = false;
      break;
    }
    if (tEnd >= tFar || acc.a >= 0.995)
    {
      break;
    }
  }
  // Rays the walk could not complete are magenta, never silently black.
  complete = complete && !OverBudget();
  gl_FragData[0] = complete ? acc : vec4(1.0, 0.0, 1.0, 1.0);
}
