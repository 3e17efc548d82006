// TestFaceLinkedCore: the face-linked structure and its builder, without VTK.
//  - the paper's figure 3 (cells A, B, C) as a hand-written link table, walked
//    with figure 4's TRAVERSEFACES;
//  - the same three cells built by the builder (figure 5) as prisms;
//  - hexahedral blocks: counts, orientation, loops;
//  - face matching independent of vertex order and start vertex;
//  - bad input: non-manifold faces, open cells, NaN points, degenerate faces.
#include "CoreTestMeshes.h"
#include "FaceLinkedStructure.h"
#include "PolygonGeometry.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <string>

using namespace facelinked;

namespace
{

std::set<FaceId> LoopOf(const FaceLinkedStructure& s, FaceId start, Side side)
{
  std::set<FaceId> visited;
  FaceId f = start;
  Side flag = side;
  int guard = 0;
  do
  {
    visited.insert(f);
    s.Next(f, flag);
  } while (f != start && ++guard < 100);
  return visited;
}

FaceId FindFace(const FaceLinkedStructure& s, std::vector<std::int64_t> ids)
{
  std::sort(ids.begin(), ids.end());
  for (FaceId f = 0; f < s.NumberOfFaces(); ++f)
  {
    std::vector<std::int64_t> v(
      s.VertexIds.begin() + s.VertexOffsets[f], s.VertexIds.begin() + s.VertexOffsets[f + 1]);
    std::sort(v.begin(), v.end());
    if (v == ids)
    {
      return f;
    }
  }
  return NoFace;
}

// Figure 3's table, written out. Faces a..f = 0..5. A lies behind a, b, c;
// B in front of b, e, f; C in front of c and d and behind f. Cell A's loop
// uses back links, B's front links, C's mixes them (c -F-> d -F-> f -B-> c).
int TestFigure3Table()
{
  enum { a, b, c, d, e, f };
  FaceLinkedStructure s;
  const FaceId none = NoFace;
  //            a     b  c  d     e     f
  s.FrontLink = { none, e, d, f, f, b };
  s.BackLink = { b, c, a, none, none, c };
  // phi / beta: the side of the linked face the same cell is on.
  auto bits = [](Side phi, Side beta)
  {
    return static_cast<std::uint8_t>(
      (phi == Side::Front ? PhiIsFront : 0) | (beta == Side::Front ? BetaIsFront : 0));
  };
  const Side F = Side::Front, B = Side::Back;
  s.Flags = { bits(B, B), bits(F, B), bits(F, B), bits(B, B), bits(F, B), bits(F, F) };
  CHECK(LoopOf(s, a, B) == (std::set<FaceId>{ a, b, c }));
  CHECK(LoopOf(s, b, F) == (std::set<FaceId>{ b, e, f }));
  CHECK(LoopOf(s, c, F) == (std::set<FaceId>{ c, d, f }));
  // The paper's walk through C: c, follow the front link to d (phi_c = F),
  // then d's front link to f (phi_d = B), then f's back link back to c.
  FaceId cur = c;
  Side flag = F;
  s.Next(cur, flag);
  CHECK(cur == d && flag == F);
  s.Next(cur, flag);
  CHECK(cur == f && flag == B);
  s.Next(cur, flag);
  CHECK(cur == c && flag == F);
  return 0;
}

// The three cells of figure 3 as triangular prisms around the z axis, built
// by the builder. With the cell order B, C, A the builder's rule (a face
// faces the first cell naming it) gives figure 3's orientation of the
// interior faces b, c, f.
int TestFigure3Built()
{
  const double r = 1.0;
  std::vector<double> pts;
  const double xy[4][2] = { { 0, 0 }, { 0, r }, { -0.866 * r, -0.5 * r }, { 0.866 * r, -0.5 * r } };
  for (double z : { 0.0, 1.0 })
    for (const auto& p : xy)
    {
      pts.insert(pts.end(), { p[0], p[1], z });
    }
  CellFaces cells;
  cells.Clear();
  cells.Points = pts.data();
  cells.NumberOfPoints = 8;
  auto prism = [&cells](std::int64_t id, std::int64_t p, std::int64_t q, std::int64_t t)
  {
    cells.BeginCell(id);
    const std::int64_t bottom[3] = { p, q, t }, top[3] = { p + 4, q + 4, t + 4 };
    cells.AddFace(bottom, 3);
    cells.AddFace(top, 3);
    const std::int64_t tri[3] = { p, q, t };
    for (int k = 0; k < 3; ++k)
    {
      const std::int64_t u = tri[k], v = tri[(k + 1) % 3];
      const std::int64_t quad[4] = { u, v, v + 4, u + 4 };
      cells.AddFace(quad, 4);
    }
    cells.EndCell();
  };
  const std::int64_t A = 2, Bc = 0, C = 1;
  prism(Bc, 0, 1, 3); // B: faces b (O-P0), e (P0-P2), f (O-P2)
  prism(C, 0, 2, 3);  // C: faces c (O-P1), d (P1-P2), f (O-P2)
  prism(A, 0, 1, 2);  // A: faces a (P0-P1), b (O-P0), c (O-P1)
  FaceLinkedStructure s;
  const BuildResult res = BuildFaceLinkedStructure(cells, s);
  CHECK(res.Ok);
  CHECK(res.Stats.Cells == 3);
  // 3 interior side faces + 3 outer side faces + 3 bottoms + 3 tops.
  CHECK(res.Stats.Faces == 12);
  CHECK(res.Stats.BoundaryFaces == 9);
  const FaceId fb = FindFace(s, { 0, 1, 5, 4 });
  const FaceId fc = FindFace(s, { 0, 2, 6, 4 });
  const FaceId ff = FindFace(s, { 0, 3, 7, 4 });
  CHECK(fb != NoFace && fc != NoFace && ff != NoFace);
  CHECK(s.FrontCell[fb] == Bc && s.BackCell[fb] == A);
  CHECK(s.FrontCell[fc] == C && s.BackCell[fc] == A);
  CHECK(s.FrontCell[ff] == Bc && s.BackCell[ff] == C);
  // Every loop visits exactly its cell's five faces, on the right sides.
  for (std::int64_t cell : { A, Bc, C })
  {
    FaceId start = NoFace;
    Side side = Side::Front;
    for (FaceId f = 0; f < s.NumberOfFaces() && start == NoFace; ++f)
    {
      if (s.FrontCell[f] == cell || s.BackCell[f] == cell)
      {
        start = f;
        side = s.FrontCell[f] == cell ? Side::Front : Side::Back;
      }
    }
    FaceId f = start;
    Side flag = side;
    int n = 0;
    do
    {
      CHECK(s.Cell(f, flag) == cell);
      s.Next(f, flag);
      ++n;
    } while (f != start && n < 20);
    CHECK(n == 5);
  }
  // Boundary faces: no back link; planes face the front cell.
  for (FaceId f = 0; f < s.NumberOfFaces(); ++f)
  {
    CHECK((s.BackLink[f] == NoFace) == (s.BackCell[f] == NoCell));
    CHECK(std::abs(glm::length(glm::dvec3(s.Planes[f])) - 1.0) < 1e-12);
  }
  // Face b's normal points from A into B: towards +x (B is at x > 0).
  CHECK(s.Planes[fb].x > 0.9);
  CHECK(ValidateFaceLinkedStructure(s, pts.data()).empty());
  return 0;
}

int TestHexBlock()
{
  HexBlock block(3, 4, 5, 0.5, 10, -3, 7);
  FaceLinkedStructure s;
  const BuildResult res = BuildFaceLinkedStructure(block.Cells, s);
  CHECK(res.Ok);
  const int nx = 3, ny = 4, nz = 5;
  CHECK(res.Stats.Cells == nx * ny * nz);
  CHECK(res.Stats.Faces == (nx + 1) * ny * nz + nx * (ny + 1) * nz + nx * ny * (nz + 1));
  CHECK(res.Stats.BoundaryFaces == 2 * (nx * ny + ny * nz + nx * nz));
  CHECK(res.Stats.MinFacesPerCell == 6 && res.Stats.MaxFacesPerCell == 6);
  CHECK(res.Stats.MaxFaceNonPlanarity < 1e-12);
  CHECK(res.Stats.NonConvexCells == 0);
  CHECK(res.Stats.NonManifoldFaces == 0);
  CHECK(res.Stats.BytesPerFace > 32.0);
  // Origin is the centre of the bounds.
  CHECK(std::abs(s.Origin.x - (10 + 0.75)) < 1e-12);
  CHECK(std::abs(s.Origin.y - (-3 + 1.0)) < 1e-12);
  CHECK(std::abs(s.Origin.z - (7 + 1.25)) < 1e-12);
  // Interior faces face the lower cell index (section 4.2).
  for (FaceId f = 0; f < s.NumberOfFaces(); ++f)
  {
    if (s.BackCell[f] != NoCell)
    {
      CHECK(s.FrontCell[f] < s.BackCell[f]);
    }
  }
  CHECK(ValidateFaceLinkedStructure(s, block.Points.data()).empty());

  // A corrupted link is caught by the validator.
  FaceLinkedStructure broken = s;
  std::swap(broken.FrontLink[0], broken.FrontLink[1]);
  CHECK(!ValidateFaceLinkedStructure(broken, block.Points.data()).empty());
  return 0;
}

// Two hexes whose shared face is listed reversed and from another start
// vertex by the second cell: still one shared face.
int TestFaceMatching()
{
  HexBlock block(2, 1, 1);
  CellFaces cells;
  cells.Clear();
  cells.Points = block.Points.data();
  cells.NumberOfPoints = block.Cells.NumberOfPoints;
  for (std::int64_t c = 0; c < 2; ++c)
  {
    cells.BeginCell(c);
    for (std::int64_t f = block.Cells.CellFaceOffsets[c]; f < block.Cells.CellFaceOffsets[c + 1]; ++f)
    {
      std::vector<std::int64_t> ids(block.Cells.FaceVertices.begin() + block.Cells.FaceOffsets[f],
        block.Cells.FaceVertices.begin() + block.Cells.FaceOffsets[f + 1]);
      if (c == 1)
      {
        std::reverse(ids.begin(), ids.end());
        std::rotate(ids.begin(), ids.begin() + 1, ids.end());
      }
      cells.AddFace(ids.data(), static_cast<std::int64_t>(ids.size()));
    }
    cells.EndCell();
  }
  FaceLinkedStructure s;
  const BuildResult res = BuildFaceLinkedStructure(cells, s);
  CHECK(res.Ok);
  CHECK(res.Stats.Faces == 11);
  CHECK(res.Stats.BoundaryFaces == 10);
  return 0;
}

int TestBadInput()
{
  // A cell identical to another: skipped as a duplicate, named as such.
  {
    HexBlock block(2, 1, 1);
    CellFaces cells = block.Cells;
    cells.Points = block.Points.data();
    cells.BeginCell(99);
    for (std::int64_t f = cells.CellFaceOffsets[1]; f < cells.CellFaceOffsets[2]; ++f)
    {
      std::vector<std::int64_t> ids(cells.FaceVertices.begin() + cells.FaceOffsets[f],
        cells.FaceVertices.begin() + cells.FaceOffsets[f + 1]);
      std::reverse(ids.begin(), ids.end()); // winding does not matter
      cells.AddFace(ids.data(), static_cast<std::int64_t>(ids.size()));
    }
    cells.EndCell();
    FaceLinkedStructure s;
    const BuildResult res = BuildFaceLinkedStructure(cells, s);
    CHECK(res.Ok);
    CHECK(res.Stats.DuplicateCells == 1 && res.Stats.SkippedCells == 1 && res.Stats.Cells == 2);
    CHECK(res.Stats.NonManifoldFaces == 0);
    CHECK(res.Warnings.size() == 1);
    CHECK(res.Warnings[0].find("cell 99 skipped: it duplicates cell 1") != std::string::npos);
    CHECK(ValidateFaceLinkedStructure(s, block.Points.data()).empty());
  }
  // A third cell naming the face two cells share (non-manifold): that cell
  // is skipped, the face and all three cells named; the rest builds, as a
  // distributed run (where no piece may see all three) renders it too.
  {
    HexBlock block(2, 1, 1);
    std::vector<double> pts = block.Points;
    CellFaces cells = block.Cells;
    // The face the two cells share: the one both name.
    std::vector<std::int64_t> shared;
    for (std::int64_t f = cells.CellFaceOffsets[0]; f < cells.CellFaceOffsets[1] && shared.empty(); ++f)
    {
      std::vector<std::int64_t> a(cells.FaceVertices.begin() + cells.FaceOffsets[f],
        cells.FaceVertices.begin() + cells.FaceOffsets[f + 1]);
      std::sort(a.begin(), a.end());
      for (std::int64_t g = cells.CellFaceOffsets[1]; g < cells.CellFaceOffsets[2]; ++g)
      {
        std::vector<std::int64_t> b(cells.FaceVertices.begin() + cells.FaceOffsets[g],
          cells.FaceVertices.begin() + cells.FaceOffsets[g + 1]);
        std::sort(b.begin(), b.end());
        if (a == b)
        {
          shared.assign(cells.FaceVertices.begin() + cells.FaceOffsets[f],
            cells.FaceVertices.begin() + cells.FaceOffsets[f + 1]);
        }
      }
    }
    CHECK(shared.size() == 4);
    // A pyramid on that face, its apex off to the side: a third cell.
    const std::int64_t apex = static_cast<std::int64_t>(pts.size() / 3);
    pts.insert(pts.end(), { 1.5, 3.0, 0.5 });
    cells.Points = pts.data();
    cells.NumberOfPoints = apex + 1;
    cells.BeginCell(99);
    cells.AddFace(shared.data(), 4);
    for (int k = 0; k < 4; ++k)
    {
      const std::int64_t tri[3] = { shared[k], shared[(k + 1) % 4], apex };
      cells.AddFace(tri, 3);
    }
    cells.EndCell();
    FaceLinkedStructure s;
    const BuildResult res = BuildFaceLinkedStructure(cells, s);
    CHECK(res.Ok);
    CHECK(res.Stats.NonManifoldFaces == 1 && res.Stats.SkippedCells == 1 && res.Stats.Cells == 2);
    CHECK(res.Warnings.size() == 1);
    CHECK(res.Warnings[0].find("cell 99 skipped") != std::string::npos);
    CHECK(res.Warnings[0].find("non-manifold") != std::string::npos);
    CHECK(res.Warnings[0].find("cell 0 and cell 1") != std::string::npos);
    CHECK(ValidateFaceLinkedStructure(s, pts.data()).empty());
  }
  // Faces listed with 0, 1 or 2 vertices: dropped, each cell named.
  {
    HexBlock block(1, 1, 1);
    CellFaces cells;
    cells.Clear();
    cells.Points = block.Points.data();
    cells.NumberOfPoints = block.Cells.NumberOfPoints;
    cells.BeginCell(7);
    for (std::int64_t f = block.Cells.CellFaceOffsets[0]; f < block.Cells.CellFaceOffsets[1]; ++f)
    {
      cells.AddFace(block.Cells.FaceVertices.data() + block.Cells.FaceOffsets[f],
        block.Cells.FaceOffsets[f + 1] - block.Cells.FaceOffsets[f]);
    }
    const std::int64_t two[2] = { 0, 1 };
    cells.AddFace(two, 2);
    cells.AddFace(two, 0);
    cells.EndCell();
    FaceLinkedStructure s;
    const BuildResult res = BuildFaceLinkedStructure(cells, s);
    CHECK(res.Ok);
    CHECK(res.Stats.Cells == 1 && res.Stats.SkippedCells == 0 && res.Stats.Faces == 6);
    CHECK(res.Stats.DegenerateFaces == 2);
    CHECK(res.Warnings.size() == 1);
    CHECK(res.Warnings[0].find("cell 7: face 6 lists 2 vertices") != std::string::npos);
    CHECK(res.Warnings[0].find("2 such faces") != std::string::npos);
  }
  // An open cell (a face missing) is skipped with a warning, the rest builds.
  {
    HexBlock block(2, 1, 1);
    CellFaces cells;
    cells.Clear();
    cells.Points = block.Points.data();
    cells.NumberOfPoints = block.Cells.NumberOfPoints;
    for (std::int64_t c = 0; c < 2; ++c)
    {
      cells.BeginCell(c);
      const std::int64_t fb = block.Cells.CellFaceOffsets[c], fe = block.Cells.CellFaceOffsets[c + 1];
      for (std::int64_t f = fb; f < fe - (c == 1 ? 1 : 0); ++f)
      {
        std::vector<std::int64_t> ids(block.Cells.FaceVertices.begin() + block.Cells.FaceOffsets[f],
          block.Cells.FaceVertices.begin() + block.Cells.FaceOffsets[f + 1]);
        cells.AddFace(ids.data(), static_cast<std::int64_t>(ids.size()));
      }
      cells.EndCell();
    }
    FaceLinkedStructure s;
    const BuildResult res = BuildFaceLinkedStructure(cells, s);
    CHECK(res.Ok);
    CHECK(res.Stats.Cells == 1 && res.Stats.SkippedCells == 1);
    CHECK(res.Warnings.size() == 1);
    CHECK(res.Warnings[0].find("cell 1") != std::string::npos);
    CHECK(res.Warnings[0].find("not closed") != std::string::npos);
  }
  // A NaN point: its cells are skipped and named.
  {
    HexBlock block(2, 1, 1);
    block.Points[3 * 0] = std::numeric_limits<double>::quiet_NaN();
    FaceLinkedStructure s;
    const BuildResult res = BuildFaceLinkedStructure(block.Cells, s);
    CHECK(res.Ok);
    CHECK(res.Stats.SkippedCells == 1);
    CHECK(res.Warnings.at(0).find("NaN") != std::string::npos);
  }
  // Nothing usable: a clear error, no crash.
  {
    CellFaces cells;
    cells.Clear();
    FaceLinkedStructure s;
    const BuildResult res = BuildFaceLinkedStructure(cells, s);
    CHECK(!res.Ok);
    CHECK(res.Errors.at(0).find("no usable") != std::string::npos);
  }
  // Out-of-range ids and degenerate faces are refused per cell.
  {
    std::vector<double> pts = { 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1 };
    CellFaces cells;
    cells.Clear();
    cells.Points = pts.data();
    cells.NumberOfPoints = 4;
    cells.BeginCell(0);
    const std::int64_t f0[3] = { 0, 1, 2 }, f1[3] = { 0, 1, 7 }, f2[3] = { 1, 2, 3 }, f3[3] = { 2, 0, 3 };
    cells.AddFace(f0, 3);
    cells.AddFace(f1, 3);
    cells.AddFace(f2, 3);
    cells.AddFace(f3, 3);
    cells.EndCell();
    FaceLinkedStructure s;
    const BuildResult res = BuildFaceLinkedStructure(cells, s);
    CHECK(!res.Ok);
    CHECK(res.Warnings.at(0).find("out of range") != std::string::npos);
  }
  return 0;
}

// Mean value coordinates: barycentric on triangles, linear precision on a
// convex and a non-convex polygon, and finite weights arbitrarily close to
// an edge (the naive tan(alpha/2) formula gives NaN there).
int TestMeanValueCoordinates()
{
  const glm::dvec3 n(0, 0, 1);
  const glm::dvec3 tri[3] = { { 0, 0, 0 }, { 2, 0, 0 }, { 0.5, 1.5, 0 } };
  double w[8];
  MeanValueCoordinates(glm::dvec3(0.7, 0.4, 0), tri, 3, n, w);
  // Barycentric of (0.7, 0.4): solve by areas.
  auto area = [](glm::dvec3 a, glm::dvec3 b, glm::dvec3 c)
  { return 0.5 * ((b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y)); };
  const glm::dvec3 x(0.7, 0.4, 0);
  const double A = area(tri[0], tri[1], tri[2]);
  CHECK(std::abs(w[0] - area(x, tri[1], tri[2]) / A) < 1e-14);
  CHECK(std::abs(w[1] - area(tri[0], x, tri[2]) / A) < 1e-14);
  CHECK(std::abs(w[2] - area(tri[0], tri[1], x) / A) < 1e-14);
  const glm::dvec3 square[4] = { { 0, 0, 0 }, { 1, 0, 0 }, { 1, 1, 0 }, { 0, 1, 0 } };
  const glm::dvec3 ell[6] = { { 0, 0, 0 }, { 3, 0, 0 }, { 3, 1, 0 }, { 1, 1, 0 }, { 1, 3, 0 },
    { 0, 3, 0 } };
  struct Case
  {
    const glm::dvec3* P;
    std::size_t N;
    glm::dvec3 X;
  };
  std::vector<Case> cases = { { square, 4, { 0.3, 0.6, 0 } }, { ell, 6, { 0.5, 2.0, 0 } },
    { ell, 6, { 2.5, 0.5, 0 } }, { ell, 6, { 0.9, 0.9, 0 } } };
  for (double d : { 1e-6, 1e-9, 1e-10, 1e-11, 1e-13, -1e-10 })
  {
    cases.push_back({ square, 4, { 0.37, d, 0 } });
    cases.push_back({ ell, 6, { 2.0, 1.0 + d, 0 } });
  }
  for (const Case& c : cases)
  {
    MeanValueCoordinates(c.X, c.P, c.N, n, w);
    double sum = 0, px = 0, py = 0;
    for (std::size_t i = 0; i < c.N; ++i)
    {
      CHECK(std::isfinite(w[i]));
      sum += w[i];
      px += w[i] * c.P[i].x;
      py += w[i] * c.P[i].y;
    }
    CHECK(std::abs(sum - 1.0) < 1e-12);
    CHECK(std::abs(px - c.X.x) < 1e-9 && std::abs(py - c.X.y) < 1e-9);
  }
  return 0;
}

} // namespace

int main()
{
  int failures = 0;
  failures += TestFigure3Table();
  failures += TestFigure3Built();
  failures += TestHexBlock();
  failures += TestFaceMatching();
  failures += TestBadInput();
  failures += TestMeanValueCoordinates();
  if (failures)
  {
    std::cerr << failures << " test groups failed\n";
    return 1;
  }
  std::cout << "all core structure tests passed\n";
  return 0;
}
