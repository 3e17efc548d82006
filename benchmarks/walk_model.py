"""The walk's cost model: what a frame reads and how long a face visit takes.

    /usr/bin/python3 benchmarks/walk_model.py [--datasets flange snappy voronoi] [--size 512]

Per dataset, with the benchmark's camera and transfer function
(benchmarks/bench.py) and the default mode (point data):

- the GPU frame (median of --frames) and the same frame with an opaque
  transfer function, where every ray stops in its first cell: the ray
  set-up alone. The walk's time is their difference;
- from the CPU tracer in float over the GPU records (the shader's twin), on
  an --rays x --rays grid of the same camera's pixel rays: the share of rays
  that hit, and per hitting ray the cells crossed, the face visits (the
  faces of the crossed cells: what the walk's loop over a cell's links
  reads) and the fanned face visits with their vertices;
- the bytes one face visit reads at least, from the layout
  (Module/FaceLinkedGPULayout.h): the plane and the links (24 bytes), and
  for a fanned face its vertex ids and points (2 or 4 + 16 bytes per
  vertex). Polygon tests at ties and beside fans read more;
- per face visit: core-nanoseconds ((frame - set-up) x cores / visits), and
  the frame's bytes against a memory bandwidth.

Prints a Markdown table. The bandwidth column assumes --bandwidth bytes per
second (default 3.35e12, NVIDIA's figure for the H100 SXM5's HBM3; the
PCIe H100 has 2.0e12): a frame could not read its records faster than
that, whatever the GPU's arithmetic.
"""

import argparse
import os
import statistics
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "Testing", "Python"))

import bench  # noqa: E402
import facelinked  # noqa: E402
from facelinked import scene  # noqa: E402
from lod_merge import camera_rays  # noqa: E402
from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402


def per_cell(out):
    """Faces, fanned faces and fanned faces' vertices per cell."""
    fd = out.GetFieldData()
    cells = vtk_to_numpy(fd.GetAbstractArray("FaceLinked.Cells"))
    FANNED = 1 << 5  # FlagBits::Fanned (Module/FaceLinkedStructure.h)
    fanned = (vtk_to_numpy(fd.GetAbstractArray("FaceLinked.Flags")) & FANNED) != 0
    offsets = vtk_to_numpy(fd.GetAbstractArray("FaceLinked.VertexOffsets"))
    sizes = np.diff(offsets)
    n = int(cells.max()) + 1
    faces, fans, fan_vertices = np.zeros(n), np.zeros(n), np.zeros(n)
    for side in (0, 1):
        c = cells[:, side]
        ok = c >= 0
        np.add.at(faces, c[ok], 1)
        np.add.at(fans, c[ok], fanned[ok])
        np.add.at(fan_vertices, c[ok], np.where(fanned, sizes, 0)[ok])
    return faces, fans, fan_vertices


def walk_counts(out, ren, n):
    from vtkmodules.vtkCommonCore import vtkDoubleArray, vtkIdList

    faces, fans, fan_vertices = per_cell(out)
    tracer = facelinked.vtkFaceLinkedRayTracer()
    tracer.SetInputData(out)
    tracer.SetPrecisionToFloat()
    if not tracer.Prepare():
        raise RuntimeError(tracer.GetLastError())
    ids, ts = vtkIdList(), vtkDoubleArray()
    hits, rows, failed = 0, [], 0
    for o, v in camera_rays(ren, n):
        k = tracer.TraceRay(o, v, ids, ts)
        if k < 0:
            failed += 1
            continue
        if k == 0:
            continue
        hits += 1
        c = np.array([ids.GetId(s) for s in range(k)])
        rows.append((k, faces[c].sum(), fans[c].sum(), fan_vertices[c].sum()))
    r = np.array(rows)
    return dict(hit_share=hits / n / n, crossings=r[:, 0].mean(), visits=r[:, 1].mean(),
                fan_visits=r[:, 2].mean(), fan_vertices=r[:, 3].mean(), failed=failed)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--datasets", nargs="+", default=["flange", "snappy", "voronoi"])
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--rays", type=int, default=128)
    ap.add_argument("--cores", type=int, default=os.cpu_count())
    ap.add_argument("--bandwidth", type=float, default=3.35e12)
    ap.add_argument("--cache", default=os.environ.get(
        "FACELINKED_CACHE", os.path.join(os.path.expanduser("~"), ".cache", "facelinked", "bench")))
    args = ap.parse_args(argv)
    print("| dataset | frame s | set-up s | hitting rays | cells crossed / ray | face visits / ray "
          "| of them fanned | bytes / visit (at least) | core-ns / visit | MB read / frame "
          "| at the bandwidth, ms |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name in args.datasets:
        _, grid, point_array, _ = bench.load_dataset(name, args.cache)
        f = facelinked.vtkFaceLinkedGrid()
        f.SetInputData(grid)
        f.Update()
        out = f.GetOutput()
        lo, hi = scene.array_range(out, point_array, "point")
        diag = scene.diagonal(out)
        prop = scene.default_property(lo, hi, diag / 20.0)
        ren = scene.default_renderer(out)
        # The layout's id width, from a small render whose window stays
        # open (a released mapper reports 0).
        _, probe, probe_win = scene.gpu_image(out, ren, prop, 16, 16, point_array, "point")
        id_bytes = 2 if probe.GetVertexIdBits() == 16 else 4
        probe_win.Finalize()
        times = {}
        for label, p in (("frame", prop), ("setup", bench.opaque_property(prop, lo, hi, diag))):
            mapper = facelinked.vtkFaceLinkedVolumeMapper()
            mapper.SetScalarMode(scene.SCALAR_MODES["point"])
            mapper.SelectScalarArray(point_array)
            times[label] = bench.time_mapper(mapper, out, p, ren, args.size, args.frames, 1e9)[0]
        w = walk_counts(out, ren, args.rays)
        rays = w["hit_share"] * args.size * args.size
        per_visit = 24 + w["fan_vertices"] / w["visits"] * (id_bytes + 16)
        visits = rays * w["visits"]
        ns = (times["frame"] - times["setup"]) * args.cores / visits * 1e9
        frame_bytes = visits * per_visit
        print(f"| {name} | {times['frame']:.3f} | {times['setup']:.3f} | {rays:,.0f} "
              f"({100 * w['hit_share']:.0f} %) | {w['crossings']:.1f} | {w['visits']:.0f} | "
              f"{w['fan_visits']:.0f} | {per_visit:.0f} | {ns:.0f} | {frame_bytes / 1e6:.0f} | "
              f"{1e3 * frame_bytes / args.bandwidth:.2f} |", flush=True)
        if w["failed"]:
            print(f"  ({w['failed']} rays of the CPU walk failed)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
