// FaceLinkedConstants.cxx: the shaders' #defines of FaceLinkedConstants.h.
#include "FaceLinkedConstants.h"

#include "FaceLinkedGPULayout.h"

#include <iomanip>
#include <sstream>

namespace facelinked
{

namespace
{

// A GLSL float literal of v (always with a '.' or an exponent).
std::string FloatLiteral(double v)
{
  std::ostringstream s;
  s << std::setprecision(9) << v;
  std::string text = s.str();
  if (text.find_first_of(".e") == std::string::npos)
  {
    text += ".0";
  }
  return text;
}

} // namespace

std::string ShaderDefines()
{
  using Tol = WalkTolerances<float>;
  std::ostringstream s;
  auto f = [&s](const char* name, double v) { s << "#define FL_" << name << " " << FloatLiteral(v) << "\n"; };
  auto i = [&s](const char* name, long v) { s << "#define FL_" << name << " " << v << "\n"; };
  auto u = [&s](const char* name, unsigned long v) { s << "#define FL_" << name << " " << v << "u\n"; };
  f("FAN_NON_PLANARITY", FanNonPlanarity);
  f("TIE", Tol::Tie);
  f("POLYGON_MISS", Tol::PolygonMiss);
  f("NON_CONVEX_BEHIND", Tol::NonConvexBehind);
  f("STEP_BACK_SLACK", Tol::StepBackSlack);
  f("INSIDE_BOUNDARY", Tol::InsideBoundary);
  f("BOX_PAD", Tol::BoxPad);
  f("TERMINATION_ALPHA", TerminationAlpha);
  i("MAX_SAMPLES_PER_SEGMENT", MaxSamplesPerSegment);
  i("ZERO_STEP_MEMORY", ZeroStepMemory);
  i("ZERO_STEP_NUDGE_AFTER", ZeroStepNudgeAfter);
  i("ZERO_STEP_NUDGE", ZeroStepNudge);
  // The GPU link words' bits (FaceLinkedGPULayout.h).
  u("LINK_MASK", LinkMask);
  u("LINK_NONE", LinkNone);
  u("LINK_SIDE_IS_FRONT", LinkSideIsFront);
  u("LINK_CELL_NON_CONVEX", LinkCellNonConvex);
  u("LINK_FANNED", LinkFanned);
  u("LINK_WINDING_ALONG_NORMAL", LinkWindingAlongNormal);
  // The ray state between passes (FaceLinkedGPULayout.h).
  i("RAY_STATE_LAYERS", RayStateLayers);
  u("RAY_BETWEEN_RUNS", RayBetweenRuns);
  u("RAY_IN_WALK", RayInWalk);
  u("RAY_DONE", RayDone);
  u("RAY_GIVEN_UP", RayGivenUp);
  u("RAY_OVER_BUDGET", RayOverBudget);
  u("RAY_STAGE_MASK", RayStageMask);
  u("RAY_ENTRY_SIDE_IS_FRONT", RayEntrySideIsFront);
  u("RAY_BACK_SIDE_IS_FRONT", RayBackSideIsFront);
  u("RAY_HAVE_ENTRY_SCALAR", RayHaveEntryScalar);
  i("RAY_STALL_SHIFT", RayStallShift);
  u("RAY_STALL_MASK", RayStallMask);
  i("RAY_MAX_STALLS", RayMaxStalls);
  u("RAY_ENTERED_BY_HINT", RayEnteredByHint);
  return s.str();
}

} // namespace facelinked
