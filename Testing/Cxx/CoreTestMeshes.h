// CoreTestMeshes.h: small meshes built directly as facelinked::CellFaces
// for the core tests (no VTK).
#ifndef CoreTestMeshes_h
#define CoreTestMeshes_h

#include "FaceLinkedStructure.h"
#include "TestCheck.h"

#include <cstdint>
#include <vector>


/// A block of nx*ny*nz hexahedra (unit cubes scaled by h, shifted by origin),
/// given as six quads per cell.
struct HexBlock
{
  int NX, NY, NZ;
  std::vector<double> Points;
  facelinked::CellFaces Cells;

  HexBlock(int nx, int ny, int nz, double h = 1.0, double ox = 0, double oy = 0, double oz = 0)
    : NX(nx)
    , NY(ny)
    , NZ(nz)
  {
    for (int k = 0; k <= nz; ++k)
      for (int j = 0; j <= ny; ++j)
        for (int i = 0; i <= nx; ++i)
        {
          Points.push_back(ox + h * i);
          Points.push_back(oy + h * j);
          Points.push_back(oz + h * k);
        }
    BuildCells({});
  }
  /// Renumbers the points: lattice point i becomes point perm[i] (its
  /// coordinates move with it), and the cells are built again.
  void RenumberPoints(const std::vector<std::int64_t>& perm)
  {
    std::vector<double> moved(Points.size());
    for (std::size_t i = 0; i < perm.size(); ++i)
    {
      for (int c = 0; c < 3; ++c)
      {
        moved[3 * static_cast<std::size_t>(perm[i]) + c] = Points[3 * i + c];
      }
    }
    Points.swap(moved);
    BuildCells(perm);
  }
  void BuildCells(const std::vector<std::int64_t>& perm)
  {
    Cells.Clear();
    Cells.Points = Points.data();
    Cells.NumberOfPoints = static_cast<std::int64_t>(Points.size() / 3);
    auto id = [&](int i, int j, int k)
    { return perm.empty() ? Id(i, j, k) : perm[static_cast<std::size_t>(Id(i, j, k))]; };
    for (int k = 0; k < NZ; ++k)
      for (int j = 0; j < NY; ++j)
        for (int i = 0; i < NX; ++i)
        {
          const std::int64_t p[8] = { id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k),
            id(i, j + 1, k), id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1),
            id(i, j + 1, k + 1) };
          const int faces[6][4] = { { 0, 3, 2, 1 }, { 4, 5, 6, 7 }, { 0, 1, 5, 4 },
            { 2, 3, 7, 6 }, { 0, 4, 7, 3 }, { 1, 2, 6, 5 } };
          Cells.BeginCell(CellId(i, j, k));
          for (const auto& f : faces)
          {
            const std::int64_t q[4] = { p[f[0]], p[f[1]], p[f[2]], p[f[3]] };
            Cells.AddFace(q, 4);
          }
          Cells.EndCell();
        }
  }
  std::int64_t Id(int i, int j, int k) const { return i + (nxp()) * (j + (NY + 1) * k); }
  std::int64_t CellId(int i, int j, int k) const { return i + NX * (j + NY * k); }
  int nxp() const { return NX + 1; }
};

#endif
