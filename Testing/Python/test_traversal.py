"""vtkFaceLinkedRayTracer against independent references.

For thousands of random rays per mesh: the sum of the segment lengths equals
the chord through the boundary surface (VTK's surface filter, brute-force
intersection), consecutive segments touch (or the gap lies outside the
mesh), and the cell of every segment contains the segment's midpoint
(winding number of VTK's own cell faces). Then the hard cases: rays through
vertices, along edges, grazing faces, across hanging nodes, on meshes far
from the origin and at tiny and huge scales. No ray may return -1."""

import math
import os

import numpy as np
import pytest

import facelinked
import facelinked_meshes as M
from facelinked import scene
import fltest
from vtkmodules.util.numpy_support import vtk_to_numpy
from fltest import CellWinding, SurfaceChords, box_chord, build, diagonal, trace, tracer_for


def public(name):
    return scene.read_mesh(os.path.join(M.PUBLIC_DATA_DIR, name))


# name -> (builder, rays, relative chord tolerance).
MESHES = {
    "hex_block": (lambda: M.hex_block(5, 4, 3), 2000, 1e-9),
    "mixed_block": (M.mixed_block, 2000, 1e-9),
    "voronoi": (lambda: M.voronoi_box(150, seed=11), 2000, 1e-9),
    "hanging_nodes": (M.hanging_node_mesh, 2000, 1e-9),
    "perturbed_hexes": (lambda: M.perturbed_hex_block(6, 0.2, seed=4), 2000, 1e-9),
    "concave_u": (M.concave_block, 2000, 1e-9),
    "torus": (M.torus_mesh, 2000, 1e-9),
    "spx": (lambda: public("spx.vtk"), 2000, 1e-9),
    "voronoi_tiny": (lambda: M.transformed(M.voronoi_box(80, seed=2), scale=1e-6), 1000, 1e-9),
    "voronoi_huge": (lambda: M.transformed(M.voronoi_box(80, seed=2), scale=1e6), 1000, 1e-9),
    "voronoi_far": (lambda: M.transformed(M.voronoi_box(80, seed=2), offset=(1e6, -1e6, 1e6)), 1000, 1e-9),
    # Warped faces, crossed as fans around their vertex average: the oracle
    # is VTK's boundary surface fanned the same way. Faces warped by less
    # than FanNonPlanarity (1e-10 of their size) keep their plane, hence
    # 1e-9, not 1e-14 (3.6e-15 measured on the flange).
    "flange": (lambda: scene.read_mesh(facelinked.DEFAULT_DATASET), 2000, 1e-9),
    "perturbed_hexes_boundary": (lambda: M.perturbed_hex_block(6, 0.1, seed=4, move_boundary=True), 2000, 1e-9),
}
# Meshes whose boundary faces are warped: their chords are compared with the
# boundary polygons fanned around their vertex average (the structure's
# model of a warped face); VTK's own triangulation of them differs by up to
# the warp, and is reported beside.
WARPED_BOUNDARY = {"flange", "perturbed_hexes_boundary"}


@pytest.fixture(scope="module", params=sorted(MESHES))
def mesh(request):
    make, rays, tol = MESHES[request.param]
    grid = make()
    f, msgs = build(grid)
    assert f.GetBuildSucceeded(), msgs.errors
    out = f.GetOutput()
    return request.param, out, rays, tol


def random_rays(grid, count, seed):
    """Rays from outside the bounds, aimed at points spread over the bounds."""
    rng = np.random.default_rng(seed)
    b = np.array(grid.GetBounds()).reshape(3, 2)
    lo, hi = b[:, 0], b[:, 1]
    diag = np.linalg.norm(hi - lo)
    for _ in range(count):
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        target = lo + (hi - lo) * rng.uniform(-0.05, 1.05, 3)
        yield target - 2.0 * diag * d, d


def test_random_rays(mesh):
    name, grid, count, tol = mesh
    tracer = tracer_for(grid)
    chords = SurfaceChords(grid, fans=name in WARPED_BOUNDARY)
    vtk_chords = SurfaceChords(grid) if name in WARPED_BOUNDARY else chords
    vtk_errors = []
    winding = CellWinding(grid)
    diag = diagonal(grid)
    failed = compared = wrong_cells = checked_cells = bad_gaps = 0
    errors = []
    for i, (o, d) in enumerate(random_rays(grid, count, seed=7)):
        n, cells, segs = trace(tracer, o, d)
        if n < 0:
            failed += 1
            continue
        chord = chords.chord(o, d)
        total = (segs[:, 1] - segs[:, 0]).sum()
        if chord is not None:
            compared += 1
            errors.append(abs(total - chord) / diag)
        if vtk_chords is not chords and vtk_chords.chord(o, d) is not None:
            vtk_errors.append(abs(total - vtk_chords.chord(o, d)) / diag)
        for k in range(1, n):
            gap = segs[k, 0] - segs[k - 1, 1]
            if gap < -1e-12 * diag:
                bad_gaps += 1  # overlap
            elif gap > 1e-9 * diag:
                # A gap must be outside the mesh: the surface is crossed there.
                hits = chords.hits(o, d)
                inside = np.searchsorted(hits, segs[k - 1, 1] + 0.5 * gap) % 2 == 1
                bad_gaps += int(inside)
        if i < 300:  # point location is slow in Python: a subset
            for c, (t0, t1) in zip(cells, segs):
                if t1 - t0 < 1e-6 * diag:
                    continue
                checked_cells += 1
                mid = o + 0.5 * (t0 + t1) * d
                if winding.winding(c, mid) < 0.5:
                    wrong_cells += 1
    errors = np.array(errors)
    print(f"{name}: {count} rays, {failed} failed, {compared} chords compared, median/max "
          f"chord error {np.median(errors):.2e}/{errors.max():.2e} of the diagonal, "
          f"{wrong_cells}/{checked_cells} wrong cells, {bad_gaps} bad gaps")
    if vtk_errors:
        print(f"  against VTK's triangulation of the warped boundary: median/max "
              f"{np.median(vtk_errors):.2e}/{np.max(vtk_errors):.2e}")
    assert failed == 0
    assert compared >= 0.95 * count
    assert bad_gaps == 0
    assert errors.max() < tol
    assert wrong_cells == 0


# --- hard cases --------------------------------------------------------------

BOX_MESHES = {
    "hex_block": lambda: M.hex_block(4, 4, 4),
    "voronoi": lambda: M.voronoi_box(100, seed=1),
    "hanging_nodes": M.hanging_node_mesh,
    "perturbed_hexes": lambda: M.perturbed_hex_block(5, 0.25, seed=3),
    "voronoi_far": lambda: M.transformed(M.voronoi_box(60, seed=4), offset=(1e6, 1e6, -1e6)),
    "hanging_tiny": lambda: M.transformed(M.hanging_node_mesh(), scale=1e-6),
}


@pytest.fixture(scope="module", params=sorted(BOX_MESHES))
def box_mesh(request):
    grid = BOX_MESHES[request.param]()
    f, msgs = build(grid)
    assert f.GetBuildSucceeded(), msgs.errors
    return request.param, f.GetOutput()


def hard_rays(grid, rng, count):
    """Rays through mesh vertices, along cell edges, grazing faces."""
    pts = np.array([grid.GetPoint(i) for i in range(grid.GetNumberOfPoints())])
    diag = diagonal(grid)
    rays = []
    for _ in range(count):
        p = pts[rng.integers(len(pts))]
        d = rng.normal(size=3)
        rays.append(("vertex", p, d / np.linalg.norm(d)))
    for _ in range(count):
        cell = grid.GetCell(int(rng.integers(grid.GetNumberOfCells())))
        e = cell.GetEdge(int(rng.integers(cell.GetNumberOfEdges())))
        a, b = np.array(grid.GetPoint(e.GetPointId(0))), np.array(grid.GetPoint(e.GetPointId(1)))
        d = (b - a) / np.linalg.norm(b - a)
        rays.append(("edge", a + rng.uniform() * (b - a), d))
    for _ in range(count):
        cell = grid.GetCell(int(rng.integers(grid.GetNumberOfCells())))
        face = cell.GetFace(int(rng.integers(cell.GetNumberOfFaces())))
        q = np.array([grid.GetPoint(face.GetPointId(k)) for k in range(face.GetNumberOfPoints())])
        n = fltest.newell_normal(q)  # not q0, q1, q2: they can be collinear (hanging nodes)
        u = np.cross(n, rng.normal(size=3))
        u /= np.linalg.norm(u)
        d = u + rng.choice([0.0, 1e-12, -1e-9, 1e-6]) * n
        rays.append(("grazing", q.mean(axis=0), d / np.linalg.norm(d)))
    return [(kind, p - 2.0 * diag * d, d) for kind, p, d in rays]


def test_hard_rays_on_box_meshes(box_mesh):
    name, grid = box_mesh
    b = np.array(grid.GetBounds()).reshape(3, 2)
    lo, hi = b[:, 0], b[:, 1]
    diag = np.linalg.norm(hi - lo)
    tracer = tracer_for(grid)
    rng = np.random.default_rng(5)
    worst = {}
    failed = 0
    for kind, o, d in hard_rays(grid, rng, 400):
        n, cells, segs = trace(tracer, o, d)
        if n < 0:
            failed += 1
            continue
        # The exact box chord, and its sensitivity: a grazing ray's chord
        # changes by e / sine for a positional error e at the boundary.
        exact = box_chord(o, d, lo, hi, with_sines=True)
        if exact is None or exact[0] == 0.0:
            continue
        exact, s0, s1 = exact
        err = abs((segs[:, 1] - segs[:, 0]).sum() - exact) / diag
        worst[kind] = max(worst.get(kind, 0.0), err * min(s0, s1))
    print(f"{name}: failed {failed}, worst chord error x boundary sine by kind {worst}")
    assert failed == 0
    for kind, err in worst.items():
        assert err < 1e-9, (kind, err)


def test_hanging_node_lines():
    """Rays perpendicular to the coarse/fine interface, exactly through the
    hanging nodes and the lines between the four coplanar faces, and
    through the middle of each coplanar face: the coarse cell must hand the
    ray to the fine cell whose face holds the exit point."""
    grid = M.hanging_node_mesh()
    f, _ = build(grid)
    out = f.GetOutput()
    tracer = tracer_for(out)
    winding = CellWinding(out)
    b = np.array(out.GetBounds()).reshape(3, 2)
    lo, hi = b[:, 0], b[:, 1]
    diag = np.linalg.norm(hi - lo)
    count = 0
    for axis in range(3):
        others = [k for k in range(3) if k != axis]
        for u in np.linspace(lo[others[0]], hi[others[0]], 17):
            for v in np.linspace(lo[others[1]], hi[others[1]], 17):
                o = np.zeros(3)
                o[axis] = lo[axis] - 1.0
                o[others[0]], o[others[1]] = u, v
                d = np.zeros(3)
                d[axis] = 1.0
                n, cells, segs = trace(tracer, o, d)
                assert n >= 0, tracer.GetLastError()
                on_box = any(o[k] == lo[k] or o[k] == hi[k] for k in others)
                if not on_box:
                    total = (segs[:, 1] - segs[:, 0]).sum()
                    assert abs(total - (hi[axis] - lo[axis])) < 1e-9 * diag
                    for c, (t0, t1) in zip(cells, segs):
                        mid = o + 0.5 * (t0 + t1) * d
                        # On a lattice line the midpoint is on a cell face:
                        # it must at least touch the cell named.
                        assert winding.winding(c, mid) > 0.2
                count += 1
    assert count == 3 * 17 * 17


def test_camera_inside_starts_in_the_containing_cell():
    grid = M.voronoi_box(120, seed=8)
    f, _ = build(grid)
    out = f.GetOutput()
    tracer = tracer_for(out)
    winding = CellWinding(out)
    rng = np.random.default_rng(3)
    for _ in range(300):
        o = rng.uniform(0.05, 0.95, 3)
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        n, cells, segs = trace(tracer, o, d)
        assert n > 0
        assert abs(segs[0, 0]) < 1e-15  # starts at the origin, not at the boundary
        assert winding.winding(cells[0], o + 0.5 * segs[0, 1] * d) > 0.5
        assert abs(segs[-1, 1] - box_chord(o, d, [0, 0, 0], [1, 1, 1])) < 1e-12


def test_rays_that_miss_return_zero_segments():
    grid = M.hex_block(2, 2, 2)
    f, _ = build(grid)
    tracer = tracer_for(f.GetOutput())
    assert trace(tracer, [-1, -1, -1], [-1, 0, 0])[0] == 0  # pointing away
    assert trace(tracer, [5, 5, 5], [1, 1, 1])[0] == 0
    assert trace(tracer, [-1, 5, 1], [1, 0, 0])[0] == 0  # passing beside


def test_nonconvex_mesh_reentry():
    """The U-shaped block: a ray across both arms leaves and re-enters."""
    grid = M.concave_block()
    f, _ = build(grid)
    out = f.GetOutput()
    tracer = tracer_for(out)
    chords = SurfaceChords(out)
    b = out.GetBounds()
    found = 0
    for y in np.linspace(b[2], b[3], 23)[1:-1]:
        for z in np.linspace(b[4], b[5], 7)[1:-1]:
            o = np.array([b[0] - 1.0, y, z])
            d = np.array([1.0, 0.0, 0.0])
            n, cells, segs = trace(tracer, o, d)
            hits = chords.hits(o, d)
            gaps = [segs[k, 0] - segs[k - 1, 1] for k in range(1, n) if segs[k, 0] - segs[k - 1, 1] > 1e-9]
            found += len(gaps) > 0
            assert abs((segs[:, 1] - segs[:, 0]).sum() - chords.chord(o, d)) < 1e-12
            assert n == 0 or len(hits) >= 2 * (len(gaps) + 1) - 2  # entries and exits
    assert found > 0, "no ray re-entered the U: the test mesh is not concave"


def test_rays_through_a_concave_boundary_edge():
    """Rays exactly through the U-block's inner (concave) edges, from the
    inside of an arm to the inside of the base: they leave the mesh and
    re-enter it at the edge, or pass inside; rounding decides which. The
    mesh is turned and moved so that no coordinate is exact. Every chord
    must match the triangulated boundary's, in both precisions. (Planar
    faces: the walk's tie rule already takes the interior face here; the
    warped meshes' edges below are the harder case.)"""
    grid = M.concave_block()
    rng = np.random.default_rng(31)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    shift = np.array([0.37, -1.91, 2.53])
    pts = vtk_to_numpy(grid.GetPoints().GetData())
    pts[:] = pts @ q.T + shift
    grid.GetPoints().Modified()
    out = build(grid)[0].GetOutput()
    diag = diagonal(out)
    oracle = SurfaceChords(out)
    n = 2000
    # The inner edges x = 1 and x = 4 at z = 1, y in (0, 2), before turning;
    # directions from the arm (x < 1, z > 1) down into the base, mirrored for
    # the other arm.
    y = rng.uniform(0.05, 1.95, n)
    left = rng.random(n) < 0.5
    edge = np.stack([np.where(left, 1.0, 4.0), y, np.ones(n)], axis=1)
    theta = rng.uniform(0.05, math.pi / 2 - 0.05, n)
    d = np.stack([np.where(left, 1.0, -1.0) * np.cos(theta), rng.uniform(-0.3, 0.3, n), -np.sin(theta)], axis=1)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    # A ray exactly through the edge has an odd number of distinct surface
    # hits; its chord is that of the ray moved by 1e-10 of the diagonal
    # into the solid's corner (x < 1 and z < 1 at the left edge), which
    # passes inside, off by no more than the move over the sine of the
    # ray's angle to the walls.
    into = np.stack([np.where(left, -1.0, 1.0), np.zeros(n), -np.ones(n)], axis=1) / math.sqrt(2)
    edge, d, into = edge @ q.T + shift, d @ q.T, into @ q.T
    o = edge - 2 * diag * d
    exact = oracle.chords(o + 1e-10 * diag * into, d)
    assert not np.isnan(exact).any()
    for precision in ("double", "float"):
        tracer = tracer_for(out)
        if precision == "float":
            tracer.SetPrecisionToFloat()
        err = []
        for i in range(n):
            count, _, segs = trace(tracer, o[i], d[i])
            assert count > 0, (precision, i)
            err.append(abs((segs[:, 1] - segs[:, 0]).sum() - exact[i]) / diag)
        err = np.array(err)
        print(f"{precision}: {n} rays through concave edges, chord error / diagonal: "
              f"max {err.max():.1e}, lost (> 1 %) {(err > 0.01).sum()}")
        assert err.max() < (1e-8 if precision == "double" else 1e-4), precision


# --- the GPU walk's float twin against the double tracer (issue 10) -------------

# Measured (issue 10): up to 5 of 150 rays along interior edges of the
# flange fail in one precision or both (3.3 %), at vertices where many fanned
# cells meet and zero-length steps around the vertex exhaust the faces the
# walk may take; none of the random rays.
DEGENERATE_SHARE = 0.04


@pytest.fixture(scope="module", params=sorted(fltest.warped_meshes()))
def warped_mesh(request):
    desc, make = fltest.warped_meshes()[request.param]
    f, msgs = build(make())
    assert f.GetBuildSucceeded(), msgs.errors
    assert f.GetNumberOfFannedFaces() > 0  # what this test is about
    return request.param, f.GetOutput()


def long_cells(cells, segs, threshold):
    return [c for c, (t0, t1) in zip(cells, segs) if t1 - t0 > threshold]


def is_subsequence(short, long):
    it = iter(long)
    return all(any(c == x for x in it) for c in short)


def test_float_twin_against_double(warped_mesh):
    """vtkFaceLinkedRayTracer.SetPrecisionToFloat() (the walk the shader
    runs, over the GPU records, in float) against the double tracer, ray by
    ray, on meshes with warped (fanned) faces: random rays, and rays through
    mesh vertices, along cell edges and grazing faces, interior ones
    included. A ray's chord is well-conditioned when the oracle's chords of
    the ray moved by 1e-5 of the diagonal (float's tolerance) across it
    spread by less than 1e-4 of the diagonal; those rays complete in both
    precisions and their chords agree to 1e-4 of the diagonal. Random and
    vertex rays, which do not run in a face plane, cross the cells they
    spend more than 2e-3 of the diagonal in in the same order, entering and
    leaving them within 1e-4 of the diagonal. Random rays must all pass.
    Rays exactly through a vertex, along an edge or in a face plane are
    degenerate, rounding decides their side (benchmarks/stability.py,
    DEGENERATE): of each kind at most DEGENERATE_SHARE may fail or differ."""
    name, grid = warped_mesh
    diag = diagonal(grid)
    oracle = SurfaceChords(grid, fans=True)
    rng = np.random.default_rng(11)
    rays = [("random", o, d) for o, d in random_rays(grid, 400, seed=12)] + hard_rays(grid, rng, 150)
    origins = np.array([o for _, o, _ in rays])
    dirs = np.array([d for _, _, d in rays])
    exact = oracle.chords(origins, dirs)
    moved = [oracle.chords(origins + 1e-5 * diag * m, dirs) for m in perpendiculars(dirs)]
    spread = np.nanmax(moved, axis=0) - np.nanmin(moved, axis=0)
    well = ~np.isnan(exact) & (spread < 1e-4 * diag)
    double, single = tracer_for(grid), tracer_for(grid)
    single.SetPrecisionToFloat()
    stats = {}
    for i, (kind, o, d) in enumerate(rays):
        st = stats.setdefault(kind, {"rays": 0, "well": 0, "failed": 0, "errors": [], "order": 0,
                                     "ends": 0.0})
        st["rays"] += 1
        if not well[i]:
            continue
        st["well"] += 1
        nd, cd, sd = trace(double, o, d)
        nf, cf, sf = trace(single, o, d)
        if nd < 0 or nf < 0:
            st["failed"] += 1
            continue
        st["errors"].append(abs((sd[:, 1] - sd[:, 0]).sum() - (sf[:, 1] - sf[:, 0]).sum()) / diag)
        if kind not in ("random", "vertex"):
            continue
        main = long_cells(cd, sd, 2e-3 * diag)
        if not is_subsequence(main, cf):
            st["order"] += 1
            continue
        # Each main cell's span (a cell left and re-entered at a vertex has
        # two segments in one precision and one in the other).
        span_d, span_f = spans(cd, sd), spans(cf, sf)
        for c in main:
            st["ends"] = max(st["ends"], float(np.abs(span_f[c] - span_d[c]).max()) / diag)
    for kind, st in stats.items():
        e = np.array(st["errors"] or [0.0])
        print(f"{name}, {kind} rays: {st['rays']} ({st['well']} well-conditioned), failed "
              f"{st['failed']}, |float - double| chord / diagonal: 99th pct "
              f"{np.percentile(e, 99):.1e}, max {e.max():.1e}; {st['order']} cross their main cells "
              f"in another order; worst segment end {st['ends']:.1e}")
    for kind, st in stats.items():
        e = np.array(st["errors"] or [0.0])
        assert st["well"] >= 0.3 * st["rays"], (kind, "too few well-conditioned rays to judge")
        assert np.percentile(e, 99) < 1e-4, kind
        if kind != "random":
            # Exactly through a vertex, along an edge, in a face plane: the
            # degenerate rays of benchmarks/stability.py (DEGENERATE).
            assert st["failed"] + (e > 0.01).sum() + st["order"] <= DEGENERATE_SHARE * st["rays"], \
                (kind, st)
            continue
        assert st["failed"] == 0, (kind, st["failed"])
        assert e.max() < 1e-3, kind
        assert st["order"] == 0, (kind, st["order"])
        assert st["ends"] < 1e-4, kind


def test_rays_through_boundary_edges(warped_mesh):
    """20,000 rays through random points of boundary edges, in random
    directions, on each warped mesh, both precisions: a chord farther than
    1 % of the diagonal from the brute-force chords of the ray and of the
    ray moved across itself (by float's or double's tolerance, eight
    directions; such a ray's exact chord is ill-conditioned) is a lost ray.
    None may be lost, in either precision. Before the walk's concave-edge
    and tie-entry rules (Walker::NearReentry, CheckFirstSegment,
    InsideBoundary), squareBend lost 1 of these in double and 4 in float, at
    a concave boundary edge where the exit by one face's plane and the
    entry test of the next face disagree on the ray's side of the edge, and
    the snappy flange 2 in float, where a tie through a boundary edge took
    the interior face and rounding missed the boundary fan beyond it."""
    name, grid = warped_mesh
    diag = diagonal(grid)
    oracle = SurfaceChords(grid, fans=True)
    rng = np.random.default_rng(5)
    eo, ed = fltest.boundary_rays(grid, rng, 20000)[-1][1:]
    d = rng.normal(size=ed.shape)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    o = eo + 2 * diag * ed - 2 * diag * d
    exact = oracle.chords(o, d)
    for precision, delta in (("double", 1e-9), ("float", 1e-5)):
        tracer = tracer_for(grid)
        if precision == "float":
            tracer.SetPrecisionToFloat()
        traced, _ = fltest.segment_chords(tracer, o, d)
        assert not np.isnan(traced).any(), (precision, "a ray failed")
        suspect = np.where(~(np.abs(traced - exact) <= 1e-6 * diag))[0]
        moved = [oracle.chords(o[suspect], d[suspect])] + [
            oracle.chords(o[suspect] + delta * diag * m, d[suspect]) for m in perpendiculars(d[suspect])]
        lo, hi = np.nanmin(moved, axis=0), np.nanmax(moved, axis=0)
        miss = np.maximum(np.maximum(lo - traced[suspect], traced[suspect] - hi), 0.0) / diag
        lost = int((miss > 0.01).sum())
        print(f"{name} {precision}: {len(o)} rays through boundary edges, {len(suspect)} off the "
              f"exact chord by > 1e-6, {lost} lost")
        assert lost == 0, (name, precision, lost)


def spans(cells, segs):
    """cell -> [first entry, last exit] over its segments."""
    out = {}
    for c, (t0, t1) in zip(cells, segs):
        lo, hi = out.get(c, (t0, t1))
        out[c] = np.array([min(lo, t0), max(hi, t1)])
    return out


def perpendiculars(dirs, count=8):
    """`count` unit vectors across each direction, at equal angles."""
    a = np.where(np.abs(dirs[:, :1]) < 0.6, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    u = np.cross(dirs, a)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    w = np.cross(dirs, u)
    return [math.cos(2 * math.pi * k / count) * u + math.sin(2 * math.pi * k / count) * w
            for k in range(count)]
