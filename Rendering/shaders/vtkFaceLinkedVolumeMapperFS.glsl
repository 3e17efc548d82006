//VTK::System::Dec
// vtkFaceLinkedVolumeMapperFS.glsl: per pixel, the face-linked walk of
// Muigg et al. (figure 6) and emission-absorption compositing.
//
// The walk is Module/FaceLinkedWalk.h's, in float in the structure's local
// frame; its twin on the CPU is Module/FaceLinkedFloatTracer.h. The shader
// is composed of pieces named after their C++ counterparts, which
// vtkFaceLinkedVolumeMapper substitutes for the tags below:
//   Constants  FaceLinkedConstants.h's float constants, as #defines (FL_...)
//   Structure  access to the GPU records      vtkFaceLinkedStructureFS.glsl
//   Polygon    polygon geometry, the watertight fan test
//                                             vtkFaceLinkedPolygonFS.glsl
//   Entries    entries from the boundary BVH  vtkFaceLinkedEntriesFS.glsl
//   Optics     compositing, pre-integration   vtkFaceLinkedOpticsFS.glsl
//   MeanValue  3D mean value coordinates      vtkFaceLinkedMeanValueFS.glsl
//   Walk       the walk                       vtkFaceLinkedWalkFS.glsl
// Rays run from the near plane (t = 0) to the far plane or the opaque depth
// (t = tFar); entries into the mesh, also behind the near plane (camera
// inside), come from the BVH.
//VTK::Output::Dec

//VTK::FaceLinked::Constants

in vec2 texCoord;

// llvmpipe (Mesa's CPU driver, this project's CI) ends the loops of a shader
// invocation after 65535 iterations in all, shared by every loop
// (LP_MAX_TGSI_LOOP_ITERATIONS in Mesa's gallivm): a ray cut off there comes
// out silently wrong. Every loop counts its iterations here; past
// uLoopBudget (set below that limit on llvmpipe, unbounded elsewhere) the ray
// is given up and drawn magenta like any ray that cannot be completed. (The
// C++ walk has no such budget: it is this driver's, not the walk's.)
uniform int uLoopBudget;
int gLoopIterations = 0;
bool OverBudget() { return gLoopIterations > uLoopBudget; }
// The driver's count is not the ray's: it is kept per group of pixels shaded
// together (8 on llvmpipe), and a loop runs as long as any of the group's
// rays needs it, so a group whose rays take different paths can spend 65535
// while each of its rays stays within uLoopBudget. Once spent, every loop
// stops after its first iteration. This probe, run last, finds that out: a
// loop that should run uProbeLoops (2) times and ran once.
uniform int uProbeLoops;
bool DriverEndedLoops()
{
  int n = 0;
  for (int i = 0; i < uProbeLoops; ++i)
  {
    ++n;
  }
  return n < uProbeLoops;
}

//VTK::FaceLinked::Structure

//VTK::FaceLinked::Polygon

//VTK::FaceLinked::Entries

//VTK::FaceLinked::Optics

//VTK::FaceLinked::MeanValue

//VTK::FaceLinked::Walk

uniform sampler2D uOpaqueDepth;
// The pixel's ray: its points on the near and far planes are affine in the
// pixel's NDC (x, y), computed in double on the CPU (a float unprojection
// through w cancels badly when far/near is large). Local frame.
uniform vec3 uNearOrigin, uNearDX, uNearDY; // near point = origin + x dx + y dy
uniform vec3 uFarOrigin, uFarDX, uFarDY;
uniform mat3 uLocalToWorldLinear; // world lengths of local vectors
// Opaque depth -> ray parameter: eye depths of the clipping planes.
uniform vec2 uClipRange;
uniform int uParallel;
uniform int uUseDepth;
// Clipping planes (vtkAbstractMapper::AddClippingPlane) in the local frame:
// the half-space n.x + d >= 0 is kept.
uniform int uNumberOfClippingPlanes;
uniform vec4 uClippingPlanes[6];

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
  SetWatertightRay(o, v);
  float tol = FL_TIE * (uDiagonal + length(o)) / length(v);
  vec4 acc = vec4(0.0);
  float tEnd = -Infinity, lastEntry = -Infinity;
  float prevT = -Infinity;
  uint prevFace = NoFace;
  int crossings = 0;
  bool complete = true;
  uint reentryFace = NoFace; // a run to begin at once (NearReentry)
  float reentryT = 0.0;
  // The entries in (t, face) order (Walker::Trace): a walk from each entry
  // at or past the end of the last (or, where parts overlap, inside it too,
  // keeping only what lies past its end).
  for (int run = 0; run <= uMaxCrossings; ++run)
  {
    ++gLoopIterations;
    if (run == uMaxCrossings || OverBudget())
    {
      complete = false;
      break;
    }
    float entryT = reentryT;
    uint entryFace = reentryFace;
    bool resumed = reentryFace != NoFace, inside = false;
    reentryFace = NoFace;
    if (!resumed)
    {
      NextEntry(o, v, uPartsOverlap == 1 ? -Infinity : tEnd - tol, prevT, prevFace, entryT, entryFace);
      if (entryFace == NoFace || entryT > tFar)
      {
        break;
      }
      prevT = entryT;
      prevFace = entryFace;
      inside = entryT < tEnd - tol;
      if (entryT <= lastEntry + tol || (inside && uPartsOverlap == 0))
      {
        continue; // the same entry through a neighbouring face, or one the last walk covered
      }
    }
    float runEnd = entryT;
    gSkipBoundaryUntil = inside ? -Infinity : tEnd;
    gCheckFirstSegment = !inside && entryT <= tEnd + tol;
    if (!Walk(o, v, lenScale, entryFace, entryT, max(tNear, inside ? tEnd : tNear), tFar, tol,
          crossings, runEnd, acc))
    {
      complete = false;
      break;
    }
    if (runEnd <= entryT + tol)
    {
      continue; // the ray only touched the mesh there
    }
    lastEntry = entryT;
    tEnd = max(tEnd, runEnd);
    if (tEnd >= tFar || acc.a >= FL_TERMINATION_ALPHA)
    {
      break;
    }
    if (gEndFace != NoFace && uPartsOverlap == 0)
    {
      reentryFace = NearReentry(o, v, gEndFace, runEnd, tol);
      reentryT = runEnd;
    }
  }
  // Rays the walk could not complete are magenta, never silently black;
  // those that ran out of the loop budget carry green 1/255 so that the
  // mapper can tell the user which it was.
  bool overBudget = OverBudget() || DriverEndedLoops();
  gl_FragData[0] = complete && !overBudget ? acc : vec4(1.0, overBudget ? 1.0 / 255.0 : 0.0, 1.0, 1.0);
}
