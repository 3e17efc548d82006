// TestFaceLinkedTraversal: the CPU walk (figure 6) on hexahedral blocks,
// where chords and cells are known in closed form. Random rays, rays along
// lattice edges and through lattice vertices, rays starting inside, and the
// same block far from the origin and at tiny and huge scales.
#include "CoreTestMeshes.h"
#include "FaceLinkedFloatTracer.h"
#include "FaceLinkedGPULayout.h"
#include "FaceLinkedTraversal.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>
#include <string>

#include <glm/vec2.hpp>

using namespace facelinked;

namespace
{

// Exact chord of the ray o + t v (t >= 0) through the box [lo, hi].
double BoxChord(const glm::dvec3& o, const glm::dvec3& v, const glm::dvec3& lo, const glm::dvec3& hi)
{
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k)
  {
    if (v[k] == 0.0)
    {
      if (o[k] < lo[k] || o[k] > hi[k])
        return 0.0;
      continue;
    }
    double a = (lo[k] - o[k]) / v[k], b = (hi[k] - o[k]) / v[k];
    if (a > b)
      std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  return t1 > t0 ? (t1 - t0) * glm::length(v) : 0.0;
}

struct Stats
{
  int Rays = 0, Failed = 0, WrongCell = 0, Gaps = 0;
  double MaxRelError = 0.0;
};

// Traces one ray and checks chord, continuity and cell ids.
void CheckRay(const FaceLinkedTracer& tracer, const HexBlock& b, double h, const glm::dvec3& lo,
  const glm::dvec3& o, const glm::dvec3& v, Stats& st, bool checkCells = true)
{
  std::vector<RaySegment> segs;
  ++st.Rays;
  if (tracer.Trace(o, v, 0.0, std::numeric_limits<double>::infinity(), segs) != TraceStatus::Ok)
  {
    ++st.Failed;
    return;
  }
  const glm::dvec3 hi = lo + h * glm::dvec3(b.NX, b.NY, b.NZ);
  const double exact = BoxChord(o, v, lo, hi);
  double sum = 0.0;
  const double vlen = glm::length(v);
  for (std::size_t i = 0; i < segs.size(); ++i)
  {
    sum += (segs[i].TExit - segs[i].TEnter) * vlen;
    if (i > 0 && std::abs(segs[i].TEnter - segs[i - 1].TExit) * vlen > 1e-9 * h * b.NX)
    {
      ++st.Gaps;
    }
    if (checkCells)
    {
      const glm::dvec3 mid = o + 0.5 * (segs[i].TEnter + segs[i].TExit) * v;
      const glm::dvec3 q = (mid - lo) / h;
      const int ci = std::clamp(static_cast<int>(std::floor(q.x)), 0, b.NX - 1);
      const int cj = std::clamp(static_cast<int>(std::floor(q.y)), 0, b.NY - 1);
      const int ck = std::clamp(static_cast<int>(std::floor(q.z)), 0, b.NZ - 1);
      // Midpoints on a lattice plane belong to either side: skip those.
      const double fx = q.x - std::floor(q.x), fy = q.y - std::floor(q.y), fz = q.z - std::floor(q.z);
      const bool onPlane = std::min({ fx, 1 - fx, fy, 1 - fy, fz, 1 - fz }) < 1e-7;
      if (!onPlane && segs[i].Cell != b.CellId(ci, cj, ck))
      {
        ++st.WrongCell;
      }
    }
  }
  const double scale = h * b.NX;
  st.MaxRelError = std::max(st.MaxRelError, std::abs(sum - exact) / scale);
}

int RunBlock(double h, const glm::dvec3& lo, std::uint32_t seed, const char* name)
{
  HexBlock block(6, 5, 4, h, lo.x, lo.y, lo.z);
  FaceLinkedStructure s;
  const BuildResult res = BuildFaceLinkedStructure(block.Cells, s);
  CHECK(res.Ok);
  FaceLinkedTracer tracer(s, block.Points.data(), block.Cells.NumberOfPoints);
  const glm::dvec3 size = h * glm::dvec3(6, 5, 4);
  const glm::dvec3 centre = lo + 0.5 * size;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Stats st;
  // Random rays from outside towards random points in (and around) the box.
  for (int i = 0; i < 3000; ++i)
  {
    const glm::dvec3 dir = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)));
    const glm::dvec3 target = centre + 0.6 * size * glm::dvec3(u(rng), u(rng), u(rng));
    const glm::dvec3 o = target - 3.0 * glm::length(size) * dir;
    CheckRay(tracer, block, h, lo, o, dir, st);
  }
  // Rays starting inside the block (camera inside).
  for (int i = 0; i < 1000; ++i)
  {
    const glm::dvec3 dir = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)));
    const glm::dvec3 o = centre + 0.45 * size * glm::dvec3(u(rng), u(rng), u(rng));
    CheckRay(tracer, block, h, lo, o, dir, st);
  }
  // Axis-aligned rays exactly along lattice edges and through faces' centres.
  for (int j = 0; j <= 5; ++j)
    for (int k = 0; k <= 4; ++k)
    {
      const glm::dvec3 o = lo + h * glm::dvec3(-2.0, j, k);
      CheckRay(tracer, block, h, lo, o, glm::dvec3(1, 0, 0), st, false);
      const glm::dvec3 o2 = lo + h * glm::dvec3(-2.0, j + 0.5, k + 0.5);
      CheckRay(tracer, block, h, lo, o2, glm::dvec3(1, 0, 0), st, false);
    }
  // Diagonal rays through lattice vertices: (i, j, k) + t (1, 1, 1).
  for (int j = -2; j <= 2; ++j)
    for (int k = -2; k <= 2; ++k)
    {
      const glm::dvec3 o = lo + h * glm::dvec3(-1.0, j - 1.0, k - 1.0);
      CheckRay(tracer, block, h, lo, o, glm::dvec3(1, 1, 1), st, false);
    }
  std::cout << name << ": rays " << st.Rays << ", failed " << st.Failed << ", wrong cells "
            << st.WrongCell << ", gaps " << st.Gaps << ", max chord error / size "
            << st.MaxRelError << "\n";
  CHECK(st.Failed == 0);
  CHECK(st.WrongCell == 0);
  CHECK(st.Gaps == 0);
  CHECK(st.MaxRelError < 1e-9);
  return 0;
}

// One prism cell over a simple 2D polygon (counter-clockwise), z in [0, 1]:
// two caps and a quad per edge. Non-convex for an L or a comb.
struct ExtrudedCell
{
  std::vector<double> Points;
  CellFaces Cells;
  explicit ExtrudedCell(const std::vector<glm::dvec2>& poly)
  {
    const std::int64_t n = static_cast<std::int64_t>(poly.size());
    for (double z : { 0.0, 1.0 })
      for (const auto& p : poly)
      {
        Points.insert(Points.end(), { p.x, p.y, z });
      }
    Cells.Clear();
    Cells.Points = Points.data();
    Cells.NumberOfPoints = 2 * n;
    Cells.BeginCell(0);
    std::vector<std::int64_t> cap;
    for (std::int64_t i = n - 1; i >= 0; --i)
      cap.push_back(i);
    Cells.AddFace(cap.data(), n);
    cap.clear();
    for (std::int64_t i = 0; i < n; ++i)
      cap.push_back(n + i);
    Cells.AddFace(cap.data(), n);
    for (std::int64_t i = 0; i < n; ++i)
    {
      const std::int64_t j = (i + 1) % n;
      const std::int64_t q[4] = { i, j, n + j, n + i };
      Cells.AddFace(q, 4);
    }
    Cells.EndCell();
  }
};

// Non-convex cells: an L and combs with 1 to 10 teeth (each a single cell,
// so a ray leaves and re-enters the same cell), against the exact chord of
// the union of the boxes they are made of.
int RunConcaveCells()
{
  std::vector<std::pair<std::string, std::vector<glm::dvec2>>> shapes;
  std::vector<std::vector<std::pair<glm::dvec2, glm::dvec2>>> boxes;
  shapes.push_back({ "L", { { 0, 0 }, { 3, 0 }, { 3, 1 }, { 1, 1 }, { 1, 3 }, { 0, 3 } } });
  boxes.push_back({ { { 0, 0 }, { 3, 1 } }, { { 0, 1 }, { 1, 3 } } });
  for (int K : { 1, 5, 10 })
  {
    // Base [0, 2K+1] x [0, 1], teeth [2i, 2i+1] x [1, 3] for i = 0..K.
    std::vector<glm::dvec2> poly = { { 0, 0 }, { 2.0 * K + 1, 0 } };
    std::vector<std::pair<glm::dvec2, glm::dvec2>> b = { { { 0, 0 }, { 2.0 * K + 1, 1 } } };
    for (int i = K; i >= 0; --i)
    {
      poly.push_back({ 2.0 * i + 1, 3 });
      poly.push_back({ 2.0 * i, 3 });
      if (i > 0)
      {
        poly.push_back({ 2.0 * i, 1 });
        poly.push_back({ 2.0 * i - 1, 1 });
      }
      b.push_back({ { 2.0 * i, 1 }, { 2.0 * i + 1, 3 } });
    }
    shapes.push_back({ "comb " + std::to_string(K), poly });
    boxes.push_back(b);
  }
  for (std::size_t si = 0; si < shapes.size(); ++si)
  {
    ExtrudedCell cell(shapes[si].second);
    FaceLinkedStructure s;
    const BuildResult res = BuildFaceLinkedStructure(cell.Cells, s);
    CHECK(res.Ok);
    CHECK(res.Stats.NonConvexCells == 1);
    FaceLinkedTracer tracer(s, cell.Points.data(), cell.Cells.NumberOfPoints);
    std::mt19937 rng(static_cast<std::uint32_t>(11 + si));
    std::uniform_real_distribution<double> u(0.0, 1.0);
    glm::dvec3 lo(1e300), hi(-1e300);
    for (const auto& b : boxes[si])
    {
      lo = glm::min(lo, glm::dvec3(b.first, 0.0));
      hi = glm::max(hi, glm::dvec3(b.second, 1.0));
    }
    double maxErr = 0.0;
    int failed = 0;
    for (int i = 0; i < 3000; ++i)
    {
      glm::dvec3 dir = glm::normalize(glm::dvec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5));
      if (i % 3 == 0)
      {
        dir = glm::normalize(glm::dvec3(1.0, 0.02 * (u(rng) - 0.5), 0.02 * (u(rng) - 0.5)));
      }
      const glm::dvec3 target = lo + (hi - lo) * glm::dvec3(u(rng), u(rng), u(rng));
      const glm::dvec3 o = target - 100.0 * dir;
      std::vector<RaySegment> segs;
      if (tracer.Trace(o, dir, 0.0, 1e300, segs) != TraceStatus::Ok)
      {
        ++failed;
        continue;
      }
      double sum = 0.0, exact = 0.0;
      for (const auto& g : segs)
      {
        sum += g.TExit - g.TEnter;
      }
      for (const auto& b : boxes[si])
      {
        exact += BoxChord(o, dir, glm::dvec3(b.first, 0.0), glm::dvec3(b.second, 1.0));
      }
      maxErr = std::max(maxErr, std::abs(sum - exact));
    }
    std::cout << shapes[si].first << " cell: failed " << failed << ", max chord error " << maxErr
              << "\n";
    CHECK(failed == 0);
    CHECK(maxErr < 1e-9);
  }
  return 0;
}

// PackForGPU's records read back against the structure they pack, field by
// field as FaceLinkedGPULayout.h documents them: links and flags in the
// link words, vertex offsets (implicit where every face has the same size),
// planes (a fanned face: its fan's centre), every kept polygon's points in
// float through the 16- or 32-bit ids, and a BVH that holds each boundary
// face once in a leaf whose box holds its vertices.
int RecordsMatchStructure(const FaceLinkedTracer& tracer, const FaceLinkedStructure& s,
  const GPUStructure& g, bool allPolygons)
{
  const std::size_t nf = s.NumberOfFaces();
  CHECK(g.Planes.size() == nf && g.Links.size() == nf);
  CHECK(g.VertexOffsets.empty() ? g.FaceSize > 0 : g.VertexOffsets.size() == nf + 1 && g.FaceSize == 0);
  const std::size_t ids = g.BrickShift ? g.VertexIds16.size() : g.VertexIds32.size();
  CHECK((g.BrickShift ? g.VertexIds32.empty() : g.VertexIds16.empty() && g.BrickBases.empty()));
  CHECK(ids % 4 == 0 && ids - g.VertexEnd(nf - 1) < 4);
  // The shader's variant: without fans (non-convex cells) it compiles the
  // fan tests (the non-convex exit) out, so the flags must say so exactly.
  bool anyNonConvex = false;
  std::size_t fanned = 0;
  for (std::size_t f = 0; f < nf; ++f)
  {
    fanned += (s.Flags[f] & Fanned) ? 1 : 0;
    anyNonConvex = anyNonConvex || (s.Flags[f] & (FrontCellNonConvex | BackCellNonConvex));
  }
  // The walk's loop for cells of planar faces, where few faces are fanned.
  const bool planarLoop = fanned > 0 && fanned <= GPUStructure::PlanarLoopMaxFannedShare * nf;
  const std::string defines = g.ShaderDefines();
  CHECK(defines.find(std::string("#define FL_HAS_FANS ") + (fanned > 0 ? "1" : "0") + "\n") != std::string::npos);
  CHECK(defines.find(std::string("#define FL_HAS_NON_CONVEX ") + (anyNonConvex ? "1" : "0") + "\n") !=
    std::string::npos);
  CHECK(defines.find(std::string("#define FL_PLANAR_LOOP ") + (planarLoop ? "1" : "0") + "\n") !=
    std::string::npos);
  for (std::size_t f = 0; f < nf; ++f)
  {
    CHECK(g.FrontLink(f) == s.FrontLink[f] && g.BackLink(f) == s.BackLink[f] && g.Flags(f) == s.Flags[f]);
    CHECK(g.IsBoundary(f) == s.IsBoundary(static_cast<FaceId>(f)));
    const GPUFacePlane& p = g.Planes[f];
    const glm::dvec4 want = (s.Flags[f] & Fanned)
      ? glm::dvec4(tracer.FanCentre(static_cast<FaceId>(f)), 0.0)
      : s.Planes[f];
    CHECK(p.Nx == static_cast<float>(want.x) && p.Ny == static_cast<float>(want.y) &&
      p.Nz == static_cast<float>(want.z) && p.D == static_cast<float>(want.w));
    const std::size_t n = static_cast<std::size_t>(s.VertexOffsets[f + 1] - s.VertexOffsets[f]);
    const std::size_t kept = g.VertexEnd(f) - g.VertexBegin(f);
    // A face keeps all of its polygon or none of it; the compact layout
    // drops only interior faces of planar convex cells.
    CHECK(kept == n || (kept == 0 && !allPolygons && !s.IsBoundary(static_cast<FaceId>(f)) &&
                         !(s.Flags[f] & (Fanned | FrontCellNonConvex | BackCellNonConvex))));
    for (std::size_t k = 0; k < kept; ++k)
    {
      const std::uint32_t id = g.VertexPointId(g.VertexBegin(f) + k);
      CHECK(id < g.Points.size());
      const glm::dvec3 x = tracer.LocalPoint(s.VertexIds[s.VertexOffsets[f] + k]);
      const GPUPoint& q = g.Points[id];
      CHECK(q.X == static_cast<float>(x.x) && q.Y == static_cast<float>(x.y) &&
        q.Z == static_cast<float>(x.z));
      // Each GPU point names its input point (point scalars go through it).
      CHECK(g.PointIds.size() == g.Points.size() && g.PointIds[id] == s.VertexIds[s.VertexOffsets[f] + k]);
    }
  }
  std::vector<int> seen(nf, 0);
  for (std::size_t i = 0; i < g.BVHNodes.size(); ++i)
  {
    const GPUBVHNode& node = g.BVHNodes[i];
    if (node.Count == 0.0f)
    {
      CHECK(node.First > static_cast<float>(i) && node.First < static_cast<float>(g.BVHNodes.size()));
      continue;
    }
    for (std::size_t j = static_cast<std::size_t>(node.First);
         j < static_cast<std::size_t>(node.First + node.Count); ++j)
    {
      CHECK(j < g.BVHFaces.size());
      const FaceId f = g.BVHFaces[j];
      CHECK(f < nf && s.IsBoundary(f));
      ++seen[f];
      for (std::int64_t k = s.VertexOffsets[f]; k < s.VertexOffsets[f + 1]; ++k)
      {
        const glm::dvec3 x = tracer.LocalPoint(s.VertexIds[k]);
        const double pad = 1e-6 * tracer.Diagonal();
        CHECK(x.x >= node.LoX - pad && x.y >= node.LoY - pad && x.z >= node.LoZ - pad);
        CHECK(x.x <= node.HiX + pad && x.y <= node.HiY + pad && x.z <= node.HiZ + pad);
      }
    }
  }
  for (std::size_t f = 0; f < nf; ++f)
  {
    CHECK(seen[f] == (s.IsBoundary(static_cast<FaceId>(f)) ? 1 : 0));
  }
  CHECK(g.Bytes() == g.Planes.size() * 16 + g.Links.size() * 8 + g.VertexOffsets.size() * 4 +
      g.VertexIds16.size() * 2 + g.VertexIds32.size() * 4 + g.BrickBases.size() * 4 +
      g.Points.size() * 16 + g.BVHNodes.size() * 32 + g.BVHFaces.size() * 4);
  return 0;
}

// The GPU's compact layout for cell scalars keeps the polygons of only the
// faces the walk's rules read (FaceLinkedGPULayout.cxx): the float walk
// over it must be the walk over all polygons, segment for segment, on a
// block whose warped faces are fanned (and, without this test, a missing
// polygon showed only as given-up rays on the GPU in CellConstant mode).
int RunCompactLayout()
{
  HexBlock block(6, 5, 4);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  // Warped in the half x < 3 only: the other half keeps planar cells whose
  // interior faces go without their polygons.
  for (std::size_t i = 0; i < block.Points.size(); i += 3)
  {
    if (block.Points[i] > 2.0)
    {
      continue;
    }
    for (int k = 0; k < 3; ++k)
    {
      const double x = block.Points[i + k], n = k == 0 ? 6 : k == 1 ? 5 : 4;
      if (x > 0.0 && x < n)
      {
        block.Points[i + k] += 0.2 * u(rng); // interior coordinates only: the box stays
      }
    }
  }
  FaceLinkedStructure s;
  CHECK(BuildFaceLinkedStructure(block.Cells, s).Ok);
  FaceLinkedTracer tracer(s, block.Points.data(), block.Cells.NumberOfPoints);
  GPUStructure all, compact;
  CHECK(PackForGPU(tracer, true, all));
  CHECK(PackForGPU(tracer, false, compact));
  CHECK(RecordsMatchStructure(tracer, s, all, true) == 0);
  CHECK(RecordsMatchStructure(tracer, s, compact, false) == 0);
  std::int64_t fanned = 0, without = 0;
  for (std::size_t f = 0; f < s.NumberOfFaces(); ++f)
  {
    fanned += (s.Flags[f] & Fanned) ? 1 : 0;
    without += compact.VertexEnd(f) == compact.VertexBegin(f) ? 1 : 0;
  }
  const FaceLinkedFloatTracer a(tracer, all, 1 << 14), b(tracer, compact, 1 << 14);
  int rays = 0, differ = 0, failed = 0;
  for (int i = 0; i < 3000; ++i)
  {
    const glm::dvec3 dir = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)));
    const glm::dvec3 target = glm::dvec3(3, 2.5, 2) + 3.5 * glm::dvec3(u(rng), u(rng), u(rng));
    const glm::dvec3 o = target - 20.0 * dir;
    std::vector<RaySegment> sa, sb;
    const TraceStatus ta = a.Trace(o, dir, 0.0, 1e30, sa);
    const TraceStatus tb = b.Trace(o, dir, 0.0, 1e30, sb);
    ++rays;
    failed += ta != TraceStatus::Ok ? 1 : 0;
    bool same = ta == tb && sa.size() == sb.size();
    for (std::size_t k = 0; same && k < sa.size(); ++k)
    {
      same = sa[k].Cell == sb[k].Cell && sa[k].TEnter == sb[k].TEnter && sa[k].TExit == sb[k].TExit;
    }
    differ += same ? 0 : 1;
  }
  std::cout << "compact GPU layout: " << fanned << " fanned faces, " << without
            << " faces without their polygon; " << rays << " float rays, " << failed
            << " failed, " << differ << " differ from the full layout\n";
  CHECK(fanned > 0);
  CHECK(without > 0);
  CHECK(failed == 0);
  CHECK(differ == 0);

  // Fan records (AddFanRecords): a limit below their size leaves the layout
  // as it was; with room, each fanned face's records are its points in the
  // order of its references, and its plane's w decodes to where they are,
  // as bits of a normal float.
  std::size_t references = 0;
  for (std::size_t f = 0; f < all.Links.size(); ++f)
  {
    references += (all.Links[f].Front & LinkFanned) ? all.VertexEnd(f) - all.VertexBegin(f) : 0;
  }
  GPUStructure records = all;
  CHECK(!AddFanRecords(records, 16 * references - 1));
  CHECK(records.FanRecordPoints.empty() && !records.FanRecords());
  CHECK(std::memcmp(records.Planes.data(), all.Planes.data(), all.Planes.size() * sizeof(GPUFacePlane)) == 0);
  CHECK(AddFanRecords(records, 16 * references));
  CHECK(records.FanRecords() && records.FanRecordPoints.size() == references);
  CHECK(records.Bytes() == all.Bytes() + 16 * references);
  int wrong = 0;
  std::size_t next = 0;
  for (std::size_t f = 0; f < all.Links.size(); ++f)
  {
    const GPUFacePlane &p = records.Planes[f], &q = all.Planes[f];
    if (!(all.Links[f].Front & LinkFanned))
    {
      wrong += std::memcmp(&p, &q, sizeof p) != 0 ? 1 : 0;
      continue;
    }
    const std::uint32_t b = all.VertexBegin(f), n = all.VertexEnd(f) - b;
    wrong += p.Nx != q.Nx || p.Ny != q.Ny || p.Nz != q.Nz ? 1 : 0; // the centre stays
    wrong += !std::isnormal(p.D) || p.D >= 4.0f ? 1 : 0;
    wrong += records.FanRecordBegin(f) != next || records.FanRecordCount(f) != n ? 1 : 0;
    for (std::uint32_t i = 0; i < n; ++i)
    {
      wrong += records.FanRecordPoints[next + i] != all.VertexPointId(b + i) ? 1 : 0;
    }
    next += n;
  }
  std::cout << "fan records: " << references << " references of " << fanned << " fanned faces, "
            << 16.0 * static_cast<double>(references) / static_cast<double>(all.Links.size())
            << " bytes per face more, " << wrong << " wrong\n";
  CHECK(wrong == 0);
  return 0;
}

} // namespace

// The GPU's point numbering and 16-bit ids (FaceLinkedGPULayout.cxx,
// NumberPoints and NarrowIds) on a block of 44^3 hexahedra (91,125 points,
// more than 16-bit ids reach): in lattice order the input order is kept
// (compacted, so monotone); with the point ids scrambled the input order has
// no locality, and the order the faces first name the points gives 16-bit
// ids again. Either way every record reads back as the structure.
int RunPointNumbering()
{
  const int n = 44;
  HexBlock block(n, n, n), scrambled(n, n, n);
  const std::int64_t np = block.Cells.NumberOfPoints;
  std::vector<std::int64_t> perm(static_cast<std::size_t>(np));
  std::iota(perm.begin(), perm.end(), 0);
  std::mt19937 rng(11);
  std::shuffle(perm.begin(), perm.end(), rng);
  scrambled.RenumberPoints(perm);
  for (const bool scramble : { false, true })
  {
    const CellFaces& cells = scramble ? scrambled.Cells : block.Cells;
    FaceLinkedStructure s;
    CHECK(BuildFaceLinkedStructure(cells, s).Ok);
    FaceLinkedTracer tracer(s, cells.Points, np);
    GPUStructure g;
    CHECK(PackForGPU(tracer, true, g));
    CHECK(RecordsMatchStructure(tracer, s, g, true) == 0);
    const bool monotone = std::is_sorted(g.PointIds.begin(), g.PointIds.end());
    std::cout << (scramble ? "scrambled" : "lattice") << " point ids: " << g.Points.size()
              << " points, " << (g.BrickShift ? 16 : 32) << "-bit ids in bricks of 2^" << g.BrickShift
              << ", input order " << (monotone ? "kept" : "replaced") << ", "
              << static_cast<double>(g.Bytes()) / static_cast<double>(s.NumberOfFaces()) << " bytes per face\n";
    CHECK(g.Points.size() == static_cast<std::size_t>(np) && g.FaceSize == 4);
    CHECK(g.BrickShift >= 8 && g.BrickShift < 31 && !g.BrickBases.empty());
    CHECK(monotone != scramble);
  }
  return 0;
}

int main()
{
  int failures = 0;
  failures += RunBlock(1.0, glm::dvec3(0.0), 1, "unit block");
  failures += RunBlock(0.25, glm::dvec3(1e6, -1e6, 1e6), 2, "block offset by 1e6");
  failures += RunBlock(1e-6, glm::dvec3(0.0), 3, "block scaled by 1e-6");
  failures += RunBlock(1e6, glm::dvec3(0.0), 4, "block scaled by 1e6");
  failures += RunConcaveCells();
  failures += RunCompactLayout();
  failures += RunPointNumbering();
  return failures ? 1 : 0;
}
