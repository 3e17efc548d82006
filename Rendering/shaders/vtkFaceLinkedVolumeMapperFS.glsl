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
//
// A frame takes as many passes as its rays need: each pass writes every
// ray's state (RayState, the layers of FaceLinkedGPULayout.h) into integer
// render targets, and a ray that has used its pass's share of loop
// iterations stops at a checkpoint and goes on from there in the next pass.
// Integer targets need declared outputs with locations, not gl_FragData,
// and floats go into them as their bits (both core in GLSL 3.30; this
// shader is GLSL 1.50 for OpenGL 3.2).
#extension GL_ARB_explicit_attrib_location : require
#extension GL_ARB_shader_bit_encoding : require
// Whether any pixel of those shaded together needs a thing (the walk's
// loop of common crossings in Walk); without the extension each pixel
// decides for itself, with the same pictures.
#extension GL_ARB_shader_group_vote : enable
#ifdef GL_ARB_shader_group_vote
#define FL_ANY_PIXEL(x) anyInvocationARB(x)
#else
#define FL_ANY_PIXEL(x) (x)
#endif
//VTK::Output::Dec

//VTK::FaceLinked::Constants

in vec2 texCoord;

// llvmpipe (Mesa's CPU driver, this project's CI) ends the loops of a shader
// invocation after 65535 iterations in all, shared by every loop
// (LP_MAX_TGSI_LOOP_ITERATIONS in Mesa's gallivm): a ray cut off there comes
// out silently wrong. Every loop counts its iterations here. Past
// uPassBudget a ray suspends at its next checkpoint; past uLoopBudget (set
// below the driver's limit on llvmpipe, unbounded elsewhere) the loops give
// up and the ray resumes from its last checkpoint in the next pass. (The
// C++ walk has neither: they are this driver's, not the walk's.)
uniform int uLoopBudget;
uniform int uPassBudget;
int gLoopIterations = 0;
bool OverBudget() { return gLoopIterations > uLoopBudget; }
// The driver's count is not the ray's: it is kept per group of pixels shaded
// together (8 on llvmpipe), and a loop runs as long as any of the group's
// rays needs it, so a group whose rays take different paths can spend 65535
// while each of its rays stays within uLoopBudget. Once spent, every loop
// stops after its first iteration. This probe, run at every checkpoint and
// last, finds that out: a loop that should run uProbeLoops (2) times and
// ran once.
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

// The ray's state between passes (FaceLinkedGPULayout.h: RayStateLayers).
// Between runs the walk fields are unused; within a walk they hold the
// cell the ray is about to enter and what the walk remembers across cells.
struct RayState
{
  vec4 Acc;
  uint Stage; // FL_RAY_BETWEEN_RUNS ... FL_RAY_OVER_BUDGET
  int Stalls; // passes in a row without a checkpoint (FL_RAY_MAX_STALLS)
  float TEnd, LastEntry, PrevT, ReentryT;
  uint PrevFace, ReentryFace;
  int Crossings, Run;
  uint EntryFace, BackFace;
  bool EntrySide, BackSide, HaveEntryScalar;
  bool EnteredByHint; // the first entry was the rasterized one
  float T, TLow, RunEntryT, BackT, EntryScalar;
  // The ray was moved off the boundary (Walker::MoveBy), by MoveOffset.
  bool Moved;
  vec3 MoveOffset;
};
RayState gRay;        // the ray as it goes
RayState gCheckpoint; // the last state this pass trusts
bool gHaveCheckpoint = false;

// A point where the ray's state is whole (between runs, or between two cells
// after a step that advanced t). True where the ray should stop here for
// this pass: if the loops ran out (its own budget or the driver's), what
// was computed since the last checkpoint is not to be trusted and the ray
// goes on from that one; otherwise this state becomes the checkpoint, and
// past uPassBudget the ray goes on from it.
bool Checkpoint()
{
  if (OverBudget() || DriverEndedLoops())
  {
    return true;
  }
  gCheckpoint = gRay;
  gCheckpoint.Stalls = 0;
  gHaveCheckpoint = true;
  return gLoopIterations > uPassBudget;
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

uniform int uResume;   // 1: the rays go on from uRayStateIn; 0: a frame's first pass
// 1: in the first pass uRayStateIn holds the rasterized entry hints instead
// (layer 0: nearest and farthest boundary face + 1, 0 for none).
uniform int uEntryHints;
uniform int uLastPass; // 1: a ray that would stop here is given up instead
uniform usampler3D uRayStateIn;
layout(location = 0) out uvec4 fragRayState0;
layout(location = 1) out uvec4 fragRayState1;
layout(location = 2) out uvec4 fragRayState2;
layout(location = 3) out uvec4 fragRayState3;
layout(location = 4) out uvec4 fragRayState4;
layout(location = 5) out uvec4 fragRayState5;

// What moves the ray's origin off the boundary by a quarter of the tie
// length along `direction` (Walker::MoveBy).
vec3 MoveOffset(vec3 v, vec3 direction, float tol)
{
  return 0.25 * tol * length(v) * normalize(direction);
}

void StoreRayState(RayState s)
{
  uint word = s.Stage | (uint(s.Stalls) << FL_RAY_STALL_SHIFT) | (s.EntrySide ? FL_RAY_ENTRY_SIDE_IS_FRONT : 0u) |
    (s.BackSide ? FL_RAY_BACK_SIDE_IS_FRONT : 0u) | (s.HaveEntryScalar ? FL_RAY_HAVE_ENTRY_SCALAR : 0u) |
    (s.EnteredByHint ? FL_RAY_ENTERED_BY_HINT : 0u);
  fragRayState0 = floatBitsToUint(s.Acc);
  fragRayState1 = uvec4(word, floatBitsToUint(vec3(s.TEnd, s.LastEntry, s.PrevT)));
  fragRayState2 = floatBitsToUint(vec4(s.ReentryT, s.T, s.TLow, s.RunEntryT));
  fragRayState3 = uvec4(s.PrevFace, s.ReentryFace, s.EntryFace, s.BackFace);
  fragRayState4 = uvec4(uint(s.Crossings), uint(s.Run), floatBitsToUint(vec2(s.BackT, s.EntryScalar)));
  fragRayState5 = uvec4(s.Moved ? 1u : 0u, floatBitsToUint(s.MoveOffset));
}

RayState LoadRayState()
{
  ivec2 p = ivec2(gl_FragCoord.xy);
  uvec4 l0 = texelFetch(uRayStateIn, ivec3(p, 0), 0);
  uvec4 l1 = texelFetch(uRayStateIn, ivec3(p, 1), 0);
  uvec4 l2 = texelFetch(uRayStateIn, ivec3(p, 2), 0);
  uvec4 l3 = texelFetch(uRayStateIn, ivec3(p, 3), 0);
  uvec4 l4 = texelFetch(uRayStateIn, ivec3(p, 4), 0);
  uvec4 l5 = texelFetch(uRayStateIn, ivec3(p, 5), 0);
  RayState s;
  s.Acc = uintBitsToFloat(l0);
  s.Stage = l1.x & FL_RAY_STAGE_MASK;
  s.Stalls = int((l1.x & FL_RAY_STALL_MASK) >> FL_RAY_STALL_SHIFT);
  s.EntrySide = (l1.x & FL_RAY_ENTRY_SIDE_IS_FRONT) != 0u;
  s.BackSide = (l1.x & FL_RAY_BACK_SIDE_IS_FRONT) != 0u;
  s.HaveEntryScalar = (l1.x & FL_RAY_HAVE_ENTRY_SCALAR) != 0u;
  s.EnteredByHint = (l1.x & FL_RAY_ENTERED_BY_HINT) != 0u;
  s.TEnd = uintBitsToFloat(l1.y);
  s.LastEntry = uintBitsToFloat(l1.z);
  s.PrevT = uintBitsToFloat(l1.w);
  s.ReentryT = uintBitsToFloat(l2.x);
  s.T = uintBitsToFloat(l2.y);
  s.TLow = uintBitsToFloat(l2.z);
  s.RunEntryT = uintBitsToFloat(l2.w);
  s.PrevFace = l3.x;
  s.ReentryFace = l3.y;
  s.EntryFace = l3.z;
  s.BackFace = l3.w;
  s.Crossings = int(l4.x);
  s.Run = int(l4.y);
  s.BackT = uintBitsToFloat(l4.z);
  s.EntryScalar = uintBitsToFloat(l4.w);
  s.Moved = l5.x != 0u;
  s.MoveOffset = uintBitsToFloat(l5.yzw);
  return s;
}

RayState FreshRay()
{
  return RayState(vec4(0.0), FL_RAY_BETWEEN_RUNS, 0, -Infinity, -Infinity, -Infinity, 0.0, NoFace,
    NoFace, 0, 0, NoFace, NoFace, true, true, false, false, 0.0, 0.0, 0.0, 0.0, 0.0, false, vec3(0.0));
}

// Rays the walk could not complete are magenta, never silently black;
// those that ran out of the loop budget carry green 1/255 so that the
// picture, too, tells which it was.
void StoreGivenUp(uint stage)
{
  gRay.Stage = stage;
  gRay.Acc = vec4(1.0, stage == FL_RAY_OVER_BUDGET ? 1.0 / 255.0 : 0.0, 1.0, 1.0);
  StoreRayState(gRay);
}

void main()
{
  vec2 ndc = 2.0 * texCoord - 1.0;
  vec3 o = uNearOrigin + ndc.x * uNearDX + ndc.y * uNearDY;
  vec3 v = uFarOrigin + ndc.x * uFarDX + ndc.y * uFarDY - o; // t in [0, 1]: near -> far
  float lenScale = length(uLocalToWorldLinear * v);
  if (uResume == 1)
  {
    gRay = LoadRayState();
    if (gRay.Stage >= FL_RAY_DONE)
    {
      StoreRayState(gRay); // finished in an earlier pass: kept as it is
      return;
    }
  }
  else
  {
    gRay = FreshRay();
  }
  RayState resumed = gRay;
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
    gRay.Stage = FL_RAY_DONE;
    StoreRayState(gRay);
    return;
  }
  // The tolerance of the pixel's ray, moved or not (Walker's is fixed at
  // its construction).
  float tol = FL_TIE * (uDiagonal + length(o)) / length(v);
  if (gRay.Moved)
  {
    o = o + gRay.MoveOffset;
  }
  SetWatertightRay(o, v);
  if (uResume == 0 && uEntryHints == 1 && uPartsOverlap == 0)
  {
    SetEntryHints(o, v, texelFetch(uRayStateIn, ivec3(ivec2(gl_FragCoord.xy), 0), 0).xy);
  }
  bool complete = true, stop = false;
  // A ray suspended within a walk goes on in the cell it was about to
  // enter; else the next run begins as on the first pass.
  bool inWalk = gRay.Stage == FL_RAY_IN_WALK, first = true;
  // The entries in (t, face) order (Walker::Trace): a walk from each entry
  // at or past the end of the last (or, where parts overlap, inside it too,
  // keeping only what lies past its end).
  for (int run = gRay.Run; run <= uMaxCrossings; ++run)
  {
    ++gLoopIterations;
    gRay.Run = run;
    if (!first && !inWalk)
    {
      gRay.Stage = FL_RAY_BETWEEN_RUNS;
      if (Checkpoint())
      {
        stop = true;
        break;
      }
    }
    first = false;
    if (run == uMaxCrossings)
    {
      complete = false;
      break;
    }
    if (inWalk)
    {
      inWalk = false;
      gSkipBoundaryUntil = -Infinity; // both concern a run's first cell only
      gCheckFirstSegment = false;
    }
    else
    {
      float entryT = gRay.ReentryT;
      uint entryFace = gRay.ReentryFace;
      bool resumed = entryFace != NoFace, inside = false;
      gRay.ReentryFace = NoFace;
      if (!resumed)
      {
        // The first entry: the rasterized nearest face where it holds one.
        entryFace = NoFace;
        if (gNearHint != NoFace && gRay.PrevFace == NoFace)
        {
          entryT = EntryThrough(gNearHint, o, v, -Infinity, -Infinity, NoFace);
          entryFace = entryT < Infinity && !gCrossingOnEdge ? gNearHint : NoFace;
          gRay.EnteredByHint = entryFace != NoFace;
          gNearHint = NoFace;
        }
        if (entryFace == NoFace)
        {
          NextEntry(o, v, uPartsOverlap == 1 ? -Infinity : gRay.TEnd - tol, gRay.PrevT, gRay.PrevFace,
            entryT, entryFace);
        }
        if (entryFace == NoFace || entryT > tFar)
        {
          break;
        }
        gRay.PrevT = entryT;
        gRay.PrevFace = entryFace;
        inside = entryT < gRay.TEnd - tol;
        if (entryT <= gRay.LastEntry + tol || (inside && uPartsOverlap == 0))
        {
          continue; // the same entry through a neighbouring face, or one the last walk covered
        }
      }
      gSkipBoundaryUntil = inside ? -Infinity : gRay.TEnd;
      gCheckFirstSegment = !inside && entryT <= gRay.TEnd + tol;
      gRay.EntryFace = entryFace;
      gRay.EntrySide = true;
      gRay.T = entryT;
      gRay.TLow = max(tNear, inside ? gRay.TEnd : tNear);
      gRay.RunEntryT = entryT;
      gRay.BackFace = NoFace;
      gRay.BackSide = true;
      gRay.BackT = 0.0;
      gRay.HaveEntryScalar = false;
      gRay.EntryScalar = 0.0;
    }
    float runEnd = gRay.T;
    bool suspended = false;
    if (!Walk(o, v, lenScale, gRay.TLow, tFar, tol, gRay.Crossings, runEnd, gRay.Acc, suspended))
    {
      complete = false;
      break;
    }
    if (suspended)
    {
      stop = true;
      break;
    }
    if (runEnd <= gRay.RunEntryT + tol)
    {
      continue; // the ray only touched the mesh there
    }
    gRay.LastEntry = gRay.RunEntryT;
    gRay.TEnd = max(gRay.TEnd, runEnd);
    if (gRay.TEnd >= tFar || gRay.Acc.a >= FL_TERMINATION_ALPHA)
    {
      break;
    }
    vec3 outward;
    if (gEndFace == NoFace && gEndAtEdge && !gRay.Moved && uPartsOverlap == 0 &&
      OnMeshBoundaryEdge(o + runEnd * v, v, tol, true, outward) && length(outward) > 0.0)
    {
      // Left at an edge of the boundary, inside no boundary face (Walker::
      // Trace): from here on the ray is moved off the boundary there, and
      // its entries are the moved ray's.
      gRay.Moved = true;
      gRay.MoveOffset = MoveOffset(v, outward, tol);
      o = o + gRay.MoveOffset;
      SetWatertightRay(o, v);
    }
    if (gEndFace != NoFace && uPartsOverlap == 0)
    {
      gRay.ReentryFace = NearReentry(o, v, gEndFace, runEnd, tol);
      gRay.ReentryT = runEnd;
      if (gRay.ReentryFace == NoFace && gEndGrazing && !gRay.Moved)
      {
        // Left along a boundary face's plane (Walker::Trace): from here on
        // the ray is moved off it, and its entries are the moved ray's.
        gRay.Moved = true;
        gRay.MoveOffset = MoveOffset(v, -PlaneTowards(gEndFace, true).xyz, tol);
        o = o + gRay.MoveOffset;
        SetWatertightRay(o, v);
      }
      else if (gRay.ReentryFace == NoFace && gEndFace == gFarHint)
      {
        break; // left through the last boundary face on the ray: no entry after
      }
    }
  }
  // Out of loop iterations (stopped at a checkpoint, or a walk that gave up
  // over budget, or the driver's count spent on the way): the next pass goes
  // on from the last checkpoint. A ray with none in this pass made no
  // progress: it tries again from where it began, FL_RAY_MAX_STALLS times.
  if (stop || OverBudget() || DriverEndedLoops())
  {
    if (uLastPass == 1 || (!gHaveCheckpoint && resumed.Stalls >= FL_RAY_MAX_STALLS))
    {
      StoreGivenUp(FL_RAY_OVER_BUDGET);
    }
    else if (gHaveCheckpoint)
    {
      StoreRayState(gCheckpoint);
    }
    else
    {
      ++resumed.Stalls;
      StoreRayState(resumed);
    }
    return;
  }
  if (!complete)
  {
    StoreGivenUp(FL_RAY_GIVEN_UP);
    return;
  }
  gRay.Stage = FL_RAY_DONE;
  StoreRayState(gRay);
}
