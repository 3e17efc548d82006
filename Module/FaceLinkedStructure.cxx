// FaceLinkedStructure.cxx: builder (paper figure 5) and validator.
#include "FaceLinkedStructure.h"

#include "PolygonGeometry.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <unordered_map>

namespace facelinked
{

void CellFaces::Clear()
{
  CellIds.clear();
  CellFaceOffsets.assign(1, 0);
  FaceOffsets.assign(1, 0);
  FaceVertices.clear();
}

void CellFaces::BeginCell(std::int64_t cellId)
{
  if (CellFaceOffsets.empty())
  {
    CellFaceOffsets.push_back(0);
  }
  if (FaceOffsets.empty())
  {
    FaceOffsets.push_back(0);
  }
  CellIds.push_back(cellId);
}

void CellFaces::AddFace(const std::int64_t* ids, std::int64_t n)
{
  FaceVertices.insert(FaceVertices.end(), ids, ids + n);
  FaceOffsets.push_back(static_cast<std::int64_t>(FaceVertices.size()));
}

void CellFaces::EndCell()
{
  CellFaceOffsets.push_back(static_cast<std::int64_t>(FaceOffsets.size()) - 1);
}

namespace
{

// Storage of a set of faces keyed by their sorted vertex ids. Buckets chain
// through NextInBucket so that no per-face heap allocation is needed.
class FaceTable
{
public:
  explicit FaceTable(std::size_t expected) { Heads.reserve(expected); }

  // Returns the face with exactly this sorted vertex set, or NoFace.
  FaceId Find(const std::int64_t* sorted, std::int64_t n, std::uint64_t hash,
    const std::vector<std::int64_t>& keyOffsets, const std::vector<std::int64_t>& keys) const
  {
    auto it = Heads.find(hash);
    FaceId f = it == Heads.end() ? NoFace : it->second;
    while (f != NoFace)
    {
      const std::int64_t b = keyOffsets[f], e = keyOffsets[f + 1];
      if (e - b == n && std::equal(sorted, sorted + n, keys.begin() + b))
      {
        return f;
      }
      f = NextInBucket[f];
    }
    return NoFace;
  }

  void Insert(FaceId f, std::uint64_t hash)
  {
    auto [it, inserted] = Heads.try_emplace(hash, f);
    NextInBucket.push_back(inserted ? NoFace : it->second);
    it->second = f;
  }

private:
  std::unordered_map<std::uint64_t, FaceId> Heads;
  std::vector<FaceId> NextInBucket;
};

std::uint64_t HashIds(const std::int64_t* ids, std::int64_t n)
{
  // FNV-1a over the 64-bit ids, then a final avalanche (splitmix64).
  std::uint64_t h = 1469598103934665603ull;
  for (std::int64_t i = 0; i < n; ++i)
  {
    h ^= static_cast<std::uint64_t>(ids[i]);
    h *= 1099511628211ull;
  }
  h ^= h >> 30;
  h *= 0xbf58476d1ce4e5b9ull;
  h ^= h >> 27;
  h *= 0x94d049bb133111ebull;
  return h ^ (h >> 31);
}

// The paper's ADDFACETOCELLLIST: inserts face f into the circular list of
// cell c, where c lies on side `side` of f. first/firstSide are the paper's
// vectors F and G (one face of each cell and the cell's side of it).
void AddFaceToCellList(FaceLinkedStructure& s, FaceId f, std::int64_t c, Side side,
  std::vector<FaceId>& first, std::vector<Side>& firstSide)
{
  auto setLink = [&s](FaceId face, Side which, FaceId target, Side flag)
  {
    if (which == Side::Front)
    {
      s.FrontLink[face] = target;
      s.Flags[face] = static_cast<std::uint8_t>(
        (s.Flags[face] & ~PhiIsFront) | (flag == Side::Front ? PhiIsFront : 0));
    }
    else
    {
      s.BackLink[face] = target;
      s.Flags[face] = static_cast<std::uint8_t>(
        (s.Flags[face] & ~BetaIsFront) | (flag == Side::Front ? BetaIsFront : 0));
    }
  };
  if (first[c] == NoFace)
  {
    first[c] = f;
    firstSide[c] = side;
    setLink(f, side, f, side); // a loop of one face
    return;
  }
  const FaceId head = first[c];
  const Side headSide = firstSide[c];
  const FaceId next = s.Link(head, headSide);
  const Side nextFlag = s.LinkFlag(head, headSide);
  setLink(head, headSide, f, side);
  setLink(f, side, next, nextFlag);
}

// Copies cell c of `in` to `out` with repeated consecutive vertices of each
// face collapsed and faces of fewer than 3 distinct vertices dropped.
// Returns a description of what makes the cell unusable, or "".
std::string CleanCell(const CellFaces& in, std::int64_t c, CellFaces& out)
{
  std::string problem;
  std::vector<std::int64_t> face, sorted;
  out.BeginCell(in.CellIds[c]);
  for (std::int64_t f = in.CellFaceOffsets[c]; f < in.CellFaceOffsets[c + 1]; ++f)
  {
    face.clear();
    for (std::int64_t k = in.FaceOffsets[f]; k < in.FaceOffsets[f + 1]; ++k)
    {
      const std::int64_t id = in.FaceVertices[k];
      if (id < 0 || id >= in.NumberOfPoints)
      {
        problem = "names a point id out of range (" + std::to_string(id) + ")";
      }
      if (face.empty() || face.back() != id)
      {
        face.push_back(id);
      }
    }
    while (face.size() > 1 && face.front() == face.back())
    {
      face.pop_back();
    }
    if (face.size() < 3)
    {
      continue; // a collapsed face has no area
    }
    sorted = face;
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end())
    {
      problem = "has a face that passes through one of its vertices twice";
    }
    out.AddFace(face.data(), static_cast<std::int64_t>(face.size()));
  }
  out.EndCell();
  return problem;
}

// Largest distance of a vertex of cell c from the plane of one of its
// faces: 0 for a flat (zero-volume) cell.
double CellThickness(const CellFaces& cells, std::int64_t c)
{
  auto point = [&cells](std::int64_t id)
  { return glm::dvec3(cells.Points[3 * id], cells.Points[3 * id + 1], cells.Points[3 * id + 2]); };
  const std::int64_t fb = cells.CellFaceOffsets[c], fe = cells.CellFaceOffsets[c + 1];
  const std::int64_t vb = cells.FaceOffsets[fb], ve = cells.FaceOffsets[fe];
  std::vector<glm::dvec3> poly;
  double thickness = 0.0;
  for (std::int64_t f = fb; f < fe; ++f)
  {
    poly.clear();
    for (std::int64_t k = cells.FaceOffsets[f]; k < cells.FaceOffsets[f + 1]; ++k)
    {
      poly.push_back(point(cells.FaceVertices[k]));
    }
    const glm::dvec3 n = NewellNormal(poly.data(), poly.size());
    const double len = glm::length(n);
    if (!(len > 0.0))
    {
      continue;
    }
    for (std::int64_t k = vb; k < ve; ++k)
    {
      thickness = std::max(thickness, std::abs(glm::dot(n / len, point(cells.FaceVertices[k]) - poly[0])));
    }
  }
  return thickness;
}

double CellDiameter(const CellFaces& cells, std::int64_t c)
{
  const std::int64_t vb = cells.FaceOffsets[cells.CellFaceOffsets[c]];
  const std::int64_t ve = cells.FaceOffsets[cells.CellFaceOffsets[c + 1]];
  glm::dvec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
  for (std::int64_t k = vb; k < ve; ++k)
  {
    const std::int64_t id = cells.FaceVertices[k];
    const glm::dvec3 p(cells.Points[3 * id], cells.Points[3 * id + 1], cells.Points[3 * id + 2]);
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  return glm::length(hi - lo);
}

// Orients the faces of cell c consistently: each edge is traversed in
// opposite directions by its two faces, and the resulting Newell normals
// point out of the cell (positive signed volume). Writes +1 or -1 per face
// (in `sign`, indexed like cells.FaceOffsets) by which the face's listed
// winding must be multiplied to point outward. Unlike "away from the
// centroid", this is right for non-convex cells too. Returns "" or why the
// faces cannot be oriented.
std::string OrientCellFaces(const CellFaces& cells, std::int64_t c, std::vector<signed char>& sign)
{
  const std::int64_t fb = cells.CellFaceOffsets[c], fe = cells.CellFaceOffsets[c + 1];
  struct Use
  {
    std::int64_t Lo, Hi, Face;
    bool Forward; // traversed from Lo to Hi
  };
  std::vector<Use> uses;
  for (std::int64_t f = fb; f < fe; ++f)
  {
    const std::int64_t vb = cells.FaceOffsets[f], ve = cells.FaceOffsets[f + 1];
    for (std::int64_t k = vb; k < ve; ++k)
    {
      const std::int64_t a = cells.FaceVertices[k], b = cells.FaceVertices[k + 1 < ve ? k + 1 : vb];
      uses.push_back({ std::min(a, b), std::max(a, b), f, a < b });
    }
    sign[f] = 0;
  }
  std::sort(uses.begin(), uses.end(), [](const Use& x, const Use& y)
    { return x.Lo < y.Lo || (x.Lo == y.Lo && (x.Hi < y.Hi || (x.Hi == y.Hi && x.Face < y.Face))); });
  // Closedness was checked: every edge has exactly two uses, adjacent here.
  std::vector<std::vector<std::pair<std::int64_t, bool>>> adjacent(static_cast<std::size_t>(fe - fb));
  for (std::size_t k = 0; k + 1 < uses.size(); k += 2)
  {
    const Use& u = uses[k];
    const Use& w = uses[k + 1];
    // Same direction: one of the two faces must be flipped.
    const bool flip = u.Forward == w.Forward;
    adjacent[u.Face - fb].emplace_back(w.Face, flip);
    adjacent[w.Face - fb].emplace_back(u.Face, flip);
  }
  std::vector<std::int64_t> stack;
  for (std::int64_t start = fb; start < fe; ++start)
  {
    if (sign[start] != 0)
    {
      continue;
    }
    sign[start] = 1;
    stack.assign(1, start);
    while (!stack.empty())
    {
      const std::int64_t f = stack.back();
      stack.pop_back();
      for (const auto& [g, flip] : adjacent[f - fb])
      {
        const signed char want = static_cast<signed char>(flip ? -sign[f] : sign[f]);
        if (sign[g] == 0)
        {
          sign[g] = want;
          stack.push_back(g);
        }
        else if (sign[g] != want)
        {
          return "has faces that cannot be oriented consistently (its surface is not orientable)";
        }
      }
    }
  }
  // Outward or inward? The signed volume decides.
  std::vector<glm::dvec3> poly;
  double volume6 = 0.0;
  for (std::int64_t f = fb; f < fe; ++f)
  {
    poly.clear();
    for (std::int64_t k = cells.FaceOffsets[f]; k < cells.FaceOffsets[f + 1]; ++k)
    {
      const std::int64_t id = cells.FaceVertices[k];
      poly.emplace_back(cells.Points[3 * id], cells.Points[3 * id + 1], cells.Points[3 * id + 2]);
    }
    // Relative to the first vertex of the cell, for accuracy far from 0.
    glm::dvec3 fc(0.0);
    for (const auto& p : poly)
    {
      fc += p;
    }
    fc /= static_cast<double>(poly.size());
    const std::int64_t id0 = cells.FaceVertices[cells.FaceOffsets[fb]];
    const glm::dvec3 ref(cells.Points[3 * id0], cells.Points[3 * id0 + 1], cells.Points[3 * id0 + 2]);
    volume6 += sign[f] * glm::dot(fc - ref, NewellNormal(poly.data(), poly.size()));
  }
  if (volume6 < 0.0)
  {
    for (std::int64_t f = fb; f < fe; ++f)
    {
      sign[f] = static_cast<signed char>(-sign[f]);
    }
  }
  return std::string();
}

std::string CellName(const CellFaces& cells, std::int64_t i)
{
  return "cell " + std::to_string(cells.CellIds[i]);
}

} // namespace

BuildResult BuildFaceLinkedStructure(
  const CellFaces& input, FaceLinkedStructure& s, const std::function<void(double)>& progress)
{
  const auto start = std::chrono::steady_clock::now();
  BuildResult result;
  s = FaceLinkedStructure();
  const std::int64_t numCells = input.NumberOfCells();
  // Work on a cleaned copy: repeated consecutive vertices collapsed (CFD
  // codes write wedges and pyramids as degenerate hexahedra), faces left
  // with fewer than 3 vertices dropped.
  CellFaces cells;
  std::vector<std::string> cleanProblems(static_cast<std::size_t>(numCells));
  cells.Clear();
  cells.Points = input.Points;
  cells.NumberOfPoints = input.NumberOfPoints;
  for (std::int64_t c = 0; c < numCells; ++c)
  {
    cleanProblems[c] = CleanCell(input, c, cells);
  }
  auto point = [&cells](std::int64_t id)
  { return glm::dvec3(cells.Points[3 * id], cells.Points[3 * id + 1], cells.Points[3 * id + 2]); };
  auto warn = [&result](const std::string& w)
  {
    if (result.Warnings.size() < 20)
    {
      result.Warnings.push_back(w);
    }
  };

  // Pass 1: decide which cells are usable and find the bounds of their points.
  std::vector<char> usable(static_cast<std::size_t>(numCells), 1);
  // Per input face: +1 / -1, the winding that makes its normal point out of
  // its cell (OrientCellFaces).
  std::vector<signed char> outward(cells.FaceOffsets.size(), 0);
  glm::dvec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
  std::vector<std::pair<std::int64_t, std::int64_t>> edges;
  for (std::int64_t c = 0; c < numCells; ++c)
  {
    const std::int64_t fb = cells.CellFaceOffsets[c], fe = cells.CellFaceOffsets[c + 1];
    std::string problem = cleanProblems[c];
    if (problem.empty() && fe - fb < 4)
    {
      problem = "has fewer than 4 faces";
    }
    edges.clear();
    for (std::int64_t f = fb; f < fe && problem.empty(); ++f)
    {
      const std::int64_t vb = cells.FaceOffsets[f], ve = cells.FaceOffsets[f + 1];
      for (std::int64_t k = vb; k < ve; ++k)
      {
        const std::int64_t a = cells.FaceVertices[k];
        const std::int64_t b = cells.FaceVertices[k + 1 < ve ? k + 1 : vb];
        const glm::dvec3 p = point(a);
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
        {
          problem = "has a point that is NaN or infinite (point " + std::to_string(a) + ")";
          break;
        }
        edges.emplace_back(std::min(a, b), std::max(a, b));
      }
    }
    if (problem.empty())
    {
      // A closed surface uses every edge exactly twice.
      std::sort(edges.begin(), edges.end());
      for (std::size_t k = 0; k < edges.size(); ++k)
      {
        std::size_t run = 1;
        while (k + run < edges.size() && edges[k + run] == edges[k])
        {
          ++run;
        }
        if (run != 2)
        {
          problem = "is not closed (edge " + std::to_string(edges[k].first) + "-" +
            std::to_string(edges[k].second) + " is used by " + std::to_string(run) +
            " of its faces, not 2)";
          break;
        }
        k += run - 1;
      }
    }
    if (problem.empty())
    {
      problem = OrientCellFaces(cells, c, outward);
    }
    if (problem.empty() && CellThickness(cells, c) <= 1e-9 * CellDiameter(cells, c))
    {
      // All vertices in every face plane: a flat cell (zero volume). It has
      // no inside to orient its planes by and contributes nothing to an
      // image; without it rays cross the zero-width gap by the re-entry
      // logic of the tracer.
      problem = "has zero volume (all its vertices lie in one plane)";
    }
    if (!problem.empty())
    {
      usable[c] = 0;
      ++result.Stats.SkippedCells;
      warn(CellName(cells, c) + " skipped: it " + problem);
      continue;
    }
    for (std::int64_t k = cells.FaceOffsets[fb]; k < cells.FaceOffsets[fe]; ++k)
    {
      const glm::dvec3 p = point(cells.FaceVertices[k]);
      lo = glm::min(lo, p);
      hi = glm::max(hi, p);
    }
  }
  const std::int64_t numUsable = numCells - result.Stats.SkippedCells;
  if (numUsable == 0)
  {
    result.Errors.push_back("no usable 3D cell in the input");
    return result;
  }
  s.Origin = 0.5 * (lo + hi);

  const std::size_t expectedFaces = static_cast<std::size_t>(cells.FaceOffsets.size());
  FaceTable table(expectedFaces);
  std::vector<std::int64_t> keyOffsets{ 0 }, keys;
  keys.reserve(cells.FaceVertices.size() / 2 + 16);
  s.Planes.reserve(expectedFaces);
  std::vector<FaceId> first(static_cast<std::size_t>(numCells), NoFace);
  std::vector<Side> firstSide(static_cast<std::size_t>(numCells), Side::Front);
  // Per-cell centroid of the face centroids (the convexity check's scale).
  std::vector<glm::dvec3> cellCentre(static_cast<std::size_t>(numCells), glm::dvec3(0.0));
  std::vector<std::int64_t> sorted;
  std::vector<glm::dvec3> poly;

  for (std::int64_t c = 0; c < numCells; ++c)
  {
    if (progress && (c & 0xFFFF) == 0)
    {
      progress(0.8 * static_cast<double>(c) / static_cast<double>(numCells));
    }
    if (!usable[c])
    {
      continue;
    }
    const std::int64_t fb = cells.CellFaceOffsets[c], fe = cells.CellFaceOffsets[c + 1];
    glm::dvec3 centre(0.0);
    for (std::int64_t f = fb; f < fe; ++f)
    {
      glm::dvec3 fc(0.0);
      const std::int64_t vb = cells.FaceOffsets[f], ve = cells.FaceOffsets[f + 1];
      for (std::int64_t k = vb; k < ve; ++k)
      {
        fc += point(cells.FaceVertices[k]);
      }
      centre += fc / static_cast<double>(ve - vb);
    }
    centre /= static_cast<double>(fe - fb);
    cellCentre[c] = centre;

    for (std::int64_t f = fb; f < fe; ++f)
    {
      const std::int64_t vb = cells.FaceOffsets[f], ve = cells.FaceOffsets[f + 1];
      const std::int64_t n = ve - vb;
      sorted.assign(cells.FaceVertices.begin() + vb, cells.FaceVertices.begin() + ve);
      std::sort(sorted.begin(), sorted.end());
      const std::uint64_t hash = HashIds(sorted.data(), n);
      FaceId face = table.Find(sorted.data(), n, hash, keyOffsets, keys);
      if (face == NoFace)
      {
        // The paper's ADDFACE for the first cell naming this face: the face
        // faces that cell (the one with the lower index, as in section 4.2).
        if (s.Planes.size() >= NoFace - 1)
        {
          result.Errors.push_back("more than 2^32 - 2 faces");
          return result;
        }
        face = static_cast<FaceId>(s.Planes.size());
        keys.insert(keys.end(), sorted.begin(), sorted.end());
        keyOffsets.push_back(static_cast<std::int64_t>(keys.size()));
        table.Insert(face, hash);
        poly.clear();
        for (std::int64_t k = vb; k < ve; ++k)
        {
          poly.push_back(point(cells.FaceVertices[k]) - s.Origin);
        }
        glm::dvec3 normal = NewellNormal(poly.data(), poly.size());
        const double len = glm::length(normal);
        glm::dvec3 fc(0.0);
        for (const auto& p : poly)
        {
          fc += p;
        }
        fc /= static_cast<double>(poly.size());
        if (!(len > 0.0))
        {
          normal = glm::dvec3(0.0);
        }
        else
        {
          normal /= len;
        }
        // The face faces its first cell: the inward normal of that cell.
        normal *= -static_cast<double>(outward[f]);
        s.Planes.emplace_back(normal, glm::dot(normal, fc));
        s.FrontLink.push_back(NoFace);
        s.BackLink.push_back(NoFace);
        s.Flags.push_back(0);
        s.VertexIds.insert(s.VertexIds.end(), cells.FaceVertices.begin() + vb,
          cells.FaceVertices.begin() + ve);
        s.VertexOffsets.push_back(static_cast<std::int64_t>(s.VertexIds.size()));
        s.FrontCell.push_back(cells.CellIds[c]);
        s.BackCell.push_back(NoCell);
        AddFaceToCellList(s, face, c, Side::Front, first, firstSide);
      }
      else if (s.BackCell[face] == NoCell && s.FrontCell[face] != cells.CellIds[c])
      {
        s.BackCell[face] = cells.CellIds[c];
        AddFaceToCellList(s, face, c, Side::Back, first, firstSide);
        // The second cell's outward normal must agree with the plane's
        // normal (which points into the first cell); else the two cells
        // overlap.
        poly.clear();
        for (std::int64_t k = vb; k < ve; ++k)
        {
          poly.push_back(point(cells.FaceVertices[k]) - s.Origin);
        }
        if (static_cast<double>(outward[f]) *
            glm::dot(NewellNormal(poly.data(), poly.size()), glm::dvec3(s.Planes[face])) < 0.0)
        {
          ++result.Stats.OverlappingFaces;
          warn("cells " + std::to_string(s.FrontCell[face]) + " and " +
            std::to_string(cells.CellIds[c]) + " lie on the same side of their shared face " +
            std::to_string(face) + " (overlapping or folded cells)");
        }
      }
      else
      {
        ++result.Stats.NonManifoldFaces;
        if (result.Errors.size() < 20)
        {
          std::ostringstream msg;
          msg << "non-manifold input: face " << face << " (points";
          for (std::int64_t k = vb; k < ve; ++k)
          {
            msg << ' ' << cells.FaceVertices[k];
          }
          msg << ") is named by cell " << s.FrontCell[face];
          if (s.BackCell[face] != NoCell)
          {
            msg << ", cell " << s.BackCell[face];
          }
          msg << " and cell " << cells.CellIds[c];
          result.Errors.push_back(msg.str());
        }
      }
    }
  }
  // VertexOffsets was filled with end offsets; prepend the leading zero.
  s.VertexOffsets.insert(s.VertexOffsets.begin(), 0);

  // Statistics.
  Statistics& st = result.Stats;
  st.Cells = numUsable;
  st.Faces = static_cast<std::int64_t>(s.NumberOfFaces());
  st.MinFacesPerCell = std::numeric_limits<std::int64_t>::max();
  std::int64_t faceRefs = 0;
  for (std::int64_t c = 0; c < numCells; ++c)
  {
    if (!usable[c])
    {
      continue;
    }
    const std::int64_t nf = cells.CellFaceOffsets[c + 1] - cells.CellFaceOffsets[c];
    st.MinFacesPerCell = std::min(st.MinFacesPerCell, nf);
    st.MaxFacesPerCell = std::max(st.MaxFacesPerCell, nf);
    faceRefs += nf;
  }
  st.AverageFacesPerCell = static_cast<double>(faceRefs) / static_cast<double>(numUsable);
  for (std::size_t f = 0; f < s.NumberOfFaces(); ++f)
  {
    st.BoundaryFaces += s.BackCell[f] == NoCell ? 1 : 0;
    const std::int64_t vb = s.VertexOffsets[f], ve = s.VertexOffsets[f + 1];
    st.MaxVerticesPerFace = std::max(st.MaxVerticesPerFace, ve - vb);
    poly.clear();
    for (std::int64_t k = vb; k < ve; ++k)
    {
      poly.push_back(point(s.VertexIds[k]) - s.Origin);
    }
    const double diameter = PolygonDiameter(poly.data(), poly.size());
    if (diameter > 0.0)
    {
      for (const auto& p : poly)
      {
        const double dist = std::abs(glm::dot(glm::dvec3(s.Planes[f]), p) - s.Planes[f].w);
        st.MaxFaceNonPlanarity = std::max(st.MaxFaceNonPlanarity, dist / diameter);
      }
    }
  }
  // Convexity: every vertex of a cell lies on the inner side of each of the
  // cell's face planes, up to what the face's own non-planarity explains
  // (a warped quad has vertices on both sides of its best-fit plane; that
  // is reported as non-planarity, not as non-convexity).
  {
    std::vector<char> nonConvex(static_cast<std::size_t>(numCells), 0);
    for (std::int64_t c = 0; c < numCells; ++c)
    {
      if (!usable[c] || first[c] == NoFace)
      {
        continue;
      }
      const std::int64_t fb = cells.CellFaceOffsets[c], fe = cells.CellFaceOffsets[c + 1];
      const std::int64_t vb = cells.FaceOffsets[fb], ve = cells.FaceOffsets[fe];
      double diameter = 0.0;
      for (std::int64_t k = vb; k < ve; ++k)
      {
        diameter = std::max(diameter, glm::length(point(cells.FaceVertices[k]) - cellCentre[c]));
      }
      const double tol = 2e-6 * diameter;
      // Walk the cell's loop: this also gives the planes oriented towards it.
      FaceId f = first[c];
      Side side = firstSide[c];
      std::size_t guard = 0;
      do
      {
        const glm::dvec4 pl = s.PlaneTowards(f, side);
        double warp = 0.0;
        for (std::int64_t k = s.VertexOffsets[f]; k < s.VertexOffsets[f + 1]; ++k)
        {
          const glm::dvec3 p = point(s.VertexIds[k]) - s.Origin;
          warp = std::max(warp, std::abs(glm::dot(glm::dvec3(pl), p) - pl.w));
        }
        for (std::int64_t k = vb; k < ve && !nonConvex[c]; ++k)
        {
          const glm::dvec3 p = point(cells.FaceVertices[k]) - s.Origin;
          if (glm::dot(glm::dvec3(pl), p) - pl.w < -(tol + 2.0 * warp))
          {
            nonConvex[c] = 1;
          }
        }
        s.Next(f, side);
      } while (f != first[c] && ++guard <= static_cast<std::size_t>(fe - fb));
      st.NonConvexCells += nonConvex[c];
      if (nonConvex[c])
      {
        f = first[c];
        side = firstSide[c];
        guard = 0;
        do
        {
          s.Flags[f] |= side == Side::Front ? FrontCellNonConvex : BackCellNonConvex;
          s.Next(f, side);
        } while (f != first[c] && ++guard <= static_cast<std::size_t>(fe - fb));
      }
    }
  }
  const double topologyBytes = static_cast<double>(
    s.Planes.size() * sizeof(glm::dvec4) + s.FrontLink.size() * sizeof(FaceId) +
    s.BackLink.size() * sizeof(FaceId) + s.Flags.size() * sizeof(std::uint8_t) +
    s.VertexOffsets.size() * sizeof(std::int64_t) + s.VertexIds.size() * sizeof(std::int64_t));
  st.BytesPerFace = st.Faces ? topologyBytes / static_cast<double>(st.Faces) : 0.0;
  st.BuildSeconds =
    std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  if (result.Errors.empty())
  {
    const std::string problem = ValidateFaceLinkedStructure(s, cells.Points);
    if (!problem.empty())
    {
      result.Errors.push_back("validation failed: " + problem);
    }
  }
  result.Ok = result.Errors.empty();
  return result;
}

std::string ValidateFaceLinkedStructure(const FaceLinkedStructure& s, const double* points)
{
  const std::size_t nf = s.NumberOfFaces();
  if (s.Planes.size() != nf || s.BackLink.size() != nf || s.Flags.size() != nf ||
    s.FrontCell.size() != nf || s.BackCell.size() != nf || s.VertexOffsets.size() != nf + 1)
  {
    return "per-face arrays differ in length";
  }
  // Faces per cell, counted from the attribution arrays.
  std::unordered_map<std::int64_t, std::int64_t> faceCount;
  std::unordered_map<std::int64_t, std::pair<FaceId, Side>> anyFace;
  std::unordered_map<std::int64_t, glm::dvec3> centroidSum;
  std::vector<double> twiceArea(nf);
  std::vector<glm::dvec3> poly;
  for (FaceId f = 0; f < nf; ++f)
  {
    if (s.FrontLink[f] >= nf || (s.BackLink[f] != NoFace && s.BackLink[f] >= nf))
    {
      return "face " + std::to_string(f) + " links outside the face array";
    }
    if ((s.BackLink[f] == NoFace) != (s.BackCell[f] == NoCell))
    {
      return "face " + std::to_string(f) + " has a back link without a back cell or vice versa";
    }
    glm::dvec3 fc(0.0);
    const std::int64_t vb = s.VertexOffsets[f], ve = s.VertexOffsets[f + 1];
    for (std::int64_t k = vb; k < ve; ++k)
    {
      const std::int64_t id = s.VertexIds[k];
      fc += glm::dvec3(points[3 * id], points[3 * id + 1], points[3 * id + 2]) - s.Origin;
    }
    fc /= static_cast<double>(std::max<std::int64_t>(1, ve - vb));
    poly.clear();
    for (std::int64_t k = vb; k < ve; ++k)
    {
      const std::int64_t id = s.VertexIds[k];
      poly.push_back(glm::dvec3(points[3 * id], points[3 * id + 1], points[3 * id + 2]) - s.Origin);
    }
    twiceArea[f] = glm::length(NewellNormal(poly.data(), poly.size()));
    for (Side side : { Side::Front, Side::Back })
    {
      const std::int64_t c = s.Cell(f, side);
      if (c == NoCell)
      {
        continue;
      }
      ++faceCount[c];
      anyFace.try_emplace(c, f, side);
      centroidSum[c] += fc;
    }
  }
  for (const auto& [cell, start] : anyFace)
  {
    const std::int64_t expected = faceCount[cell];
    const glm::dvec3 centre = centroidSum[cell] / static_cast<double>(expected);
    FaceId f = start.first;
    Side side = start.second;
    std::int64_t visited = 0;
    // Six times the cell's volume from its planes oriented towards it:
    // positive exactly when every plane faces into the cell, for convex and
    // non-convex cells alike.
    double volume6 = 0.0;
    do
    {
      if (s.Cell(f, side) != cell)
      {
        return "the loop of cell " + std::to_string(cell) + " reaches face " + std::to_string(f) +
          " which does not belong to it on that side";
      }
      const glm::dvec4 pl = s.PlaneTowards(f, side);
      volume6 += twiceArea[f] * (glm::dot(glm::dvec3(pl), centre) - pl.w);
      if (side == Side::Back && s.BackLink[f] == NoFace)
      {
        return "the loop of cell " + std::to_string(cell) + " follows a missing back link";
      }
      s.Next(f, side);
      ++visited;
    } while (!(f == start.first && side == start.second) && visited <= expected);
    if (visited != expected)
    {
      return "the loop of cell " + std::to_string(cell) + " visits " + std::to_string(visited) +
        " faces, the cell has " + std::to_string(expected);
    }
    if (!(volume6 > 0.0))
    {
      return "the planes of cell " + std::to_string(cell) + " face out of it (volume <= 0)";
    }
  }
  return std::string();
}

} // namespace facelinked
