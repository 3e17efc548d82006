"""Command line: python3 -m facelinked {info,render,bench} ...

  info MESH [--json]       build the face-linked structure, print statistics
  render [MESH] [options]  volume-render to PNG with the GPU mapper (or
                           --backend cpu); no MESH: the embedded default
                           dataset, the OpenFOAM flange
  bench [options]          speed against error of every mode beside VTK's
                           mappers (benchmarks/bench.py in the source tree;
                           --stability for the stability report, --scale
                           for the scale benchmark; --help)
"""

import argparse
import json
import os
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
        "fanned_faces": f.GetNumberOfFannedFaces(),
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


class UsageError(ValueError):
    """A command-line argument that cannot work: reported as argparse does."""


def _warn(text):
    print(f"warning: {text}", file=sys.stderr)


def cmd_render(args):
    folder = os.path.dirname(os.path.abspath(args.out))
    if not os.path.isdir(folder):
        raise UsageError(f"--out {args.out}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise UsageError(f"--out {args.out}: the folder {folder} is not writable")
    path = args.mesh or DEFAULT_DATASET
    grid = scene.read_mesh(path)
    f = _build(grid)
    if not f.GetBuildSucceeded():
        print(f"error: cannot build the face-linked structure: {f.GetLastError()}", file=sys.stderr)
        return 1
    out = f.GetOutput()
    stats = statistics(f)
    name, assoc = scene.pick_array(out, args.array, args.association)
    summary = scene.array_summary(out, name, assoc)
    if summary.finite == 0:
        raise ValueError(f"the {assoc} array {name!r} has no finite value ({summary.nan} NaN, "
                         f"{summary.infinite} infinite): there is nothing to render")
    if summary.infinite:
        _warn(f"the {assoc} array {name!r} has {summary.infinite} infinite values: they are drawn "
              "as NaN values are (transparent)")
    lo, hi = summary.lo, summary.hi
    if hi == lo:
        _warn(f"the {assoc} array {name!r} is constant ({lo:g}): the transfer function is "
              "centred on that value, so the mesh shows in one colour")
    bounds, bad = scene.finite_bounds(out)
    if bad:
        _warn(f"{bad} points have an infinite or NaN coordinate: they and their cells are left "
              "out (of the picture and of the camera's framing)")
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
    if not scene.write_png(rgb, args.out) or not os.path.isfile(args.out):
        print(f"error: could not write {args.out}", file=sys.stderr)
        return 1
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


def _positive_int(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"{value} is not a positive size")
    return value


def _positive_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not value > 0.0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"{text} is not a positive finite number")
    return value


def _non_negative_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not value >= 0.0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"{text} is not a non-negative finite number")
    return value


def _finite_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if value != value or value in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"{text} is not a finite number")
    return value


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
    p.set_defaults(func=cmd_info, parser=p)
    p = sub.add_parser("render", help="volume-render to a PNG")
    p.add_argument("mesh", nargs="?", help="mesh (default: the embedded OpenFOAM flange)")
    p.add_argument("--array", help="scalar array (default: active point scalars)")
    p.add_argument("--association", choices=("point", "cell"), help="force point or cell data")
    p.add_argument("--size", nargs=2, type=_positive_int, default=(512, 512), metavar=("W", "H"))
    p.add_argument("--out", default="facelinked.png")
    p.add_argument("--backend", default="gpu", choices=("gpu", "cpu"),
                   help="gpu: vtkFaceLinkedVolumeMapper in a headless EGL window (default); "
                        "cpu: the double-precision reference ray tracer")
    p.add_argument("--azimuth", type=_finite_float, default=30.0)
    p.add_argument("--elevation", type=_finite_float, default=30.0)
    p.add_argument("--parallel", action="store_true", help="parallel projection")
    p.add_argument("--step", type=_non_negative_float, default=0.0,
                   help="sample distance (world units; 0 = diagonal/500 on the GPU, "
                        "diagonal/1000 on the CPU)")
    p.add_argument("--opacity-scale", type=_positive_float, default=1.0,
                   help="multiplies the scalar opacity unit distance (larger = more transparent)")
    p.add_argument("--interpolation", default="auto", choices=sorted(scene.INTERPOLATION),
                   help="auto (default: cell for cell data, linear for point data), cell, linear "
                        "or meanvalue (3D mean value coordinates, sampled)")
    p.add_argument("--integration", default="pre", choices=sorted(scene.INTEGRATION),
                   help="pre (pre-integrated, default) or sampled")
    p.set_defaults(func=cmd_render, parser=p)
    sub.add_parser("bench", help="speed against error of every mode beside VTK's mappers "
                                 "(bench --help for its options)")
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except UsageError as e:
        # As argparse reports a bad argument: the command's usage, the
        # reason, exit status 2.
        args.parser.error(str(e))
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
