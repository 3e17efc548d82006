"""The scale benchmark's meshes (benchmarks/scale.py): the numpy-built
hexahedral block is the block a per-cell construction gives, its slabs
tile it, its .pvtu reads back as it, and the builder's memory stays below
the bound of issue 12 on a block large enough to measure."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from vtkmodules.util.numpy_support import vtk_to_numpy

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(HERE)), "benchmarks"))

import facelinked  # noqa: E402
import scale  # noqa: E402


def cell_corners(grid):
    """Each cell's 8 corner coordinates, rounded, as sorted rows."""
    pts = vtk_to_numpy(grid.GetPoints().GetData())
    conn = vtk_to_numpy(grid.GetCells().GetConnectivityArray()).reshape(-1, 8)
    corners = np.round(pts[conn], 9).reshape(len(conn), -1)
    return corners[np.lexsort(corners.T[::-1])]


def test_block_is_the_lattice_of_hexahedra():
    n = 5
    grid = scale.hex_block(n)
    assert grid.GetNumberOfCells() == n ** 3 and grid.GetNumberOfPoints() == (n + 1) ** 3
    assert set(vtk_to_numpy(grid.GetCellTypesArray())) == {12}  # VTK_HEXAHEDRON
    pts = vtk_to_numpy(grid.GetPoints().GetData())
    # Cell (i, j, k) spans its lattice cube: corner 0 within 0.2 of (i, j, k)
    # and corner 6 within 0.2 of (i+1, j+1, k+1), x fastest.
    conn = vtk_to_numpy(grid.GetCells().GetConnectivityArray()).reshape(-1, 8)
    k, j, i = np.meshgrid(np.arange(n), np.arange(n), np.arange(n), indexing="ij")
    ijk = np.column_stack([i.ravel(), j.ravel(), k.ravel()]).astype(float)
    assert np.abs(pts[conn[:, 0]] - ijk).max() <= 0.2 + 1e-12
    assert np.abs(pts[conn[:, 6]] - (ijk + 1)).max() <= 0.2 + 1e-12
    # The boundary is the flat box, the interior moved.
    on_box = np.any((pts == 0) | (pts == n), axis=1)
    assert np.all(np.any(np.isclose(pts[on_box], 0) | np.isclose(pts[on_box], n), axis=1))
    assert np.abs(pts[~on_box] - np.round(pts[~on_box])).max() > 0.1
    wave = vtk_to_numpy(grid.GetPointData().GetArray("wave"))
    assert wave.dtype == np.float32 and len(wave) == grid.GetNumberOfPoints()


def test_block_builds_with_the_counts_of_a_lattice():
    n = 6
    f = facelinked.vtkFaceLinkedGrid()
    f.SetInputData(scale.hex_block(n))
    f.Update()
    assert f.GetBuildSucceeded(), f.GetLastError()
    assert f.GetNumberOfFaces() == 3 * n * n * (n + 1)
    assert f.GetNumberOfBoundaryFaces() == 6 * n * n
    assert f.GetNumberOfSkippedCells() == 0 and f.GetNumberOfNonManifoldFaces() == 0
    assert f.GetMaximumFaceNonPlanarity() > 0.01  # warped faces, the point of the block


def test_the_block_written_for_pvbatch_reads_back(tmp_path):
    n = 7
    whole = cell_corners(scale.hex_block(n))
    grid = facelinked.read_mesh(scale.write_block(n, str(tmp_path)))
    assert grid.GetNumberOfCells() == n ** 3
    assert np.array_equal(cell_corners(grid), whole)
    wave = vtk_to_numpy(grid.GetPointData().GetArray("wave"))
    assert np.array_equal(wave, vtk_to_numpy(scale.hex_block(n).GetPointData().GetArray("wave")))


def test_build_peak_memory_stays_within_grid_plus_twice_the_structure():
    """Issue 12's bound, on the 1M-cell block in a fresh process: the build
    adds at most twice the finished structure to the resident memory the
    process had with the grid in it. The structure counted as the filter
    stores it: the topology (81 bytes per face here) and the front and back
    cell ids (16). Measured 0.53 GB added for 3.03M faces (bound 0.59);
    before Store freed the core's vectors as it went, 0.67 GB."""
    proc = subprocess.run([sys.executable, os.path.join(os.path.dirname(scale.__file__), "scale.py"),
                           "--worker", "hex1m", "--size", "32", "--frames", "1"],
                          capture_output=True, text=True, timeout=900)
    rows = [json.loads(line[4:]) for line in proc.stdout.splitlines() if line.startswith("ROW ")]
    assert proc.returncode == 0 and rows, proc.stderr[-2000:]
    row = rows[0]
    assert "error" not in row, row
    structure = row["faces"] * (row["cpu_bytes_per_face"] + 16)
    assert row["build_extra_gb"] * 1e9 <= 2 * structure, row
    assert row["incomplete"] == 0
    # The GPU layout for hexahedra with point data (FaceLinkedGPULayout.h):
    # 24 bytes of plane and links, 8 of 16-bit ids, no offsets, a third of a
    # point (16 bytes) and the BVH: 37.9 measured, at most 40 asked for.
    assert row["vertex_id_bits"] == 16 and row["implicit_offsets"] == "yes", row
    assert 37.0 <= row["gpu_bytes_per_face"] <= 40.0, row
