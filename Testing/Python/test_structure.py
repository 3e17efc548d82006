"""vtkFaceLinkedGrid: the structure for every supported cell type, generated
polyhedral meshes, a real OpenFOAM mesh, the field-data layout, the .vtu
round trip, progress, and bad input."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkCommand
from vtkmodules.vtkCommonDataModel import (
    VTK_HEXAGONAL_PRISM,
    VTK_HEXAHEDRON,
    VTK_PENTAGONAL_PRISM,
    VTK_PIXEL,
    VTK_POLYHEDRON,
    VTK_PYRAMID,
    VTK_TETRA,
    VTK_VOXEL,
    VTK_WEDGE,
)
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridWriter

import facelinked
import facelinked_meshes as M
from fltest import SurfaceChords, build, trace, tracer_for
from facelinked import scene

FACES_OF = {
    VTK_TETRA: 4,
    VTK_HEXAHEDRON: 6,
    VTK_VOXEL: 6,
    VTK_WEDGE: 5,
    VTK_PYRAMID: 5,
    VTK_PENTAGONAL_PRISM: 7,
    VTK_HEXAGONAL_PRISM: 8,
    VTK_POLYHEDRON: 12,  # the dodecahedron
}


def arrays(grid):
    fd = grid.GetFieldData()
    get = lambda name: vtk_to_numpy(fd.GetAbstractArray(name))  # noqa: E731
    return {
        "planes": get("FaceLinked.Planes"),
        "links": get("FaceLinked.Links"),
        "flags": get("FaceLinked.Flags"),
        "offsets": get("FaceLinked.VertexOffsets"),
        "ids": get("FaceLinked.VertexIds"),
        "cells": get("FaceLinked.Cells"),
        "origin": get("FaceLinked.Origin").reshape(3),
    }


def loops_visit_their_cells(a):
    """Walks figure 4's TRAVERSEFACES from every face side: each loop must
    close and visit exactly the faces whose Cells entry names that cell."""
    none = 0xFFFFFFFF
    links, flags, cells = a["links"], a["flags"], a["cells"]
    expected = {}
    for f, (front, back) in enumerate(cells):
        expected.setdefault(int(front), set()).add(f)
        if back >= 0:
            expected.setdefault(int(back), set()).add(f)
    for f in range(len(links)):
        for side in (0, 1):  # 0 = front, 1 = back
            cell = cells[f][side]
            if cell < 0:
                assert links[f][1] == none
                continue
            visited, face, s = set(), f, side
            for _ in range(len(expected[cell]) + 1):
                assert cells[face][s] == cell
                visited.add(face)
                nxt = links[face][s]
                s = 0 if flags[face] & (1 << s) else 1  # bit 0 phi, bit 1 beta
                face = int(nxt)
                if face == f and s == side:
                    break
            else:
                raise AssertionError(f"loop of cell {cell} from face {f} does not close")
            assert visited == expected[cell]


def _cyclic(ids):
    """A polygon's vertex cycle up to rotation and reversal."""
    ids = [int(i) for i in ids]
    forms = []
    for seq in (ids, ids[::-1]):
        forms += [tuple(seq[k:] + seq[:k]) for k in range(len(seq))]
    return min(forms)


def faces_match_vtk(grid, a):
    """Each cell's faces in the structure (by their Cells entries, which
    loops_visit_their_cells ties to the link loops) are the faces VTK's own
    cell classes give (vtkCell::GetFace), vertex cycle for vertex cycle up to
    rotation and reversal: the structure's polygons checked against VTK's
    model of the cell, not against the builder's."""
    offsets, ids, cells = a["offsets"], a["ids"], a["cells"]
    ours = {}
    for f, (front, back) in enumerate(cells):
        poly = _cyclic(ids[offsets[f]:offsets[f + 1]])
        for c in (front, back):
            if c >= 0:
                ours.setdefault(int(c), []).append(poly)
    def cycle(face):
        ids = [face.GetPointId(k) for k in range(face.GetNumberOfPoints())]
        # A voxel's faces are vtkPixels, whose points are in lattice order
        # (0, 1, 2, 3 = (0,0), (1,0), (0,1), (1,1)), not around the polygon.
        return [ids[0], ids[1], ids[3], ids[2]] if face.GetCellType() == VTK_PIXEL else ids

    for c in range(grid.GetNumberOfCells()):
        cell = grid.GetCell(c)
        theirs = sorted(_cyclic(cycle(cell.GetFace(i))) for i in range(cell.GetNumberOfFaces()))
        assert sorted(ours.get(c, [])) == theirs, f"cell {c}: faces differ from VTK's"


def centroid_side(grid, a):
    """Signed distance of each face's front cell centroid to the face plane."""
    pts = vtk_to_numpy(grid.GetPoints().GetData()).astype(float) - a["origin"]
    out = []
    for f, plane in enumerate(a["planes"]):
        cell = grid.GetCell(int(a["cells"][f][0]))
        ids = [cell.GetPointId(k) for k in range(cell.GetNumberOfPoints())]
        c = pts[ids].mean(axis=0)
        out.append(plane[:3] @ c - plane[3])
    return np.array(out)


@pytest.mark.parametrize("cell_type", sorted(FACES_OF))
def test_single_cell(cell_type):
    grid = M.single_cell(cell_type)
    f, msgs = build(grid)
    assert f.GetBuildSucceeded(), msgs.errors
    n = FACES_OF[cell_type]
    assert f.GetNumberOfCells() == 1
    assert f.GetNumberOfFaces() == n
    assert f.GetNumberOfBoundaryFaces() == n
    assert f.GetMinimumFacesPerCell() == n == f.GetMaximumFacesPerCell()
    assert f.GetNumberOfNonConvexCells() == 0
    assert f.GetMaximumFaceNonPlanarity() < 1e-9
    out = f.GetOutput()
    a = arrays(out)
    assert np.all(a["links"][:, 1] == 0xFFFFFFFF)  # boundary faces: no back link
    assert np.allclose(np.linalg.norm(a["planes"][:, :3], axis=1), 1.0)
    assert np.all(centroid_side(out, a) > 0)  # planes face their cell
    loops_visit_their_cells(a)
    faces_match_vtk(grid, a)
    # A ray through the cell's vertex mean along x crosses exactly this
    # cell, and its length matches the cell's extent along that line (convex
    # cell), as the brute-force intersection of VTK's triangulated boundary
    # gives it. (The bounding box's centre can lie on the boundary: a
    # tetrahedron's does.)
    tr = tracer_for(out)
    b = out.GetBounds()
    c = np.array([grid.GetPoint(i) for i in range(grid.GetNumberOfPoints())]).mean(axis=0)
    origin = [b[0] - 1, c[1], c[2]]
    n_seg, ids, segs = trace(tr, origin, [1, 0, 0])
    assert n_seg == 1 and ids[0] == 0 and segs[0, 1] > segs[0, 0]
    exact = SurfaceChords(out).chord(np.array(origin), np.array([1.0, 0.0, 0.0]))
    assert exact is not None and abs((segs[0, 1] - segs[0, 0]) - exact) < 1e-12 * (b[1] - b[0]), \
        (segs[0], exact)


def test_repeated_vertices_collapse_a_hexahedron_into_a_wedge():
    """Wedges written as VTK_HEXAHEDRON with repeated point ids (as some
    exporters write prisms): the builder collapses the repeated vertices,
    drops the face that shrinks to an edge without a word, and the cells
    trace as the same mesh written as VTK_WEDGE, whose boundary VTK's own
    surface filter gives to the brute-force chord oracle."""
    from fltest import random_rays_through_bounds, segment_chords

    pts = np.array([(x, y, z) for z in (0.0, 1.0) for y in (0.0, 1.0, 2.0) for x in (0.0, 1.0, 2.0)])
    pid = lambda i, j, k: i + 3 * j + 9 * k  # noqa: E731
    wedges = []
    for j in range(2):
        for i in range(2):
            a, b, c, d = pid(i, j, 0), pid(i + 1, j, 0), pid(i + 1, j + 1, 0), pid(i, j + 1, 0)
            wedges += [(a, b, c, a + 9, b + 9, c + 9), (a, c, d, a + 9, c + 9, d + 9)]
    as_wedges = M._make_grid(pts, [(VTK_WEDGE, w) for w in wedges])
    as_hexes = M._make_grid(pts, [(VTK_HEXAHEDRON, (w[0], w[1], w[2], w[2], w[3], w[4], w[5], w[5]))
                                  for w in wedges])
    f, msgs = build(as_hexes)
    fw, _ = build(as_wedges)
    assert f.GetBuildSucceeded() and fw.GetBuildSucceeded()
    assert not msgs.warnings and not msgs.errors, (msgs.warnings, msgs.errors)
    # 5 faces per wedge, each interior face once: 8 * 5 = 24 boundary + 2 * 8.
    assert f.GetNumberOfFaces() == fw.GetNumberOfFaces() == 32
    assert f.GetNumberOfBoundaryFaces() == 24
    o, d = random_rays_through_bounds(as_wedges, np.random.default_rng(5), 400)
    got, segments = segment_chords(tracer_for(f.GetOutput()), o, d)
    want = SurfaceChords(as_wedges).chords(o, d)
    ok = ~np.isnan(want)
    assert ok.sum() > 300 and not np.isnan(got).any()
    assert np.abs(got[ok] - want[ok]).max() < 1e-12 * 3.0
    assert max(len(s[0]) for s in segments) >= 3  # rays cross several wedges


def test_hex_block_counts_and_orientation():
    nx, ny, nz = 4, 3, 2
    grid = M.hex_block(nx, ny, nz)
    f, _ = build(grid)
    assert f.GetBuildSucceeded()
    assert f.GetNumberOfFaces() == (nx + 1) * ny * nz + nx * (ny + 1) * nz + nx * ny * (nz + 1)
    assert f.GetNumberOfBoundaryFaces() == 2 * (nx * ny + ny * nz + nx * nz)
    a = arrays(f.GetOutput())
    interior = a["cells"][:, 1] >= 0
    # Section 4.2: a face faces the cell with the lower index.
    assert np.all(a["cells"][interior, 0] < a["cells"][interior, 1])
    loops_visit_their_cells(a)


@pytest.mark.parametrize("name, make", [
    ("mixed", M.mixed_block),
    ("voronoi", lambda: M.voronoi_box(150, seed=3)),
    ("hanging", M.hanging_node_mesh),
    ("perturbed", lambda: M.perturbed_hex_block(5, 0.2, seed=1)),
    ("concave", M.concave_block),
])
def test_generated_meshes(name, make):
    grid = make()
    f, msgs = build(grid)
    assert f.GetBuildSucceeded(), msgs.errors
    assert f.GetNumberOfCells() == grid.GetNumberOfCells()
    assert f.GetNumberOfSkippedCells() == 0
    # Each interior face is in two cells' loops, a boundary face in one.
    refs = f.GetAverageFacesPerCell() * f.GetNumberOfCells()
    assert abs(refs - (2 * f.GetNumberOfFaces() - f.GetNumberOfBoundaryFaces())) < 0.5
    a = arrays(f.GetOutput())
    loops_visit_their_cells(a)
    faces_match_vtk(grid, a)
    assert np.all(centroid_side(f.GetOutput(), a) > 0)
    if name == "voronoi":
        assert f.GetMinimumFacesPerCell() >= 4 and f.GetMaximumFacesPerCell() >= 12
        assert f.GetMaximumVerticesPerFace() >= 7
        assert f.GetNumberOfNonConvexCells() == 0
    if name == "hanging":
        assert f.GetMaximumFacesPerCell() == 9  # coarse cells: 4 coplanar quads on top
        assert f.GetNumberOfNonConvexCells() == 0
    if name == "perturbed":
        assert f.GetMaximumFaceNonPlanarity() > 1e-3  # warped interior quads


def test_openfoam_flange_default_dataset():
    grid = scene.read_mesh(facelinked.DEFAULT_DATASET)
    f, msgs = build(grid)
    assert f.GetBuildSucceeded(), msgs.errors
    assert f.GetNumberOfCells() == 16785
    assert f.GetNumberOfSkippedCells() == 0
    assert f.GetMaximumFacesPerCell() == 15
    # polyDualMesh makes concave cells and warped faces: counted, warned.
    assert f.GetNumberOfNonConvexCells() > 1000
    assert f.GetMaximumFaceNonPlanarity() > 0.05
    assert not msgs.warnings  # concave cells are handled, not warned about
    a = arrays(f.GetOutput())
    nonconvex_faces = (a["flags"] & 0b1100) != 0
    assert nonconvex_faces.any() and not nonconvex_faces.all()
    loops_visit_their_cells(a)
    faces_match_vtk(grid, a)
    stats = f.GetOutput().GetFieldData().GetArray("FaceLinked.Statistics")
    names = [stats.GetComponentName(i) for i in range(stats.GetNumberOfComponents())]
    assert names[:3] == ["Cells", "SkippedCells", "Faces"]
    assert stats.GetComponent(0, 2) == f.GetNumberOfFaces()


def test_vtu_round_trip_keeps_the_structure(tmp_path):
    grid = M.voronoi_box(60, seed=5)
    f, _ = build(grid)
    path = str(tmp_path / "voronoi.vtu")
    w = vtkXMLUnstructuredGridWriter()
    w.SetFileName(path)
    w.SetInputData(f.GetOutput())
    assert w.Write() == 1
    back = facelinked.read_mesh(path)  # appended data, VTK's default: needs FaceLinked's reader
    a0, a1 = arrays(f.GetOutput()), arrays(back)
    for k in a0:
        assert np.array_equal(a0[k], a1[k]), k
    t0, t1 = tracer_for(f.GetOutput()), tracer_for(back)
    rng = np.random.default_rng(2)
    for _ in range(50):
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        o = np.array([0.5, 0.5, 0.5]) + rng.uniform(-0.3, 0.3, 3) - 3 * d
        n0, c0, s0 = trace(t0, o, d)
        n1, c1, s1 = trace(t1, o, d)
        assert n0 == n1 > 0 and np.array_equal(c0, c1) and np.array_equal(s0, s1)
    assert t1.GetUsedAttachedStructure()


def test_progress_is_reported():
    seen = []
    f = facelinked.vtkFaceLinkedGrid()
    f.AddObserver(vtkCommand.ProgressEvent, lambda o, e: seen.append(o.GetProgress()))
    f.SetInputData(M.voronoi_box(80))
    f.Update()
    assert seen[0] == 0.0 and seen[-1] == 1.0
    assert all(b >= a for a, b in zip(seen, seen[1:]))


def test_bad_input_nonmanifold():
    """A third cell naming a face two cells share is skipped and named with
    the face and both cells; the rest builds. (The verdict is the same in a
    distributed run, where no piece need see all three cells.)"""
    f, msgs = build(M.two_cubes_nonmanifold())
    assert f.GetBuildSucceeded(), msgs.errors
    assert f.GetNumberOfNonManifoldFaces() == 1
    assert f.GetNumberOfCells() == 2 and f.GetNumberOfSkippedCells() == 1
    assert not msgs.errors and len(msgs.warnings) == 1
    w = msgs.warnings[0]
    assert "cell 2 skipped" in w and "non-manifold" in w and "cell 0 and cell 1" in w, w


def test_bad_input_duplicate_cells():
    """Two identical cells: the second is named as a duplicate and skipped
    (it used to fail the build with "the planes of cell 2 face out of it")."""
    f, msgs = build(M.duplicate_cells())
    assert f.GetBuildSucceeded(), msgs.errors
    assert f.GetNumberOfDuplicateCells() == 1 and f.GetNumberOfSkippedCells() == 1
    assert f.GetNumberOfCells() == 2 and f.GetNumberOfNonManifoldFaces() == 0
    assert any("cell 2 skipped: it duplicates cell 0 (the same 8 points and 6 faces)" in w
               for w in msgs.warnings), msgs.warnings


def test_bad_input_faces_with_fewer_than_3_vertices():
    f, msgs = build(M.degenerate_faces_polyhedron())
    assert f.GetBuildSucceeded(), msgs.errors
    assert f.GetNumberOfCells() == 1 and f.GetNumberOfFaces() == 6
    assert f.GetNumberOfDegenerateFaces() == 2
    assert any("cell 0: face 6 lists 2 vertices (a polygon needs 3) and was dropped" in w
               for w in msgs.warnings), msgs.warnings


def test_bad_input_overlapping_blocks():
    """Blocks that overlap without sharing a face: counted, warned about with
    the cells named on both sides. A valid mesh with warped faces reports
    no overlap (no false alarm from the winding-number test)."""
    grid, first = M.overlapping_blocks()
    f, msgs = build(grid)
    assert f.GetBuildSucceeded(), msgs.errors
    n = f.GetNumberOfOverlappingCells()
    assert n > 0
    stats = f.GetOutput().GetFieldData().GetArray("FaceLinked.Statistics")
    assert stats.GetComponent(0, 16) == n
    w = [w for w in msgs.warnings if "inside another part of the mesh" in w]
    assert len(w) == 1 and f"{n} cells lie inside" in w[0], msgs.warnings
    import re
    pairs = re.findall(r"cell (\d+) \(its boundary face \d+\) lies inside cell (\d+)", w[0])
    assert pairs and all((int(a) < first) != (int(b) < first) for a, b in pairs), w[0]
    # Rays draw the union of the parts, each point once: the chord is that
    # of the union of the two boxes, in closed form, in double and float.
    import numpy as np
    from fltest import box_chord, trace, tracer_for
    out = f.GetOutput()
    lo_a, hi_a = np.zeros(3), np.array([4.0, 2.0, 2.0])
    lo_b, hi_b = lo_a + (2.0, 0.3, 0.4), hi_a + (2.0, 0.3, 0.4)
    lo_i, hi_i = np.maximum(lo_a, lo_b), np.minimum(hi_a, hi_b)
    rng = np.random.default_rng(4)
    for precision in ("double", "float"):
        tracer = tracer_for(out)
        if precision == "float":
            tracer.SetPrecisionToFloat()
        worst = 0.0
        for _ in range(300):
            d = rng.normal(size=3)
            d /= np.linalg.norm(d)
            o = rng.uniform([0, 0, 0], [6, 2.3, 2.4]) - 20.0 * d
            # Both boxes are convex, so the union's chord is the sum less the
            # intersection's.
            union = box_chord(o, d, lo_a, hi_a) + box_chord(o, d, lo_b, hi_b) - \
                box_chord(o, d, lo_i, hi_i)
            n, cells, segs = trace(tracer, o, d)
            assert n >= 0, tracer.GetLastError()
            assert all(segs[k, 0] >= segs[k - 1, 1] - 1e-6 for k in range(1, n))  # no point twice
            worst = max(worst, abs((segs[:, 1] - segs[:, 0]).sum() - union))
        print(f"overlapping blocks, {precision}: worst union chord error {worst:.1e}")
        assert worst < (1e-9 if precision == "double" else 1e-4)
    for clean in (M.perturbed_hex_block(8, 0.2, seed=1), scene.read_mesh(facelinked.DEFAULT_DATASET)):
        f, msgs = build(clean)
        assert f.GetNumberOfOverlappingCells() == 0, msgs.warnings


def test_bad_input_open_polyhedron():
    grid = M.open_polyhedron()
    f, msgs = build(grid)
    assert f.GetNumberOfSkippedCells() == grid.GetNumberOfCells()
    assert any("not closed" in w for w in msgs.warnings)
    assert not f.GetBuildSucceeded() and msgs.errors


def test_bad_input_nan_point():
    f, msgs = build(M.nan_points_grid())
    assert any("NaN" in w for w in msgs.warnings)
    assert f.GetNumberOfSkippedCells() >= 1


def test_bad_input_only_2d_cells():
    grid = M.only_2d_cells()
    f, msgs = build(grid)
    assert not f.GetBuildSucceeded()
    assert f.GetNumberOfSkippedCells() == grid.GetNumberOfCells()
    assert len(msgs.warnings) == 1 and "not linear 3D cells" in msgs.warnings[0]
    assert "no usable 3D cell" in f.GetLastError()


def test_bad_input_empty_grid():
    f, msgs = build(M.empty_grid())
    assert not f.GetBuildSucceeded() and len(msgs.errors) == 1


def test_tracer_on_bad_input_reports_instead_of_crashing():
    tr = tracer_for(M.only_2d_cells())
    from fltest import Messages
    Messages(tr)
    n, _, _ = trace(tr, [-5, 0.5, 0.5], [1, 0, 0])
    assert n == -1 and "cannot build" in tr.GetLastError()
    tr = tracer_for(M.hex_block(2, 2, 2))
    assert trace(tr, [0, 0, 0], [0, 0, 0])[0] == -1  # zero direction
    assert "invalid ray" in tr.GetLastError()
    assert trace(tr, [float("nan"), 0, 0], [1, 0, 0])[0] == -1


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "facelinked", *args],
                          capture_output=True, text=True, timeout=300)


def test_cli_info_json():
    r = run_cli("info", facelinked.DEFAULT_DATASET, "--json")
    assert r.returncode == 0, r.stderr
    stats = json.loads(r.stdout)
    assert stats["cells"] == 16785 and stats["faces"] > stats["boundary_faces"] > 0
    assert stats["faces_per_cell_max"] == 15
    assert stats["bytes_per_face"] > 0


def test_cli_rejects_missing_and_unsupported_files(tmp_path):
    r = run_cli("info", str(tmp_path / "nope.vtu"))
    assert r.returncode == 2 and "no such file" in r.stderr
    bad = tmp_path / "mesh.stl"
    bad.write_text("solid x\nendsolid x\n")
    r = run_cli("info", str(bad))
    assert r.returncode == 2 and "unsupported" in r.stderr


def test_reads_openfoam_case_directory(tmp_path):
    """read_mesh on something that is not an OpenFOAM case fails clearly."""
    with pytest.raises(ValueError, match="not an OpenFOAM case"):
        scene.read_mesh(str(tmp_path))


def test_public_polyhedron_file():
    path = os.path.join(M.PUBLIC_DATA_DIR, "polyhedron2pieces.vtu")
    grid = scene.read_mesh(path)
    f, msgs = build(grid)
    assert f.GetBuildSucceeded(), msgs.errors
    assert f.GetNumberOfCells() == 4


def test_ghost_cells_are_left_out():
    """Cells another piece owns (vtkGhostType DUPLICATECELL) are not part of
    this piece's structure, so a distributed render does not count them
    twice; the face between owned and ghost cells becomes a boundary."""
    from vtkmodules.vtkCommonCore import vtkUnsignedCharArray
    grid = M.hex_block(4, 1, 1)
    ghosts = vtkUnsignedCharArray()
    ghosts.SetName("vtkGhostType")
    for c in range(4):
        ghosts.InsertNextValue(1 if c >= 2 else 0)  # cells 2, 3: DUPLICATECELL
    grid.GetCellData().AddArray(ghosts)
    f, msgs = build(grid)
    assert f.GetBuildSucceeded(), msgs.errors
    assert f.GetNumberOfCells() == 2 and f.GetNumberOfGhostCells() == 2
    assert f.GetNumberOfFaces() == 11 and f.GetNumberOfBoundaryFaces() == 10
    n, cells, segs = trace(tracer_for(f.GetOutput()), [-1, 0.5, 0.5], [1, 0, 0])
    assert list(cells) == [0, 1] and abs(segs[-1, 1] - 3.0) < 1e-12
