"""OpenFOAM cases: a sanity check of the mesh files, then VTK's reader.

vtkOpenFOAMReader sizes its arrays from what the files say: a list length
in a header, or the largest cell id in ``owner`` (the number of cells is
that plus one). A broken case, with one wrong number, makes it allocate
gigabytes and thrash or crash. check_case reads the headers and the owner
and neighbour lists first and refuses a case whose numbers cannot be right,
naming the file. It reads the lists with numpy, about 1 s per 10 million
faces.
"""

import gzip
import os
import re

from .reading import MeshError

_POLYMESH_FILES = ("points", "faces", "owner", "neighbour")


def _open(path):
    """The file's bytes (a .gz beside it is read too, as OpenFOAM does)."""
    if os.path.exists(path):
        with open(path, "rb") as fh:
            return fh.read()
    if os.path.exists(path + ".gz"):
        with gzip.open(path + ".gz", "rb") as fh:
            return fh.read()
    return None


def _header(data, name):
    """(format, label bytes, body) of an OpenFOAM file: body starts at the
    first list's length."""
    m = re.search(rb"FoamFile\s*\{(.*?)\}", data, re.DOTALL)
    if not m:
        raise MeshError(f"{name}: no FoamFile header (is it an OpenFOAM file?)")
    head = m.group(1)
    fmt = re.search(rb"format\s+(\w+)\s*;", head)
    fmt = fmt.group(1).decode() if fmt else "ascii"
    label = re.search(rb"label\s*=\s*(\d+)", head)
    label_bytes = int(label.group(1)) // 8 if label else 4
    return fmt, label_bytes, data[m.end():]


def _strip_comments(body):
    body = re.sub(rb"/\*.*?\*/", b" ", body, flags=re.DOTALL)
    return re.sub(rb"//[^\n]*", b" ", body)


def _first_list(body, name):
    """(length, bytes after the list's opening bracket)."""
    m = re.search(rb"(\d+)\s*\(", body)
    if not m:
        raise MeshError(f"{name}: no list found after the header")
    return int(m.group(1)), body[m.end():]


def _labels(data, name, fmt, label_bytes, count, rest):
    import numpy as np

    if fmt == "binary":
        need = count * label_bytes
        if len(rest) < need:
            raise MeshError(f"{name} says it holds {count:,} labels but has only "
                            f"{len(rest):,} bytes of data: the file is truncated or broken")
        return np.frombuffer(rest[:need], dtype=np.int32 if label_bytes == 4 else np.int64)
    end = rest.find(b")")
    if end < 0:
        raise MeshError(f"{name}: the list is not closed (truncated file)")
    values = np.array(rest[:end].split(), dtype=np.int64)
    if values.size != count:
        raise MeshError(f"{name} says it holds {count:,} labels but lists {values.size:,}")
    return values


def _check_polymesh(mesh_dir):
    files = {}
    for f in _POLYMESH_FILES:
        data = _open(os.path.join(mesh_dir, f))
        if data is None:
            raise MeshError(f"{mesh_dir}: the mesh has no '{f}' file")
        files[f] = data
    counts = {}
    lists = {}
    formats = {}
    for f, data in files.items():
        name = os.path.join(mesh_dir, f)
        fmt, label_bytes, body = _header(data, name)
        if fmt == "ascii":
            body = _strip_comments(body)
        count, rest = _first_list(body, name)
        # The least an entry can take: a label or a point in ASCII needs at
        # least two characters; in binary a point is 3 scalars (4 bytes or
        # more each), a label 4 or 8 bytes. A length beyond that is a broken
        # header, which would make the reader allocate it.
        least = 2 if fmt == "ascii" else (12 if f == "points" else label_bytes)
        if count * least > len(rest) + 16:
            raise MeshError(f"{name} says it holds {count:,} entries, which cannot fit in its "
                            f"{len(data):,} bytes: the file is truncated or its header is broken")
        counts[f] = count
        formats[f] = fmt
        if f in ("owner", "neighbour"):
            lists[f] = _labels(data, name, fmt, label_bytes, count, rest)
    # A binary face list is compact: its first list holds one offset more
    # than there are faces.
    n_faces = counts["faces"] - (1 if formats["faces"] == "binary" else 0)
    if counts["owner"] != n_faces:
        raise MeshError(f"{mesh_dir}: 'owner' lists {counts['owner']:,} faces, 'faces' {n_faces:,}")
    if counts["neighbour"] > n_faces:
        raise MeshError(f"{mesh_dir}: 'neighbour' lists more faces ({counts['neighbour']:,}) "
                        f"than 'faces' ({n_faces:,})")
    # Each cell has at least 4 faces and each face at most 2 cells, so a
    # mesh has at most half as many cells as faces: a larger cell id is a
    # broken number (vtkOpenFOAMReader would allocate that many cells).
    for f in ("owner", "neighbour"):
        ids = lists[f]
        if ids.size and (ids.min() < 0 or ids.max() >= max(n_faces // 2, 1)):
            bad = int(ids.max()) if ids.max() >= max(n_faces // 2, 1) else int(ids.min())
            raise MeshError(f"{os.path.join(mesh_dir, f)} names cell {bad:,}, impossible in a mesh "
                            f"of {n_faces:,} faces: the file is broken")


def check_case(path, case_dir):
    """Refuses (MeshError) a case whose mesh files cannot be right."""
    mesh_dir = os.path.join(case_dir, "constant", "polyMesh")
    if not os.path.isdir(mesh_dir):
        if any(d.startswith("processor") for d in os.listdir(case_dir)):
            return  # a decomposed case: each processor's mesh is read by VTK as it is
        raise MeshError(f"{path}: the case has no constant/polyMesh (run blockMesh or "
                        "reconstructParMesh first)")
    _check_polymesh(mesh_dir)


def read_case(control):
    """The internal mesh at the last time step as a vtkUnstructuredGrid, or
    None. Polyhedra stay VTK_POLYHEDRON (DecomposePolyhedra off) and cell
    data is also interpolated to the points."""
    from vtkmodules.vtkCommonDataModel import vtkUnstructuredGrid
    from vtkmodules.vtkIOGeometry import vtkOpenFOAMReader

    reader = vtkOpenFOAMReader()
    reader.SetFileName(control)
    reader.DecomposePolyhedraOff()
    reader.CreateCellToPointOn()
    reader.UpdateInformation()
    times = reader.GetTimeValues()
    if times is not None and times.GetNumberOfTuples() > 0:
        reader.UpdateTimeStep(times.GetValue(times.GetNumberOfTuples() - 1))
    reader.Update()
    out = reader.GetOutput()
    block = out.GetBlock(0) if out is not None and out.GetNumberOfBlocks() > 0 else None
    if block is None or not isinstance(block, vtkUnstructuredGrid):
        return None
    grid = vtkUnstructuredGrid()
    grid.ShallowCopy(block)
    return grid
