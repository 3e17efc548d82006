"""Command line: python3 -m facelinked {info,render,bench} ...

  info MESH [--json]       build the face-linked structure, print statistics
  render [MESH] [options]  volume-render to PNG with the GPU mapper (or
                           --backend cpu); no MESH: the embedded default
                           dataset, the OpenFOAM flange
  bench [options]          speed against error of every mode beside VTK's
                           mappers (benchmarks/bench.py in the source tree;
                           --stability for the stability report; --help)
"""

import argparse
import json
import sys
import time

from . import DEFAULT_DATASET, vtkFaceLinkedGrid
from . import scene


def _build(grid):
    f = vtkFaceLinkedGrid()
    f.SetInputData(grid)
    f.Update()
    return f


def statistics(f):
    """The filter's statistics as a dict (the names of FaceLinked.Statistics)."""
    return {
        "build_succeeded": bool(f.GetBuildSucceeded()),
        "cells": f.GetNumberOfCells(),
        "skipped_cells": f.GetNumberOfSkippedCells(),
        "faces": f.GetNumberOfFaces(),
        "boundary_faces": f.GetNumberOfBoundaryFaces(),
        "faces_per_cell_min": f.GetMinimumFacesPerCell(),
        "faces_per_cell_avg": round(f.GetAverageFacesPerCell(), 4),
        "faces_per_cell_max": f.GetMaximumFacesPerCell(),
        "max_vertices_per_face": f.GetMaximumVerticesPerFace(),
        "max_face_nonplanarity": f.GetMaximumFaceNonPlanarity(),
        "nonconvex_cells": f.GetNumberOfNonConvexCells(),
        "nonmanifold_faces": f.GetNumberOfNonManifoldFaces(),
        "duplicate_cells": f.GetNumberOfDuplicateCells(),
        "degenerate_faces": f.GetNumberOfDegenerateFaces(),
        "overlapping_faces": f.GetNumberOfOverlappingFaces(),
        "overlapping_cells": f.GetNumberOfOverlappingCells(),
        "bytes_per_face": round(f.GetBytesPerFace(), 3),
        "build_seconds": round(f.GetBuildTime(), 4),
        "error": f.GetLastError(),
    }


def cmd_info(args):
    grid = scene.read_mesh(args.mesh)
    f = _build(grid)
    stats = statistics(f)
    stats["mesh"] = args.mesh
    stats["input_cells"] = grid.GetNumberOfCells()
    stats["points"] = grid.GetNumberOfPoints()
    if args.json:
        print(json.dumps(stats, indent=2))
    else:
        width = max(len(k) for k in stats)
        for k, v in stats.items():
            print(f"{k:<{width}}  {v}")
    return 0 if stats["build_succeeded"] else 1


def cmd_render(args):
    path = args.mesh or DEFAULT_DATASET
    grid = scene.read_mesh(path)
    f = _build(grid)
    if not f.GetBuildSucceeded():
        print(f"error: cannot build the face-linked structure: {f.GetLastError()}", file=sys.stderr)
        return 1
    out = f.GetOutput()
    stats = statistics(f)
    name, assoc = scene.pick_array(out, args.array)
    if args.association:
        assoc = args.association
    lo, hi = scene.array_range(out, name, assoc)
    diag = scene.diagonal(out)
    prop = scene.default_property(lo, hi, diag / 20.0 * args.opacity_scale)
    ren = scene.default_renderer(out, args.azimuth, args.elevation, args.parallel)
    w, h = args.size
    t0 = time.perf_counter()
    if args.backend == "gpu":
        try:
            rgb, mapper, _ = scene.gpu_image(out, ren, prop, w, h, name, assoc, args.step,
                                             interpolation=args.interpolation,
                                             integration=args.integration)
        except RuntimeError as e:
            print(f"error: {e} (try --backend cpu)", file=sys.stderr)
            return 1
        backend = (f"gpu (vtkFaceLinkedVolumeMapper, EGL), {w}x{h}, {time.perf_counter() - t0:.2f} s "
                   f"incl. upload and shader compile, {mapper.GetBytesPerFace():.1f} GPU bytes/face")
        incomplete = mapper.GetNumberOfIncompleteRays()
        used = mapper.GetLastInterpolationMode()
    else:
        image, ref = scene.reference_image(out, ren, prop, w, h, name, assoc, args.step,
                                           interpolation=args.interpolation,
                                           integration=args.integration)
        rgb = scene.composite_over(scene.rgba_to_numpy(image))
        backend = (f"cpu reference, {w}x{h}, {time.perf_counter() - t0:.2f} s, "
                   f"{ref.GetNumberOfSegments()} cell segments")
        incomplete = ref.GetNumberOfIncompleteRays()
        used = ref.GetLastInterpolationMode()
    scene.write_png(rgb, args.out)
    print(f"mesh          {path}")
    print(f"cells         {stats['cells']} ({stats['faces']} faces, {stats['boundary_faces']} on the boundary)")
    print(f"faces/cell    {stats['faces_per_cell_min']} / {stats['faces_per_cell_avg']} / {stats['faces_per_cell_max']} (min/avg/max)")
    print(f"bytes/face    {stats['bytes_per_face']} (CPU structure)")
    print(f"build         {stats['build_seconds']} s")
    print(f"array         {name} ({assoc} data, range {lo:g} .. {hi:g})")
    print(f"backend       {backend}")
    names = {v: k for k, v in scene.INTERPOLATION.items()}
    print(f"mode          interpolation {names.get(used, used)}, integration {args.integration}")
    print(f"incomplete    {incomplete} rays")
    print(f"wrote         {args.out}")
    return 0 if incomplete == 0 else 1


def cmd_bench(argv):
    """Runs benchmarks/bench.py of the source tree this package was built
    from (its dataset generators live in the tree's Testing/ folder)."""
    import os
    import runpy

    try:
        from ._paths import SOURCE_DIR
    except ImportError:
        SOURCE_DIR = ""
    source = os.environ.get("FACELINKED_SOURCE_DIR", SOURCE_DIR)
    script = os.path.join(source, "benchmarks", "bench.py")
    if not os.path.exists(script):
        print(f"error: no benchmark at {script}: set FACELINKED_SOURCE_DIR to a FaceLinked "
              "source tree", file=sys.stderr)
        return 2
    sys.path.insert(0, os.path.dirname(script))
    bench = runpy.run_path(script, run_name="facelinked_bench")
    return bench["main"](argv)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["bench"]:
        return cmd_bench(argv[1:])
    parser = argparse.ArgumentParser(prog="python3 -m facelinked", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("info", help="print the face-linked structure's statistics")
    p.add_argument("mesh", help=".vtu, .vtk or OpenFOAM case")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_info)
    p = sub.add_parser("render", help="volume-render to a PNG")
    p.add_argument("mesh", nargs="?", help="mesh (default: the embedded OpenFOAM flange)")
    p.add_argument("--array", help="scalar array (default: active point scalars)")
    p.add_argument("--association", choices=("point", "cell"), help="force point or cell data")
    p.add_argument("--size", nargs=2, type=int, default=(512, 512), metavar=("W", "H"))
    p.add_argument("--out", default="facelinked.png")
    p.add_argument("--backend", default="gpu", choices=("gpu", "cpu"),
                   help="gpu: vtkFaceLinkedVolumeMapper in a headless EGL window (default); "
                        "cpu: the double-precision reference ray tracer")
    p.add_argument("--azimuth", type=float, default=30.0)
    p.add_argument("--elevation", type=float, default=30.0)
    p.add_argument("--parallel", action="store_true", help="parallel projection")
    p.add_argument("--step", type=float, default=0.0,
                   help="sample distance (world units; 0 = diagonal/500 on the GPU, "
                        "diagonal/1000 on the CPU)")
    p.add_argument("--opacity-scale", type=float, default=1.0,
                   help="multiplies the scalar opacity unit distance (larger = more transparent)")
    p.add_argument("--interpolation", default="auto", choices=sorted(scene.INTERPOLATION),
                   help="auto (default: cell for cell data, linear for point data), cell, linear "
                        "or meanvalue (3D mean value coordinates, sampled)")
    p.add_argument("--integration", default="pre", choices=sorted(scene.INTEGRATION),
                   help="pre (pre-integrated, default) or sampled")
    p.set_defaults(func=cmd_render)
    sub.add_parser("bench", help="speed against error of every mode beside VTK's mappers "
                                 "(bench --help for its options)")
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
