"""Reading meshes: facelinked.read_mesh, the one function for users' files.

Formats (chosen by the file's content where it can be, else its name):
- VTK XML unstructured grids, ``.vtu``, in every encoding VTK and ParaView
  write: appended (raw or base64, the writers' default), inline binary,
  ASCII, with or without zlib/LZ4/LZMA compression;
- partitioned ones, ``.pvtu``, with their pieces;
- legacy VTK files, ``.vtk``, holding an unstructured grid;
- OpenFOAM cases: the case directory, its ``system/controlDict``, or a
  ``.foam`` / ``.OpenFOAM`` file in it (ParaView's convention).

Why not vtkXMLUnstructuredGridReader: with a current libexpat (Debian 12
after 2.5.0-1+deb12u2) VTK 9.2's XML readers return no cells from files
with appended data. The readers used here (vtkFaceLinkedXMLUnstructuredGridReader
and its .pvtu twin) switch the parser's reparse deferral off, which fixes
that; they are plain VTK readers otherwise.

Every problem with the input raises MeshError (a ValueError) whose message
is one line naming the file and the cause: missing, empty, truncated, of the
wrong data type, not an OpenFOAM case, or holding no 3D cells. VTK's own
error output during the read is collected, not printed, and its first line
becomes the cause.
"""

import contextlib
import os
import re

from vtkmodules.vtkCommonCore import vtkLogger, vtkOutputWindow, vtkStringOutputWindow


class MeshError(ValueError):
    """A mesh file that cannot be read; the message names the file and why."""


@contextlib.contextmanager
def vtk_messages():
    """Collects what VTK would print (errors, warnings) while the block runs;
    yields a function returning the collected lines. VTK prints each message
    twice, through vtkOutputWindow and through vtkLogger's stderr sink:
    both are redirected."""
    previous = vtkOutputWindow.GetInstance()
    previous.Register(None)  # keep it alive while it is not the instance
    verbosity = vtkLogger.GetCurrentVerbosityCutoff()
    sink = vtkStringOutputWindow()
    vtkOutputWindow.SetInstance(sink)
    vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_OFF)
    try:
        yield lambda: [line for line in sink.GetOutput().splitlines() if line.strip()]
    finally:
        vtkLogger.SetStderrVerbosity(verbosity)
        vtkOutputWindow.SetInstance(previous)
        previous.UnRegister(None)


def _vtk_cause(lines):
    """The first real message of VTK's output, without its source location
    ("ERROR: In /build/.../x.cxx, line 12" and "vtkX (0x...): ")."""
    for line in lines:
        text = line.strip()
        if re.match(r"^(ERROR|Warning|WARNING|Generic Warning|Debug): In ", text):
            continue
        text = re.sub(r"^\S+ \(0x[0-9a-f]+\): ", "", text)
        text = re.sub(r"^(ERROR|Warning): ", "", text)
        if text:
            return text
    return ""


def _head(path, size=4096):
    with open(path, "rb") as fh:
        return fh.read(size)


def _tail(path, size=256):
    with open(path, "rb") as fh:
        fh.seek(max(0, os.path.getsize(path) - size))
        return fh.read()


def _xml_type(path):
    """The VTKFile type attribute ("UnstructuredGrid", "PolyData", ...)."""
    head = _head(path).decode("latin-1")
    m = re.search(r"<VTKFile\b[^>]*\btype\s*=\s*[\"'](\w+)[\"']", head)
    if not m:
        if "<VTKFile" in head:
            raise MeshError(f"{path}: the VTKFile element has no type attribute")
        raise MeshError(f"{path} is not a VTK XML file (no <VTKFile> element at its start)")
    return m.group(1)


def _legacy_type(path):
    """The DATASET of a legacy .vtk file ("UNSTRUCTURED_GRID", ...)."""
    head = _head(path, 1024)
    if not head.startswith(b"# vtk DataFile"):
        raise MeshError(f"{path} is not a legacy VTK file (no '# vtk DataFile' header)")
    m = re.search(rb"^\s*DATASET\s+(\w+)", head, re.MULTILINE)
    if not m:
        raise MeshError(f"{path}: its header names no DATASET (a legacy VTK file without a data set)")
    return m.group(1).decode().upper()


_WRONG_TYPE = ("{path} holds {kind}, not an unstructured grid: volume rendering needs 3D cells "
               "(in ParaView, Filters > Alphabetical > Tetrahedralize or Delaunay 3D make some)")


def _checked(grid, path, lines):
    if grid is None or not grid.IsA("vtkUnstructuredGrid"):
        raise MeshError(f"{path} does not hold an unstructured grid")
    if grid.GetNumberOfCells() == 0:
        cause = _vtk_cause(lines)
        if cause:
            raise MeshError(f"{path}: {cause}")
        raise MeshError(f"{path} holds an unstructured grid with no cells")
    return grid


def _read_xml(path):
    from .FaceLinkedVTK import vtkFaceLinkedXMLUnstructuredGridReader

    kind = _xml_type(path)
    if kind == "PUnstructuredGrid":
        return _read_pvtu(path)
    if kind != "UnstructuredGrid":
        raise MeshError(_WRONG_TYPE.format(path=path, kind=f"{kind} data (VTKFile type=\"{kind}\")"))
    if b"</VTKFile>" not in _tail(path):
        raise MeshError(f"{path} is truncated (it does not end with </VTKFile>): "
                        "the writer was interrupted or the copy is incomplete")
    reader = vtkFaceLinkedXMLUnstructuredGridReader()
    reader.SetFileName(path)
    with vtk_messages() as lines:
        reader.Update()
        return _checked(reader.GetOutput(), path, lines())


def _read_pvtu(path):
    """The pieces of a .pvtu, each read as a .vtu and appended, their shared
    points merged. (VTK 9.2's vtkXMLPUnstructuredGridReader keeps one
    piece's FaceLocations for every piece's cells, which breaks polyhedra.)"""
    import xml.etree.ElementTree as ET

    from vtkmodules.vtkFiltersCore import vtkAppendFilter

    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        raise MeshError(f"{path} is not a well-formed .pvtu file ({e})") from None
    sources = [p.get("Source") for p in root.iter("Piece") if p.get("Source")]
    if not sources:
        raise MeshError(f"{path} names no pieces (no <Piece Source=...> elements)")
    append = vtkAppendFilter()
    append.MergePointsOn()
    for source in sources:
        piece = os.path.join(os.path.dirname(os.path.abspath(path)), source)
        if not os.path.exists(piece):
            raise MeshError(f"{path}: its piece {source} is missing (looked for {piece})")
        try:
            append.AddInputData(_read_xml(piece))
        except MeshError as e:
            raise MeshError(f"{path}: piece {source}: {e}") from None
    with vtk_messages() as lines:
        append.Update()
        return _checked(append.GetOutput(), path, lines())


def _read_legacy(path):
    from vtkmodules.vtkIOLegacy import vtkUnstructuredGridReader

    kind = _legacy_type(path)
    if kind != "UNSTRUCTURED_GRID":
        raise MeshError(_WRONG_TYPE.format(path=path, kind=f"a {kind} data set"))
    reader = vtkUnstructuredGridReader()
    reader.SetFileName(path)
    reader.ReadAllScalarsOn()
    reader.ReadAllVectorsOn()
    reader.ReadAllFieldsOn()
    with vtk_messages() as lines:
        reader.Update()
        return _checked(reader.GetOutput(), path, lines())


def _openfoam_control(path):
    """system/controlDict of the case that path names (a case directory, its
    controlDict, or a .foam / .OpenFOAM file), or None."""
    if os.path.isdir(path):
        control = os.path.join(path, "system", "controlDict")
    elif os.path.basename(path) == "controlDict":
        control = path
    elif path.lower().endswith((".foam", ".openfoam")):
        control = os.path.join(os.path.dirname(os.path.abspath(path)), "system", "controlDict")
    else:
        return None
    if not os.path.isfile(control):
        raise MeshError(f"{path} is not an OpenFOAM case (no system/controlDict beside it)")
    return control


def _read_openfoam(path, control):
    from .openfoam import check_case, read_case

    check_case(path, os.path.dirname(os.path.dirname(control)))
    with vtk_messages() as lines:
        grid = read_case(control)
        if grid is None:
            cause = _vtk_cause(lines())
            raise MeshError(f"{path}: no internal mesh found" + (f" ({cause})" if cause else ""))
        return _checked(grid, path, lines())


def read_mesh(path):
    """Reads an unstructured grid from a user's file (see the module's
    docstring for the formats) and returns a vtkUnstructuredGrid. Raises
    MeshError (a ValueError) with a one-line message naming the file and
    the cause when it cannot."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise MeshError(f"{path}: no such file or directory")
    control = _openfoam_control(path)
    if control is not None:
        return _read_openfoam(path, control)
    if os.path.isdir(path):
        raise MeshError(f"{path} is a directory but not an OpenFOAM case (no system/controlDict)")
    if os.path.getsize(path) == 0:
        raise MeshError(f"{path} is empty (0 bytes)")
    lower = path.lower()
    head = _head(path, 64)
    if lower.endswith((".vtu", ".pvtu")) or head.lstrip().startswith((b"<?xml", b"<VTKFile")):
        return _read_xml(path)
    if lower.endswith(".vtk") or head.startswith(b"# vtk DataFile"):
        return _read_legacy(path)
    raise MeshError(f"{path}: unsupported mesh file (use .vtu, .pvtu, legacy .vtk, or an "
                    "OpenFOAM case: its directory, system/controlDict or a .foam file)")
