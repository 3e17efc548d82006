#!/usr/bin/python3
"""Numerical stability report: generated hard cases, each traced by the CPU
tracer (vtkFaceLinkedRayTracer, double) with at least --rays rays and
rendered by the GPU mapper with at least as many pixel rays.

    python3 -m facelinked bench --stability [--rays 100000] [--out DIR] [--quick]

Every case fills an axis-aligned box exactly, so the exact chord of any ray
is the box chord (computed independently, in closed form). Per case:
  - CPU: rays that could not be completed, of them those that hit the step
    bound, and the chord error |sum of segment lengths - exact chord| /
    diagonal (median, 99th percentile, max). Rays lying in a face plane of
    the box have no well-defined chord and are not compared. A ray grazing
    the box changes its chord a lot for a tiny move (a ray 3.5e-9 above a
    face, tilted 1e-9 towards it, has chord 0 while a ray 4e-9 lower has
    0.58): the asserted bound is a backward error. The tracer's chord must
    be the exact chord of some ray within delta of the given one, up to
    1e-9 of the diagonal, where delta = 1e-9 of the diagonal plus 100 units
    in the last place of the coordinates (at an offset of 1e6 a double
    coordinate alone is uncertain by 1.2e-10). The spread is taken over the
    six rays moved by delta along the axes.
  - GPU: two views of --gpu-size^2 pixel rays each (an oblique perspective
    view, and a parallel view whose pixel rays run along lattice lines:
    through vertices and edges): incomplete (magenta) rays, and the image
    error (RMSE, max over RGB) against the CPU reference of the same view.

Rays per case: a quarter through mesh vertices, a quarter along cell
edges, a quarter grazing faces (offsets 0, 1e-12, -1e-9, 1e-6 off the
face plane), a quarter random through the bounds.

A second section, watertightness on warped faces (issue 10), takes the real
meshes the project generates whose faces are warped (fltest.warped_meshes:
the flange, the snappy flange, a squareBend polyDualMesh, hexahedra with
every point moved), whose boundary is no box. Per mesh: --rays random rays
through the bounds plus a tenth as many through boundary vertices and
through and along boundary edges, traced in double and in float (the GPU
walk's twin), each chord against the brute-force chord through the
boundary surface fanned around each face's vertex average (the structure's
geometry of a warped face; Testing/Cxx/FaceLinkedTestOracle.cxx, no
FaceLinked code). A ray is lost when it fails or its chord is off by more
than 1 % of the diagonal from the chord of every ray within delta of it
(delta: 1e-9 of the diagonal in double, 1e-5 in float, as for the boxes;
the rays moved by delta across it in eight directions stand for them).
On the GPU, a --gpu-size^2 view with a coverage transfer function (opaque
white over a black background): a pixel whose ray and its four quarter-pixel
neighbours all pass more than 0.5 % of the diagonal through the surface
must not come out background. Reported per mesh beside the share of faces
fanned and the GPU bytes per face.
"""

import argparse
import math
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "Testing", "Python"))

import facelinked  # noqa: E402
import facelinked_meshes as M  # noqa: E402
from facelinked import scene  # noqa: E402
import fltest  # noqa: E402
from fltest import build  # noqa: E402

# Asserted bounds: backward chord error (see the module comment) and GPU
# against CPU RMSE (8-bit output: ~0.0015 is quantization alone).
CHORD_BOUND = 1e-9
ULPS = 100
GPU_RMSE_BOUND = 0.006


def sliver_mesh(n=6, jitter=1e-4, seed=3):
    """vtkDelaunay3D of an (n+1)^3 lattice of the unit box whose interior
    points are jittered by `jitter`: lattice points are cospherical, so the
    Delaunay tetrahedra include many slivers (near-zero volume)."""
    from vtkmodules.vtkCommonCore import vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkPolyData
    from vtkmodules.vtkFiltersCore import vtkDelaunay3D
    from vtkmodules.util.numpy_support import numpy_to_vtk

    g = np.stack(np.meshgrid(*(np.linspace(0, 1, n + 1),) * 3, indexing="ij"), -1).reshape(-1, 3)
    rng = np.random.default_rng(seed)
    interior = np.all((g > 1e-9) & (g < 1 - 1e-9), axis=1)
    g[interior] += jitter * rng.uniform(-1, 1, size=(interior.sum(), 3))
    pts = vtkPoints()
    pts.SetData(numpy_to_vtk(g, deep=True))
    pd = vtkPolyData()
    pd.SetPoints(pts)
    d = vtkDelaunay3D()
    d.SetInputData(pd)
    d.Update()
    out = d.GetOutput()
    return M._attach_scalars(out)


def cases(quick):
    n = 4 if quick else 8
    return [
        ("hex lattice (vertex, edge, grazing rays)", lambda: M.hex_block(n, n, n)),
        ("hanging nodes (coplanar faces)", M.hanging_node_mesh),
        ("non-planar quads, perturbation 0.05", lambda: M.perturbed_hex_block(n, 0.05, seed=1)),
        ("non-planar quads, perturbation 0.2", lambda: M.perturbed_hex_block(n, 0.2, seed=2)),
        ("non-planar quads, perturbation 0.25 (the fold limit)",
         lambda: M.perturbed_hex_block(n, 0.25, seed=3)),
        ("near-degenerate faces (Voronoi of a lattice jittered by 1e-5)",
         lambda: M.near_degenerate_voronoi(3 if quick else 5, 1e-5)),
        ("slivers (Delaunay of a jittered lattice)", lambda: sliver_mesh(4 if quick else 6)),
        ("Voronoi, scale 1e-6", lambda: M.transformed(M.voronoi_box(60, seed=2), scale=1e-6)),
        ("Voronoi, scale 1e6", lambda: M.transformed(M.voronoi_box(60, seed=2), scale=1e6)),
        ("Voronoi, offset 1e6", lambda: M.transformed(M.voronoi_box(60, seed=2),
                                                      offset=(1e6, -1e6, 1e6))),
    ]


def hard_rays(grid, rng, count):
    """(origins, directions, kinds): vertex, edge, grazing and random rays,
    count / 4 each, starting two diagonals before their target point."""
    pts = np.array([grid.GetPoint(i) for i in range(grid.GetNumberOfPoints())])
    b = np.array(grid.GetBounds()).reshape(3, 2)
    lo, hi = b[:, 0], b[:, 1]
    diag = np.linalg.norm(hi - lo)
    q = count // 4
    targets, dirs, kinds = [], [], []

    def unit(v):
        return v / np.linalg.norm(v, axis=-1, keepdims=True)

    # Vertices.
    targets.append(pts[rng.integers(len(pts), size=q)])
    dirs.append(unit(rng.normal(size=(q, 3))))
    kinds += ["vertex"] * q
    # Edges and faces of random cells.
    ncells = grid.GetNumberOfCells()
    edge_t, edge_d, graze_t, graze_d = [], [], [], []
    cell_ids = rng.integers(ncells, size=q)
    for c in cell_ids:
        cell = grid.GetCell(int(c))
        e = cell.GetEdge(int(rng.integers(cell.GetNumberOfEdges())))
        a, bb = pts[e.GetPointId(0)], pts[e.GetPointId(1)]
        edge_t.append(a + rng.uniform() * (bb - a))
        edge_d.append(bb - a)
        face = cell.GetFace(int(rng.integers(cell.GetNumberOfFaces())))
        fq = pts[[face.GetPointId(k) for k in range(face.GetNumberOfPoints())]]
        nrm = np.cross(fq[1] - fq[0], fq[2] - fq[0])
        nrm /= max(np.linalg.norm(nrm), 1e-300)
        u = np.cross(nrm, rng.normal(size=3))
        u /= np.linalg.norm(u)
        graze_t.append(fq.mean(axis=0))
        graze_d.append(u + rng.choice([0.0, 1e-12, -1e-9, 1e-6]) * nrm)
    targets += [np.array(edge_t), np.array(graze_t)]
    dirs += [unit(np.array(edge_d)), unit(np.array(graze_d))]
    kinds += ["edge"] * q + ["grazing"] * q
    # Random.
    r = count - 3 * q
    targets.append(lo + (hi - lo) * rng.uniform(-0.05, 1.05, size=(r, 3)))
    dirs.append(unit(rng.normal(size=(r, 3))))
    kinds += ["random"] * r
    t, d = np.concatenate(targets), np.concatenate(dirs)
    return t - 2.0 * diag * d, d, np.array(kinds)


def box_chords(o, v, lo, hi):
    """Exact chords of o + t v (t >= 0) through the box, with the sines at
    entry and exit; NaN for rays lying in a face plane of the box."""
    with np.errstate(divide="ignore", invalid="ignore"):
        a = (lo - o) / v
        b = (hi - o) / v
    tlo, thi = np.minimum(a, b), np.maximum(a, b)
    parallel = v == 0.0
    inside = (o >= lo) & (o <= hi)
    tlo = np.where(parallel, np.where(inside, -np.inf, np.inf), tlo)
    thi = np.where(parallel, np.where(inside, np.inf, -np.inf), thi)
    t0 = np.maximum(tlo.max(axis=1), 0.0)
    t1 = thi.min(axis=1)
    chord = np.maximum(t1 - t0, 0.0)
    s0 = np.abs(v[np.arange(len(v)), np.argmax(tlo, axis=1)])
    s1 = np.abs(v[np.arange(len(v)), np.argmin(thi, axis=1)])
    in_plane = np.any(parallel & ((o == lo) | (o == hi)), axis=1)
    chord[in_plane] = np.nan
    return chord, np.where(chord > 0, s0, 1.0), np.where(chord > 0, s1, 1.0)


def cpu_part(grid, rays, seed):
    from vtkmodules.vtkCommonCore import vtkDoubleArray, vtkIdList
    from vtkmodules.util.numpy_support import vtk_to_numpy

    tracer = facelinked.vtkFaceLinkedRayTracer()
    tracer.SetInputData(grid)
    b = np.array(grid.GetBounds()).reshape(3, 2)
    lo, hi = b[:, 0], b[:, 1]
    diag = np.linalg.norm(hi - lo)
    o, d, kinds = hard_rays(grid, np.random.default_rng(seed), rays)
    exact, s0, s1 = box_chords(o, d, lo, hi)
    totals = np.full(len(o), np.nan)
    incomplete = step_bound = 0
    cells, ts = vtkIdList(), vtkDoubleArray()
    t0 = time.perf_counter()
    for i in range(len(o)):
        n = tracer.TraceRay(o[i].tolist(), d[i].tolist(), cells, ts)
        if n < 0:
            incomplete += 1
            step_bound += int("step" in tracer.GetLastError().lower())
            continue
        if n > 0:
            seg = vtk_to_numpy(ts).reshape(-1, 2)
            totals[i] = float((seg[:, 1] - seg[:, 0]).sum())
        else:
            totals[i] = 0.0
    seconds = time.perf_counter() - t0
    ok = ~np.isnan(totals) & ~np.isnan(exact)
    abs_err = np.abs(totals[ok] - exact[ok])
    err = abs_err / diag
    # Backward error: the spread of the exact chords of the rays moved by
    # delta along each axis.
    delta = CHORD_BOUND * diag + ULPS * float(np.spacing(np.abs(b).max()))
    spread = np.zeros(int(ok.sum()))
    for axis in range(3):
        for sign in (-1.0, 1.0):
            moved = o[ok].copy()
            moved[:, axis] += sign * delta
            c, _, _ = box_chords(moved, d[ok], lo, hi)
            spread = np.maximum(spread, np.nan_to_num(np.abs(c - exact[ok]), nan=np.inf))
    beyond = np.maximum(abs_err - spread, 0.0) / diag
    violations = beyond > CHORD_BOUND
    return {"rays": len(o), "incomplete": incomplete, "step_bound": step_bound,
            "compared": int(ok.sum()), "median": float(np.median(err)),
            "p99": float(np.percentile(err, 99)), "max": float(err.max()),
            "beyond": float(beyond.max()), "violations": int(violations.sum()),
            "seconds": seconds,
            "worst_kind": str(kinds[ok][np.argmax(beyond)])}


def gpu_part(grid, size):
    """Two views: oblique perspective, and parallel along the lattice lines."""
    out = build(grid)[0].GetOutput()
    lo_s, hi_s = scene.array_range(out, "pscalar", "point")
    b = np.array(out.GetBounds()).reshape(3, 2)
    lo, hi = b[:, 0], b[:, 1]
    diag = np.linalg.norm(hi - lo)
    prop = scene.default_property(lo_s, hi_s, diag / 6.0)
    results = []
    for view in ("oblique", "lattice"):
        ren = scene.default_renderer(out, 33.0, 27.0)
        if view == "lattice":
            cam = ren.GetActiveCamera()
            c = 0.5 * (lo + hi)
            cam.SetParallelProjection(True)
            cam.SetFocalPoint(*c)
            cam.SetPosition(c[0], c[1], c[2] + 3.0 * diag)
            cam.SetViewUp(0, 1, 0)
            # Pixel centres on the lattice lines where the mesh has them.
            cam.SetParallelScale(0.5 * (hi[1] - lo[1]) * 1.02)
            cam.SetClippingRange(diag, 5.0 * diag)
        win = facelinked.vtkFaceLinkedEGLRenderWindow()
        gpu, mapper, _ = scene.gpu_image(out, ren, prop, size, size, "pscalar", "point", window=win)
        image, ref = scene.reference_image(out, ren, prop, size, size, "pscalar", "point")
        cpu = scene.composite_over(scene.rgba_to_numpy(image), ren.GetBackground())
        diff = np.abs(gpu - cpu)
        results.append({"view": view, "rays": size * size,
                        "incomplete": mapper.GetNumberOfIncompleteRays(),
                        "cpu_incomplete": ref.GetNumberOfIncompleteRays(),
                        "rmse": float(np.sqrt((diff ** 2).mean())), "max": float(diff.max())})
        ren.RemoveAllViewProps()
        win.RemoveRenderer(ren)
        win.Finalize()
    return results


# --- watertightness on warped faces (issue 10) ------------------------------------

LOST = 0.01          # of the diagonal: a chord off by more is a lost ray
P99_BOUND = {"double": 1e-6, "float": 1e-4}
DELTA = {"double": 1e-9, "float": 1e-5}  # of the diagonal: the backward error's move
COVERAGE_CHORD = 0.005  # of the diagonal: a pixel ray that long through the mesh must show
# Rays exactly through a boundary vertex or along a boundary edge are
# degenerate: rounding decides on which side of the surface they pass, and
# where the surface bends there the walk can take the other side than a ray
# a hair away (it leaves at the vertex and misses the re-entry, or cycles
# between cells it only touches and is given up). Measured (issue 10,
# 10,000 rays of each kind per mesh, 2026-12-23): through vertices at most
# 0.05 % in double and 0.04 % in float failed or were lost, along edges at
# most 0.04 % and 0.20 % (0.17 % and 0.53 % after the first round of the
# walk's rules for rays along boundary edges, 1.8 % in both before it);
# before fans 0.5 % and 7.7 % (double, flange, 200 rays). They are
# reported, and at most this share of each kind may fail or be lost (the
# quick run has 400 of each, of which at most 1 is: too few for a bound near
# the measured share; 3 % before the second round); every other ray must
# not.
DEGENERATE = ("boundary vertex", "boundary edge")
DEGENERATE_BOUND = 0.01


def backward_miss(oracle, o, d, traced, delta):
    """Distance of each traced chord from the range of the oracle's chords
    of the ray and of the eight rays moved by delta across it (at 45 degree
    steps around it: a ray along a boundary edge has a different chord on
    each side, and a notch can be as narrow as a right angle). NaN-free
    where any of them has a chord (a touching ray has none)."""
    a = np.where(np.abs(d[:, :1]) < 0.6, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    u = np.cross(d, a)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    w = np.cross(d, u)
    chords = [oracle.chords(o, d)]
    for k in range(8):
        phi = k * math.pi / 4.0
        chords.append(oracle.chords(o + delta * (math.cos(phi) * u + math.sin(phi) * w), d))
    c = np.array(chords)
    lo, hi = np.nanmin(c, axis=0), np.nanmax(c, axis=0)
    return np.maximum(np.maximum(lo - traced, traced - hi), 0.0)


def watertight_cpu(out, oracle, rays, seed):
    """Per precision: failed and lost rays (the degenerate kinds apart), and
    the 99th percentile and max forward error / diagonal of random rays."""
    rng = np.random.default_rng(seed)
    diag = scene.diagonal(out)
    o, d = fltest.random_rays_through_bounds(out, rng, rays)
    kinds = [("random", o, d)] + fltest.boundary_rays(out, rng, max(rays // 10, 50))
    # Through boundary edges at random directions as well as along them.
    eo, ed = kinds[-1][1], kinds[-1][2]
    cross = rng.normal(size=ed.shape)
    cross /= np.linalg.norm(cross, axis=1, keepdims=True)
    kinds.append(("through boundary edge", eo + 2 * diag * ed - 2 * diag * cross, cross))
    exact = {k: oracle.chords(ko, kd) for k, ko, kd in kinds}
    results = {}
    for precision in ("double", "float"):
        tracer = facelinked.vtkFaceLinkedRayTracer()
        tracer.SetInputData(out)
        if precision == "float":
            tracer.SetPrecisionToFloat()
        r = {"failed": 0, "lost": 0, "compared": 0, "seconds": 0.0}
        for kind, ko, kd in kinds:
            t0 = time.perf_counter()
            traced, _ = fltest.segment_chords(tracer, ko, kd)
            r["seconds"] += time.perf_counter() - t0
            failed = np.isnan(traced)
            r["failed"] += int(failed.sum())
            ok = ~failed
            forward = np.abs(traced - exact[kind]) / diag
            if kind == "random":
                f = forward[ok & ~np.isnan(exact[kind])]
                r["compared"] = int(f.size)
                r["p99"], r["max"] = float(np.percentile(f, 99)), float(f.max())
            # Backward error only where the forward one is not already small.
            suspect = ok & ~(forward <= 1e-6)
            lost = 0
            if suspect.any():
                delta = DELTA[precision] * diag + 100 * float(np.spacing(np.abs(ko).max()))
                miss = backward_miss(oracle, ko[suspect], kd[suspect], traced[suspect], delta) / diag
                lost = int((miss > LOST).sum())
            if kind in DEGENERATE:
                # Exactly through a boundary vertex or along a boundary edge:
                # counted apart (DEGENERATE_BOUND says why).
                r[kind] = (int(failed.sum()), lost)
                r["failed"] -= int(failed.sum())
            else:
                r["lost"] += lost
        results[precision] = r
    return results, {k: len(ko) for k, ko, _ in kinds}


def watertight_gpu(out, oracle, size):
    """Pixels showing background where the mesh is, and given-up rays, in a
    coverage view; and the GPU's bytes per face."""
    from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
    from vtkmodules.vtkRenderingCore import vtkColorTransferFunction, vtkVolumeProperty
    from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction, vtkUnstructuredGrid

    grid = vtkUnstructuredGrid()
    grid.ShallowCopy(out)
    x = vtk_to_numpy(grid.GetPoints().GetData())[:, 0].astype(float)
    arr = numpy_to_vtk(x.copy(), deep=True)
    arr.SetName("coverage")
    grid.GetPointData().AddArray(arr)
    diag = scene.diagonal(grid)
    color = vtkColorTransferFunction()
    color.AddRGBPoint(x.min(), 1, 1, 1)
    color.AddRGBPoint(x.max(), 1, 1, 1)
    opacity = vtkPiecewiseFunction()
    opacity.AddPoint(x.min(), 0.99)
    opacity.AddPoint(x.max(), 0.99)
    prop = vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(diag / 1000.0)
    ren = scene.default_renderer(grid, 33.0, 27.0)
    ren.SetBackground(0, 0, 0)
    win = facelinked.vtkFaceLinkedEGLRenderWindow()
    gpu, mapper, _ = scene.gpu_image(grid, ren, prop, size, size, "coverage", "point", window=win)
    incomplete = mapper.GetNumberOfIncompleteRays()
    bytes_per_face = mapper.GetBytesPerFace()
    # The pixel rays, and quarter-pixel moves of them: (near, far) points
    # (the image's row 0 is at the bottom, as display y).
    def rays(dx, dy):
        o, d = [], []
        for y in range(size):
            for xx in range(size):
                ends = []
                for z in (0.0, 1.0):
                    ren.SetDisplayPoint(xx + 0.5 + dx, y + 0.5 + dy, z)
                    ren.DisplayToWorld()
                    w = ren.GetWorldPoint()
                    ends.append(np.array(w[:3]) / w[3])
                v = ends[1] - ends[0]
                o.append(ends[0])
                d.append(v / np.linalg.norm(v))
        return np.array(o), np.array(d)
    inside = np.ones(size * size, bool)
    for dx, dy in ((0, 0), (0.25, 0), (-0.25, 0), (0, 0.25), (0, -0.25)):
        o, d = rays(dx, dy)
        c = oracle.chords(o, d)
        inside &= np.nan_to_num(c, nan=0.0) > COVERAGE_CHORD * diag
    shown = gpu.reshape(-1, 3).max(axis=1) > 0.5
    holes = int((inside & ~shown).sum())
    ren.RemoveAllViewProps()
    win.RemoveRenderer(ren)
    win.Finalize()
    return {"holes": holes, "inside": int(inside.sum()), "incomplete": incomplete,
            "bytes_per_face": bytes_per_face}


def watertight_section(rays, gpu_size, quick):
    lines = ["", "## Watertightness on warped faces", "",
             f"Per mesh: {rays:,} random rays, and a tenth as many through boundary vertices, "
             f"along boundary edges and through them; GPU: a {gpu_size}x{gpu_size} coverage view.",
             "",
             "| mesh | cells | faces fanned | GPU bytes/face | precision | random and through-edge "
             "rays: failed | lost | chord error / diagonal, random rays: 99th pct | max | "
             "through boundary vertices: failed | lost | along boundary edges: failed | lost | "
             "GPU pixels inside | GPU background there | GPU incomplete |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    failures = []
    for i, (name, (desc, make)) in enumerate(fltest.warped_meshes(full=not quick).items()):
        f, _ = build(make())
        if not f.GetBuildSucceeded():
            failures.append(f"{name}: the build failed: {f.GetLastError()}")
            continue
        out = f.GetOutput()
        oracle = fltest.SurfaceChords(out, fans=True)
        cpu, counts = watertight_cpu(out, oracle, rays, seed=200 + i)
        gpu = watertight_gpu(out, oracle, gpu_size)
        fanned = f"{f.GetNumberOfFannedFaces():,} of {f.GetNumberOfFaces():,} " \
                 f"({100.0 * f.GetNumberOfFannedFaces() / max(f.GetNumberOfFaces(), 1):.1f} %)"
        mesh_cols = [desc, f"{out.GetNumberOfCells():,}", fanned, f"{gpu['bytes_per_face']:.1f}"]
        gpu_cols = [str(gpu["inside"]), str(gpu["holes"]), str(gpu["incomplete"])]
        for precision, r in cpu.items():
            first = precision == "double"
            cols = (mesh_cols if first else [""] * 4) + [
                precision, str(r["failed"]), str(r["lost"]), f"{r['p99']:.1e}", f"{r['max']:.1e}",
                str(r["boundary vertex"][0]), str(r["boundary vertex"][1]),
                str(r["boundary edge"][0]), str(r["boundary edge"][1])] + \
                (gpu_cols if first else [""] * 3)
            lines.append("| " + " | ".join(cols) + " |")
            print(lines[-1], f"({r['seconds']:.1f} s tracing)", flush=True)
            if r["failed"] or r["lost"]:
                failures.append(f"{name}, {precision}: {r['failed']} rays failed, {r['lost']} lost")
            for kind in DEGENERATE:
                bad = sum(r[kind])
                if bad > DEGENERATE_BOUND * counts[kind]:
                    failures.append(f"{name}, {precision}: {bad} of {counts[kind]} rays ({kind}) "
                                    f"failed or were lost (bound {DEGENERATE_BOUND:.0%})")
            if r["p99"] > P99_BOUND[precision]:
                failures.append(f"{name}, {precision}: 99th percentile chord error {r['p99']:.1e} > "
                                f"{P99_BOUND[precision]:g} of the diagonal")
        if gpu["holes"] or gpu["incomplete"]:
            failures.append(f"{name}: GPU shows background in {gpu['holes']} pixels where the mesh "
                            f"is, {gpu['incomplete']} rays incomplete")
    lines += ["", f"Bounds asserted: no ray failed or lost (off by more than {LOST:g} of the diagonal "
              f"from every ray within delta) but those exactly through boundary vertices or along "
              f"boundary edges, of which at most {DEGENERATE_BOUND:.0%} of each kind "
              f"(benchmarks/stability.py says why), "
              f"99th percentile chord error of random rays at most "
              f"{P99_BOUND['double']:g} (double) and {P99_BOUND['float']:g} (float) of the diagonal, "
              f"no GPU pixel background where the mesh is, no GPU ray incomplete."]
    return lines, failures


def main(args=None):
    if args is None or not hasattr(args, "rays"):
        ap = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
        ap.add_argument("--rays", type=int, default=100000)
        ap.add_argument("--gpu-size", type=int, default=320)
        ap.add_argument("--out", default="bench-results")
        ap.add_argument("--quick", action="store_true")
        args = ap.parse_args()
    rays = getattr(args, "rays", 100000)
    gpu_size = getattr(args, "gpu_size", 320)
    if args.quick:
        rays, gpu_size = 4000, 64
    os.makedirs(args.out, exist_ok=True)
    lines = [f"CPU: {rays:,} rays per case; GPU: 2 views of {gpu_size}x{gpu_size} pixel rays.", "",
             "| case | cells | CPU incomplete | step bound | chord error / diagonal: median | "
             "99th pct | max | beyond the conditioning: max | rays beyond the bound | "
             "GPU incomplete | GPU vs CPU RMSE | max |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    failures = []
    started = time.perf_counter()
    for i, (name, make) in enumerate(cases(args.quick)):
        grid = make()
        f, _ = build(grid)
        if not f.GetBuildSucceeded():
            failures.append(f"{name}: the build failed: {f.GetLastError()}")
            continue
        out = f.GetOutput()
        cpu = cpu_part(out, rays, seed=100 + i)
        gpu = gpu_part(grid, gpu_size)
        g_inc = sum(g["incomplete"] for g in gpu) + sum(g["cpu_incomplete"] for g in gpu)
        g_rmse = max(g["rmse"] for g in gpu)
        g_max = max(g["max"] for g in gpu)
        lines.append(f"| {name} | {out.GetNumberOfCells():,} | {cpu['incomplete']} | "
                     f"{cpu['step_bound']} | {cpu['median']:.1e} | {cpu['p99']:.1e} | "
                     f"{cpu['max']:.1e} | {cpu['beyond']:.1e} | {cpu['violations']} | {g_inc} | "
                     f"{g_rmse:.4f} | "
                     f"{g_max:.3f} |")
        print(lines[-1], f"({cpu['seconds']:.1f} s CPU trace)", flush=True)
        if cpu["incomplete"]:
            failures.append(f"{name}: {cpu['incomplete']} incomplete CPU rays")
        if cpu["violations"]:
            failures.append(f"{name}: {cpu['violations']} rays' chords are off by more than "
                            f"{CHORD_BOUND:g} of the diagonal beyond their conditioning "
                            f"(worst {cpu['beyond']:.1e}, a {cpu['worst_kind']} ray)")
        if g_inc:
            failures.append(f"{name}: {g_inc} incomplete GPU/CPU pixel rays")
        if g_rmse > GPU_RMSE_BOUND:
            failures.append(f"{name}: GPU RMSE {g_rmse:.4f} > {GPU_RMSE_BOUND}")
    lines += ["", f"Bounds asserted: 0 incomplete rays, chord error within {CHORD_BOUND:g} of "
              f"the diagonal of the exact chord of a ray moved by at most delta "
              f"({CHORD_BOUND:g} of the diagonal + {ULPS} ulps of the coordinates), "
              f"GPU RMSE <= {GPU_RMSE_BOUND}."]
    w_lines, w_failures = watertight_section(2000 if args.quick else rays, gpu_size, args.quick)
    lines += w_lines
    failures += w_failures
    lines += ["", f"Run took {(time.perf_counter() - started) / 60:.1f} min."]
    with open(os.path.join(args.out, "stability.md"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    for f in failures:
        print("FAIL:", f)
    print(f"wrote {os.path.join(args.out, 'stability.md')}:",
          "FAILED" if failures else "all bounds hold")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
