//VTK::FaceLinked::Polygon::Dec
// vtkFaceLinkedPolygonFS.glsl: polygon geometry on the face records: the
// 2D frame, a face's size, the distance outside a polygon with its size
// (walk::DistanceOutsidePolygon and FaceSize in Module/FaceLinkedWalk.h,
// from one loop: PolygonMissAndSize), polygon mean
// value coordinates (Module/PolygonGeometry.h), and the watertight fan
// crossing (Module/Watertight.h, walk::CrossFan). Part of
// vtkFaceLinkedVolumeMapperFS.glsl.

void PlaneFrame(vec3 n, out vec3 u, out vec3 v)
{
  vec3 a = abs(n.x) < 0.6 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
  u = normalize(cross(n, a));
  v = cross(n, u);
}

// A face's size: the largest distance of a vertex from its first vertex.
float FaceSize(uint f)
{
  uint b = VertexBegin(f), e = VertexEnd(f);
  vec3 p0 = VertexPoint(b);
  float size = 0.0;
  for (uint k = b + 1u; k < e; ++k)
  {
    ++gLoopIterations;
    size = max(size, length(VertexPoint(k) - p0));
  }
  return size;
}

// The polygon edge of face f nearest to x (k: from vertex k to the next)
// and its distance (walk::NearestPolygonEdge).
uint NearestPolygonEdge(uint f, vec3 x, out float distance)
{
  uint b = VertexBegin(f), e = VertexEnd(f);
  distance = Infinity;
  uint nearest = b;
  for (uint k = b; k < e; ++k)
  {
    ++gLoopIterations;
    vec3 p = VertexPoint(k), q = VertexPoint(k + 1u < e ? k + 1u : b);
    vec3 pq = q - p;
    float len2 = dot(pq, pq);
    float s = len2 > 0.0 ? clamp(dot(x - p, pq) / len2, 0.0, 1.0) : 0.0;
    float d = length(x - (p + s * pq));
    if (d < distance)
    {
      distance = d;
      nearest = k;
    }
  }
  return nearest;
}

// Distance from x to the nearest edge of face f's polygon, in 3D
// (walk::DistanceToPolygonEdges).
float DistanceToPolygonEdges(uint f, vec3 x)
{
  float distance;
  NearestPolygonEdge(f, x, distance);
  return distance;
}

// The normal of boundary face f towards its cell near its edge k
// (walk::InwardNormalNear): a planar face's plane normal, a fanned face's
// fan triangle (centre, k, k + 1) as the entries cross it.
vec3 InwardNormalNear(uint f, uint k)
{
  if (!IsFanned(f))
  {
    return PlaneTowards(f, true).xyz;
  }
  uint b = VertexBegin(f), e = VertexEnd(f);
  vec3 c = FanCentre(f);
  vec3 n = cross(VertexPoint(k) - c, VertexPoint(k + 1u < e ? k + 1u : b) - c);
  return WindingAlongNormal(f) ? n : -n;
}

// One edge (pb, pa) of a polygon in its plane's frame, for the point q:
// the even-odd rule's crossing, and the distance to the edge.
void PolygonEdgeStep(vec2 pa, vec2 pb, vec2 q, inout bool inside, inout float best)
{
  if ((pa.y > q.y) != (pb.y > q.y) && q.x < (pb.x - pa.x) * (q.y - pa.y) / (pb.y - pa.y) + pa.x)
  {
    inside = !inside;
  }
  vec2 edge = pb - pa;
  float len2 = dot(edge, edge);
  float s = len2 > 0.0 ? clamp(dot(q - pa, edge) / len2, 0.0, 1.0) : 0.0;
  best = min(best, length(pa + s * edge - q));
}

// Distance from x to planar face f measured in its plane (normal n): 0 when
// the projection of x lies inside or on the polygon (even-odd rule), else
// the distance to the nearest edge; 0 where !wantMiss. And `size`, FaceSize,
// from the same loop over the vertices: the non-convex exit needs both, and
// on llvmpipe two loops ran at every face visit, masked, whatever the cell.
float PolygonMissAndSize(uint f, vec3 n, vec3 x, bool wantMiss, out float size)
{
  uint b = VertexBegin(f), e = VertexEnd(f);
  vec3 U, W;
  PlaneFrame(n, U, W);
  vec2 q = vec2(dot(x, U), dot(x, W));
  bool inside = false;
  float best = Infinity;
  size = 0.0;
  vec3 prev = VertexPoint(e - 1u), p0 = vec3(0.0);
  vec2 pb = vec2(dot(prev, U), dot(prev, W));
  for (uint k = b; k < e; ++k)
  {
    ++gLoopIterations;
    vec3 p = VertexPoint(k);
    p0 = k == b ? p : p0;
    size = max(size, length(p - p0));
    vec2 pa = vec2(dot(p, U), dot(p, W));
    PolygonEdgeStep(pa, pb, q, inside, best);
    pb = pa;
  }
  return !wantMiss || inside ? 0.0 : best;
}

// FaceScalar's cases at a vertex or on an edge of planar face f (frame U,
// W; x at q; tolerance eps), the first in its order; `otherwise` where
// none applies (PlanarMissSizeAndScalar).
float FaceScalarAt(uint f, vec3 U, vec3 W, vec2 q, float eps, float otherwise)
{
  uint first = VertexBegin(f), end = VertexEnd(f);
  vec4 pi = VertexPointAndScalar(first);
  vec2 si = vec2(dot(pi.xyz, U), dot(pi.xyz, W)) - q;
  for (uint k = first; k < end; ++k)
  {
    ++gLoopIterations;
    uint k1 = k + 1u < end ? k + 1u : first;
    vec4 pj = VertexPointAndScalar(k1);
    vec2 sj = vec2(dot(pj.xyz, U), dot(pj.xyz, W)) - q;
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
    pi = pj;
    si = sj;
  }
  return otherwise;
}

// PolygonMissAndSize (wantMiss) and FaceScalar of planar face f at x from
// one loop over its vertices, with the same values in the same order: the
// common crossing asks both of its planar exit (whether its polygon holds
// the crossing, and the exit's point scalar), and on llvmpipe each loop
// over a face pays a fetch of an id and a point per vertex, for all 8
// pixels shaded together. The mean value sum takes vertex k - 1's weight
// in turn k, once edge (k - 1, k) is known. FaceScalar's cases at a vertex
// or on an edge need its tolerance, which the loop knows only at its end:
// where one may apply (the nearest vertex or edge within 0.1 % above that
// tolerance, so that rounding cannot hide one), FaceScalarAt finds it as
// FaceScalar would (its loop runs once, masked, where no pixel needs it).
float PlanarMissSizeAndScalar(uint f, vec3 n, vec3 x, out float size, out float scalar)
{
  uint b = VertexBegin(f), e = VertexEnd(f);
  vec3 U, W;
  PlaneFrame(n, U, W);
  vec2 q = vec2(dot(x, U), dot(x, W));
  bool inside = false;
  float best = Infinity;
  size = 0.0;
  vec4 last = VertexPointAndScalar(e - 1u);
  vec3 p0 = vec3(0.0);
  vec2 pb = vec2(dot(last.xyz, U), dot(last.xyz, W));
  // The mean value sums: vertex k - 1's offset from q, its distance, its
  // scalar; the tan of the half angle at edge (k - 2, k - 1) and at the
  // last edge (e - 1, b).
  vec2 sPrev = pb - q;
  float rPrev = length(sPrev), wPrevScalar = last.w;
  float tPrev = 0.0, tLast = 0.0, sumW = 0.0, sumWF = 0.0, scale = 0.0, firstScalar = 0.0;
  // The nearest vertex and the nearest edge crossed between its ends (the
  // quantities FaceScalar compares with its tolerance).
  float nearVertex = Infinity, nearEdge = Infinity;
  for (uint k = b; k < e; ++k)
  {
    ++gLoopIterations;
    vec4 ps = VertexPointAndScalar(k);
    vec3 p = ps.xyz;
    p0 = k == b ? p : p0;
    firstScalar = k == b ? ps.w : firstScalar;
    size = max(size, length(p - p0));
    vec2 pa = vec2(dot(p, U), dot(p, W));
    PolygonEdgeStep(pa, pb, q, inside, best);
    pb = pa;
    vec2 sk = pa - q;
    float r = length(sk);
    scale = max(scale, r);
    nearVertex = min(nearVertex, r);
    float a2 = sPrev.x * sk.y - sPrev.y * sk.x, d = dot(sPrev, sk);
    nearEdge = d < 0.0 ? min(nearEdge, abs(a2) / (rPrev + r)) : nearEdge;
    float tCur = d >= 0.0 ? a2 / (rPrev * r + d) : (rPrev * r - d) / a2;
    if (k == b)
    {
      tLast = tCur; // edge (e - 1, b): the first vertex's weight needs it
    }
    else
    {
      float w = (tPrev + tCur) / rPrev;
      sumW += w;
      sumWF += w * wPrevScalar;
    }
    tPrev = tCur;
    sPrev = sk;
    rPrev = r;
    wPrevScalar = ps.w;
  }
  float w = (tPrev + tLast) / rPrev; // the last vertex's
  sumW += w;
  sumWF += w * wPrevScalar;
  scalar = abs(sumW) > 1e-30 ? sumWF / sumW : firstScalar;
  float eps = 1e-6 * max(scale, 1e-30);
  if (min(nearVertex, nearEdge) <= 1.001 * eps)
  {
    scalar = FaceScalarAt(f, U, W, q, eps, scalar);
  }
  return inside ? 0.0 : best;
}

// Mean value coordinates of x on planar face f applied to the point scalars
// (stable tan(alpha/2) on both sides of pi/2, as in PolygonGeometry.h),
// from the loop the walk's common crossing shares with its polygon test.
float FaceScalar(uint f, vec3 x)
{
  float size, scalar;
  PlanarMissSizeAndScalar(f, texelFetch(uFacePlanes, int(f)).xyz, x, size, scalar);
  return scalar;
}

// --- the watertight ray/triangle test (Module/Watertight.h) ---------------

// The ray in Woop, Benthin and Wald's frame: the axis of the largest
// direction component is z, and a shear maps the direction to (0, 0, 1).
ivec3 gRayAxes;
vec3 gRayShear;
vec3 gRayOrigin;

void SetWatertightRay(vec3 o, vec3 d)
{
  vec3 a = abs(d);
  int kz = a.x > a.y ? (a.x > a.z ? 0 : 2) : (a.y > a.z ? 1 : 2);
  int kx = (kz + 1) % 3;
  int ky = (kx + 1) % 3;
  if (d[kz] < 0.0)
  {
    int tmp = kx; // keep the frame right-handed (winding preserved)
    kx = ky;
    ky = tmp;
  }
  gRayAxes = ivec3(kx, ky, kz);
  gRayShear = vec3(d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]);
  gRayOrigin = o;
}

vec3 WatertightTransform(vec3 p)
{
  vec3 q = p - gRayOrigin;
  return vec3(q[gRayAxes.x] - gRayShear.x * q[gRayAxes.z], q[gRayAxes.y] - gRayShear.y * q[gRayAxes.z],
    gRayShear.z * q[gRayAxes.z]);
}

// Whether point a comes first on the edge (a, b) (Watertight.h:
// EdgeFirst): the lexicographically lower point in the ray's frame.
bool EdgeFirst(vec3 a, vec3 b)
{
  return a.x < b.x || (a.x == b.x && (a.y < b.y || (a.y == b.y && a.z < b.z)));
}

// The edge function of the directed edge a -> b between two points,
// evaluated from the edge's first point and negated for the other
// direction: the two triangles of an edge see one value, whatever the
// compiler fuses (Watertight.h says why).
float EdgeFunction(vec3 a, vec3 b)
{
  return EdgeFirst(a, b) ? b.x * a.y - b.y * a.x : -(a.x * b.y - a.y * b.x);
}

// The edge function of a fan's spoke centre c -> p: the centre comes first
// on its spokes (p -> c is its negation).
float Spoke(vec3 c, vec3 p)
{
  return p.x * c.y - p.y * c.x;
}

// The crossing of the ray with a fanned face (walk::FanCrossing).
struct FanCrossing
{
  bool Hit;
  bool OnEdge;
  float T;
  vec3 Weights; // centre, vertex k, vertex k + 1
  uint Vertex;  // k
};

// One triangle of a fan as CrossFanAhead sees it: crossed at or after its
// tFrom along the wanted orientation, or the other way; where; its edge
// functions (u, v, w) and their sum.
struct FanTriangleHit
{
  bool Along, Back;
  float T;
  vec3 Weights;
  float Det;
};

// CrossFanAhead's test of the triangle (centre c, p, q), with the spokes'
// edge functions it shares with its neighbours.
FanTriangleHit FanTriangleAhead(vec3 c, vec3 p, vec3 q, float spokeP, float spokeQ,
  int direction, float tFrom)
{
  float u = EdgeFunction(p, q);
  float v = -spokeQ; // q -> c
  float w = spokeP;  // c -> p
  bool inside = !((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0));
  float det = u + v + w;
  float T = (u * c.z + v * p.z + w * q.z) / det;
  bool hit = inside && det != 0.0 && T >= tFrom;
  bool along = (det > 0.0 ? -1 : 1) == direction;
  return FanTriangleHit(hit && along, hit && !along, T, vec3(u, v, w), det);
}

// One triangle (centre c, p, q) of a fan: keeps its crossing in `ahead`
// (nearest at or after tFrom) or `behind` (farthest before it) when the
// orientation is `direction`. k: the polygon vertex of p.
void FanTriangle(vec3 c, vec3 p, vec3 q, uint k, int direction, float tFrom,
  inout FanCrossing ahead, inout FanCrossing behind)
{
  // Woop et al.'s test of the triangle (centre, p, q).
  float u = EdgeFunction(p, q);
  float v = -Spoke(c, q);
  float w = Spoke(c, p);
  bool inside = !((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0));
  float det = u + v + w;
  if (inside && det != 0.0)
  {
    int sign = det > 0.0 ? -1 : 1; // +1: the ray runs along the triangle's normal
    float T = (u * c.z + v * p.z + w * q.z) / det;
    if (sign == direction)
    {
      bool isAhead = T >= tFrom;
      FanCrossing slot = isAhead ? ahead : behind;
      bool better = isAhead ? (!slot.Hit || T < slot.T) : (!slot.Hit || T > slot.T);
      if (better)
      {
        slot = FanCrossing(true, u == 0.0 || v == 0.0 || w == 0.0, T, vec3(u, v, w) / det, k);
        if (isAhead)
        {
          ahead = slot;
        }
        else
        {
          behind = slot;
        }
      }
    }
  }
}

// Crossings of fanned face f by the ray whose orientation `direction`
// (+1: along the stored winding's normal, -1: against it) is wanted: the
// nearest at or after tFrom, else the farthest before it (walk::CrossFan).
// Two triangles per loop iteration: on llvmpipe the iterations run out.
FanCrossing CrossFan(uint f, int direction, float tFrom)
{
  FanCrossing ahead = FanCrossing(false, false, 0.0, vec3(0.0), 0u);
  FanCrossing behind = ahead;
  uint b = VertexBegin(f), e = VertexEnd(f);
  vec3 c = WatertightTransform(FanCentre(f));
  vec3 p = WatertightTransform(VertexPoint(b));
  for (uint k = b; k < e; k += 2u)
  {
    ++gLoopIterations;
    uint k1 = k + 1u < e ? k + 1u : b;
    vec3 q = WatertightTransform(VertexPoint(k1));
    FanTriangle(c, p, q, k, direction, tFrom, ahead, behind);
    if (k + 1u < e)
    {
      uint k2 = k + 2u < e ? k + 2u : b;
      vec3 r = WatertightTransform(VertexPoint(k2));
      FanTriangle(c, q, r, k + 1u, direction, tFrom, ahead, behind);
      q = r;
    }
    p = q;
  }
  return ahead.Hit ? ahead : behind;
}

// Fan vertex k of CrossFanAhead: a fan record (FL_FAN_RECORDS), else
// reference k's point, each with its scalar.
vec4 FanVertex(uint k)
{
#if FL_FAN_RECORDS == 1
  return FanRecord(k);
#else
  return VertexPointAndScalar(k);
#endif
}

// CrossFan's nearest crossing at or after tFrom only, what an exit needs
// (Walker::Exit takes a fan only ahead): the same triangles in the same
// order, so the same crossing, without the slot for one behind. Each spoke
// (centre to vertex) is shared by two triangles and evaluated once: the
// value Spoke gives both of them, negated for one. On llvmpipe
// both sides of every branch run, so what is not computed at all is what
// is saved; this is the walk's most frequent loop. `scalar`: FanScalar of
// the crossing, from the point scalars the loop fetches with the points
// anyway (the same sum in the same order), so that an exit's scalar needs
// no second loop over the face. `record`: the face's plane record, which
// Exit has fetched: the fan's centre and, with fan records, where its
// records are. `crossedBack`: whether a triangle is
// crossed the other way at or after tFrom (what the cell beyond asks of
// its entry fan, from later on: where none is, it need not test the fan
// again).
FanCrossing CrossFanAhead(uint f, vec4 record, int direction, float tFrom, out float scalar,
  out bool crossedBack)
{
  FanCrossing ahead = FanCrossing(false, false, 0.0, vec3(0.0), 0u);
  crossedBack = false;
  float det0 = 1.0;
#if FL_FAN_RECORDS == 1
  // The fan's points from its records, in the order of its references: k
  // counts records here, and the crossing's Vertex is a record (the walk
  // does not read it; CrossFan's, which FanScalar reads, is a reference).
  uint b = FanRecordBegin(record), e = b + FanRecordCount(record);
#else
  uint b = VertexBegin(f), e = VertexEnd(f);
#endif
  vec3 c = WatertightTransform(record.xyz);
  vec4 pb = FanVertex(b);
  vec3 p = WatertightTransform(pb.xyz);
  vec3 p0 = p;
  float sum = pb.w, sp = pb.w; // the scalars' sum, vertex k's scalar
  float sk = 0.0, sk1 = 0.0;   // the crossed triangle's vertex scalars
  float first = Spoke(c, p);
  float spokeP = first;
  // The triangles (centre, k, k + 1) up to the last vertex, then the one
  // that closes the fan back to vertex b, outside the loop: it needs no
  // fetch (on llvmpipe a fetch in the loop ran for it too).
  for (uint k = b; k + 1u < e; ++k)
  {
    ++gLoopIterations;
    vec4 qs = FanVertex(k + 1u);
    vec3 q = WatertightTransform(qs.xyz);
    float spokeQ = Spoke(c, q);
    sum += qs.w;
    FanTriangleHit h = FanTriangleAhead(c, p, q, spokeP, spokeQ, direction, tFrom);
    crossedBack = crossedBack || h.Back;
    if (h.Along && (!ahead.Hit || h.T < ahead.T))
    {
      ahead = FanCrossing(true, h.Weights.x == 0.0 || h.Weights.y == 0.0 || h.Weights.z == 0.0, h.T,
        h.Weights, k);
      det0 = h.Det;
      sk = sp;
      sk1 = qs.w;
    }
    p = q;
    spokeP = spokeQ;
    sp = qs.w;
  }
  FanTriangleHit h = FanTriangleAhead(c, p, p0, spokeP, first, direction, tFrom);
  crossedBack = crossedBack || h.Back;
  if (h.Along && (!ahead.Hit || h.T < ahead.T))
  {
    ahead = FanCrossing(true, h.Weights.x == 0.0 || h.Weights.y == 0.0 || h.Weights.z == 0.0, h.T,
      h.Weights, e - 1u);
    det0 = h.Det;
    sk = sp;
    sk1 = pb.w;
  }
  ahead.Weights /= det0;
  float mean = sum / float(e - b);
  scalar = ahead.Weights.x * mean + ahead.Weights.y * sk + ahead.Weights.z * sk1;
  return ahead;
}

// Whether the ray crosses planar face f with orientation `direction`, and
// where (walk::CrossPlanarFace): the watertight test of the triangles
// (first vertex, k, k + 1), whose signed hits sum to the polygon's winding
// number about the crossing (non-convex polygons too); t at the plane.
// Whether the last CrossPlanarFace or FanEntryAfter crossing lies on an
// edge of one of the triangles it counted (an edge function exactly 0):
// there a neighbouring face may hold the same crossing (the rasterized
// entries leave such rays to the BVH, whose tie rule decides).
bool gCrossingOnEdge = false;

bool CrossPlanarFace(uint f, vec3 origin, vec3 dir, int direction, out float t)
{
  gCrossingOnEdge = false;
  uint b = VertexBegin(f), e = VertexEnd(f);
  t = 0.0;
  if (e < b + 3u)
  {
    return false;
  }
  vec3 a = WatertightTransform(VertexPoint(b));
  vec3 p = WatertightTransform(VertexPoint(b + 1u));
  int winding = 0;
  float zLo = min(a.z, p.z), zHi = max(a.z, p.z); // the vertices' t range
  for (uint k = b + 1u; k + 1u < e; ++k)
  {
    ++gLoopIterations;
    vec3 q = WatertightTransform(VertexPoint(k + 1u));
    zLo = min(zLo, q.z);
    zHi = max(zHi, q.z);
    float u = EdgeFunction(p, q);
    float v = EdgeFunction(q, a);
    float w = EdgeFunction(a, p);
    bool inside = !((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0));
    float det = u + v + w;
    if (inside && det != 0.0)
    {
      winding += det > 0.0 ? -1 : 1; // +1: the ray runs along the triangle's normal
      gCrossingOnEdge = gCrossingOnEdge || u == 0.0 || v == 0.0 || w == 0.0;
    }
    p = q;
  }
  vec4 pl = texelFetch(uFacePlanes, int(f));
  float denom = dot(pl.xyz, dir);
  if (winding * direction <= 0 || denom == 0.0)
  {
    return false;
  }
  t = (pl.w - dot(pl.xyz, origin)) / denom;
  // In the face's plane within the tie tolerance: within the range of the
  // vertices' t (walk::CrossPlanarFace says why).
  if (abs(denom) < FL_TIE * length(pl.xyz) * length(dir))
  {
    t = clamp(t, zLo, zHi);
  }
  return true;
}

// The point scalar where the ray crosses fanned face f through the triangle
// of `x`: barycentric on that triangle, the centre taking the mean of the
// face's vertex values (exact for a field linear in space).
float FanScalar(uint f, FanCrossing x)
{
  uint b = VertexBegin(f), e = VertexEnd(f);
  float mean = 0.0;
  for (uint k = b; k < e; ++k)
  {
    ++gLoopIterations;
    mean += VertexPointAndScalar(k).w;
  }
  mean /= float(e - b);
  uint k1 = x.Vertex + 1u < e ? x.Vertex + 1u : b;
  return x.Weights.x * mean + x.Weights.y * VertexPointAndScalar(x.Vertex).w +
    x.Weights.z * VertexPointAndScalar(k1).w;
}
