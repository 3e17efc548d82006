#!/usr/bin/python3
"""Converts a solved OpenFOAM case to FaceLinked's embedded .vtu fixture.

    /usr/bin/python3 foam_to_vtu.py CASE OUTPUT.vtu [--field T] [--no-report]

CASE is an OpenFOAM case directory (or a .foam file in one).  Reads the last
time step's internal mesh with vtkOpenFOAMReader, polyhedra kept as
VTK_POLYHEDRON (DecomposePolyhedra off), the field as cell data plus its
cell-to-point interpolation as point data, and writes a binary, zlib
compressed .vtu (inline binary) holding only that field.  Coordinates are written
unchanged (OpenFOAM's metres) in the reader's float32, as is the field.

Must run with this machine's VTK 9.2 (/usr/bin/python3): polyhedral .vtu
files written by VTK >= 9.4 lose their faces in VTK 9.1/9.2 readers.

Prints a report (cell types, polyhedra and their face counts, field range,
conformity, convexity, file size, time) unless --no-report.
"""

import argparse
import os
import sys
import time

import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonDataModel import (
    VTK_POLYHEDRON,
    vtkCellTypes,
    vtkUnstructuredGrid,
)
from vtkmodules.vtkIOGeometry import vtkOpenFOAMReader
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader, vtkXMLUnstructuredGridWriter

HERE = os.path.dirname(os.path.abspath(__file__))
# The mesh checks live with the test meshes (Testing/Python).
sys.path.insert(0, os.path.join(HERE, "..", "..", "Python"))
import facelinked_meshes as fm  # noqa: E402


def read_case(case, field):
    """Internal mesh at the last time step, as a vtkUnstructuredGrid."""
    if os.path.isdir(case):
        foam = os.path.join(case, os.path.basename(os.path.normpath(case)) + ".foam")
        if not os.path.exists(foam):
            # The reader only needs a file inside the case to locate it.
            open(foam, "w").close()
    else:
        foam = case
    r = vtkOpenFOAMReader()
    r.SetFileName(foam)
    r.UpdateInformation()
    r.DecomposePolyhedraOff()
    r.CreateCellToPointOn()
    r.ReadZonesOff()
    for i in range(r.GetNumberOfPatchArrays()):
        name = r.GetPatchArrayName(i)
        r.SetPatchArrayStatus(name, 1 if name == "internalMesh" else 0)
    for i in range(r.GetNumberOfCellArrays()):
        name = r.GetCellArrayName(i)
        r.SetCellArrayStatus(name, 1 if name == field else 0)
    times = r.GetTimeValues()
    last = times.GetValue(times.GetNumberOfTuples() - 1)
    r.UpdateTimeStep(last)
    out = r.GetOutput()
    mesh = None
    for b in range(out.GetNumberOfBlocks()):
        if out.GetMetaData(b).Get(out.NAME()) == "internalMesh":
            mesh = out.GetBlock(b)
    if mesh is None:
        raise RuntimeError("no internalMesh block in %s" % foam)
    grid = vtkUnstructuredGrid()
    grid.ShallowCopy(mesh)
    # Keep only the field: the fixture is meant to be small and unambiguous.
    for attrs in (grid.GetPointData(), grid.GetCellData()):
        for k in reversed(range(attrs.GetNumberOfArrays())):
            if attrs.GetArrayName(k) != field:
                attrs.RemoveArray(k)
        if attrs.GetArray(field) is None:
            raise RuntimeError("field %s missing after reading" % field)
        attrs.SetActiveScalars(field)
    grid.GetFieldData().Initialize()
    return grid, last


def write_vtu(grid, path):
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    w = vtkXMLUnstructuredGridWriter()
    w.SetFileName(path)
    w.SetInputData(grid)
    # Inline binary, not VTK's default appended mode: with a current libexpat
    # (Debian 12 after 2.5.0-1+deb12u2) plain VTK 9.2 and ParaView 5.11
    # readers read no cells from appended data, and this file must open in
    # them as well as in facelinked.read_mesh.
    w.SetDataModeToBinary()
    w.SetCompressorTypeToZLib()
    w.SetCompressionLevel(9)
    w.SetHeaderTypeToUInt64()
    if not w.Write():
        raise RuntimeError("writing %s failed" % path)


def report(grid, path, field, elapsed):
    types = {}
    for i in range(grid.GetNumberOfCells()):
        t = grid.GetCellType(i)
        types[t] = types.get(t, 0) + 1
    print("cells %d, points %d" % (grid.GetNumberOfCells(), grid.GetNumberOfPoints()))
    for t, c in sorted(types.items()):
        print("  %-20s %d" % (vtkCellTypes.GetClassNameFromTypeId(t), c))
    faces = fm.cell_faces(grid)
    nf = [len(f) for i, f in enumerate(faces) if grid.GetCellType(i) == VTK_POLYHEDRON]
    if nf:
        hist = np.bincount(nf)
        print("polyhedra %d, faces per polyhedron %d..%d  (histogram %s)" % (
            len(nf), min(nf), max(nf),
            ", ".join("%d:%d" % (k, v) for k, v in enumerate(hist) if v)))
    for kind, attrs in (("point", grid.GetPointData()), ("cell", grid.GetCellData())):
        a = vtk_to_numpy(attrs.GetArray(field))
        print("%s %s: %s, range %.6g .. %.6g" % (kind, field, a.dtype, a.min(), a.max()))
    b = grid.GetBounds()
    print("bounds x %.6g..%.6g  y %.6g..%.6g  z %.6g..%.6g (unchanged coordinates)" % b)
    print("conformity", fm.check_conformity(grid))
    # Convexity: every point of a cell on the inner side of each of its faces'
    # planes, to 1e-6 of the cell size; "true" excludes a face's own points,
    # i.e. separates concave cells from convex cells with non-planar faces.
    all_pts, others = fm.convexity_excursions(grid)
    names = np.array([vtkCellTypes.GetClassNameFromTypeId(grid.GetCellType(i))[3:]
                      for i in range(grid.GetNumberOfCells())])
    for tol in (1e-6, 1e-4, 1e-3, 1e-2, 1e-1):
        bad, true = all_pts > tol, others > tol
        by_type = ", ".join("%s %d/%d" % (t, (bad & (names == t)).sum(), (true & (names == t)).sum())
                            for t in sorted(set(names)))
        print("non-convex at %g of cell size: %d cells, %d through other points than the "
              "face's own (%s)" % (tol, bad.sum(), true.sum(), by_type))
    print("worst excursion %.3g of cell size (%.3g excluding the face's own points)" % (
        all_pts.max(), others.max()))
    # Round trip through this VTK's reader: polyhedra must keep their faces.
    rd = vtkXMLUnstructuredGridReader()  # VTK's own reader: the file must not need FaceLinked's
    rd.SetFileName(path)
    rd.Update()
    back = rd.GetOutput()
    same = (back.GetNumberOfCells() == grid.GetNumberOfCells()
            and fm.cell_faces(back) == faces)
    print("file %s: %.0f kB; read back %s" % (
        path, os.path.getsize(path) / 1024.0, "identical faces" if same else "DIFFERENT"))
    print("conversion time %.2f s" % elapsed)
    return same


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("case")
    ap.add_argument("output")
    ap.add_argument("--field", default="T")
    ap.add_argument("--no-report", action="store_true")
    args = ap.parse_args()
    t0 = time.perf_counter()
    grid, t = read_case(args.case, args.field)
    write_vtu(grid, args.output)
    elapsed = time.perf_counter() - t0
    print("time step %g written to %s" % (t, args.output))
    if not args.no_report and not report(grid, args.output, args.field, elapsed):
        sys.exit(1)


if __name__ == "__main__":
    main()
