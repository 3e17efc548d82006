//VTK::FaceLinked::MeanValue::Dec
// vtkFaceLinkedMeanValueFS.glsl: Ju, Schaefer and Warren's 3D mean value
// coordinates inside a cell (Module/MeanValueCoordinates3D.h), the cell's
// faces as triangles: a planar face fanned from its first vertex, a fanned
// face as its fan around its centre (the centre taking the mean of the
// face's values), both oriented away from the cell. Part of
// vtkFaceLinkedVolumeMapperFS.glsl.

// One triangle's contribution to Ju et al.'s weights at x (vertices with
// their scalar in w). Returns true, with the interpolated value, where x is
// at a vertex or on the triangle. The angles and the spherical triangle's
// cosines come straight from cross products, e_k = u_k x u_(k+1)
// (MeanValueCoordinates3D.h says why: the published sqrt(1 - c^2) loses
// digits near a face). Written out per vertex: no loops (they would count
// against llvmpipe's loop budget) and no dynamically indexed arrays.
// aWeight is A's part: its weight, or where x is on the triangle its share of
// the value (a fan's centre takes its value only after the fan, see below).
bool TriangleMeanValue(vec4 A, vec4 B, vec4 C, vec3 x, float eps, inout float sumW,
  inout float sumWF, out float value, out float aWeight)
{
  vec3 da = A.xyz - x, db = B.xyz - x, dc = C.xyz - x;
  float ra = length(da), rb = length(db), rc = length(dc);
  bool exact = ra < eps || rb < eps || rc < eps;
  value = ra < eps ? A.w : (rb < eps ? B.w : C.w);
  aWeight = ra < eps ? 1.0 : 0.0;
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
      aWeight = exact ? w.x / sw : 0.0;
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
      aWeight = wa;
    }
  }
  return exact;
}

// One triangle (A, B, C) of a face, turned outward when `reverse`; adds its
// part unless x was found on the mesh already. Returns A's weight.
float FaceTriangle(vec4 A, vec4 B, vec4 C, bool reverse, vec3 x, float eps, inout float sumW,
  inout float sumWF, inout bool exact, inout float exactValue)
{
  float aWeight = 0.0;
  if (!exact)
  {
    exact = TriangleMeanValue(A, reverse ? C : B, reverse ? B : C, x, eps, sumW, sumWF, exactValue,
      aWeight);
  }
  return aWeight;
}

// The scalar at x inside the cell on side `front` of face `face`, by Ju et
// al.'s coordinates over the cell's faces as triangles (see the top). The
// loops over a face's vertices take two triangles per iteration: on llvmpipe
// the loop iterations, not the arithmetic, are what runs out.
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
    uint first = VertexBegin(f), end = VertexEnd(f);
    // Outward: reverse the stored order when it winds about the normal
    // towards this cell.
    bool reverse = WindingAlongNormal(f) == side;
    vec4 p0 = VertexPointAndScalar(first);
    if (IsFanned(f))
    {
      // The centre's value is the mean of the face's, known only after the
      // fan: the coordinates are linear in the values, so the fan runs with
      // the centre at 0 and its weight (or share) times the mean is added
      // after, in the same pass over the face.
      float mean = 0.0, centreWeight = 0.0;
      vec4 c = vec4(FanCentre(f), 0.0);
      vec4 pb = p0;
      for (uint k = first; k < end; k += 2u)
      {
        ++gLoopIterations;
        bool wasExact = exact;
        vec4 pc = VertexPointAndScalar(k + 1u < end ? k + 1u : first);
        mean += pb.w;
        float w = FaceTriangle(c, pb, pc, reverse, x, eps, sumW, sumWF, exact, exactValue);
        centreWeight = exact && !wasExact ? w : centreWeight + w;
        pb = pc;
        if (k + 1u < end)
        {
          wasExact = exact;
          pc = VertexPointAndScalar(k + 2u < end ? k + 2u : first);
          mean += pb.w;
          w = FaceTriangle(c, pb, pc, reverse, x, eps, sumW, sumWF, exact, exactValue);
          centreWeight = exact && !wasExact ? w : centreWeight + w;
          pb = pc;
        }
      }
      mean /= float(end - first);
      if (exact)
      {
        exactValue += centreWeight * mean;
      }
      else
      {
        sumWF += centreWeight * mean;
      }
    }
    else
    {
      vec4 pb = VertexPointAndScalar(first + 1u);
      for (uint k = first + 2u; k < end && !exact; k += 2u)
      {
        ++gLoopIterations;
        vec4 pc = VertexPointAndScalar(k);
        FaceTriangle(p0, pb, pc, reverse, x, eps, sumW, sumWF, exact, exactValue);
        pb = pc;
        if (k + 1u < end)
        {
          pc = VertexPointAndScalar(k + 1u);
          FaceTriangle(p0, pb, pc, reverse, x, eps, sumW, sumWF, exact, exactValue);
          pb = pc;
        }
      }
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
  vec3 origin = VertexPoint(VertexBegin(face));
  for (int visits = 0; visits < uMaxLoop; ++visits)
  {
    ++gLoopIterations;
    uint first = VertexBegin(f), end = VertexEnd(f);
    for (uint k = first; k < end; ++k)
    {
      ++gLoopIterations;
      vec4 p = VertexPointAndScalar(k);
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
    int n = int(clamp(ceil(len / uSampleDistance), 1.0, float(FL_MAX_SAMPLES_PER_SEGMENT)));
    float h = len / float(n);
    float prev = 0.0;
    int k = 0;
    bool haveK = false; // the node interval of prev
    for (int i = 0; i < n && acc.a < FL_TERMINATION_ALPHA && !OverBudget(); ++i)
    {
      ++gLoopIterations;
      float s = CellMeanValue(face, front, o + mix(ta, tb, (float(i) + 0.5) / float(n)) * v, size);
      if (isnan(s))
      {
        // a NaN (or infinite) value at a vertex: transparent
        haveK = false;
      }
      else if (FL_PRE_INTEGRATED == 0)
      {
        Add(acc, Lookup(s), h);
      }
      else
      {
        float from = i == 0 || isnan(prev) ? s : prev;
        if (!haveK)
        {
          k = NodeInterval(from);
          haveK = true;
        }
        AddSegmentPreIntegratedFrom(acc, from, s, i == 0 ? 0.5 * h : h, k);
      }
      prev = s;
    }
    if (FL_PRE_INTEGRATED == 1 && haveK)
    {
      AddSegmentPreIntegratedFrom(acc, prev, prev, 0.5 * h, k);
    }
  }
}
