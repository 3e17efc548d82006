#!/usr/bin/python3
"""Frame time and error of vtkFaceLinkedVolumeMapper beside VTK's own
unstructured-grid volume mappers, in one run, on the same camera, transfer
function and image size (headless EGL window, whatever OpenGL it gets: Mesa
llvmpipe on the CPU here).

    /usr/bin/python3 benchmarks/bench_mappers.py [--size 512] [--frames 5]

VTK's mappers need tetrahedra: they get vtkDataSetTriangleFilter's output.
Frame time is the median of --frames renders after one warm-up render (the
warm-up pays for uploads and shader compilation). Error is against the
double-precision CPU reference (vtkFaceLinkedReferenceRenderer) of the
original grid: RMSE and max over RGB in [0, 1], composited over black.

VTK's unstructured mappers do not share vtkVolumeProperty's unit-distance
meaning (see shared/PLATFORM.md): vtkUnstructuredGridVolumeRayCastMapper
behaves as extinction a / u. Its row "(converted)" gets the opacity
transfer function mapped to -ln(1 - a), which gives it the same extinction
as the reference; projected tetrahedra and ZSweep are shown unconverted.
"""

import argparse
import math
import os
import statistics
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "Testing", "Python"))

import facelinked  # noqa: E402
import facelinked_meshes as M  # noqa: E402
from facelinked import scene  # noqa: E402
from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction  # noqa: E402
from vtkmodules.vtkFiltersGeneral import vtkDataSetTriangleFilter  # noqa: E402
from vtkmodules.vtkRenderingCore import vtkVolume, vtkVolumeProperty  # noqa: E402
from vtkmodules.vtkRenderingVolume import (  # noqa: E402
    vtkProjectedTetrahedraMapper,
    vtkUnstructuredGridVolumeRayCastMapper,
    vtkUnstructuredGridVolumeZSweepMapper,
)
import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: E402,F401  (projected tetrahedra)


def datasets():
    yield "flange (OpenFOAM polyDualMesh)", scene.read_mesh(facelinked.DEFAULT_DATASET), "T"
    yield "Voronoi box, 500 polyhedra", M.voronoi_box(500, seed=0), "pscalar"
    yield "spx.vtk (tets)", scene.read_mesh(os.path.join(M.PUBLIC_DATA_DIR, "spx.vtk")), None


def time_mapper(mapper, grid, prop, ren, size, frames):
    win = facelinked.vtkFaceLinkedEGLRenderWindow()
    win.SetSize(size, size)
    win.AddRenderer(ren)
    mapper.SetInputData(grid)
    vol = vtkVolume()
    vol.SetMapper(mapper)
    vol.SetProperty(prop)
    ren.RemoveAllViewProps()
    ren.AddVolume(vol)
    win.Render()  # warm-up: uploads, shader compilation, sorting structures
    times = []
    for _ in range(frames):
        t0 = time.perf_counter()
        win.Render()
        win.WaitForCompletion()
        times.append(time.perf_counter() - t0)
    img = scene.grab_rgb(win)
    memory = (mapper.GetGPUMemoryBytes(), mapper.GetBytesPerFace()) \
        if hasattr(mapper, "GetGPUMemoryBytes") else None
    ren.RemoveAllViewProps()
    win.Finalize()
    return statistics.median(times), img, memory


def converted(prop):
    """The property with opacity a -> -ln(1 - a): a / u then equals the
    reference's extinction -ln(1 - a) / u."""
    out = vtkVolumeProperty()
    out.DeepCopy(prop)
    src = prop.GetScalarOpacity()
    f = vtkPiecewiseFunction()
    node = [0.0] * 4
    for i in range(src.GetSize()):
        src.GetNodeValue(i, node)
        f.AddPoint(node[0], min(1.0, -math.log(max(1e-12, 1.0 - node[1]))))
    out.SetScalarOpacity(f)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--frames", type=int, default=5)
    args = ap.parse_args()
    probe = facelinked.vtkFaceLinkedEGLRenderWindow()
    if not probe.InitializeEGL():
        sys.exit("no EGL OpenGL context: " + probe.GetEGLError())
    print(f"EGL: {probe.GetEGLInfo()}; {args.size}x{args.size}, median of {args.frames} frames\n")
    probe.Finalize()
    print("| dataset | mapper | cells given | median frame s | ratio to face-linked | "
          "RMSE | max error |")
    print("|---|---|---|---|---|---|---|")
    for name, grid, array in datasets():
        f = facelinked.vtkFaceLinkedGrid()
        f.SetInputData(grid)
        f.Update()
        out = f.GetOutput()
        array, assoc = scene.pick_array(out, array)
        lo, hi = scene.array_range(out, array, assoc)
        prop = scene.default_property(lo, hi, scene.diagonal(out) / 20.0)
        ren = scene.default_renderer(out)
        ren.SetBackground(0, 0, 0)
        t0 = time.perf_counter()
        ref_img, _ = scene.reference_image(out, ren, prop, args.size, args.size, array, assoc)
        ref_time = time.perf_counter() - t0
        reference = scene.rgba_to_numpy(ref_img)[..., :3]
        tets = vtkDataSetTriangleFilter()
        tets.SetInputData(out)
        tets.Update()
        tet_grid = tets.GetOutput()
        tet_grid.GetPointData().SetActiveScalars(array) if assoc == "point" else \
            tet_grid.GetCellData().SetActiveScalars(array)
        ours = facelinked.vtkFaceLinkedVolumeMapper()
        ours.SetScalarMode(scene.SCALAR_MODES[assoc])
        ours.SelectScalarArray(array)
        rows = [("face-linked (this project)", ours, out, prop)]
        for label, cls, p in (("projected tetrahedra", vtkProjectedTetrahedraMapper, prop),
                              ("Bunyk ray cast", vtkUnstructuredGridVolumeRayCastMapper, prop),
                              ("Bunyk ray cast (converted)", vtkUnstructuredGridVolumeRayCastMapper,
                               converted(prop)),
                              ("ZSweep", vtkUnstructuredGridVolumeZSweepMapper, prop)):
            m = cls()
            m.SetScalarMode(scene.SCALAR_MODES[assoc])
            m.SelectScalarArray(array)
            rows.append((label, m, tet_grid, p))
        base = None
        memory = (0, 0.0)
        for label, mapper, g, p in rows:
            seconds, img, mem = time_mapper(mapper, g, p, ren, args.size, args.frames)
            base = base or seconds
            memory = memory if mem is None else mem
            d = img - reference
            print(f"| {name} | {label} | {g.GetNumberOfCells():,} | {seconds:.3f} | "
                  f"{seconds / base:.2f} | {math.sqrt((d ** 2).mean()):.4f} | {np.abs(d).max():.3f} |")
        print(f"| {name} | CPU reference (double) | {out.GetNumberOfCells():,} | {ref_time:.3f} | "
              f"{ref_time / base:.2f} | 0 | 0 |")
        print(f"| {name} | face-linked GPU memory: {memory[0] / 1e6:.2f} MB, {memory[1]:.1f} B/face, "
              f"{f.GetNumberOfFaces():,} faces | | | | | |")


if __name__ == "__main__":
    main()
