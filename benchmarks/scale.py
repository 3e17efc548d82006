#!/usr/bin/python3
"""Scale: build memory and time, GPU bytes, upload and frame time of large
grids, one separate process per grid (issue 12).

    python3 -m facelinked bench --scale [--scale-cases hex1m hex4m hex16m poly1m]
                                        [--out DIR] [--size 512] [--frames 3]
    (or /usr/bin/python3 benchmarks/scale.py ...)

Cases:
  hex4k, hex64k, hex1m, hex4m, hex16m   an n x n x n block of VTK_HEXAHEDRON
      cells (n = 16, 40, 100, 160, 252: 4,096 to 16,003,008 cells), interior points
      moved by 0.2 U(-1, 1) of the spacing (non-planar faces, as hex1m of
      the main benchmark), point field "wave" as float32. Generated in the
      worker with numpy straight into VTK arrays (no Python loop per cell).
  poly1m   OpenFOAM polyDualMesh of the squareBend tutorial's blockMesh refined
      by 2.2 per axis (Testing/Data/generate/make_squarebend_dual.sh
      --divisor 0.45): 1,261,575 polyhedra, warped and partly non-convex,
      field "wave"; generated once into --cache (about 2 minutes).

For each case a fresh worker process generates (or reads) the grid, then:
  build    vtkFaceLinkedGrid::Update(): seconds, and the process's peak
           resident memory so far (getrusage ru_maxrss: generation included,
           which peaks lower), also less the resident memory before the build;
           ns per face-vertex reference of the input cells.
  render   vtkFaceLinkedVolumeMapper, point field, default mode, a size x size
           headless EGL window: the first frame (structure load, BVH, packing,
           upload, shader compilation) and the median of --frames frames after
           it; GPU bytes (GetGPUMemoryBytes, per face GetBytesPerFace, per
           cell); incomplete rays; the process's peak resident memory at the end.
A worker that fails (out of memory, a GL limit) is reported with its error:
the table says whether the case fit.

--mpi 1 2 4: the hex cases of --mpi-cases (default: those of --scale-cases)
also go through ParaView: benchmarks/scale_pv.py under mpiexec -np N
facelinked-pvbatch --symmetric, which reports each rank's peak resident
memory, the frame times and the image; the images of N > 1 ranks must match
the 1-rank one within RMSE 0.01 over the pixels neither gave up (magenta
pixels, rays over llvmpipe's loop budget, are counted apart).

Writes DIR/scale.csv and DIR/scale.md; exits 1 unless every case fit.
"""

import argparse
import csv
import json
import os
import resource
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

HEX_CASES = {"hex4k": 16, "hex64k": 40, "hex1m": 100, "hex4m": 160, "hex16m": 252}
CASES = list(HEX_CASES) + ["poly1m"]
DEFAULT_CASES = ["hex1m", "hex4m", "hex16m", "poly1m"]
POLY_DIVISOR = "0.45"
# A distributed image against the 1-rank one: the pieces' k-d boxes order the
# compositing, so rays through cells that straddle a split differ slightly
# (docs/paraview.md: RMSE 0.0015 and 0.0019 on the flange).
MPI_RMSE_BOUND = 0.01


def rss_now():
    """Resident bytes of this process now (VmRSS)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    return 0


def peak_rss():
    """Peak resident bytes of this process so far (ru_maxrss is in KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def hex_points(n, amplitude=0.2, seed=1):
    """The (n+1)^3 lattice points of unit spacing, x fastest, interior points
    moved by amplitude * U(-1, 1) per axis (numpy's default_rng(seed)), so
    that the hexahedra's faces are not planar while the boundary stays the
    flat box [0, n]^3."""
    import numpy as np

    m = n + 1
    axis = np.arange(m, dtype=np.float64)
    pts = np.empty((m ** 3, 3))
    lattice = np.meshgrid(axis, axis, axis, indexing="ij")  # (k, j, i): x fastest
    for a in range(3):
        pts[:, a] = lattice[2 - a].ravel()
    del lattice
    rng = np.random.default_rng(seed)
    interior = np.all((pts > 0.5) & (pts < n - 0.5), axis=1)
    pts[interior] += amplitude * rng.uniform(-1.0, 1.0, size=(int(interior.sum()), 3))
    return pts


def hex_block(n):
    """The n^3 block of VTK_HEXAHEDRON cells on hex_points(n), with the
    point field "wave" (float32). Built with numpy straight into the grid's
    arrays (no Python loop per cell): the grid a reader of a .vtu with
    64-bit ids would hold."""
    import numpy as np
    from vtkmodules.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray
    from vtkmodules.vtkCommonCore import vtkPoints
    from vtkmodules.vtkCommonDataModel import VTK_HEXAHEDRON, vtkCellArray, vtkUnstructuredGrid

    m = n + 1
    pts = hex_points(n)
    c = np.arange(n, dtype=np.int64)
    kk, jj, ii = np.meshgrid(c, c, c, indexing="ij")
    base = (ii + m * (jj + m * kk)).ravel()
    del ii, jj, kk
    conn = np.empty((base.size, 8), np.int64)
    for q, (a, b, d) in enumerate([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0),
                                   (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]):
        conn[:, q] = base + a + m * (b + m * d)
    del base
    cells = vtkCellArray()
    cells.SetData(numpy_to_vtkIdTypeArray(np.arange(0, conn.size + 1, 8, dtype=np.int64), deep=True),
                  numpy_to_vtkIdTypeArray(conn.ravel(), deep=True))
    del conn
    grid = vtkUnstructuredGrid()
    points = vtkPoints()
    points.SetData(numpy_to_vtk(pts, deep=True))
    grid.SetPoints(points)
    grid.SetCells(VTK_HEXAHEDRON, cells)
    u = pts / float(n)  # the block's bounds are [0, n]^3
    del pts
    wave = (0.5 + 0.3 * np.sin(2 * np.pi * 1.3 * u[:, 0]) * np.cos(2 * np.pi * 1.1 * u[:, 1])
            + 0.2 * u[:, 2]).astype(np.float32)
    del u
    array = numpy_to_vtk(wave, deep=True)
    array.SetName("wave")
    grid.GetPointData().AddArray(array)
    grid.GetPointData().SetActiveScalars("wave")
    return grid


def write_block(n, directory):
    """The n^3 block as one .vtu (base64 appended data, uncompressed), for
    the ranks of pvbatch: rank 0 reads it and ParaView redistributes the
    cells. Returns its path.

    Not a .pvtu of slabs, which would let every rank read its own piece:
    ParaView 5.11's redistribution crashed on 2 ranks, SIGSEGV in
    vtkExtractCells, on .pvtu files of 4 slabs (their pieces read back
    intact): its RedistributeDataSet filter alone on the 70^3 block, the
    representation's ordered compositing on the 160^3 block; not on those of
    40^3 and 100^3, and not on one .vtu of each. Raw appended pieces crashed
    it even at 10^3 (docs/scale.md)."""
    from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridWriter

    os.makedirs(directory, exist_ok=True)
    path = os.path.join(directory, f"hex{n}.vtu")
    if os.path.exists(path):
        return path
    w = vtkXMLUnstructuredGridWriter()
    w.SetFileName(path + ".part")
    w.SetInputData(hex_block(n))
    w.SetDataModeToAppended()
    w.SetCompressorTypeToNone()
    w.SetHeaderTypeToUInt64()
    if not w.Write():
        raise RuntimeError(f"cannot write {path}")
    os.replace(path + ".part", path)
    return path


def poly_path(cache):
    return os.path.join(cache, f"squarebend_dual_{POLY_DIVISOR}.vtu")


def make_poly(cache):
    path = poly_path(cache)
    if not os.path.exists(path):
        os.makedirs(cache, exist_ok=True)
        print(f"  generating {path} (polyDualMesh, a few minutes)", flush=True)
        import facelinked  # the built package (the source tree's has no compiled module)

        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([os.path.dirname(os.path.dirname(facelinked.__file__)),
                                             env.get("PYTHONPATH", "")])
        subprocess.run(["bash", os.path.join(ROOT, "Testing", "Data", "generate",
                                             "make_squarebend_dual.sh"), path + ".part",
                        "--divisor", POLY_DIVISOR], check=True, env=env)
        os.replace(path + ".part", path)
    return path


def worker(case, size, frames, cache):
    """One case in this process; returns the result row."""
    import facelinked
    from facelinked import scene
    from vtkmodules.vtkRenderingCore import vtkVolume

    row = dict(case=case)
    t0 = time.perf_counter()
    if case in HEX_CASES:
        grid = hex_block(HEX_CASES[case])
    else:
        grid = scene.read_mesh(poly_path(cache))
    row["input_s"] = time.perf_counter() - t0
    row["cells"] = grid.GetNumberOfCells()
    row["points"] = grid.GetNumberOfPoints()
    row["grid_mb"] = grid.GetActualMemorySize() / 1024.0
    before = rss_now()
    row["rss_before_build_gb"] = before / 1e9

    f = facelinked.vtkFaceLinkedGrid()
    f.SetInputData(grid)
    t0 = time.perf_counter()
    f.Update()
    row["build_s"] = time.perf_counter() - t0
    row["build_peak_gb"] = peak_rss() / 1e9
    row["build_extra_gb"] = (peak_rss() - before) / 1e9
    if not f.GetBuildSucceeded():
        row["error"] = f.GetLastError()
        return row
    out = f.GetOutput()
    row["faces"] = f.GetNumberOfFaces()
    row["cpu_bytes_per_face"] = f.GetBytesPerFace()
    # Face-vertex references of the input cells: every interior face is named
    # by two cells, a boundary face by one.
    import numpy as np
    from vtkmodules.util.numpy_support import vtk_to_numpy
    fd = out.GetFieldData()
    offsets = vtk_to_numpy(fd.GetArray("FaceLinked.VertexOffsets"))
    back = vtk_to_numpy(fd.GetArray("FaceLinked.Links"))[:, 1]
    counts = np.diff(offsets)
    refs = int(2 * counts.sum() - counts[back == 0xFFFFFFFF].sum())
    del offsets, back, counts
    row["refs"] = refs
    row["build_ns_per_ref"] = row["build_s"] / refs * 1e9 if refs else None
    del grid, f

    win = facelinked.vtkFaceLinkedEGLRenderWindow()
    if not win.InitializeEGL():
        row["error"] = "no EGL context: " + win.GetEGLError()
        return row
    win.SetSize(size, size)
    ren = scene.default_renderer(out)
    win.AddRenderer(ren)
    lo, hi = scene.array_range(out, "wave", "point")
    prop = scene.default_property(lo, hi, scene.diagonal(out) / 20.0)
    mapper = facelinked.vtkFaceLinkedVolumeMapper()
    mapper.SetScalarMode(scene.SCALAR_MODES["point"])
    mapper.SelectScalarArray("wave")
    mapper.SetInputData(out)
    vol = vtkVolume()
    vol.SetMapper(mapper)
    vol.SetProperty(prop)
    ren.AddVolume(vol)
    t0 = time.perf_counter()
    win.Render()
    win.WaitForCompletion()
    row["first_frame_s"] = time.perf_counter() - t0
    if mapper.GetGPUMemoryBytes() == 0:
        row["error"] = "nothing uploaded (see the mapper's error above)"
        return row
    times = []
    for _ in range(frames):
        t0 = time.perf_counter()
        win.Render()
        win.WaitForCompletion()
        times.append(time.perf_counter() - t0)
    row["frame_s"] = statistics.median(times)
    row["gpu_bytes"] = mapper.GetGPUMemoryBytes()
    row["gpu_bytes_per_face"] = mapper.GetBytesPerFace()
    row["vertex_id_bits"] = mapper.GetVertexIdBits()
    row["implicit_offsets"] = "yes" if mapper.GetImplicitVertexOffsets() else "no"
    row["gpu_bytes_per_cell"] = row["gpu_bytes"] / row["cells"]
    row["incomplete"] = mapper.GetNumberOfIncompleteRays()
    row["render_peak_gb"] = peak_rss() / 1e9
    win.Finalize()
    return row


COLUMNS = ["case", "cells", "points", "faces", "refs", "grid_mb", "input_s", "build_s",
           "build_ns_per_ref", "rss_before_build_gb", "build_peak_gb", "build_extra_gb",
           "cpu_bytes_per_face", "first_frame_s", "frame_s", "gpu_bytes", "gpu_bytes_per_face",
           "vertex_id_bits", "implicit_offsets", "gpu_bytes_per_cell", "incomplete", "render_peak_gb", "ranks", "rank_peak_gb",
           "total_peak_gb", "rmse_vs_np1", "max_vs_np1", "magenta", "magenta_np1", "fit", "error"]


def run_case(case, args):
    if case == "poly1m":
        try:
            make_poly(args.cache)
        except (subprocess.CalledProcessError, OSError) as e:
            return dict(case=case, error=f"cannot generate the mesh: {e}", fit="no")
    cmd = [sys.executable, os.path.abspath(__file__), "--worker", case, "--size", str(args.size),
           "--frames", str(args.frames), "--cache", args.cache]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    row = None
    for line in proc.stdout.splitlines():
        if line.startswith("ROW "):
            row = json.loads(line[4:])
    if row is None:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
        why = "killed by signal %d (out of memory?)" % -proc.returncode if proc.returncode < 0 \
            else " / ".join(tail) or f"exit status {proc.returncode}"
        row = dict(case=case, error=why)
    row["fit"] = "yes" if "error" not in row and row.get("incomplete") == 0 else "no"
    row["wall_s"] = time.perf_counter() - t0
    return row


def pvbatch_launcher():
    """facelinked-pvbatch: $FACELINKED_PVBATCH, the build tree's, or on PATH."""
    import shutil

    for candidate in (os.environ.get("FACELINKED_PVBATCH"),
                      os.path.join(ROOT, "build", "bin", "facelinked-pvbatch"),
                      shutil.which("facelinked-pvbatch")):
        if candidate and os.access(candidate, os.X_OK):
            return candidate
    raise RuntimeError("no facelinked-pvbatch: build the ParaView plugin or set FACELINKED_PVBATCH")


def run_mpi(case, ranks, args):
    """The case's block through ParaView on `ranks` ranks (scale_pv.py)."""
    import glob
    import numpy as np

    path = write_block(HEX_CASES[case], os.path.join(args.cache, "blocks"))
    out = os.path.join(args.out, f"mpi_{case}_np{ranks}")
    for old in glob.glob(os.path.join(out, "*")):
        os.remove(old)
    # --symmetric: every rank runs the script, so that each reports its memory.
    launch = [pvbatch_launcher(), "--symmetric"]
    if ranks > 1:
        launch = ["mpiexec", "--allow-run-as-root", "--oversubscribe", "-np", str(ranks)] + launch
    # Xvfb with -noreset: see docs/paraview.md (ranks' start-up probes).
    cmd = ["xvfb-run", "-a", "-s", "-noreset -screen 0 1024x768x24"] + launch + [
        os.path.join(HERE, "scale_pv.py"), path, str(HEX_CASES[case]), out, str(args.size),
        str(args.frames)]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    row = dict(case=f"{case} pvbatch np{ranks}", ranks=ranks, wall_s=time.perf_counter() - t0)
    parts = []
    for r in range(ranks):
        try:
            with open(os.path.join(out, f"rank{r}.json")) as f:
                parts.append(json.load(f))
        except OSError:
            pass
    if proc.returncode != 0 or len(parts) != ranks:
        tail = (proc.stderr + proc.stdout).strip().splitlines()[-3:]
        row["error"] = f"status {proc.returncode}: " + " / ".join(tail)
        row["fit"] = "no"
        return row
    with open(os.path.join(out, "pvbatch.log"), "w") as f:
        f.write(proc.stdout + proc.stderr)
    zero = [p for p in parts if p["rank"] == 0][0]
    row.update(cells=HEX_CASES[case] ** 3, first_frame_s=zero["first_frame_s"], frame_s=zero["frame_s"],
               rank_peak_gb=max(p["peak_gb"] for p in parts),
               total_peak_gb=sum(p["peak_gb"] for p in parts))
    image = os.path.join(out, "image.png")
    one = os.path.join(args.out, f"mpi_{case}_np1", "image.png")
    if ranks > 1 and os.path.exists(one):
        from facelinked import scene

        a, b = scene.read_png(image), scene.read_png(one)
        # Pixels a mapper gave up are magenta (1, 0, 1) and warned about (a
        # ray over llvmpipe's loop budget, docs/gpu.md): counted apart, and
        # left out of the comparison. One rank's rays through the 16M block
        # are longer than those of each of 2 ranks, and 928 of them ran out.
        def magenta(x):
            return (x[..., 0] > 0.99) & (x[..., 1] < 0.01) & (x[..., 2] > 0.99)
        row["magenta"], row["magenta_np1"] = int(magenta(a).sum()), int(magenta(b).sum())
        keep = ~(magenta(a) | magenta(b))
        d = (a - b)[keep]
        row["rmse_vs_np1"] = float(np.sqrt(np.mean(d ** 2))) if d.size else 0.0
        row["max_vs_np1"] = float(np.abs(d).max()) if d.size else 0.0
    errors = [line for line in (proc.stdout + proc.stderr).splitlines()
              if "ERROR" in line or "ERR|" in line]
    if errors:
        row["error"] = errors[0]
    elif row.get("rmse_vs_np1", 0.0) > MPI_RMSE_BOUND:
        row["error"] = f"the image differs from one rank's by RMSE {row['rmse_vs_np1']:.4f}"
    row["fit"] = "no" if "error" in row else "yes"
    return row


def fmt(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def write(rows, out):
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "scale.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: fmt(r.get(k)) for k in COLUMNS})
    single = [r for r in rows if "ranks" not in r]
    mpi = [r for r in rows if "ranks" in r]
    tables = [(single, ["case", "cells", "faces", "build_s", "build_ns_per_ref", "build_peak_gb",
                        "gpu_bytes_per_face", "vertex_id_bits", "implicit_offsets",
                        "gpu_bytes_per_cell", "first_frame_s", "frame_s", "incomplete",
                        "render_peak_gb", "fit"]),
              (mpi, ["case", "ranks", "first_frame_s", "frame_s", "rank_peak_gb", "total_peak_gb",
                     "rmse_vs_np1", "max_vs_np1", "magenta", "magenta_np1", "fit"])]
    with open(os.path.join(out, "scale.md"), "w") as f:
        for chosen, shown in tables:
            if not chosen:
                continue
            f.write("| " + " | ".join(shown) + " |\n|" + "---|" * len(shown) + "\n")
            for r in chosen:
                f.write("| " + " | ".join(fmt(r.get(k)) for k in shown) + " |\n")
            f.write("\n")
        for r in rows:
            if r.get("error"):
                f.write(f"{r['case']}: {r['error']}\n\n")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scale-cases", nargs="*", default=DEFAULT_CASES, choices=CASES,
                    help="the cases rendered in one process (none: only --mpi's)")
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--frames", type=int, default=3)
    ap.add_argument("--out", default="bench-results")
    ap.add_argument("--cache", default=os.environ.get(
        "FACELINKED_CACHE", os.path.join(os.path.expanduser("~"), ".cache", "facelinked", "bench")))
    ap.add_argument("--mpi", nargs="*", type=int, metavar="RANKS",
                    help="also render the hex cases through facelinked-pvbatch on these rank "
                         "counts (default 1 2 4), ParaView distributing the block")
    ap.add_argument("--mpi-cases", nargs="+", choices=list(HEX_CASES),
                    help="the hex cases --mpi renders (default: those of --scale-cases)")
    ap.add_argument("--worker", choices=CASES, help=argparse.SUPPRESS)
    args, _ = ap.parse_known_args(argv)
    if args.worker:
        row = worker(args.worker, args.size, args.frames, args.cache)
        print("ROW " + json.dumps(row), flush=True)
        return 0
    rows = []
    for case in args.scale_cases:
        print(f"{case}:", flush=True)
        row = run_case(case, args)
        rows.append(row)
        print("  " + ", ".join(f"{k} {fmt(row.get(k))}" for k in
                               ("cells", "faces", "build_s", "build_peak_gb", "gpu_bytes_per_face",
                                "vertex_id_bits", "first_frame_s", "frame_s", "incomplete", "fit", "error")
                               if row.get(k) is not None), flush=True)
        write(rows, args.out)
    if args.mpi is not None:
        for case in args.mpi_cases or [c for c in args.scale_cases if c in HEX_CASES]:
            for ranks in args.mpi or [1, 2, 4]:
                print(f"{case} through pvbatch on {ranks} rank(s):", flush=True)
                row = run_mpi(case, ranks, args)
                rows.append(row)
                print("  " + ", ".join(f"{k} {fmt(row.get(k))}" for k in
                                       ("first_frame_s", "frame_s", "rank_peak_gb", "total_peak_gb",
                                        "rmse_vs_np1", "max_vs_np1", "magenta", "magenta_np1",
                                        "fit", "error")
                                       if row.get(k) is not None), flush=True)
                write(rows, args.out)
    print(f"wrote {os.path.join(args.out, 'scale.csv')} and scale.md")
    return 0 if all(r["fit"] == "yes" for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
