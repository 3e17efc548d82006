#!/usr/bin/python3
"""Level of detail by merging cells, measured before building it (issue 13).

    /usr/bin/python3 benchmarks/lod_merge.py [--datasets flange squarebend]
                                             [--out DIR] [--frames 5] [--size 512]

The paper (section 6) proposes coarser levels made by merging neighbouring
cells: the merged cell's faces are the faces of its parts that it keeps, one
loop of links over them. Whether such a level renders faster depends only on
the walk's cost per cell, so this script measures that first, without the
levels-in-one-structure machinery: it writes each merged level as a mesh of
its own (each merged cell a VTK_POLYHEDRON with exactly the faces the level's
links would loop over) and renders it with the unchanged mapper, which walks
the same loops a level would.

Levels, for each dataset:
  level 0      the input.
  pairs k      k rounds of pairing: every cell merges with the neighbour
               (across an interior face) whose mean vertex value is closest,
               if that neighbour is still unpaired in this round; so level k
               has about 2^-k of the cells.
  transparent  the transfer function hides the lower half of the field's
               range (opacity 0 below the median of the point values); cells
               whose every vertex lies there are fully transparent, and
               connected runs of them merge (breadth first, up to CAP cells
               per merged cell, CAP 8, 64 and unbounded). Rendered with that
               transfer function, against level 0 with it.

Per level: cells, faces, average and largest faces per cell; the GPU frame
(default mode, point field, median of --frames after a warm-up, EGL,
size x size); RGB RMSE against level 0's GPU image; incomplete rays; and
from the CPU reference walk of a 48 x 48 grid of the same camera's rays,
crossings per hitting ray and face visits per hitting ray (the sum over
the crossed cells of their face counts: what the walk's loop over a cell's
links reads).

Writes DIR/lod_merge.csv and DIR/lod_merge.md.
"""

import argparse
import csv
import math
import os
import statistics
import sys
from collections import deque

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "Testing", "Python"))

import bench  # noqa: E402
import facelinked  # noqa: E402
import facelinked_meshes as M  # noqa: E402
from facelinked import scene  # noqa: E402
from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402

DATASETS = {
    "flange": lambda cache: scene.read_mesh(facelinked.DEFAULT_DATASET),
    "squarebend": lambda cache: _squarebend(cache),
}


def _squarebend(cache):
    import subprocess

    path = os.path.join(cache, "squarebend_T.vtu")
    if not os.path.exists(path):
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(
            [os.path.dirname(os.path.dirname(facelinked.__file__)), env.get("PYTHONPATH", "")])
        subprocess.run(["bash", os.path.join(os.path.dirname(HERE), "Testing", "Data", "generate",
                                             "make_squarebend_dual.sh"), path, "--solve"],
                       check=True, env=env)
    return scene.read_mesh(path)


# --- merging ----------------------------------------------------------------------


def neighbours(cells):
    owner = {}
    for c, faces in enumerate(cells):
        for f in faces:
            owner.setdefault(frozenset(f), []).append(c)
    nb = [set() for _ in cells]
    for cs in owner.values():
        if len(cs) == 2:
            nb[cs[0]].add(cs[1])
            nb[cs[1]].add(cs[0])
    return nb


def union(cells, members):
    """The faces of the merged cell: every face of its members named once
    (faces named twice are between two members and go)."""
    count = {}
    for c in members:
        for f in cells[c]:
            key = frozenset(f)
            count[key] = count.get(key, 0) + 1
    return [f for c in members for f in cells[c] if count[frozenset(f)] == 1]


def closed(faces):
    """Whether every edge of the merged cell is used by exactly two of its
    faces: cells that touch only along an edge or at a vertex do not merge
    into one (the builder refuses such a cell as not closed)."""
    count = {}
    for f in faces:
        for a, b in zip(f, f[1:] + f[:1]):
            key = (a, b) if a < b else (b, a)
            count[key] = count.get(key, 0) + 1
    return all(n == 2 for n in count.values())


def pair_round(cells, value):
    nb = neighbours(cells)
    mean = [np.mean([value[v] for f in faces for v in f]) for faces in cells]
    group = [-1] * len(cells)
    out = []
    for c in range(len(cells)):
        if group[c] >= 0:
            continue
        faces = cells[c]
        members = [c]
        for d in sorted((d for d in nb[c] if group[d] < 0), key=lambda d: (abs(mean[d] - mean[c]), d)):
            merged = union(cells, [c, d])
            if closed(merged):
                members.append(d)
                faces = merged
                break
        for m in members:
            group[m] = len(out)
        out.append(faces)
    return out


class Cluster:
    """A merged cell grown one cell at a time: its boundary faces and how
    many of them use each edge, kept incrementally."""

    def __init__(self, cells, c):
        self.cells = cells
        self.faces = {}
        self.edges = {}
        self.members = []
        self.add(c)

    @staticmethod
    def _edges(f):
        for a, b in zip(f, f[1:] + f[:1]):
            yield (a, b) if a < b else (b, a)

    def _toggle(self, f, sign):
        for e in self._edges(f):
            self.edges[e] = self.edges.get(e, 0) + sign

    def add(self, c):
        """Adds cell c if the result stays closed (see closed()); returns
        whether it did."""
        changes = []
        for f in self.cells[c]:
            key = frozenset(f)
            if key in self.faces:
                changes.append((key, self.faces.pop(key), -1))
            else:
                self.faces[key] = f
                changes.append((key, f, +1))
            self._toggle(changes[-1][1], changes[-1][2])
        touched = {e for f in self.cells[c] for e in self._edges(f)}
        if all(self.edges.get(e, 0) in (0, 2) for e in touched):
            self.members.append(c)
            return True
        for key, f, sign in reversed(changes):
            self._toggle(f, -sign)
            if sign > 0:
                del self.faces[key]
            else:
                self.faces[key] = f
        return False


def transparent_merge(cells, transparent, cap):
    nb = neighbours(cells)
    done = [False] * len(cells)
    out = []
    for c in range(len(cells)):
        if done[c]:
            continue
        done[c] = True
        if not transparent[c]:
            out.append(cells[c])
            continue
        cluster = Cluster(cells, c)
        queue = deque([c])
        while queue and (cap is None or len(cluster.members) < cap):
            for d in sorted(nb[queue.popleft()]):
                if (not done[d] and transparent[d] and (cap is None or len(cluster.members) < cap)
                        and cluster.add(d)):
                    done[d] = True
                    queue.append(d)
        out.append(list(cluster.faces.values()))
    return out


def to_grid(source, cells):
    from vtkmodules.vtkCommonCore import vtkIdList
    from vtkmodules.vtkCommonDataModel import VTK_POLYHEDRON, vtkUnstructuredGrid

    g = vtkUnstructuredGrid()
    g.SetPoints(source.GetPoints())
    g.GetPointData().ShallowCopy(source.GetPointData())
    g.Allocate(len(cells))
    for faces in cells:
        stream = vtkIdList()
        stream.InsertNextId(len(faces))
        for f in faces:
            stream.InsertNextId(len(f))
            for v in f:
                stream.InsertNextId(int(v))
        g.InsertNextCell(VTK_POLYHEDRON, stream)
    return g


# --- measuring --------------------------------------------------------------------


def camera_rays(ren, n):
    cam = ren.GetActiveCamera()
    p = np.array(cam.GetPosition())
    d = np.array(cam.GetFocalPoint()) - p
    d /= np.linalg.norm(d)
    up = np.array(cam.GetViewUp())
    right = np.cross(d, up)
    right /= np.linalg.norm(right)
    up = np.cross(right, d)
    h = math.tan(math.radians(cam.GetViewAngle()) / 2.0)
    for j in range(n):
        for i in range(n):
            x = (2.0 * (i + 0.5) / n - 1.0) * h
            y = (2.0 * (j + 0.5) / n - 1.0) * h
            yield p, d + x * right + y * up


def walk_counts(grid, cells, ren, n):
    from vtkmodules.vtkCommonCore import vtkDoubleArray, vtkIdList

    tracer = facelinked.vtkFaceLinkedRayTracer()
    tracer.SetInputData(grid)
    if not tracer.Prepare():
        raise RuntimeError(tracer.GetLastError())
    ids, ts = vtkIdList(), vtkDoubleArray()
    crossings, visits, failed = [], [], 0
    for o, v in camera_rays(ren, n):
        k = tracer.TraceRay(o, v, ids, ts)
        if k < 0:
            failed += 1
        elif k > 0:
            crossings.append(k)
            visits.append(sum(len(cells[ids.GetId(s)]) for s in range(k)))
    return (float(np.mean(crossings)) if crossings else 0.0,
            float(np.mean(visits)) if visits else 0.0, failed)


def measure(name, label, grid, cells, prop, args, reference):
    f = facelinked.vtkFaceLinkedGrid()
    f.SetInputData(grid)
    f.Update()
    if not f.GetBuildSucceeded():
        raise RuntimeError(f"{name} {label}: {f.GetLastError()}")
    out = f.GetOutput()
    ren = scene.default_renderer(out)
    mapper = facelinked.vtkFaceLinkedVolumeMapper()
    med, _, image, _, stats = bench.time_mapper(mapper, out, prop, ren, args.size, args.frames, 600)
    rmse = (float(np.sqrt(np.mean((image[..., :3] - reference[..., :3]) ** 2)))
            if reference is not None else 0.0)
    crossings, visits, failed = walk_counts(out, cells, scene.default_renderer(out), args.rays)
    sizes = [len(c) for c in cells]
    row = {"dataset": name, "level": label, "cells": len(cells), "faces": f.GetNumberOfFaces(),
           "faces_per_cell": statistics.mean(sizes), "max_faces_per_cell": max(sizes),
           "frame_s": med, "rmse_vs_level0": rmse, "incomplete": stats["incomplete"],
           "crossings_per_ray": crossings, "face_visits_per_ray": visits,
           "cpu_failed_rays": failed}
    print("  " + ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                           for k, v in row.items() if k != "dataset"), flush=True)
    return row, image


def run_dataset(name, args):
    print(f"{name}:", flush=True)
    grid = DATASETS[name](args.cache)
    array = "T"
    cells = [[tuple(int(v) for v in f) for f in faces] for faces in M.cell_faces(grid)]
    value = vtk_to_numpy(grid.GetPointData().GetArray(array)).astype(float)
    grid.GetPointData().SetActiveScalars(array)
    lo, hi = float(value.min()), float(value.max())
    rows = []

    f = facelinked.vtkFaceLinkedGrid()
    f.SetInputData(grid)
    f.Update()
    diag = scene.diagonal(f.GetOutput())
    prop = scene.default_property(lo, hi, diag / 20.0)
    row, ref = measure(name, "0", grid, cells, prop, args, None)
    rows.append(row)
    level = cells
    for k in range(1, args.pair_rounds + 1):
        level = pair_round(level, value)
        row, _ = measure(name, f"pairs {k}", to_grid(grid, level), level, prop, args, ref)
        rows.append(row)

    # The transfer function that hides the lower half of the values.
    median = float(np.median(value))
    half = scene.default_property(lo, hi, diag / 20.0)
    opacity = half.GetScalarOpacity()
    opacity.RemoveAllPoints()
    opacity.AddPoint(lo, 0.0)
    opacity.AddPoint(median, 0.0)
    opacity.AddPoint(median + 1e-6 * (hi - lo), 0.05)
    opacity.AddPoint(hi, 0.6)
    transparent = [max(value[v] for fc in faces for v in fc) < median for faces in cells]
    row, ref_half = measure(name, "0, half hidden", grid, cells, half, args, None)
    rows.append(row)
    for cap in (8, 64, None):
        level = transparent_merge(cells, transparent, cap)
        label = f"transparent, cap {cap if cap else 'none'}"
        row, _ = measure(name, label, to_grid(grid, level), level, half, args, ref_half)
        rows.append(row)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--datasets", nargs="+", default=["flange", "squarebend"], choices=DATASETS)
    ap.add_argument("--out", default="lod-results")
    ap.add_argument("--cache", default=os.environ.get("FACELINKED_CACHE", bench.DEFAULT_CACHE))
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--rays", type=int, default=48, help="n: the CPU walk counts n x n rays")
    ap.add_argument("--pair-rounds", type=int, default=3)
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    os.makedirs(args.cache, exist_ok=True)
    rows = []
    for name in args.datasets:
        rows += run_dataset(name, args)
    keys = list(rows[0])
    with open(os.path.join(args.out, "lod_merge.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    lines = ["| dataset | level | cells | faces/cell (max) | frame | RMSE vs level 0 | incomplete "
             "| crossings/ray | face visits/ray |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['dataset']} | {r['level']} | {r['cells']:,} | {r['faces_per_cell']:.1f} "
                     f"({r['max_faces_per_cell']}) | {r['frame_s']:.3f} s | {r['rmse_vs_level0']:.4f} "
                     f"| {r['incomplete']} | {r['crossings_per_ray']:.1f} "
                     f"| {r['face_visits_per_ray']:.0f} |")
    with open(os.path.join(args.out, "lod_merge.md"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
