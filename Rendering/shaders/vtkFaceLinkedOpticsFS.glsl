//VTK::FaceLinked::Optics::Dec
// vtkFaceLinkedOpticsFS.glsl: emission-absorption compositing and partial
// pre-integration (Module/EmissionAbsorption.h, Module/PreIntegration.h),
// on scalars normalised over the array's finite range (the mapper uploads
// u = (s - lo) / (hi - lo) computed in double). Part of
// vtkFaceLinkedVolumeMapperFS.glsl.

uniform sampler2D uTransferFunction; // RGBA over [uScalarRange.x, .y]
uniform vec2 uScalarRange;           // the transfer functions' range, normalised
uniform float uUnitDistance;
uniform float uSampleDistance;       // world units
uniform int uClampColor;   // 0: colour 0 outside the transfer function's range
uniform int uClampOpacity; // 0: opacity 0 outside it
// Pre-integration: psi over (g_front, g_back), g = sqrt(x) / (1 + sqrt(x));
// the piecewise-linear (r, g, b, extinction) nodes.
uniform sampler2D uPsiTable;
uniform samplerBuffer uOpticalX; // node scalars, increasing
uniform samplerBuffer uOpticalY; // (r, g, b, extinction per world unit)
uniform int uOpticalCount;
uniform vec4 uOpticalBelow, uOpticalAbove;
// Transparent-cell skipping: entry i counts the transfer-function table
// entries 0..i with opacity > 0.
uniform samplerBuffer uOpacityPrefix;
uniform int uSkipTransparent;
// FL_PRE_INTEGRATED (a #define of the mode): 1 partial pre-integration, 0 sampled.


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
  int n = int(clamp(ceil(len / uSampleDistance), 1.0, float(FL_MAX_SAMPLES_PER_SEGMENT)));
  float h = len / float(n);
  for (int i = 0; i < n && acc.a < FL_TERMINATION_ALPHA && !OverBudget(); ++i)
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
  for (int i = 0; i <= count && acc.a < FL_TERMINATION_ALPHA && !OverBudget(); ++i)
  {
    ++gLoopIterations;
    float sb = i < count ? OpticalX(up ? b + i : e - 1 - i) : s1;
    // The piece lies on node interval b - 1 + i (rising) or e - 1 - i.
    int k = up ? b - 1 + i : e - 1 - i;
    AddLinearPiece(acc, OpticalAt(k, sa), OpticalAt(k, sb), (sb - sa) / (s1 - s0) * len);
    sa = sb;
  }
}

// Node interval of s (OpticalAt's k): X(k) <= s < X(k + 1), -1 below.
int NodeInterval(float s)
{
  return NodeBound(s, true) - 1;
}

// As AddSegmentPreIntegrated, for a run of short pieces (mean value
// samples): k is the node interval of s0 on entry and that of s1 on return,
// found by stepping from the last one instead of two binary searches per
// piece (on llvmpipe every loop iteration counts against the budget, and
// consecutive samples are rarely more than a node apart).
void AddSegmentPreIntegratedFrom(inout vec4 acc, float s0, float s1, float len, inout int k)
{
  if (isnan(s0) || isnan(s1) || !(len > 0.0))
  {
    return;
  }
  bool up = s1 > s0;
  float sa = s0;
  for (int i = 0; i <= uOpticalCount && acc.a < FL_TERMINATION_ALPHA && !OverBudget(); ++i)
  {
    ++gLoopIterations;
    // The interval's end in the direction of travel.
    float edge = up ? (k + 1 < uOpticalCount ? OpticalX(k + 1) : Infinity)
                    : (k >= 0 ? OpticalX(k) : -Infinity);
    bool last = s0 == s1 || (up ? s1 < edge : s1 >= edge);
    float sb = last ? s1 : edge;
    AddLinearPiece(acc, OpticalAt(k, sa), OpticalAt(k, sb),
      s0 == s1 ? len : (sb - sa) / (s1 - s0) * len);
    if (last)
    {
      break;
    }
    sa = sb;
    k += up ? 1 : -1;
  }
}

