#!/usr/bin/python3
"""Structure statistics and build times of the face-linked structure for the
test meshes, as a markdown table (the README's table comes from this).

    /usr/bin/python3 benchmarks/structure_stats.py [--repeat 5]

Build time is the median of --repeat builds of vtkFaceLinkedGrid (the core
builder and validator, as reported by GetBuildTime; conversion of VTK cells
to face lists is not included), so a noisy machine shows in the spread, not
the figure. A voxel block series at the end checks that the time per
face-vertex reference stays flat (the build is linear).
"""

import argparse
import os
import platform
import statistics
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "Testing", "Python"))

import facelinked  # noqa: E402
import facelinked_meshes as M  # noqa: E402
from facelinked import scene  # noqa: E402
from vtkmodules.vtkCommonDataModel import vtkImageData  # noqa: E402
from vtkmodules.vtkFiltersCore import vtkAppendFilter  # noqa: E402


def public(name):
    return lambda: scene.read_mesh(os.path.join(M.PUBLIC_DATA_DIR, name))


MESHES = [
    ("flange (OpenFOAM polyDualMesh, default)", lambda: scene.read_mesh(facelinked.DEFAULT_DATASET)),
    ("Voronoi box, 500 cells", lambda: M.voronoi_box(500, seed=0)),
    ("hanging-node block", M.hanging_node_mesh),
    ("mixed cell types", M.mixed_block),
    ("spx.vtk (tets)", public("spx.vtk")),
    ("torus.vtk (tets, non-convex)", public("torus.vtk")),
    ("hexa.vtk (hexahedra)", public("hexa.vtk")),
    ("PentaHexa.vtk (prisms)", public("PentaHexa.vtk")),
    ("fire_ug.vtu (hexahedra)", public("fire_ug.vtu")),
    ("polyhedron2pieces.vtu", public("polyhedron2pieces.vtu")),
]


def voxel_block(n):
    img = vtkImageData()
    img.SetDimensions(n + 1, n + 1, n + 1)
    app = vtkAppendFilter()
    app.SetInputData(img)
    app.Update()
    return app.GetOutput()


def measure(grid, repeat):
    times = []
    for _ in range(repeat):
        f = facelinked.vtkFaceLinkedGrid()
        f.SetInputData(grid)
        f.Update()
        times.append(f.GetBuildTime())
    return f, statistics.median(times), min(times), max(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores; "
          f"median of {args.repeat} builds\n")
    print("| mesh | cells | faces | boundary | faces/cell min/avg/max | max verts/face | "
          "max non-planarity | non-convex cells | skipped | bytes/face | build ms |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name, make in MESHES:
        grid = make()
        f, med, lo, hi = measure(grid, args.repeat)
        print(f"| {name} | {f.GetNumberOfCells():,} | {f.GetNumberOfFaces():,} | "
              f"{f.GetNumberOfBoundaryFaces():,} | {f.GetMinimumFacesPerCell()} / "
              f"{f.GetAverageFacesPerCell():.2f} / {f.GetMaximumFacesPerCell()} | "
              f"{f.GetMaximumVerticesPerFace()} | {f.GetMaximumFaceNonPlanarity():.2g} | "
              f"{f.GetNumberOfNonConvexCells():,} | {f.GetNumberOfSkippedCells()} | "
              f"{f.GetBytesPerFace():.1f} | {1e3 * med:.1f} |")
    print("\nLinear build: voxel blocks (6 faces x 4 vertices per cell)\n")
    print("| cells | faces | build ms | ns per face-vertex reference |")
    print("|---|---|---|---|")
    for n in (20, 40, 80):
        grid = voxel_block(n)
        f, med, lo, hi = measure(grid, max(1, args.repeat // 2))
        refs = 24 * grid.GetNumberOfCells()
        print(f"| {grid.GetNumberOfCells():,} | {f.GetNumberOfFaces():,} | {1e3 * med:.0f} | "
              f"{1e9 * med / refs:.0f} |")


if __name__ == "__main__":
    main()
