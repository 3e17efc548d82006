"""facelinked.read_mesh and the CLI on the files users have: .vtu in every
encoding VTK and ParaView write (appended raw and base64, inline binary,
ASCII; compressed or not), .pvtu, legacy .vtk, OpenFOAM cases (directory,
controlDict, case.foam), on this machine's current libexpat; and the bad
files a user may hand them, each refused with one line that names it."""

import os
import resource
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOLegacy import vtkPolyDataWriter
from vtkmodules.vtkIOXML import (
    vtkXMLPolyDataWriter,
    vtkXMLUnstructuredGridReader,
    vtkXMLUnstructuredGridWriter,
)
from vtkmodules.vtkFiltersSources import vtkSphereSource
from vtkmodules.vtkIOParallelXML import vtkXMLPUnstructuredGridWriter

import facelinked
from facelinked import MeshError, read_mesh
from facelinked.reading import vtk_messages
from facelinked.FaceLinkedVTK import vtkFaceLinkedXMLUnstructuredGridReader

CAVITY = "/usr/share/doc/openfoam-examples/examples/incompressible/icoFoam/cavity/cavity"

# (name, writer set-up): every encoding of VTK's XML writer.
ENCODINGS = {
    "appended-raw-zlib": lambda w: (w.SetDataModeToAppended(), w.EncodeAppendedDataOff(), w.SetCompressorTypeToZLib()),
    "appended-raw-none": lambda w: (w.SetDataModeToAppended(), w.EncodeAppendedDataOff(), w.SetCompressorTypeToNone()),
    "appended-raw-lz4": lambda w: (w.SetDataModeToAppended(), w.EncodeAppendedDataOff(), w.SetCompressorTypeToLZ4()),
    "appended-raw-lzma": lambda w: (w.SetDataModeToAppended(), w.EncodeAppendedDataOff(), w.SetCompressorTypeToLZMA()),
    "appended-base64-zlib": lambda w: (w.SetDataModeToAppended(), w.EncodeAppendedDataOn(), w.SetCompressorTypeToZLib()),
    "appended-base64-none": lambda w: (w.SetDataModeToAppended(), w.EncodeAppendedDataOn(), w.SetCompressorTypeToNone()),
    "binary-zlib": lambda w: (w.SetDataModeToBinary(), w.SetCompressorTypeToZLib()),
    "binary-none": lambda w: (w.SetDataModeToBinary(), w.SetCompressorTypeToNone()),
    "ascii": lambda w: (w.SetDataModeToAscii(),),
}


@pytest.fixture(scope="module")
def flange():
    return read_mesh(facelinked.DEFAULT_DATASET)


def _write(grid, path, setup=None, writer=vtkXMLUnstructuredGridWriter):
    w = writer()
    w.SetFileName(str(path))
    w.SetInputData(grid)
    if setup:
        setup(w)
    assert w.Write() == 1
    return str(path)


def _same(a, b):
    n = vtk_to_numpy
    assert a.GetNumberOfCells() == b.GetNumberOfCells() == 16785
    assert np.array_equal(n(a.GetPoints().GetData()), n(b.GetPoints().GetData()))
    assert np.array_equal(n(a.GetCells().GetConnectivityArray()), n(b.GetCells().GetConnectivityArray()))
    assert np.array_equal(n(a.GetFaces()), n(b.GetFaces()))
    assert np.array_equal(n(a.GetPointData().GetArray("T")), n(b.GetPointData().GetArray("T")))
    assert np.array_equal(n(a.GetCellData().GetArray("T")), n(b.GetCellData().GetArray("T")))


def _cli(*args, timeout=300):
    env = dict(os.environ)
    return subprocess.run([sys.executable, "-m", "facelinked", *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, env=env)


def test_this_machine_has_a_users_libexpat():
    """The tests below mean something only with the libexpat users have
    (Debian 12 after 2.5.0-1+deb12u2: reparse deferral)."""
    assert vtkFaceLinkedXMLUnstructuredGridReader.ExpatHasReparseDeferral(), (
        "this machine's libexpat1 is older than a user's: apt-get install libexpat1")


def test_vtk_reader_alone_reads_no_cells_from_appended_data(flange, tmp_path):
    """The platform bug this project works around, still there: if VTK's own
    reader read appended data, the readers below would test nothing."""
    path = _write(flange, tmp_path / "a.vtu", ENCODINGS["appended-raw-zlib"])
    r = vtkXMLUnstructuredGridReader()
    r.SetFileName(path)
    with vtk_messages() as lines:  # its parser errors, kept off the output
        r.Update()
    assert r.GetOutput().GetNumberOfCells() == 0
    assert any("not well-formed" in line for line in lines())


def test_embedded_dataset_reads_with_vtks_own_reader():
    """The embedded flange is inline binary: plain VTK and ParaView read it."""
    r = vtkXMLUnstructuredGridReader()
    r.SetFileName(facelinked.DEFAULT_DATASET)
    r.Update()
    assert r.GetOutput().GetNumberOfCells() == 16785


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
def test_read_mesh_reads_every_encoding(flange, tmp_path, encoding):
    path = _write(flange, tmp_path / f"{encoding}.vtu", ENCODINGS[encoding])
    _same(flange, read_mesh(path))


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
def test_cli_info_and_render_read_every_encoding(flange, tmp_path, encoding):
    path = _write(flange, tmp_path / f"{encoding}.vtu", ENCODINGS[encoding])
    info = _cli("info", path, "--json")
    assert info.returncode == 0, info.stderr
    assert '"cells": 16785' in info.stdout
    out = tmp_path / "out.png"
    render = _cli("render", path, "--size", 48, 40, "--out", out)
    assert render.returncode == 0, render.stdout + render.stderr
    assert "16785" in render.stdout and out.stat().st_size > 0


def test_pvtu_with_appended_pieces(flange, tmp_path):
    w = vtkXMLPUnstructuredGridWriter()
    w.SetFileName(str(tmp_path / "flange.pvtu"))
    w.SetInputData(flange)
    w.SetNumberOfPieces(3)
    w.SetStartPiece(0)
    w.SetEndPiece(2)
    assert w.Write() == 1
    pieces = sorted(tmp_path.glob("flange_*.vtu"))
    assert len(pieces) == 3
    # The writer wrote the whole grid into every piece (a grid that is not
    # streamed upstream): make the pieces thirds of it, as a parallel run's are.
    from vtkmodules.vtkCommonCore import vtkIdList
    from vtkmodules.vtkFiltersCore import vtkExtractCells

    n = flange.GetNumberOfCells()
    for k, piece in enumerate(pieces):
        ids = vtkIdList()
        for c in range(k * n // 3, (k + 1) * n // 3):
            ids.InsertNextId(c)
        part = vtkExtractCells()
        part.SetInputData(flange)
        part.SetCellList(ids)
        part.Update()
        _write(part.GetOutput(), piece)
    grid = read_mesh(tmp_path / "flange.pvtu")
    assert grid.GetNumberOfCells() == 16785
    info = _cli("info", tmp_path / "flange.pvtu", "--json")
    assert info.returncode == 0 and '"cells": 16785' in info.stdout, info.stderr


def test_main_job_renders_the_embedded_dataset(tmp_path):
    """setup.sh's main job: render with no mesh given."""
    out = tmp_path / "facelinked.png"
    r = _cli("render", "--size", 96, 96, "--out", out)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "incomplete    0 rays" in r.stdout
    from vtkmodules.vtkIOImage import vtkPNGReader

    png = vtkPNGReader()
    png.SetFileName(str(out))
    png.Update()
    rgb = vtk_to_numpy(png.GetOutput().GetPointData().GetScalars()).astype(float)
    background = np.array([0.1, 0.1, 0.12]) * 255
    volume = np.abs(rgb - background).max(axis=1) > 8
    assert 0.1 < volume.mean() < 0.9, volume.mean()


@pytest.fixture(scope="module")
def cavity(tmp_path_factory):
    if not os.path.isdir(CAVITY) or shutil.which("blockMesh") is None:
        pytest.fail("OpenFOAM (packages openfoam, openfoam-examples) is not installed")
    case = tmp_path_factory.mktemp("foam") / "cavity"
    shutil.copytree(CAVITY, case)
    env = dict(os.environ, WM_PROJECT_DIR="/usr/share/openfoam")
    subprocess.run(["blockMesh", "-case", str(case)], check=True, capture_output=True, env=env)
    (case / "case.foam").write_text("")
    return case


@pytest.mark.parametrize("name", ["", "system/controlDict", "case.foam"])
def test_openfoam_case_in_every_form(cavity, name):
    grid = read_mesh(os.path.join(cavity, name) if name else cavity)
    assert grid.GetNumberOfCells() == 400  # blockMesh's 20 x 20 x 1 hexahedra
    info = _cli("info", os.path.join(cavity, name) if name else cavity, "--json")
    assert info.returncode == 0 and '"cells": 400' in info.stdout, info.stderr


def _broken_case(cavity, tmp_path, file, old, new):
    case = tmp_path / "broken"
    shutil.copytree(cavity, case)
    path = case / "constant" / "polyMesh" / file
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    return case


@pytest.mark.parametrize("file, old, new, message", [
    # The owner list names a cell id of 2e9: vtkOpenFOAMReader would
    # allocate 2e9 cells (16 GB) before anything could fail.
    ("owner", "\n(\n0\n", "\n(\n2000000000\n", "names cell 2,000,000,000"),
    # A list header of 1.6e9 faces in a 31 kB file.
    ("faces", "\n1640\n(", "\n1640000000\n(", "cannot fit"),
    ("neighbour", "\n(\n1\n", "\n(\n-5\n", "names cell -5"),
])
def test_broken_openfoam_case_fails_fast_with_bounded_memory(cavity, tmp_path, file, old, new, message):
    case = _broken_case(cavity, tmp_path, file, old, new)
    start = time.perf_counter()
    r = _cli("info", case, timeout=60)
    assert r.returncode == 2, r.stdout + r.stderr
    assert message in r.stderr and str(case) in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
    assert time.perf_counter() - start < 30
    # The child's peak memory: the reader never allocated the broken size.
    assert resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss < 1_000_000  # kB


def _bad_files(tmp_path, flange):
    """(path, expected words in the one-line error)."""
    sphere = vtkSphereSource()
    sphere.Update()
    cases = []
    cases.append((_write(sphere.GetOutput(), tmp_path / "surface.vtu", writer=vtkXMLPolyDataWriter),
                  "holds PolyData data"))
    legacy = tmp_path / "surface.vtk"
    w = vtkPolyDataWriter()
    w.SetFileName(str(legacy))
    w.SetInputData(sphere.GetOutput())
    w.Write()
    cases.append((str(legacy), "holds a POLYDATA data set"))
    empty = tmp_path / "empty.vtu"
    empty.write_bytes(b"")
    cases.append((str(empty), "is empty"))
    whole = _write(flange, tmp_path / "whole.vtu", ENCODINGS["appended-raw-zlib"])
    data = open(whole, "rb").read()
    truncated = tmp_path / "truncated.vtu"
    truncated.write_bytes(data[: len(data) // 2])
    cases.append((str(truncated), "is truncated"))
    garbage = tmp_path / "garbage.vtu"
    garbage.write_text("this is not a mesh\n")
    cases.append((str(garbage), "is not a VTK XML file"))
    cases.append((str(tmp_path / "missing.vtu"), "no such file"))
    cases.append((str(tmp_path), "not an OpenFOAM case"))
    other = tmp_path / "mesh.stl"
    other.write_text("solid x\nendsolid x\n")
    cases.append((str(other), "unsupported mesh file"))
    return cases


def test_bad_files_raise_one_clear_line(flange, tmp_path):
    for path, words in _bad_files(tmp_path, flange):
        with pytest.raises(MeshError) as e:
            read_mesh(path)
        text = str(e.value)
        assert words in text and path in text and "\n" not in text, text


def test_bad_files_on_the_cli(flange, tmp_path):
    for path, words in _bad_files(tmp_path, flange):
        for cmd in ("info", "render"):
            r = _cli(cmd, path, "--out", tmp_path / "x.png") if cmd == "render" else _cli(cmd, path)
            assert r.returncode == 2, (path, r.stdout, r.stderr)
            lines = r.stderr.strip().splitlines()
            assert len(lines) == 1 and words in lines[0] and path in lines[0], (path, r.stderr)
            assert not os.path.exists(tmp_path / "x.png")


def test_inconsistent_polyhedron_arrays_are_reported_not_crashed(flange):
    """A grid whose FaceLocations covers only some of its cells (what VTK
    9.2's own .pvtu reader makes of polyhedra): the build names the problem
    and skips those polyhedra; nothing reads outside the arrays."""
    from vtkmodules.vtkCommonCore import vtkIdTypeArray, vtkUnsignedCharArray
    from vtkmodules.vtkCommonDataModel import vtkUnstructuredGrid
    from vtkmodules.util.numpy_support import numpy_to_vtk

    from fltest import build

    n = flange.GetNumberOfCells()
    types = vtkUnsignedCharArray()
    types.SetNumberOfValues(n)
    for c in range(n):
        types.SetValue(c, flange.GetCellType(c))
    locations = vtk_to_numpy(flange.GetFaceLocations())[: n // 3].copy()
    broken = vtkUnstructuredGrid()
    broken.SetPoints(flange.GetPoints())
    broken.SetCells(types, flange.GetCells(), numpy_to_vtk(locations, deep=True, array_type=vtkIdTypeArray().GetDataType()),
                    flange.GetFaces())
    f, msgs = build(broken)
    assert f.GetBuildSucceeded(), msgs.errors
    polyhedra = sum(1 for c in range(n // 3, n) if flange.GetCellType(c) == 42)
    assert polyhedra > 0
    assert f.GetNumberOfSkippedCells() == polyhedra
    assert any(f"{polyhedra} polyhedra were skipped" in w and "FaceLocations" in w for w in msgs.warnings), msgs.warnings
