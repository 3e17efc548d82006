// FaceLinkedStructure.cxx: builder (paper figure 5) and validator.
//
// The build runs in passes, so that memory stays close to the finished
// structure and the per-cell work runs on every thread:
//   1. per cell, in parallel: clean the faces, check the cell (closed,
//      orientable, finite, not flat), orient its faces, hash its point set
//      and each face's vertex set;
//   2. sequential: match faces through a hash table (the slots of the cells
//      ahead prefetched, the table on huge pages), link the cell loops
//      (ADDFACE / ADDFACETOCELLLIST), refuse duplicate and non-manifold
//      cells before any of their faces is linked;
//   3. per face, in parallel: the planes and the face statistics;
//   4. per cell, in parallel: convexity, and a check of every loop.
#include "FaceLinkedStructure.h"

#include "FaceLinkedConstants.h"
#include "Parallel.h"
#include "PolygonGeometry.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>

#ifdef __linux__
#include <sys/mman.h>
#endif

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

void CellFaces::GetCell(std::int64_t c, CellBuffer& out) const
{
  out.Clear();
  for (std::int64_t f = CellFaceOffsets[c]; f < CellFaceOffsets[c + 1]; ++f)
  {
    out.AddFace(FaceVertices.data() + FaceOffsets[f], FaceOffsets[f + 1] - FaceOffsets[f]);
  }
}

namespace
{

// Warnings and errors are kept to this many lines each (they are counted
// in full in the statistics).
constexpr std::size_t MaxMessages = 20;

// Asks the kernel to back [p, p + bytes) with transparent huge pages. The
// face table is read at random: with 4 KiB pages nearly every lookup of a
// large table also misses the TLB, and a page walk in a virtual machine
// costs several memory reads. Only advice: a kernel in "never" mode, or
// another OS, ignores it.
void AdviseHugePages(void* p, std::size_t bytes)
{
#ifdef __linux__
  constexpr std::uintptr_t Huge = 2u << 20;
  const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(p) + Huge - 1) & ~(Huge - 1);
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(Huge - 1);
  if (end > begin)
  {
    madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
  }
#else
  (void)p;
  (void)bytes;
#endif
}

// A hint to load p's cache line now (GCC and Clang; a no-op elsewhere).
inline void Prefetch(const void* p)
{
#if defined(__GNUC__)
  __builtin_prefetch(p);
#else
  (void)p;
#endif
}

std::uint64_t Mix(std::uint64_t h)
{
  // splitmix64's finaliser: a good avalanche for a few multiplications.
  h ^= h >> 30;
  h *= 0xbf58476d1ce4e5b9ull;
  h ^= h >> 27;
  h *= 0x94d049bb133111ebull;
  return h ^ (h >> 31);
}

std::uint64_t HashIds(const std::int64_t* ids, std::int64_t n)
{
  std::uint64_t h = 1469598103934665603ull;
  for (std::int64_t i = 0; i < n; ++i)
  {
    h ^= static_cast<std::uint64_t>(ids[i]);
    h *= 1099511628211ull;
  }
  return Mix(h);
}

glm::dvec3 PointOf(const CellSource& cells, std::int64_t id)
{
  const double* p = cells.Points + 3 * id;
  return { p[0], p[1], p[2] };
}

// A cell's faces after cleaning, and what the cleaning found.
struct CleanCell
{
  CellBuffer Faces;
  std::string Problem;           // why the cell is unusable, or ""
  std::int64_t ListedDegenerate = 0; // faces listed with < 3 vertices
  std::int64_t FirstDegenerate = -1, FirstDegenerateSize = 0;
};

// Copies `in` to `out.Faces` with repeated consecutive vertices of each face
// collapsed (CFD codes write wedges and pyramids as degenerate hexahedra)
// and faces of fewer than 3 distinct vertices dropped. Faces *listed* with
// fewer than 3 vertices are counted apart: they are an error of the input,
// warned about; collapsed ones are not.
void Clean(const CellBuffer& in, std::int64_t numPoints, CleanCell& out, std::vector<std::int64_t>& face)
{
  out.Faces.Clear();
  out.Problem.clear();
  out.ListedDegenerate = 0;
  out.FirstDegenerate = -1;
  for (std::int64_t f = 0; f < in.NumberOfFaces(); ++f)
  {
    const std::int64_t vb = in.FaceOffsets[f], ve = in.FaceOffsets[f + 1];
    if (ve - vb < 3)
    {
      if (out.ListedDegenerate++ == 0)
      {
        out.FirstDegenerate = f;
        out.FirstDegenerateSize = ve - vb;
      }
      continue;
    }
    face.clear();
    for (std::int64_t k = vb; k < ve; ++k)
    {
      const std::int64_t id = in.Vertices[k];
      if (id < 0 || id >= numPoints)
      {
        out.Problem = "names a point id out of range (" + std::to_string(id) + ")";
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
    out.Faces.AddFace(face.data(), static_cast<std::int64_t>(face.size()));
  }
}

// Scratch buffers of one thread, reused from cell to cell so that the
// per-cell work allocates nothing once warm.
struct Scratch
{
  CellBuffer Raw;
  CleanCell Cell;
  std::vector<std::int64_t> Face, Sorted;
  struct Use
  {
    std::int64_t Lo, Hi;
    std::int32_t Face;
    bool Forward;
  };
  std::vector<Use> Uses;
  std::vector<std::int32_t> AdjStart, Stack;
  std::vector<std::pair<std::int32_t, bool>> Adj;
  std::vector<glm::dvec3> Poly;
};

// Checks that cell (already cleaned) is closed, finite and orientable, and
// writes +1 / -1 per face into `sign`: the factor that makes the face's
// listed winding's Newell normal point out of the cell (positive signed
// volume). Unlike "away from the centroid", this is right for non-convex
// cells too. Returns "" or what is wrong.
std::string CheckAndOrient(const CellSource& cells, const CellBuffer& cell, Scratch& sc,
  signed char* sign)
{
  const std::int64_t nf = cell.NumberOfFaces();
  if (nf < 4)
  {
    return "has fewer than 4 faces";
  }
  sc.Uses.clear();
  for (std::int64_t f = 0; f < nf; ++f)
  {
    const std::int64_t vb = cell.FaceOffsets[f], ve = cell.FaceOffsets[f + 1];
    for (std::int64_t k = vb; k < ve; ++k)
    {
      const std::int64_t a = cell.Vertices[k], b = cell.Vertices[k + 1 < ve ? k + 1 : vb];
      const glm::dvec3 p = PointOf(cells, a);
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      {
        return "has a point that is NaN or infinite (point " + std::to_string(a) + ")";
      }
      sc.Uses.push_back({ std::min(a, b), std::max(a, b), static_cast<std::int32_t>(f), a < b });
    }
    sign[f] = 0;
  }
  std::sort(sc.Uses.begin(), sc.Uses.end(), [](const Scratch::Use& x, const Scratch::Use& y)
    { return x.Lo < y.Lo || (x.Lo == y.Lo && (x.Hi < y.Hi || (x.Hi == y.Hi && x.Face < y.Face))); });
  // A closed surface uses every edge exactly twice.
  for (std::size_t k = 0; k < sc.Uses.size();)
  {
    std::size_t run = 1;
    while (k + run < sc.Uses.size() && sc.Uses[k + run].Lo == sc.Uses[k].Lo &&
      sc.Uses[k + run].Hi == sc.Uses[k].Hi)
    {
      ++run;
    }
    if (run != 2)
    {
      return "is not closed (edge " + std::to_string(sc.Uses[k].Lo) + "-" +
        std::to_string(sc.Uses[k].Hi) + " is used by " + std::to_string(run) +
        " of its faces, not 2)";
    }
    k += run;
  }
  // Face adjacency (compressed rows): faces sharing an edge; `flip` when
  // they traverse it in the same direction (one of them must turn round).
  sc.AdjStart.assign(static_cast<std::size_t>(nf + 1), 0);
  for (std::size_t k = 0; k < sc.Uses.size(); k += 2)
  {
    ++sc.AdjStart[sc.Uses[k].Face + 1];
    ++sc.AdjStart[sc.Uses[k + 1].Face + 1];
  }
  std::partial_sum(sc.AdjStart.begin(), sc.AdjStart.end(), sc.AdjStart.begin());
  sc.Adj.resize(sc.Uses.size());
  {
    std::vector<std::int32_t>& fill = sc.Stack; // reused as a cursor per face
    fill.assign(sc.AdjStart.begin(), sc.AdjStart.end() - 1);
    for (std::size_t k = 0; k < sc.Uses.size(); k += 2)
    {
      const Scratch::Use& u = sc.Uses[k];
      const Scratch::Use& w = sc.Uses[k + 1];
      const bool flip = u.Forward == w.Forward;
      sc.Adj[fill[u.Face]++] = { w.Face, flip };
      sc.Adj[fill[w.Face]++] = { u.Face, flip };
    }
  }
  for (std::int64_t start = 0; start < nf; ++start)
  {
    if (sign[start] != 0)
    {
      continue;
    }
    sign[start] = 1;
    sc.Stack.assign(1, static_cast<std::int32_t>(start));
    while (!sc.Stack.empty())
    {
      const std::int32_t f = sc.Stack.back();
      sc.Stack.pop_back();
      for (std::int32_t k = sc.AdjStart[f]; k < sc.AdjStart[f + 1]; ++k)
      {
        const auto [g, flip] = sc.Adj[k];
        const signed char want = static_cast<signed char>(flip ? -sign[f] : sign[f]);
        if (sign[g] == 0)
        {
          sign[g] = want;
          sc.Stack.push_back(g);
        }
        else if (sign[g] != want)
        {
          return "has faces that cannot be oriented consistently (its surface is not orientable)";
        }
      }
    }
  }
  // Outward or inward? The signed volume decides. Relative to the cell's
  // first vertex, for accuracy far from the origin.
  const glm::dvec3 ref = PointOf(cells, cell.Vertices[0]);
  double volume6 = 0.0, thickness = 0.0;
  glm::dvec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
  for (std::int64_t f = 0; f < nf; ++f)
  {
    sc.Poly.clear();
    for (std::int64_t k = cell.FaceOffsets[f]; k < cell.FaceOffsets[f + 1]; ++k)
    {
      sc.Poly.push_back(PointOf(cells, cell.Vertices[k]) - ref);
      lo = glm::min(lo, sc.Poly.back());
      hi = glm::max(hi, sc.Poly.back());
    }
    glm::dvec3 fc(0.0);
    for (const auto& p : sc.Poly)
    {
      fc += p;
    }
    fc /= static_cast<double>(sc.Poly.size());
    const glm::dvec3 n = NewellNormal(sc.Poly.data(), sc.Poly.size());
    volume6 += sign[f] * glm::dot(fc, n);
    // Flatness: the largest distance of a cell vertex from a face plane.
    const double len = glm::length(n);
    if (len > 0.0)
    {
      for (const std::int64_t id : cell.Vertices)
      {
        thickness = std::max(thickness, std::abs(glm::dot(n / len, PointOf(cells, id) - ref - sc.Poly[0])));
      }
    }
  }
  if (thickness <= 1e-9 * glm::length(hi - lo))
  {
    // All vertices in every face plane: a flat cell (zero volume). It has
    // no inside to orient its planes by and contributes nothing to an
    // image; without it rays cross the zero-width gap by the tracer's
    // re-entry logic.
    return "has zero volume (all its vertices lie in one plane)";
  }
  if (volume6 < 0.0)
  {
    for (std::int64_t f = 0; f < nf; ++f)
    {
      sign[f] = static_cast<signed char>(-sign[f]);
    }
  }
  return std::string();
}

// Sorted copy of a face's ids (the face's key, whatever its winding).
void SortedIds(const std::int64_t* ids, std::int64_t n, std::vector<std::int64_t>& out)
{
  out.assign(ids, ids + n);
  std::sort(out.begin(), out.end());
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

// Where two listings of one face (the same vertex set) agree in direction:
// +1 for the same cyclic order, -1 for the reverse.
int WindingAgreement(const std::int64_t* a, const std::int64_t* b, std::int64_t n)
{
  const std::int64_t at = std::find(b, b + n, a[0]) - b;
  return b[(at + 1) % n] == a[1] ? 1 : -1;
}

// Builder-internal bit of Flags during the build (cleared at the end): the
// stored winding's Newell normal points out of the front cell.
constexpr std::uint8_t StoredWindingOutward = 1u << 7;

struct Messages
{
  std::vector<std::string> Lines;
  void Add(const std::string& m)
  {
    if (Lines.size() < MaxMessages)
    {
      Lines.push_back(m);
    }
  }
};

} // namespace

BuildResult BuildFaceLinkedStructure(
  const CellSource& cells, FaceLinkedStructure& s, const std::function<void(double)>& progress)
{
  const auto start = std::chrono::steady_clock::now();
  BuildResult result;
  Statistics& st = result.Stats;
  s = FaceLinkedStructure();
  const std::int64_t numCells = cells.NumberOfCells();
  auto report = [&progress](double f)
  {
    if (progress)
    {
      progress(f);
    }
  };
  auto cellName = [&cells](std::int64_t c) { return "cell " + std::to_string(cells.CellId(c)); };

  // ---- Pass 1: per cell, in parallel. ------------------------------------
  // Per cell: usable, number of (cleaned) faces, a hash of its point set
  // (duplicate cells). Per cleaned face: its orientation sign. Chunks are
  // contiguous and joined in order, so the result is the serial one.
  std::vector<std::uint8_t> usable(static_cast<std::size_t>(numCells), 0);
  std::vector<std::uint32_t> faceCount(static_cast<std::size_t>(numCells), 0);
  std::vector<std::uint32_t> pointSetHash(static_cast<std::size_t>(numCells), 0);
  const int chunks = NumberOfChunks(numCells, 2048);
  struct Chunk
  {
    std::vector<signed char> Signs;
    std::vector<std::uint64_t> Hashes; ///< of each cleaned face's sorted ids
    Messages Warnings;
    std::int64_t Skipped = 0, Degenerate = 0, Refs = 0;
    glm::dvec3 Lo{ std::numeric_limits<double>::max() }, Hi{ -std::numeric_limits<double>::max() };
  };
  std::vector<Chunk> chunk(static_cast<std::size_t>(chunks));
  std::atomic<std::int64_t> done{ 0 };
  ParallelChunks(numCells, chunks,
    [&](int k, std::int64_t begin, std::int64_t end)
    {
      Chunk& out = chunk[static_cast<std::size_t>(k)];
      Scratch sc;
      for (std::int64_t c = begin; c < end; ++c)
      {
        cells.GetCell(c, sc.Raw);
        Clean(sc.Raw, cells.NumberOfPoints, sc.Cell, sc.Face);
        const CellBuffer& cell = sc.Cell.Faces;
        if (sc.Cell.ListedDegenerate > 0)
        {
          out.Degenerate += sc.Cell.ListedDegenerate;
          out.Warnings.Add(cellName(c) + ": face " + std::to_string(sc.Cell.FirstDegenerate) +
            " lists " + std::to_string(sc.Cell.FirstDegenerateSize) +
            " vertices (a polygon needs 3) and was dropped" +
            (sc.Cell.ListedDegenerate > 1
                ? " (" + std::to_string(sc.Cell.ListedDegenerate) + " such faces in this cell)"
                : std::string()));
        }
        const std::size_t at = out.Signs.size();
        out.Signs.resize(at + static_cast<std::size_t>(cell.NumberOfFaces()));
        std::string problem = sc.Cell.Problem;
        if (problem.empty())
        {
          problem = CheckAndOrient(cells, cell, sc, out.Signs.data() + at);
        }
        if (!problem.empty())
        {
          out.Signs.resize(at);
          ++out.Skipped;
          out.Warnings.Add(cellName(c) + " skipped: it " + problem);
          continue;
        }
        usable[c] = 1;
        faceCount[c] = static_cast<std::uint32_t>(cell.NumberOfFaces());
        for (std::int64_t f = 0; f < cell.NumberOfFaces(); ++f)
        {
          const std::int64_t vb = cell.FaceOffsets[f], ve = cell.FaceOffsets[f + 1];
          SortedIds(cell.Vertices.data() + vb, ve - vb, sc.Sorted);
          out.Hashes.push_back(HashIds(sc.Sorted.data(), ve - vb));
        }
        out.Refs += static_cast<std::int64_t>(cell.Vertices.size());
        SortedIds(cell.Vertices.data(), static_cast<std::int64_t>(cell.Vertices.size()), sc.Sorted);
        sc.Sorted.erase(std::unique(sc.Sorted.begin(), sc.Sorted.end()), sc.Sorted.end());
        pointSetHash[c] = static_cast<std::uint32_t>(
          HashIds(sc.Sorted.data(), static_cast<std::int64_t>(sc.Sorted.size())) >> 32);
        for (const std::int64_t id : sc.Sorted)
        {
          out.Lo = glm::min(out.Lo, PointOf(cells, id));
          out.Hi = glm::max(out.Hi, PointOf(cells, id));
        }
        if (k == 0 && ((c - begin) & 0x3FFF) == 0)
        {
          report(0.3 * static_cast<double>(done.load() + (c - begin) * chunks) / std::max<std::int64_t>(numCells, 1));
        }
      }
      done += end - begin;
    });
  std::vector<signed char> signs;
  std::vector<std::uint64_t> faceHash; // indexed like signs
  std::vector<std::int64_t> signStart(static_cast<std::size_t>(numCells) + 1, 0);
  glm::dvec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
  std::int64_t cellFaceRefs = 0;
  {
    std::size_t total = 0;
    for (const Chunk& ch : chunk)
    {
      total += ch.Signs.size();
    }
    signs.reserve(total);
    faceHash.reserve(total);
    for (Chunk& ch : chunk)
    {
      signs.insert(signs.end(), ch.Signs.begin(), ch.Signs.end());
      std::vector<signed char>().swap(ch.Signs);
      faceHash.insert(faceHash.end(), ch.Hashes.begin(), ch.Hashes.end());
      std::vector<std::uint64_t>().swap(ch.Hashes);
      st.SkippedCells += ch.Skipped;
      st.DegenerateFaces += ch.Degenerate;
      cellFaceRefs += ch.Refs;
      for (std::string& w : ch.Warnings.Lines)
      {
        if (result.Warnings.size() < MaxMessages)
        {
          result.Warnings.push_back(std::move(w));
        }
      }
      lo = glm::min(lo, ch.Lo);
      hi = glm::max(hi, ch.Hi);
    }
    for (std::int64_t c = 0; c < numCells; ++c)
    {
      signStart[c + 1] = signStart[c] + faceCount[c];
    }
  }
  if (st.SkippedCells == numCells)
  {
    result.Errors.push_back("no usable 3D cell in the input");
    return result;
  }
  s.Origin = 0.5 * (lo + hi);

  // ---- Pass 2: face matching and the cell loops (sequential). ------------
  const std::int64_t cellFaces = signStart[numCells];
  std::size_t capacity = 1024;
  while (capacity < static_cast<std::size_t>(cellFaces) + static_cast<std::size_t>(cellFaces) / 4)
  {
    capacity *= 2;
  }
  if (cellFaces >= static_cast<std::int64_t>(NoFace) - 1)
  {
    result.Errors.push_back("more than 2^32 - 2 faces: split the grid");
    return result;
  }
  // Open addressing, linear probing: a slot holds a face id and its tag (the
  // hash's upper 32 bits), so that most mismatches are rejected without
  // touching the face's records. The slot lookups are the build's cache
  // misses (a random slot per cell face: 87% of this pass at 1M cells), so
  // the slots of the cells a few ahead are prefetched; their hashes come
  // from pass 1.
  constexpr std::uint64_t EmptySlot = ~0ull;
  std::vector<std::uint64_t> table;
  table.reserve(capacity);
  AdviseHugePages(table.data(), capacity * sizeof(std::uint64_t));
  table.assign(capacity, EmptySlot);
  const std::size_t mask = capacity - 1;
  const std::size_t expectedFaces = static_cast<std::size_t>(cellFaces / 2 + cellFaces / 8 + 16);
  s.FrontLink.reserve(expectedFaces);
  s.BackLink.reserve(expectedFaces);
  s.Flags.reserve(expectedFaces);
  s.FrontCell.reserve(expectedFaces);
  s.BackCell.reserve(expectedFaces);
  s.VertexOffsets.reserve(expectedFaces + 1);
  // Interior faces are named twice: about half the references are stored.
  s.VertexIds.reserve(static_cast<std::size_t>(cellFaceRefs / 2 + cellFaceRefs / 8 + 64));
  s.VertexOffsets.push_back(0);
  std::vector<FaceId> first(static_cast<std::size_t>(numCells), NoFace);
  std::vector<Side> firstSide(static_cast<std::size_t>(numCells), Side::Front);
  Scratch sc;
  std::vector<std::int64_t> stored, otherSorted;
  std::vector<FaceId> found;
  auto sameSet = [&](FaceId f, const std::vector<std::int64_t>& sorted)
  {
    const std::int64_t b = s.VertexOffsets[f], e = s.VertexOffsets[f + 1];
    if (e - b != static_cast<std::int64_t>(sorted.size()))
    {
      return false;
    }
    SortedIds(s.VertexIds.data() + b, e - b, stored);
    return stored == sorted;
  };
  auto lookup = [&](std::uint64_t hash, const std::vector<std::int64_t>& sorted)
  {
    const std::uint64_t tag = hash >> 32;
    for (std::size_t slot = hash & mask;; slot = (slot + 1) & mask)
    {
      const std::uint64_t entry = table[slot];
      if (entry == EmptySlot)
      {
        return NoFace;
      }
      const FaceId f = static_cast<FaceId>(entry & 0xFFFFFFFFu);
      if ((entry >> 32) == tag && sameSet(f, sorted))
      {
        return f;
      }
    }
  };
  auto insert = [&](std::uint64_t hash, FaceId face)
  {
    std::size_t slot = hash & mask;
    while (table[slot] != EmptySlot)
    {
      slot = (slot + 1) & mask;
    }
    table[slot] = (hash >> 32) << 32 | face;
  };
  constexpr std::int64_t PrefetchAhead = 8; // cells
  auto prefetch = [&](std::int64_t c)
  {
    if (c < numCells)
    {
      for (std::int64_t i = signStart[c]; i < signStart[c + 1]; ++i)
      {
        Prefetch(&table[faceHash[static_cast<std::size_t>(i)] & mask]);
      }
    }
  };
  // The point set of cell c, sorted and unique (duplicate-cell check).
  auto pointSet = [&](std::int64_t c, std::vector<std::int64_t>& out)
  {
    cells.GetCell(c, sc.Raw);
    Clean(sc.Raw, cells.NumberOfPoints, sc.Cell, sc.Face);
    SortedIds(sc.Cell.Faces.Vertices.data(), static_cast<std::int64_t>(sc.Cell.Faces.Vertices.size()), out);
    out.erase(std::unique(out.begin(), out.end()), out.end());
  };
  CleanCell cellNow;
  std::vector<std::int64_t> cellPoints;
  for (std::int64_t c = 0; c < PrefetchAhead; ++c)
  {
    prefetch(c);
  }
  for (std::int64_t c = 0; c < numCells; ++c)
  {
    if ((c & 0xFFFF) == 0)
    {
      report(0.3 + 0.4 * static_cast<double>(c) / static_cast<double>(numCells));
    }
    prefetch(c + PrefetchAhead);
    if (!usable[c])
    {
      continue;
    }
    cells.GetCell(c, sc.Raw);
    Clean(sc.Raw, cells.NumberOfPoints, cellNow, sc.Face);
    const CellBuffer& cell = cellNow.Faces;
    const std::int64_t nf = cell.NumberOfFaces();
    // Look every face up before linking any, so that a cell refused here
    // leaves no trace in the structure.
    found.assign(static_cast<std::size_t>(nf), NoFace);
    const std::uint64_t* hashes = faceHash.data() + signStart[c]; // from pass 1
    std::string refusal;
    for (std::int64_t f = 0; f < nf && refusal.empty(); ++f)
    {
      const std::int64_t vb = cell.FaceOffsets[f], ve = cell.FaceOffsets[f + 1];
      SortedIds(cell.Vertices.data() + vb, ve - vb, sc.Sorted);
      const FaceId face = lookup(hashes[f], sc.Sorted);
      found[f] = face;
      if (face == NoFace)
      {
        continue;
      }
      const std::int64_t owner = s.FrontCell[face];
      // A duplicate of an earlier cell shares every face with it, its first
      // one included: compare with the cells of that face (point-set hash
      // first, then the point sets).
      for (const std::int64_t other : { owner, s.BackCell[face] })
      {
        if (f != 0 || other == NoCell || pointSetHash[other] != pointSetHash[c] ||
          faceCount[other] != faceCount[c])
        {
          continue;
        }
        SortedIds(cell.Vertices.data(), static_cast<std::int64_t>(cell.Vertices.size()), cellPoints);
        cellPoints.erase(std::unique(cellPoints.begin(), cellPoints.end()), cellPoints.end());
        pointSet(other, otherSorted);
        if (otherSorted == cellPoints)
        {
          ++st.DuplicateCells;
          refusal = "duplicates " + cellName(other) + " (the same " +
            std::to_string(cellPoints.size()) + " points and " + std::to_string(nf) + " faces)";
          break;
        }
      }
      if (!refusal.empty())
      {
        break;
      }
      if (s.BackCell[face] != NoCell)
      {
        ++st.NonManifoldFaces;
        std::ostringstream msg;
        msg << "names face " << face << " (points";
        for (std::int64_t k = vb; k < ve; ++k)
        {
          msg << ' ' << cell.Vertices[k];
        }
        msg << ") that " << cellName(owner) << " and " << cellName(s.BackCell[face])
            << " already share (non-manifold input: a face has at most two cells)";
        refusal = msg.str();
      }
    }
    if (!refusal.empty())
    {
      usable[c] = 0;
      ++st.SkippedCells;
      if (result.Warnings.size() < MaxMessages)
      {
        result.Warnings.push_back(cellName(c) + " skipped: it " + refusal);
      }
      continue;
    }
    const signed char* sign = signs.data() + signStart[c];
    for (std::int64_t f = 0; f < nf; ++f)
    {
      const std::int64_t vb = cell.FaceOffsets[f], ve = cell.FaceOffsets[f + 1];
      FaceId face = found[f];
      if (face == NoFace)
      {
        // The paper's ADDFACE for the first cell naming this face: the face
        // faces that cell (the one with the lower index, as in section 4.2).
        face = static_cast<FaceId>(s.FrontLink.size());
        insert(hashes[f], face);
        s.FrontLink.push_back(NoFace);
        s.BackLink.push_back(NoFace);
        s.Flags.push_back(sign[f] > 0 ? StoredWindingOutward : 0);
        s.VertexIds.insert(s.VertexIds.end(), cell.Vertices.begin() + vb, cell.Vertices.begin() + ve);
        s.VertexOffsets.push_back(static_cast<std::int64_t>(s.VertexIds.size()));
        s.FrontCell.push_back(c); // the cell's index for now; the caller's id at the end
        s.BackCell.push_back(NoCell);
        AddFaceToCellList(s, face, c, Side::Front, first, firstSide);
        continue;
      }
      s.BackCell[face] = c;
      AddFaceToCellList(s, face, c, Side::Back, first, firstSide);
      // The two cells' outward normals must be opposite; else they lie on
      // the same side of the face (overlapping or folded cells). Decided on
      // the windings alone, no arithmetic.
      const std::int64_t b = s.VertexOffsets[face];
      const int frontOut = (s.Flags[face] & StoredWindingOutward) ? 1 : -1;
      if (frontOut * sign[f] * WindingAgreement(s.VertexIds.data() + b, cell.Vertices.data() + vb, ve - vb) > 0)
      {
        ++st.OverlappingFaces;
        if (result.Warnings.size() < MaxMessages)
        {
          result.Warnings.push_back(cellName(s.FrontCell[face]) + " and " + cellName(c) +
            " lie on the same side of their shared face " + std::to_string(face) +
            " (overlapping or folded cells)");
        }
      }
    }
  }
  std::vector<std::uint64_t>().swap(table);
  std::vector<std::uint64_t>().swap(faceHash);
  std::vector<signed char>().swap(signs);
  std::vector<std::int64_t>().swap(signStart);
  std::vector<std::uint32_t>().swap(pointSetHash);
  const std::size_t numFaces = s.FrontLink.size();
  report(0.7);

  // ---- Pass 3: planes and face statistics, per face, in parallel. --------
  s.Planes.resize(numFaces);
  const int faceChunks = NumberOfChunks(static_cast<std::int64_t>(numFaces));
  struct FaceStats
  {
    std::int64_t Boundary = 0, MaxVertices = 0, Fanned = 0;
    double MaxNonPlanarity = 0.0;
  };
  std::vector<FaceStats> faceStats(static_cast<std::size_t>(faceChunks));
  ParallelChunks(static_cast<std::int64_t>(numFaces), faceChunks,
    [&](int k, std::int64_t begin, std::int64_t end)
    {
      FaceStats& fs = faceStats[static_cast<std::size_t>(k)];
      std::vector<glm::dvec3> poly;
      for (std::int64_t f = begin; f < end; ++f)
      {
        const std::int64_t vb = s.VertexOffsets[f], ve = s.VertexOffsets[f + 1];
        poly.clear();
        double magnitude = 0.0; // largest input coordinate of the face
        for (std::int64_t i = vb; i < ve; ++i)
        {
          const glm::dvec3 p = PointOf(cells, s.VertexIds[i]);
          magnitude = std::max({ magnitude, std::abs(p.x), std::abs(p.y), std::abs(p.z) });
          poly.push_back(p - s.Origin);
        }
        glm::dvec3 normal = NewellNormal(poly.data(), poly.size());
        const double len = glm::length(normal);
        glm::dvec3 fc(0.0);
        for (const auto& p : poly)
        {
          fc += p;
        }
        fc /= static_cast<double>(poly.size());
        normal = len > 0.0 ? normal / len : glm::dvec3(0.0);
        // Towards the front cell: against that cell's outward normal. The
        // stored winding then runs along the normal exactly when it was not
        // the outward one.
        const bool outward = (s.Flags[f] & StoredWindingOutward) != 0;
        if (outward)
        {
          normal = -normal;
        }
        std::uint8_t flags = static_cast<std::uint8_t>(s.Flags[f] & ~StoredWindingOutward);
        flags |= outward ? 0 : WindingAlongNormal;
        s.Planes[f] = glm::dvec4(normal, glm::dot(normal, fc));
        fs.Boundary += s.BackLink[f] == NoFace ? 1 : 0;
        fs.MaxVertices = std::max(fs.MaxVertices, ve - vb);
        const double diameter = PolygonDiameter(poly.data(), poly.size());
        double warp = 0.0;
        if (diameter > 0.0)
        {
          for (const auto& p : poly)
          {
            warp = std::max(warp, std::abs(glm::dot(normal, p) - s.Planes[f].w) / diameter);
          }
        }
        fs.MaxNonPlanarity = std::max(fs.MaxNonPlanarity, warp);
        // Warped faces are crossed as fans (FaceLinkedConstants.h says why);
        // a warp that the rounding of the input coordinates explains is none.
        const double rounding =
          diameter > 0.0 ? FanRoundingUlps * std::numeric_limits<double>::epsilon() * magnitude / diameter : 0.0;
        if (warp > std::max(FanNonPlanarity, rounding))
        {
          flags |= Fanned;
          ++fs.Fanned;
        }
        s.Flags[f] = flags;
      }
    });
  st.Faces = static_cast<std::int64_t>(numFaces);
  for (const FaceStats& fs : faceStats)
  {
    st.BoundaryFaces += fs.Boundary;
    st.FannedFaces += fs.Fanned;
    st.MaxVerticesPerFace = std::max(st.MaxVerticesPerFace, fs.MaxVertices);
    st.MaxFaceNonPlanarity = std::max(st.MaxFaceNonPlanarity, fs.MaxNonPlanarity);
  }
  report(0.8);

  // ---- Pass 4: convexity and a check of every loop, per cell. ------------
  // Convexity: every vertex of a cell lies on the inner side of each of the
  // cell's face planes, up to what the face's own non-planarity explains (a
  // warped quad has vertices on both sides of its best-fit plane; that is
  // non-planarity, not non-convexity). The loop check: the loop closes after
  // exactly the cell's faces, every face on it belongs to the cell, and the
  // planes face into it (positive volume from the planes).
  std::vector<std::uint8_t> nonConvex(static_cast<std::size_t>(numCells), 0);
  struct CellStats
  {
    std::int64_t MinFaces = std::numeric_limits<std::int64_t>::max(), MaxFaces = 0, FaceRefs = 0;
    std::int64_t Cells = 0, NonConvex = 0;
    Messages Errors;
  };
  std::vector<CellStats> cellStats(static_cast<std::size_t>(chunks));
  ParallelChunks(numCells, chunks,
    [&](int k, std::int64_t begin, std::int64_t end)
    {
      CellStats& cs = cellStats[static_cast<std::size_t>(k)];
      std::vector<std::int64_t> vertices;
      std::vector<glm::dvec3> poly;
      for (std::int64_t c = begin; c < end; ++c)
      {
        if (!usable[c])
        {
          continue;
        }
        const std::int64_t nf = faceCount[c];
        ++cs.Cells;
        cs.MinFaces = std::min(cs.MinFaces, nf);
        cs.MaxFaces = std::max(cs.MaxFaces, nf);
        cs.FaceRefs += nf;
        // The cell's vertices and centre (of the face centroids), from its loop.
        vertices.clear();
        glm::dvec3 centre(0.0);
        FaceId f = first[c];
        Side side = firstSide[c];
        std::int64_t visited = 0;
        bool member = true;
        do
        {
          if (s.Cell(f, side) != c)
          {
            cs.Errors.Add("the loop of " + cellName(c) + " reaches face " + std::to_string(f) +
              ", which does not belong to it on that side");
            member = false;
            break;
          }
          glm::dvec3 fc(0.0);
          for (std::int64_t i = s.VertexOffsets[f]; i < s.VertexOffsets[f + 1]; ++i)
          {
            vertices.push_back(s.VertexIds[i]);
            fc += PointOf(cells, s.VertexIds[i]) - s.Origin;
          }
          centre += fc / static_cast<double>(s.VertexOffsets[f + 1] - s.VertexOffsets[f]);
          s.Next(f, side);
        } while (!(f == first[c] && side == firstSide[c]) && ++visited < nf + 1);
        if (!member)
        {
          continue;
        }
        if (visited + 1 != nf)
        {
          cs.Errors.Add("the loop of " + cellName(c) + " visits " + std::to_string(visited + 1) +
            " faces, the cell has " + std::to_string(nf));
          continue;
        }
        centre /= static_cast<double>(nf);
        std::sort(vertices.begin(), vertices.end());
        vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
        double diameter = 0.0;
        for (const std::int64_t id : vertices)
        {
          diameter = std::max(diameter, glm::length(PointOf(cells, id) - s.Origin - centre));
        }
        const double tol = 2e-6 * diameter;
        double volume6 = 0.0;
        f = first[c];
        side = firstSide[c];
        for (std::int64_t i = 0; i < nf; ++i, s.Next(f, side))
        {
          const glm::dvec4 pl = s.PlaneTowards(f, side);
          const glm::dvec3 n(pl);
          poly.clear();
          for (std::int64_t j = s.VertexOffsets[f]; j < s.VertexOffsets[f + 1]; ++j)
          {
            poly.push_back(PointOf(cells, s.VertexIds[j]) - s.Origin);
          }
          double warp = 0.0;
          for (const auto& p : poly)
          {
            warp = std::max(warp, std::abs(glm::dot(n, p) - pl.w));
          }
          volume6 += glm::length(NewellNormal(poly.data(), poly.size())) * (glm::dot(n, centre) - pl.w);
          for (std::size_t j = 0; j < vertices.size() && !nonConvex[c]; ++j)
          {
            if (glm::dot(n, PointOf(cells, vertices[j]) - s.Origin) - pl.w < -(tol + 2.0 * warp))
            {
              nonConvex[c] = 1;
            }
          }
        }
        cs.NonConvex += nonConvex[c];
        if (!(volume6 > 0.0))
        {
          cs.Errors.Add("the planes of " + cellName(c) + " face out of it (volume <= 0)");
        }
      }
    });
  std::int64_t faceRefs = 0;
  st.MinFacesPerCell = std::numeric_limits<std::int64_t>::max();
  for (CellStats& cs : cellStats)
  {
    st.Cells += cs.Cells;
    st.MinFacesPerCell = std::min(st.MinFacesPerCell, cs.MinFaces);
    st.MaxFacesPerCell = std::max(st.MaxFacesPerCell, cs.MaxFaces);
    st.NonConvexCells += cs.NonConvex;
    faceRefs += cs.FaceRefs;
    for (std::string& e : cs.Errors.Lines)
    {
      if (result.Errors.size() < MaxMessages)
      {
        result.Errors.push_back("validation failed: " + std::move(e));
      }
    }
  }
  st.AverageFacesPerCell = st.Cells ? static_cast<double>(faceRefs) / static_cast<double>(st.Cells) : 0.0;
  // Flag the faces of non-convex cells (few): sequential, since two cells
  // of one face may lie in different chunks.
  for (std::int64_t c = 0; c < numCells; ++c)
  {
    if (!nonConvex[c])
    {
      continue;
    }
    FaceId f = first[c];
    Side side = firstSide[c];
    for (std::uint32_t i = 0; i < faceCount[c]; ++i, s.Next(f, side))
    {
      s.Flags[f] |= side == Side::Front ? FrontCellNonConvex : BackCellNonConvex;
    }
  }
  // Cell indices -> the caller's ids.
  ParallelChunks(static_cast<std::int64_t>(numFaces), faceChunks,
    [&](int, std::int64_t begin, std::int64_t end)
    {
      for (std::int64_t f = begin; f < end; ++f)
      {
        s.FrontCell[f] = cells.CellId(s.FrontCell[f]);
        s.BackCell[f] = s.BackCell[f] == NoCell ? NoCell : cells.CellId(s.BackCell[f]);
      }
    });

  const double topologyBytes = static_cast<double>(
    s.Planes.size() * sizeof(glm::dvec4) + s.FrontLink.size() * sizeof(FaceId) +
    s.BackLink.size() * sizeof(FaceId) + s.Flags.size() * sizeof(std::uint8_t) +
    s.VertexOffsets.size() * sizeof(std::int64_t) + s.VertexIds.size() * sizeof(std::int64_t));
  st.BytesPerFace = st.Faces ? topologyBytes / static_cast<double>(st.Faces) : 0.0;
  st.BuildSeconds =
    std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  report(1.0);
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
  // (cell, face, side) for every side of every face, sorted by cell: each
  // cell's faces counted from the attribution arrays, no map per cell.
  struct Side3
  {
    std::int64_t Cell;
    FaceId Face;
    Side S;
  };
  std::vector<Side3> sides;
  sides.reserve(2 * nf);
  std::vector<double> twiceArea(nf);
  std::vector<glm::dvec3> centroid(nf), poly;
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
    poly.clear();
    glm::dvec3 fc(0.0);
    for (std::int64_t k = s.VertexOffsets[f]; k < s.VertexOffsets[f + 1]; ++k)
    {
      const std::int64_t id = s.VertexIds[k];
      poly.push_back(glm::dvec3(points[3 * id], points[3 * id + 1], points[3 * id + 2]) - s.Origin);
      fc += poly.back();
    }
    centroid[f] = fc / static_cast<double>(std::max<std::size_t>(1, poly.size()));
    twiceArea[f] = glm::length(NewellNormal(poly.data(), poly.size()));
    sides.push_back({ s.FrontCell[f], f, Side::Front });
    if (s.BackCell[f] != NoCell)
    {
      sides.push_back({ s.BackCell[f], f, Side::Back });
    }
  }
  std::sort(sides.begin(), sides.end(),
    [](const Side3& a, const Side3& b) { return a.Cell < b.Cell || (a.Cell == b.Cell && a.Face < b.Face); });
  for (std::size_t i = 0; i < sides.size();)
  {
    std::size_t j = i;
    glm::dvec3 centre(0.0);
    while (j < sides.size() && sides[j].Cell == sides[i].Cell)
    {
      centre += centroid[sides[j].Face];
      ++j;
    }
    const std::int64_t cell = sides[i].Cell;
    const std::int64_t expected = static_cast<std::int64_t>(j - i);
    centre /= static_cast<double>(expected);
    FaceId f = sides[i].Face;
    Side side = sides[i].S;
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
    } while (!(f == sides[i].Face && side == sides[i].S) && visited <= expected);
    if (visited != expected)
    {
      return "the loop of cell " + std::to_string(cell) + " visits " + std::to_string(visited) +
        " faces, the cell has " + std::to_string(expected);
    }
    if (!(volume6 > 0.0))
    {
      return "the planes of cell " + std::to_string(cell) + " face out of it (volume <= 0)";
    }
    i = j;
  }
  return std::string();
}

} // namespace facelinked
