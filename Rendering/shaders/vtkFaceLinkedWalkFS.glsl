//VTK::FaceLinked::Walk::Dec
// vtkFaceLinkedWalkFS.glsl: the walk of a ray from cell to cell, rule for
// rule the walk::Walker of Module/FaceLinkedWalk.h (whose file comment
// lists the rules), in float, with the same names; the C++ keeps the
// candidates in a list, the shader walks the cell's faces a second time
// instead, one pass for all the choices that look past the nearest
// candidate (Search), and it takes the common crossing in a loop of its own,
// without the code of the other rules (Walk says why). Composites each
// segment as it goes. Part of vtkFaceLinkedVolumeMapperFS.glsl.

uniform int uMaxCrossings;  // bound on cell crossings per ray
uniform int uPartsOverlap;  // 1: parts of the mesh overlap (walk the union)
// FL_INTERPOLATION (1 CellConstant, 2 SegmentLinear, 3 MeanValue) and
// FL_PRE_INTEGRATED (1: partial pre-integration, 0: sampled) are #defines
// of the mapper's mode (vtkFaceLinkedVolumeMapper: ModeDefines), so that a
// mode's shader holds no code of the others: llvmpipe runs both sides of
// every branch.
uniform samplerBuffer uFaceCellValues; // (front cell's value, back cell's value), normalised

// A face of the current cell the ray could leave through (walk::Candidate).
struct Candidate
{
  uint Face;
  bool Side; // the current cell's side of Face (true: front)
  float T;
  bool Fanned;
  bool OnEdge;
  // The point scalar at its crossing, kept for the exit: a fanned
  // candidate's from its fan test (CrossingScalar would find the same
  // crossing again), the common crossing's planar nearest one's from its
  // polygon test (CommonCrossings).
  bool HaveScalar;
  float Scalar;
  // A fanned candidate's fan is crossed only the way out of this cell from
  // its test's tFrom on: the cell beyond, entered through it, has no later
  // exit through it (NextCandidate).
  bool OneWay;
};
Candidate MakeCandidate(uint f, bool side, float t, bool fanned, bool onEdge)
{
  return Candidate(f, side, t, fanned, onEdge, false, 0.0, false);
}

// Whether the ray can leave the cell on side `side` of face f, where, and
// whether through an edge or vertex of a fan's triangle (Walker::Exit).
// links: f's link words. fan: a fanned face's crossing (Hit false where
// there is none ahead; then Exit is false and s and onEdge are not used)
// and its point scalar.
// crossedBack: a fan is crossed the other way too, at or after tFrom.
// fans: false (a constant at the call) in a scan that leaves fanned faces
// to another (CommonCrossings): the compiler then drops the fan test.
// The face's plane record is fetched once for both kinds (a fan's holds
// its centre): llvmpipe runs both sides.
bool Exit(uint f, uvec2 links, bool side, vec3 o, vec3 v, float tFrom, out float s, out bool onEdge,
  out FanCrossing fan, out float fanScalar, out bool crossedBack, bool fans)
{
  onEdge = false;
  s = Infinity;
  fan = FanCrossing(false, false, 0.0, vec3(0.0), 0u);
  fanScalar = 0.0;
  crossedBack = false;
  vec4 record = texelFetch(uFacePlanes, int(f));
  if (fans && LinksFanned(links))
  {
    // Leaving the cell: against the normal towards it.
    int towardsCell = (LinksWindingAlongNormal(links) ? 1 : -1) * (side ? 1 : -1);
    // A fan only ahead (Walker::Exit says why).
    fan = CrossFanAhead(f, record, -towardsCell, tFrom, fanScalar, crossedBack);
    s = fan.T;
    onEdge = fan.OnEdge;
    return fan.Hit;
  }
  vec4 pl = side ? record : -record; // PlaneTowards(f, side)
  float denom = dot(pl.xyz, v);
  if (!(denom < 0.0))
  {
    return false;
  }
  s = (pl.w - dot(pl.xyz, o)) / denom;
  return true;
}

// The cell's candidates in the walk's order: the faces of its loop after
// the entry face, then the entry face itself where a later triangle of its
// fan is left through (a folded fan). `phase` starts at 0; past uMaxLoop
// loop steps it becomes 3 (the ray is given up). Returns false when no
// face is left; `valid` says whether this face is a candidate.
// In a run's first cell, boundary faces crossed at or before this t (the
// end of the last run) are not exits (Walker::SkipBoundaryUntil).
float gSkipBoundaryUntil = -Infinity;
// The run begins within tol of the last run's end: its first segment must
// lie inside its cell (Walker::CheckFirstSegment).
bool gCheckFirstSegment = false;
// The boundary face the last run left the mesh through (NoFace where it
// ended otherwise: at tHigh, opaque, only touching, on a boundary edge).
uint gEndFace = NoFace;
// The last run left through gEndFace along its plane (Walker::EndGrazing).
bool gEndGrazing = false;
// The last run ended at an edge of the boundary, inside no boundary face
// (Walker::EndAtEdge).
bool gEndAtEdge = false;
// The cell's entry face is a fan that the last cell's test saw crossed only
// the way into this cell, from before this cell's t on: its later
// triangles hold no exit (phase 1 below would find none), so its test is
// not run again. Not a rule: the C++ walk (Walker::Exit's entry fan) runs
// the test and finds no crossing. On llvmpipe the test ran, masked, in
// almost every cell of a warped mesh (4.7 % of the flange's shader
// instructions).
bool gEntryFanOneWay = false;

// `links` carries f's link words from one call to the next (start: those
// of entryFace), so that each face visit fetches them once. One call of
// Exit serves both kinds of candidate: on llvmpipe a second call site ran
// its fan test (masked) on every face visit. fans: as Exit's.
bool NextCandidate(uint entryFace, bool entrySide, vec3 o, vec3 v, float t, float tol,
  inout uint f, inout bool side, inout uvec2 links, inout int phase, inout int visits, out Candidate c,
  out bool valid, bool fans)
{
  valid = false;
  c = MakeCandidate(NoFace, true, Infinity, false, false);
  bool entryFan = false; // the candidate is the fanned entry face (phase 1)
  if (phase == 0)
  {
    ++gLoopIterations;
    NextFromLinks(f, side, links);
    links = Links(f);
    if (++visits > uMaxLoop)
    {
      phase = 3;
      return false;
    }
    if (f == entryFace)
    {
      phase = 1;
    }
  }
  if (phase == 1)
  {
    // f is entryFace again: a later triangle of its fan, if it has one.
    phase = 2;
    if (!fans || !LinksFanned(links) || gEntryFanOneWay)
    {
      return false;
    }
    entryFan = true;
  }
  else if (phase != 0)
  {
    return false;
  }
  float s;
  bool onEdge, crossedBack;
  FanCrossing fan;
  float fanScalar;
  bool exits = Exit(f, links, entryFan ? entrySide : side, o, v, entryFan ? t + tol : t - tol, s, onEdge,
    fan, fanScalar, crossedBack, fans);
  if (entryFan)
  {
    valid = exits && s >= t + tol;
    // Its crossing is not kept: from t + tol, it need not be the one
    // CrossingScalar finds from the exit's t - tol.
    c = MakeCandidate(entryFace, entrySide, s, true, onEdge);
  }
  else
  {
    valid = exits && !(LinksBoundary(links) && s <= gSkipBoundaryUntil);
    c = Candidate(f, side, s, LinksFanned(links), onEdge, fan.Hit, fanScalar, LinksFanned(links) && !crossedBack);
  }
  return true;
}

// Whether a polygon holds a crossing it misses by `miss` (Walker::Holds),
// from the miss and the face's size; the miss becomes relative to the size.
bool MissHolds(inout float miss, float size, float vlen, float tol)
{
  if (miss == 0.0)
  {
    return true;
  }
  size = max(size, 1e-30);
  miss /= size;
  return miss <= FL_POLYGON_MISS + tol * vlen / size;
}
// Whether c's polygon holds its own crossing (Walker::Holds). The miss and
// the face's size come from one loop over its vertices (Miss and FaceSize
// give the same values from two).
bool Holds(Candidate c, vec3 o, vec3 v, float t, float tol, out float miss)
{
  float size;
  miss = PolygonMissAndSize(c.Face, texelFetch(uFacePlanes, int(c.Face)).xyz, o + max(t, c.T) * v,
    !c.Fanned, size);
  return MissHolds(miss, size, length(v), tol);
}

// ConvexExit's last choice was an interior face that won a tie over a
// boundary face holding the point too (Walker::TieOverBoundary).
bool gTieOverBoundary = false;

// What the walk's second pass over the cell's candidates finds for each
// rule that looks past the nearest one: Walker::ConvexExit's searches (a
// clean fan crossing ahead, the nearest polygon that holds its crossing,
// the tie's choice) and Walk's zero-step way on (the nearest candidate not
// crossed at this t yet). The C++ keeps the candidates in a list and
// searches it per rule; here one pass, with one polygon test per
// candidate, serves them all: on llvmpipe every loop of the shader runs at
// least once per crossing, for the 8 pixels shaded together, whether any
// of them needs it or not. A pass per rule (four, with three polygon test
// sites) cost 16 % of the flange's shader instructions; this one pass, with
// the two merged call sites below, took 9 % off the total (docs/gpu.md).
struct SecondPass
{
  bool HaveClean, HaveHolder, HaveTie, HaveOther;
  Candidate Clean, Holder, Tie, Other;
  bool OtherHolds;
  // The tie's choice: whether its polygon holds the crossing, whether it is
  // an interior face, by how much it misses; whether a boundary face holds.
  bool TieHolds, TieInterior, BoundaryHolds;
  float TieMiss;
};

// Whether face f is among the faces crossed since t last advanced.
bool InZeroStepMemory(uint f, uint zero[FL_ZERO_STEP_MEMORY])
{
  bool found = false;
  for (int i = 0; i < FL_ZERO_STEP_MEMORY; ++i)
  {
    found = found || zero[i] == f;
  }
  return found;
}

SecondPass NoSecondPass()
{
  Candidate none = MakeCandidate(NoFace, true, Infinity, false, false);
  return SecondPass(false, false, false, false, none, none, none, none, false, false, false, false, Infinity);
}

SecondPass Search(uint entryFace, bool entrySide, vec3 o, vec3 v, float t, float tol, Candidate nearest,
  uint arrived, uint zero[FL_ZERO_STEP_MEMORY])
{
  SecondPass s = NoSecondPass();
  uint f = entryFace;
  bool side = entrySide, valid;
  uvec2 links = Links(entryFace);
  int phase = 0, visits = 0;
  Candidate c;
  while (NextCandidate(entryFace, entrySide, o, v, t, tol, f, side, links, phase, visits, c, valid, true))
  {
    float miss;
    bool holds = Holds(c, o, v, t, tol, miss);
    // ConvexExit (1): a fan crossed cleanly further on.
    if (valid && c.Fanned && !c.OnEdge && c.T > t + tol && (!s.HaveClean || c.T < s.Clean.T))
    {
      s.Clean = c;
      s.HaveClean = true;
    }
    // ConvexExit (3): the nearest polygon that holds its crossing.
    if (valid && (!s.HaveHolder || c.T < s.Holder.T) && holds)
    {
      s.Holder = c;
      s.HaveHolder = true;
    }
    // ConvexExit (4), ties: the polygon that holds its crossing, then an
    // interior face, then the nearest; failing all, the one that misses least.
    if (valid && !(c.T > nearest.T + tol))
    {
      bool interior = !IsBoundary(c.Face);
      s.BoundaryHolds = s.BoundaryHolds || (holds && !interior);
      bool better = !s.HaveTie || (holds != s.TieHolds ? holds
          : holds ? (interior != s.TieInterior ? interior : c.T < s.Tie.T)
                  : (miss != s.TieMiss ? miss < s.TieMiss : c.T < s.Tie.T));
      if (better)
      {
        s.Tie = c;
        s.HaveTie = true;
        s.TieHolds = holds;
        s.TieInterior = interior;
        s.TieMiss = miss;
      }
    }
    // Walk's zero-step rule: the nearest way on not crossed at this t yet.
    bool known = c.Face == arrived || InZeroStepMemory(c.Face, zero);
    if (valid && !known && (!s.HaveOther || max(c.T, t) < max(s.Other.T, t)))
    {
      s.Other = c;
      s.HaveOther = true;
      s.OtherHolds = holds;
    }
  }
  return s;
}

// Figure 6's nearest plane with the walk's refinements (Walker::ConvexExit),
// from the second pass's searches; false where no candidate holds its
// crossing in a cell with a fan. `forced`: the nearest candidate was taken
// only because the cell was stepped back into; where the point lies on an
// edge of the boundary, Walker::ConvexExit has no exit then, which Walk
// asks with its one point query per crossing.
bool ConvexExit(float t, float tol, Candidate nearest, bool tie, bool cellFanned, bool stepBack,
  bool nearestHolds, SecondPass s, out Candidate exit, out bool forced)
{
  exit = nearest;
  forced = false;
  // A ray exactly through a vertex or an edge of a fan's triangle may only
  // touch the cell there: a fan crossed cleanly further on is the exit.
  if (nearest.OnEdge && nearest.T <= t + tol && s.HaveClean)
  {
    exit = s.Clean;
    return true;
  }
  if (!tie && (!cellFanned || nearest.Fanned))
  {
    return true; // the common case: one nearest plane
  }
  if (!tie)
  {
    // Beside a fan a plane can be crossed first outside its polygon: the
    // nearest candidate whose polygon holds its crossing is the exit.
    if (nearestHolds)
    {
      return true;
    }
    // Came back into this cell from one it only touched: inside, so the
    // nearest candidate (else it would step back and forth), unless the ray
    // lies on an edge of the boundary: then it only touches this cell too
    // (Walk tells).
    exit = s.HaveHolder ? s.Holder : nearest;
    forced = !s.HaveHolder && stepBack;
    return s.HaveHolder || stepBack;
  }
  exit = s.HaveTie ? s.Tie : nearest;
  gTieOverBoundary = s.HaveTie && s.TieHolds && s.TieInterior && s.BoundaryHolds;
  return true;
}

// In a non-convex cell: the nearest crossing ahead whose polygon holds the
// hit point (Walker::NonConvexExit), chosen as the walk's one pass over
// the cell's candidates goes (NonConvexConsider for each valid one, in the
// same order as Walker::NonConvexExit's loop over its list), not in a pass
// of its own: on llvmpipe a second pass ran, fan tests and all, whenever
// any of the 8 pixels shaded together was in a non-convex cell.
struct NonConvexChoice
{
  bool HaveBest, HaveClosest, HaveNearest;
  Candidate Best, Closest, Nearest;
  float ClosestMiss;
};

NonConvexChoice NoNonConvexChoice()
{
  Candidate none = MakeCandidate(NoFace, true, Infinity, false, false);
  return NonConvexChoice(false, false, false, none, none, none, Infinity);
}

void NonConvexConsider(inout NonConvexChoice n, Candidate c, vec3 o, vec3 v, float t, float tol)
{
  float vlen = length(v);
  if (!n.HaveNearest || c.T < n.Nearest.T)
  {
    n.Nearest = c;
    n.HaveNearest = true;
  }
  // Miss (a fanned candidate's triangle holds its crossing) and the face's
  // size from one loop over its vertices.
  float size;
  float miss = PolygonMissAndSize(c.Face, texelFetch(uFacePlanes, int(c.Face)).xyz,
    o + max(t, c.T) * v, !c.Fanned, size);
  if (c.T < t - tol - FL_NON_CONVEX_BEHIND * size / vlen)
  {
    return; // behind the ray by more than warped faces explain
  }
  bool holds = true;
  if (miss != 0.0)
  {
    size = max(size, 1e-30);
    miss /= size;
    holds = miss <= FL_POLYGON_MISS + tol * vlen / size;
  }
  if (holds && c.T >= t - tol && (!n.HaveBest || c.T < n.Best.T))
  {
    n.Best = c;
    n.HaveBest = true;
  }
  if (!n.HaveClosest || miss < n.ClosestMiss || (miss == n.ClosestMiss && c.T < n.Closest.T))
  {
    n.Closest = c;
    n.ClosestMiss = miss;
    n.HaveClosest = true;
  }
}

Candidate NonConvexExit(NonConvexChoice n)
{
  return n.HaveBest ? n.Best : (n.HaveClosest ? n.Closest : n.Nearest);
}

float CellValue(uint f, bool front)
{
  vec2 v = texelFetch(uFaceCellValues, int(f)).xy;
  return front ? v.x : v.y;
}

// The point scalar where the ray crosses face f at t (segment-linear):
// barycentric on the crossed fan triangle, or the polygon's mean value
// coordinates. leaving: the crossing leaves the cell on side `side`.
// fans: f may be fanned; false (a constant at the call) where the caller
// knows it is planar, so that the compiler drops the fan test (llvmpipe
// would run it, masked, at every call).
float CrossingScalar(uint f, bool side, bool leaving, vec3 o, vec3 v, float t, float tol, bool fans)
{
  if (fans && IsFanned(f))
  {
    int towardsCell = (WindingAlongNormal(f) ? 1 : -1) * (side ? 1 : -1);
    FanCrossing x = CrossFan(f, leaving ? -towardsCell : towardsCell, t - tol);
    return FanScalar(f, x);
  }
  return FaceScalar(f, o + t * v);
}

// Composites the segment [a, b] of the cell entered through (entryFace,
// entrySide) at t and left at tExit through exit. fans: false where the
// scalars it may need are those of planar faces (CrossingScalar).
void Composite(inout vec4 acc, uint entryFace, bool entrySide, Candidate exit, vec3 o,
  vec3 v, float lenScale, float t, float tExit, float a, float b, float tol,
  inout bool haveEntryScalar, inout float entryScalar, bool fans)
{
#if FL_INTERPOLATION == 3
  AddMeanValueSegment(acc, entryFace, entrySide, o, v, a, b, (b - a) * lenScale);
#else
#if FL_INTERPOLATION == 2
  // The exit scalar of one segment is the entry scalar of the next (the
  // same face and point): carried over, so that each face's interpolation
  // runs once per crossing.
  // A fanned exit found by Exit from t - tol carries its crossing's scalar
  // (that crossing is the nearest ahead of t - tol, so of tExit - tol too),
  // and the common crossing's planar exit the scalar at its crossing, from
  // its polygon test. The others come from one call site in a loop: on
  // llvmpipe each call site's fan test and polygon loops ran, masked, at
  // every crossing.
  float fa = entryScalar, fb = exit.Scalar;
  bool needEntry = !haveEntryScalar, needExit = !exit.HaveScalar;
  while (needEntry || needExit)
  {
    ++gLoopIterations;
    float x = CrossingScalar(needEntry ? entryFace : exit.Face, needEntry ? entrySide : exit.Side,
      !needEntry, o, v, needEntry ? t : tExit, tol, fans);
    fa = needEntry ? x : fa;
    fb = needEntry ? fb : x;
    needExit = needExit && needEntry; // this turn was the entry's: the exit's may follow
    needEntry = false;
  }
  entryScalar = fb;
  haveEntryScalar = true;
  float span = tExit - t;
  float s0 = span > 0.0 ? mix(fa, fb, (a - t) / span) : fa;
  float s1 = span > 0.0 ? mix(fa, fb, (b - t) / span) : fb;
#else
  float s0 = CellValue(entryFace, entrySide), s1 = s0;
#endif
  if (s0 == s1)
  {
    Add(acc, Lookup(s0), (b - a) * lenScale); // exact in either mode
  }
  else if (Transparent(min(s0, s1), max(s0, s1)))
  {
    // adds nothing: skip the sampling
  }
  else
  {
#if FL_PRE_INTEGRATED == 1
    AddSegmentPreIntegrated(acc, s0, s1, (b - a) * lenScale);
#else
    AddSegment(acc, s0, s1, (b - a) * lenScale);
#endif
  }
#endif
}

// Whether x lies on the cell's side of each of its planar faces' planes,
// within slack (Walker::InsidePlanes).
bool InsidePlanes(uint entry, bool side, vec3 x, float slack)
{
  uint f = entry;
  bool s = side;
  for (int visits = 0; visits < uMaxLoop; ++visits)
  {
    ++gLoopIterations;
    if (!IsFanned(f))
    {
      vec4 pl = PlaneTowards(f, s);
      if (dot(pl.xyz, x) - pl.w < -slack)
      {
        return false;
      }
    }
    Next(f, s);
    if (f == entry)
    {
      break;
    }
  }
  return true;
}

// Whether x lies on the cell's side of each of its boundary faces with an
// edge within `radius` of x, within slack: a planar face's plane, a fanned
// face's triangle at its polygon edge nearest x (Walker::InsideBoundary).
bool InsideBoundary(uint entry, bool side, vec3 x, float radius, float slack)
{
  uint f = entry;
  bool s = side;
  for (int visits = 0; visits < uMaxLoop; ++visits)
  {
    ++gLoopIterations;
    if (IsBoundary(f))
    {
      float d;
      uint k = NearestPolygonEdge(f, x, d);
      vec3 n = normalize(InwardNormalNear(f, k)); // boundary faces face their cell
      float h = IsFanned(f) ? dot(n, x - VertexPoint(k)) : dot(n, x) - PlaneTowards(f, true).w;
      if (d <= radius && h < -slack)
      {
        return false;
      }
    }
    Next(f, s);
    if (f == entry)
    {
      break;
    }
  }
  return true;
}

// Whether x lies on an edge of a boundary face of the cell on side `side`
// of face `entry` (Walker::OnBoundaryEdge).
bool OnBoundaryEdge(uint entry, bool side, vec3 x, float tolLength)
{
  uint f = entry;
  bool s = side;
  for (int visits = 0; visits < uMaxLoop; ++visits)
  {
    ++gLoopIterations;
    if (IsBoundary(f) &&
      DistanceToPolygonEdges(f, x) <= 2.0 * FL_FAN_NON_PLANARITY * FaceSize(f) + tolLength)
    {
      return true;
    }
    Next(f, s);
    if (f == entry)
    {
      break;
    }
  }
  return false;
}

// Lines 7-23 of figure 6: one pass over the candidates among the cell's
// faces, for the nearest, the next nearest's t (a tie is the second within
// tol of the first), their number, whether the cell has a fan and whether
// its entry face is one; in a non-convex cell, its choice as the pass goes
// (NonConvexConsider). Returns
// NextCandidate's last phase: 3 where the cell loop was longer than the
// largest cell. fans: as Exit's (a fanned face's candidate is then not
// the walk's; cellFanned says the cell has one).
int ScanCell(uint entryFace, bool entrySide, vec3 o, vec3 v, float t, float tol, bool nonConvex,
  inout NonConvexChoice choice, out Candidate nearest, out float minT, out float secondT, out int count,
  out bool cellFanned, out bool entryFanned, bool fans)
{
  uint f = entryFace;
  bool side = entrySide, valid;
  uvec2 links = Links(entryFace);
  int phase = 0, visits = 0;
  count = 0;
  entryFanned = LinksFanned(links);
  cellFanned = entryFanned;
  Candidate c;
  nearest = MakeCandidate(NoFace, true, Infinity, false, false);
  minT = Infinity;
  secondT = Infinity;
  while (NextCandidate(entryFace, entrySide, o, v, t, tol, f, side, links, phase, visits, c, valid, fans))
  {
    cellFanned = cellFanned || c.Fanned;
    if (valid)
    {
      ++count;
      if (nonConvex)
      {
        NonConvexConsider(choice, c, o, v, t, tol);
      }
      if (c.T < minT)
      {
        secondT = minT;
        minT = c.T;
        nearest = c;
      }
      else if (c.T < secondT)
      {
        secondT = c.T;
      }
    }
  }
  return phase;
}

// The part of the segment [t, tExit] in [tLow, tHigh], composited; the
// entry scalar carried to the next cell is lost where there is none.
void CompositeStep(inout vec4 acc, uint entryFace, bool entrySide, Candidate exit, vec3 o, vec3 v,
  float lenScale, float t, float tExit, float tLow, float tHigh, float tol, inout bool haveEntryScalar,
  inout float entryScalar, bool fans)
{
  float a = max(t, tLow), b = min(tExit, tHigh);
  if (b > a)
  {
    Composite(acc, entryFace, entrySide, exit, o, v, lenScale, t, tExit, a, b, tol, haveEntryScalar,
      entryScalar, fans);
  }
  else
  {
    haveEntryScalar = false;
  }
}

// The walk's state between two cells, after a step that advanced t, into
// gRay; true where the ray stops here for this pass (Checkpoint).
bool WalkCheckpoint(uint entryFace, bool entrySide, float t, uint backFace, bool backSide, float backT,
  bool haveEntryScalar, float entryScalar, int crossings, vec4 acc)
{
  gRay.Stage = FL_RAY_IN_WALK;
  gRay.EntryFace = entryFace;
  gRay.EntrySide = entrySide;
  gRay.T = t;
  gRay.BackFace = backFace;
  gRay.BackSide = backSide;
  gRay.BackT = backT;
  gRay.HaveEntryScalar = haveEntryScalar;
  gRay.EntryScalar = entryScalar;
  gRay.Crossings = crossings;
  gRay.Acc = acc;
  return Checkpoint();
}

// Walk's common crossings, in a loop of their own (Walk says why), until a
// pixel of the group needs more: returns 0 then, with the scan of the cell
// the ray is in (the general step's), 1 where the run ended, and 2 where
// the ray stopped at a checkpoint. fans: false for the loop over cells
// whose faces are all planar (FL_PLANAR_LOOP), which is compiled without
// any fan test and which the group leaves as soon as a pixel's cell has a
// fanned face; true for the loop that takes any cell.
int CommonCrossings(bool fans, vec3 o, vec3 v, float lenScale, float tLow, float tHigh, float tol,
  bool bounced, bool tieEntered, inout int crossings, inout bool stepped, inout uint entryFace,
  inout bool entrySide, inout float t, inout float tEnd, inout vec4 acc, inout uint backFace,
  inout bool backSide, inout float backT, inout uint arrived, inout bool haveEntryScalar,
  inout float entryScalar, out bool nonConvex, out Candidate nearest, out float minT, out float secondT,
  out int count, out int phase, out bool cellFanned, out bool holds)
{
  bool entryFanned;
  while (true)
  {
    ++gLoopIterations;
    bool inBudget = crossings < uMaxCrossings && !OverBudget();
    nonConvex = CellIsNonConvex(entryFace, entrySide);
    NonConvexChoice none = NoNonConvexChoice();
    phase = ScanCell(entryFace, entrySide, o, v, t, tol, false, none, nearest, minT, secondT, count,
      cellFanned, entryFanned, fans);
    float miss;
#if FL_INTERPOLATION == 2
    // A planar nearest candidate's polygon test and its point scalar, the
    // exit's if this step takes it, from one loop (PlanarMissSizeAndScalar):
    // carried with the candidate as a fanned one carries its fan's.
    holds = true;
    if (count > 0 && !nearest.Fanned)
    {
      float size, scalar;
      miss = PlanarMissSizeAndScalar(nearest.Face, texelFetch(uFacePlanes, int(nearest.Face)).xyz,
        o + max(t, nearest.T) * v, size, scalar);
      nearest.HaveScalar = true;
      nearest.Scalar = scalar;
      holds = !(nonConvex || cellFanned) || MissHolds(miss, size, length(v), tol);
    }
#else
    holds = !(nonConvex || (cellFanned && !nearest.Fanned)) || Holds(nearest, o, v, t, tol, miss);
#endif
    // The point scalars this step may need are planar faces' (a fanned
    // exit carries its own from Exit, except a folded entry fan's later
    // triangle): its composite holds no fan test.
    bool planarScalars = FL_INTERPOLATION != 2 ||
      ((haveEntryScalar || !entryFanned) && (nearest.HaveScalar || !nearest.Fanned));
    bool simple = inBudget && phase != 3 && count > 0 && !bounced && !tieEntered && !gCheckFirstSegment &&
      nearest.T > t + tol && (nonConvex || secondT > minT + tol) && holds && planarScalars &&
      (fans || !cellFanned);
    if (FL_ANY_PIXEL(!simple))
    {
      break;
    }
    ++crossings;
    stepped = true;
    backFace = entryFace;
    backSide = entrySide;
    backT = t;
    float tExit = nearest.T;
    arrived = nearest.Face;
    CompositeStep(acc, entryFace, entrySide, nearest, o, v, lenScale, t, tExit, tLow, tHigh, tol,
      haveEntryScalar, entryScalar, false);
    t = tExit;
    tEnd = tExit;
    if (IsBoundary(nearest.Face) || tExit >= tHigh || acc.a >= FL_TERMINATION_ALPHA)
    {
      gEndFace = IsBoundary(nearest.Face) && tExit < tHigh ? nearest.Face : NoFace;
      return 1;
    }
    gSkipBoundaryUntil = -Infinity;
    entryFace = nearest.Face;
    entrySide = !nearest.Side;
    gEntryFanOneWay = nearest.OneWay;
    if (WalkCheckpoint(entryFace, entrySide, t, backFace, backSide, backT, haveEntryScalar, entryScalar,
          crossings, acc))
    {
      return 2;
    }
  }
  return 0;
}

// One run from a boundary entry (Walker::Walk); composites the parts in
// [tLow, tHigh]. Returns false when the ray is given up (pixel marked).
// It begins in the cell that gRay's walk fields name (a boundary entry, or
// where the last pass stopped), and stops there again (`suspended`) where
// Checkpoint says so: after a step that advanced t, the walk's memory is
// what those fields hold (the zero-step memory is empty then, and a cell
// entered by a tie over a boundary face is not a checkpoint).
bool Walk(vec3 o, vec3 v, float lenScale, float tLow, float tHigh, float tol, inout int crossings,
  inout float tEnd, inout vec4 acc, out bool suspended)
{
  suspended = false;
  uint entryFace = gRay.EntryFace;
  bool entrySide = gRay.EntrySide;
  float t = gRay.T;
  gEndFace = NoFace;
  gEndGrazing = false;
  gEndAtEdge = false;
  gEntryFanOneWay = false; // a run's first cell, or one resumed: not known
  // The last FL_ZERO_STEP_MEMORY faces crossed since t last advanced, and
  // the face by which t was last reached (the cell's entry face here).
  uint zero[FL_ZERO_STEP_MEMORY];
  for (int i = 0; i < FL_ZERO_STEP_MEMORY; ++i)
  {
    zero[i] = NoFace;
  }
  uint arrived = entryFace;
  int zeroSteps = 0;
  bool bounced = false; // the last cell had no exit: the ray steps back
  // This cell was entered by an interior face that won a tie over a
  // boundary face (Walker::Walk).
  bool tieEntered = false;
  // The face and side by which the previous cell was entered, and when.
  uint backFace = gRay.BackFace;
  bool backSide = gRay.BackSide;
  float backT = gRay.BackT;
  bool haveEntryScalar = gRay.HaveEntryScalar;
  float entryScalar = gRay.EntryScalar;
#if FL_INTERPOLATION == 2
  // The first cell's entry scalar, here once: the first composite would
  // compute the same (the same face, side and t), but where the entry face
  // is a fan, the inner loop's composite has no fan test (planarScalars), so
  // every run entered through a fanned boundary face left that loop for the
  // general step at once: 79 % of the snappy flange's rays. A schedule, not
  // a rule: the walk's segments are the same (the C++ walk has no scalars;
  // the CPU renderers interpolate them on its segments afterwards).
  if (!haveEntryScalar)
  {
    entryScalar = CrossingScalar(entryFace, entrySide, false, o, v, t, tol, true);
    haveEntryScalar = true;
  }
#endif
  while (true)
  {
    // The common crossing first, in a loop of its own (CommonCrossings;
    // two, one for cells of planar faces, where FL_PLANAR_LOOP), while
    // every pixel shaded together takes it: entered neither by stepping
    // back nor by a tie over a boundary face, no first segment to check, and the exit
    // ahead of t (no zero-length step): a convex cell's one nearest
    // candidate (no tie) whose polygon holds its crossing where that is
    // asked, or a non-convex cell's nearest candidate where its polygon
    // holds its crossing (the nearest holder ahead: NonConvexExit's choice,
    // found without that choice's polygon test of every candidate, which
    // the general step makes for itself). There the general step below
    // (lines 24-34 and the rules after them) takes that exit and nothing
    // else. This is not a rule but a schedule: llvmpipe runs every loop and
    // both sides of every branch for the 8 pixels shaded together (Mesa
    // 22.3 skips no code whose pixels are all masked off), so that in one
    // loop the rare rules' code ran at every crossing. Here the group
    // leaves this loop as soon as one of its pixels needs more
    // (FL_ANY_PIXEL: GL_ARB_shader_group_vote where the driver has it, else
    // each pixel on its own), takes the general step once, with the scan
    // of this loop's last turn, and comes back. The C++ walk is one loop.
    bool fastStepped = false;
    // The scan of the cell the ray is in, at its t: the general step uses
    // that of the loop's last turn, which left the state as it found it.
    bool nonConvex;
    Candidate nearest;
    float minT, secondT;
    int count, phase;
    bool cellFanned, holds;
#if FL_PLANAR_LOOP == 1
    // Cells of planar faces first: on a mesh with few fans (FL_PLANAR_LOOP)
    // the loop over any cell ran its fan test, masked, at every face visit.
    int planarEnded = CommonCrossings(false, o, v, lenScale, tLow, tHigh, tol, bounced, tieEntered,
      crossings, fastStepped, entryFace, entrySide, t, tEnd, acc, backFace, backSide, backT, arrived,
      haveEntryScalar, entryScalar, nonConvex, nearest, minT, secondT, count, phase, cellFanned, holds);
    if (planarEnded != 0)
    {
      suspended = planarEnded == 2;
      return true;
    }
#endif
    // (Not `ended = 0; if (ended == 0) ended = CommonCrossings(...)`: on
    // the flange, where that `if` is a constant, the shader counted 39 %
    // more instructions.)
    int ended = CommonCrossings(true, o, v, lenScale, tLow, tHigh, tol, bounced, tieEntered, crossings,
      fastStepped, entryFace, entrySide, t, tEnd, acc, backFace, backSide, backT, arrived, haveEntryScalar,
      entryScalar, nonConvex, nearest, minT, secondT, count, phase, cellFanned, holds);
    if (ended != 0)
    {
      suspended = ended == 2;
      return true;
    }
    if (fastStepped)
    {
      // t advanced: the zero-step memory starts afresh.
      for (int i = 0; i < FL_ZERO_STEP_MEMORY; ++i)
      {
        zero[i] = NoFace;
      }
      zeroSteps = 0;
    }
    // The general step: every rule, in the cell the loop above scanned last.
    ++gLoopIterations;
    if (++crossings > uMaxCrossings || OverBudget())
    {
      return false;
    }
    bool steppedBack = bounced; // this cell was entered by stepping back
    // A non-convex cell's choice (NonConvexConsider), in a scan of its own:
    // the loop above has none.
    NonConvexChoice choice = NoNonConvexChoice();
    if (nonConvex)
    {
      Candidate n;
      float m, m2;
      int k;
      bool fanned, entry;
      ScanCell(entryFace, entrySide, o, v, t, tol, true, choice, n, m, m2, k, fanned, entry, true);
    }
    if (phase == 3)
    {
      return false; // a cell loop longer than the largest cell
    }
    bool tie = secondT <= minT + tol;
    // The second pass, only where a pixel needs it (a loop that no pixel of
    // the 8 enters runs once, masked): where ConvexExit looks past the
    // nearest candidate, or where the exit it would take otherwise (the
    // nearest, or the non-convex choice) meets the zero-step rule. Else
    // neither reads it.
    // nearestHolds is read by ConvexExit only beside a fan, where the
    // nearest candidate is planar and there is no tie: the loop above
    // tested its polygon there.
    bool nearestHolds = nonConvex || tie || count == 0 || holds;
    Candidate guess = nonConvex ? NonConvexExit(choice) : nearest;
    bool guessRemembered = guess.Face == arrived || InZeroStepMemory(guess.Face, zero);
    bool needSearch = count > 0 &&
      ((!nonConvex && ((nearest.OnEdge && nearest.T <= t + tol) || tie || !nearestHolds)) ||
        (guess.T <= t + tol && guessRemembered));
    SecondPass second = NoSecondPass();
    if (needSearch)
    {
      second = Search(entryFace, entrySide, o, v, t, tol, nearest, arrived, zero);
    }
    // Lines 24-34: the exit face.
    Candidate exit;
    bool haveExit = false, forced = false;
    gTieOverBoundary = false;
    if (count > 0)
    {
      if (nonConvex)
      {
        exit = NonConvexExit(choice);
        haveExit = true;
      }
      else
      {
        haveExit = ConvexExit(t, tol, nearest, tie, cellFanned, steppedBack, nearestHolds, second, exit, forced);
      }
    }
    // Whether the point lies on an edge of the boundary, asked once per
    // crossing at most: for a cell stepped back into that has no exit, or
    // took its nearest candidate only for that (then it has none either).
    // On llvmpipe a second inlined BVH query here cost 1.7 % of the
    // flange's shader instructions, though almost no ray takes it.
    bool onMeshEdge = steppedBack && (!haveExit || forced) && OnMeshBoundaryEdge(o + t * v, v, tol);
    haveExit = haveExit && !(forced && onMeshEdge);
    uint chosen = haveExit ? exit.Face : NoFace;
    bool tieChosen = gTieOverBoundary;
    // Entered by a tie over a boundary face: a segment outside the cell's
    // boundary means the ray only touches it; step back.
    if (tieEntered && haveExit && exit.T > t + tol &&
      exit.T - t > FL_STEP_BACK_SLACK * FaceSize(exit.Face) / length(v) &&
      !InsideBoundary(entryFace, entrySide, o + 0.5 * (t + exit.T) * v, (exit.T - t) * length(v),
        FL_INSIDE_BOUNDARY * (uDiagonal + length(o))))
    {
      haveExit = false;
    }
    tieEntered = false;
    bool bounce = !haveExit;
    bounced = bounce;
    bool firstChecked = gCheckFirstSegment;
    gCheckFirstSegment = false;
    // A run begun where the last one ended, at an edge: a first segment
    // outside the cell means the ray only touches the mesh here (tested
    // below, with the stepped-back cell's segment: an exit ahead takes
    // neither the bounce nor the zero-step rule in between).
    bool checkFirst = firstChecked && !bounce && !CellIsNonConvex(entryFace, entrySide) && exit.T > t + tol;
    if (bounce)
    {
      // The ray only touches this cell: entered from outside, the run ends;
      // else step back into the cell it came from at the same t.
      if (IsBoundary(entryFace))
      {
        tEnd = t;
        return true;
      }
      if (steppedBack && onMeshEdge)
      {
        // Stepped back into a cell with no exit either: the two only touch
        // the ray here. On an edge of the boundary the ray leaves the mesh
        // there (elsewhere the zero-step nudges move it on).
        gEndAtEdge = true;
        tEnd = t;
        return true;
      }
      exit = MakeCandidate(entryFace, entrySide, t, IsFanned(entryFace), false);
    }
    // Never cross a remembered face again at the same t.
    bool remembered = InZeroStepMemory(exit.Face, zero);
    bool retraced = false; // stepped back once more, out of a stuck cell
    bool zeroStep = !bounce && exit.T <= t + tol && (remembered || exit.Face == arrived);
    // Whether the point lies on an edge of a boundary face of this cell:
    // asked by a stuck cell and by a stepped-back cell whose segment leaves
    // it (never both, with the same arguments), so asked once, where either
    // may come. Only there: on llvmpipe a loop that no pixel of the 8 needs
    // runs once, masked, but one that every pixel enters runs in full (asked
    // at every crossing, it cost 8 % of the flange's shader instructions).
    bool onBoundaryEdge = (zeroStep || steppedBack) &&
      OnBoundaryEdge(entryFace, entrySide, o + t * v, tol * length(v));
    // Nor the face t was reached by, while another candidate is left.
    if (zeroStep)
    {
      // The nearest candidate not crossed at this t yet (the second pass).
      bool found = second.HaveOther;
      Candidate other = second.Other;
      // Beside a fan, a plane ahead only where its polygon holds the
      // crossing (as ConvexExit's nearest; the nearest only, Walker says why).
      if (found && cellFanned && !other.Fanned && other.T > t + tol && !second.OtherHolds)
      {
        found = false;
      }
      if (!found && !remembered)
      {
        other = exit; // back across the face t was reached by: no other way on
        found = true;
      }
      if (!found)
      {
        // Stuck at a point: on an edge of the boundary the ray leaves the
        // mesh there.
        if (onBoundaryEdge)
        {
          gEndAtEdge = true;
          tEnd = t;
          return true;
        }
        // Else step back into the cell before, which may have another way
        // on: through the face this cell was entered by, or where it was
        // itself stepped back into, the one the cell before was entered by.
        uint back = steppedBack ? backFace : entryFace;
        bool backSideNow = steppedBack ? backSide : entrySide;
        if (back == NoFace || IsBoundary(back) || (steppedBack && backT < t - tol))
        {
          return false;
        }
        other = MakeCandidate(back, backSideNow, t, IsFanned(back), false);
        bounced = true;
        backFace = steppedBack ? NoFace : backFace;
        retraced = true;
      }
      exit = other;
    }
    // Stepped back into a cell that the ray, too, may only touch here: a
    // segment to an exit ahead must lie inside the cell's planes, unless it
    // is within FL_STEP_BACK_SLACK of the exit face's size. The same test as
    // a run's checked first segment (above; the two never meet): one site.
    bool checkBack = steppedBack && !bounce && !retraced && exit.T > t + tol;
    if ((checkFirst || checkBack) && exit.T - t > FL_STEP_BACK_SLACK * FaceSize(exit.Face) / length(v) &&
      !InsidePlanes(entryFace, entrySide, o + 0.5 * (t + exit.T) * v, tol * length(v)))
    {
      if (checkFirst)
      {
        tEnd = t;
        return true;
      }
      if (onBoundaryEdge)
      {
        gEndAtEdge = true;
        tEnd = t;
        return true;
      }
      if (backFace == NoFace || IsBoundary(backFace) || backT < t - tol)
      {
        return false;
      }
      // This cell too is only touched: step back once more.
      exit = MakeCandidate(backFace, backSide, t, IsFanned(backFace), false);
      bounced = true;
      backFace = NoFace;
    }
    else if (!bounce && !retraced)
    {
      backFace = entryFace;
      backSide = entrySide;
      backT = t;
    }
    float tExit = max(t, exit.T);
    bool advanced = tExit > t + tol;
    if (advanced)
    {
      for (int i = 0; i < FL_ZERO_STEP_MEMORY; ++i)
      {
        zero[i] = NoFace;
      }
      arrived = exit.Face;
      zeroSteps = 0;
    }
    else
    {
      for (int i = FL_ZERO_STEP_MEMORY - 1; i > 0; --i)
      {
        zero[i] = zero[i - 1];
      }
      zero[0] = exit.Face;
      // A cycle of three or more cells around a point: move on.
      if (++zeroSteps > FL_ZERO_STEP_NUDGE_AFTER)
      {
        tExit += float(FL_ZERO_STEP_NUDGE) * tol;
        exit.HaveScalar = false; // its crossing is behind the moved point
        zeroSteps = 0;
        haveEntryScalar = false; // the next entry point moved
      }
    }
    CompositeStep(acc, entryFace, entrySide, exit, o, v, lenScale, t, tExit, tLow, tHigh, tol,
      haveEntryScalar, entryScalar, true);
    // A planar exit crossed behind t: the ray runs in its plane.
    bool grazing = !exit.Fanned && exit.T < t - tol;
    t = tExit;
    tEnd = tExit;
    if (IsBoundary(exit.Face) || tExit >= tHigh || acc.a >= FL_TERMINATION_ALPHA)
    {
      gEndFace = IsBoundary(exit.Face) && tExit < tHigh ? exit.Face : NoFace;
      gEndGrazing = gEndFace != NoFace && grazing;
      return true;
    }
    gSkipBoundaryUntil = -Infinity; // the first cell only
    tieEntered = tieChosen && !bounced && exit.Face == chosen;
    // Continue in the cell on the other side of the exit face.
    entryFace = exit.Face;
    entrySide = !exit.Side;
    // The exit's fan test ran from before this t, and t only grows.
    gEntryFanOneWay = exit.OneWay;
    if (advanced && !tieEntered &&
      WalkCheckpoint(entryFace, entrySide, t, backFace, backSide, backT, haveEntryScalar, entryScalar,
        crossings, acc))
    {
      suspended = true;
      return true;
    }
  }
}
