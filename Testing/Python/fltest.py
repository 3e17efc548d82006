"""Shared helpers of the Python tests: building the structure, tracing rays,
and the independent references the tests compare against (chords through
the VTK-extracted boundary surface by brute-force ray/triangle intersection,
point-in-cell by the generalized winding number of VTK's own cell faces).
None of the references uses FaceLinked code."""

import ctypes
import math
import os
import subprocess

import numpy as np
from vtkmodules.util.misc import calldata_type
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.util.vtkConstants import VTK_STRING
from vtkmodules.vtkCommonCore import vtkCommand, vtkDoubleArray, vtkIdList
from vtkmodules.vtkCommonDataModel import VTK_PIXEL
from vtkmodules.vtkFiltersCore import vtkTriangleFilter
from vtkmodules.vtkFiltersGeometry import vtkDataSetSurfaceFilter

from facelinked import vtkFaceLinkedGrid, vtkFaceLinkedRayTracer


class Messages:
    """Collects the error and warning events of a VTK object (so tests can
    assert on them, and they do not clutter the output)."""

    def __init__(self, obj):
        self.errors, self.warnings = [], []
        obj.AddObserver(vtkCommand.ErrorEvent, self._error)
        obj.AddObserver(vtkCommand.WarningEvent, self._warning)

    @calldata_type(VTK_STRING)
    def _error(self, obj, event, data=None):
        self.errors.append(str(data))

    @calldata_type(VTK_STRING)
    def _warning(self, obj, event, data=None):
        self.warnings.append(str(data))


def build(grid, quiet=True):
    f = vtkFaceLinkedGrid()
    msgs = Messages(f) if quiet else None
    f.SetInputData(grid)
    f.Update()
    return f, msgs


def tracer_for(grid):
    t = vtkFaceLinkedRayTracer()
    t.SetInputData(grid)
    return t


def trace(tracer, origin, direction):
    """(n, cells, segments): segments as an (n, 2) array of (t_enter, t_exit)."""
    cells, ts = vtkIdList(), vtkDoubleArray()
    n = tracer.TraceRay(list(map(float, origin)), list(map(float, direction)), cells, ts)
    if n <= 0:
        return n, np.zeros(0, dtype=np.int64), np.zeros((0, 2))
    ids = np.array([cells.GetId(i) for i in range(n)], dtype=np.int64)
    return n, ids, vtk_to_numpy(ts).reshape(-1, 2).copy()


def newell_normal(q):
    """Unit Newell normal of a polygon given as an (n, 3) array (test-side
    implementation, independent of the C++ one)."""
    nxt = np.roll(q, -1, axis=0)
    n = np.array([((q[:, 1] - nxt[:, 1]) * (q[:, 2] + nxt[:, 2])).sum(),
                  ((q[:, 2] - nxt[:, 2]) * (q[:, 0] + nxt[:, 0])).sum(),
                  ((q[:, 0] - nxt[:, 0]) * (q[:, 1] + nxt[:, 1])).sum()])
    return n / np.linalg.norm(n)


def diagonal(grid):
    b = grid.GetBounds()
    return math.dist(b[0::2], b[1::2])


class SurfaceChords:
    """Chords of rays through the boundary surface of a grid, as
    vtkDataSetSurfaceFilter + vtkTriangleFilter extract it, by brute-force
    Moller-Trumbore intersection with every triangle (vtkOBBTree misses
    hits on the torus, so it is not used)."""

    def __init__(self, grid, fans=False):
        """fans: triangulate each boundary polygon as a fan around its
        vertex average, the geometry OpenFOAM gives faces (and the
        face-linked walk gives warped ones). Without it, VTK's
        triangulation of warped faces is used."""
        surf = vtkDataSetSurfaceFilter()
        surf.SetInputData(grid)
        if fans:
            surf.Update()
            poly = surf.GetOutput()
            pts = vtk_to_numpy(poly.GetPoints().GetData()).astype(float)
            offs = vtk_to_numpy(poly.GetPolys().GetOffsetsArray())
            conn = vtk_to_numpy(poly.GetPolys().GetConnectivityArray())
            tris = []
            for b, e in zip(offs[:-1], offs[1:]):
                q = pts[conn[b:e]]
                centre = q.mean(axis=0)
                tris.extend((centre, q[k], q[(k + 1) % len(q)]) for k in range(len(q)))
            tris = np.array(tris)
            self.a, self.e1, self.e2 = tris[:, 0], tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
        else:
            tri = vtkTriangleFilter()
            tri.SetInputConnection(surf.GetOutputPort())
            tri.Update()
            poly = tri.GetOutput()
            pts = vtk_to_numpy(poly.GetPoints().GetData()).astype(float)
            ids = vtk_to_numpy(poly.GetPolys().GetConnectivityArray()).reshape(-1, 3)
            self.a = pts[ids[:, 0]]
            self.e1 = pts[ids[:, 1]] - self.a
            self.e2 = pts[ids[:, 2]] - self.a
        self.diag = diagonal(grid)

    def triangles(self):
        """The surface's triangles, (n, 3, 3)."""
        return np.stack([self.a, self.a + self.e1, self.a + self.e2], axis=1)

    def chords(self, origins, directions):
        """chord() of many rays at once, by the C++ brute force of
        Testing/Cxx/FaceLinkedTestOracle.cxx (the same test as hits(), every
        ray against every triangle; no FaceLinked code): an array, NaN where
        chord() gives None. Directions of unit length."""
        lib = oracle_library()
        tris = np.ascontiguousarray(self.triangles().reshape(-1, 9), dtype=np.float64)
        rays = np.ascontiguousarray(np.hstack([np.asarray(origins, float), np.asarray(directions, float)]))
        out = np.empty(len(rays))
        ptr = ctypes.POINTER(ctypes.c_double)
        lib.facelinked_oracle_chords(tris.ctypes.data_as(ptr), ctypes.c_int64(len(tris)),
                                     rays.ctypes.data_as(ptr), ctypes.c_int64(len(rays)),
                                     ctypes.c_double(1e-9 * self.diag), out.ctypes.data_as(ptr),
                                     ctypes.c_int(os.cpu_count() or 1))
        return out

    def hits(self, o, v):
        o, v = np.asarray(o, float), np.asarray(v, float)
        pv = np.cross(v, self.e2)
        det = np.einsum("ij,ij->i", self.e1, pv)
        ok = det != 0
        inv = np.zeros_like(det)
        inv[ok] = 1.0 / det[ok]
        tv = o - self.a
        u = np.einsum("ij,ij->i", tv, pv) * inv
        qv = np.cross(tv, self.e1)
        w = (qv @ v) * inv
        t = np.einsum("ij,ij->i", self.e2, qv) * inv
        eps = 1e-12
        sel = ok & (u >= -eps) & (w >= -eps) & (u + w <= 1 + eps)
        return np.sort(t[sel])

    def chord(self, o, v):
        """Length inside the surface of o + t v, t >= 0, for unit v; None for
        an odd number of distinct hits (a tangent ray)."""
        t = self.hits(o, v)
        merged = []
        for x in t:
            if not merged or x - merged[-1] > 1e-9 * self.diag:
                merged.append(x)
        if len(merged) % 2:
            return None
        total = 0.0
        for a, b in zip(merged[0::2], merged[1::2]):
            a, b = max(a, 0.0), max(b, 0.0)
            total += b - a
        return total


def box_chord(o, v, lo, hi, with_sines=False):
    """Exact chord of o + t v (t >= 0, unit v) through an axis-aligned box;
    None for a ray lying in one of the box's face planes. with_sines: also return the sines of the angles between the ray and the
    box faces it enters and leaves by (a chord's sensitivity to a positional
    error e is about e / sine)."""
    t0, t1 = 0.0, math.inf
    s0 = s1 = 1.0
    for k in range(3):
        if v[k] == 0.0:
            if o[k] == lo[k] or o[k] == hi[k]:
                return None  # the ray lies in a face plane of the box: ambiguous
            if o[k] < lo[k] or o[k] > hi[k]:
                return (0.0, 1.0, 1.0) if with_sines else 0.0
            continue
        a, b = (lo[k] - o[k]) / v[k], (hi[k] - o[k]) / v[k]
        a, b = min(a, b), max(a, b)
        if a > t0:
            t0, s0 = a, abs(v[k])
        if b < t1:
            t1, s1 = b, abs(v[k])
    chord = max(0.0, t1 - t0)
    return (chord, s0, s1) if with_sines else chord


class CellWinding:
    """Point-in-cell by the generalized winding number of the cell's faces as
    VTK's own cell classes give them, each fan-triangulated around its vertex
    average: about 1 inside, about 0 outside, for convex and non-convex
    closed cells alike. A planar face's fan covers its polygon whatever the
    apex; a warped face's fan around its vertex average is the surface
    OpenFOAM computes face areas and centres from, so two cells sharing a
    face split space along the same surface and no point is in neither."""

    def __init__(self, grid):
        self.grid = grid
        self.cache = {}

    def _triangles(self, cell_id):
        if cell_id not in self.cache:
            cell = self.grid.GetCell(int(cell_id))
            tris = []
            for f in range(cell.GetNumberOfFaces()):
                face = cell.GetFace(f)
                ids = [face.GetPointId(k) for k in range(face.GetNumberOfPoints())]
                if face.GetCellType() == VTK_PIXEL:  # voxel faces: lattice order
                    ids = [ids[0], ids[1], ids[3], ids[2]]
                p = np.array([self.grid.GetPoint(i) for i in ids], dtype=float)
                if len(p) == 3:
                    tris.append(p)
                    continue
                centre = p.mean(axis=0)
                for k in range(len(p)):
                    tris.append((centre, p[k], p[(k + 1) % len(p)]))
            self.cache[cell_id] = np.array(tris, dtype=float)
        return self.cache[cell_id]

    def winding(self, cell_id, x):
        tri = self._triangles(cell_id) - np.asarray(x, float)
        a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
        la, lb, lc = (np.linalg.norm(q, axis=1) for q in (a, b, c))
        num = np.einsum("ij,ij->i", a, np.cross(b, c))
        den = la * lb * lc + np.einsum("ij,ij->i", a, b) * lc + \
            np.einsum("ij,ij->i", b, c) * la + np.einsum("ij,ij->i", c, a) * lb
        return abs(2.0 * np.arctan2(num, den).sum() / (4.0 * math.pi))


def random_unit(rng):
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


_ORACLE = None


def oracle_library():
    """The chord oracle (libFaceLinkedTestOracle.so, built with the tests):
    $FACELINKED_TEST_ORACLE (ctest sets it), else next to the build tree's
    Python package. A missing oracle is an error, not a skipped check."""
    global _ORACLE
    if _ORACLE is None:
        path = os.environ.get("FACELINKED_TEST_ORACLE")
        if not path:
            import facelinked
            pkg = os.path.dirname(os.path.abspath(facelinked.__file__))
            path = os.path.normpath(os.path.join(pkg, "..", "..", "..", "libFaceLinkedTestOracle.so"))
        if not os.path.exists(path):
            raise RuntimeError(f"the tests' chord oracle {path} is missing: build the project's tests "
                               "(target FaceLinkedTestOracle) or set FACELINKED_TEST_ORACLE")
        lib = ctypes.CDLL(path)
        ptr = ctypes.POINTER(ctypes.c_double)
        lib.facelinked_oracle_chords.argtypes = [ptr, ctypes.c_int64, ptr, ctypes.c_int64,
                                                 ctypes.c_double, ptr, ctypes.c_int]
        lib.facelinked_oracle_chords.restype = ctypes.c_int
        _ORACLE = lib
    return _ORACLE


# --- generated meshes with warped faces ---------------------------------------

HERE = os.path.dirname(os.path.abspath(__file__))
GENERATE = os.path.join(HERE, "..", "Data", "generate")


def mesh_cache():
    return os.environ.get("FACELINKED_TEST_CACHE",
                          os.path.join(os.path.expanduser("~"), ".cache", "facelinked", "test-meshes"))


def generated(name, script, *args):
    """The grid a generator script of Testing/Data/generate writes, made
    once into mesh_cache() (OpenFOAM runs there: seconds to a minute)."""
    from facelinked import read_mesh
    path = os.path.join(mesh_cache(), name + ".vtu")
    if not os.path.exists(path):
        os.makedirs(mesh_cache(), exist_ok=True)
        import facelinked
        env = dict(os.environ)
        pkg_root = os.path.dirname(os.path.dirname(os.path.abspath(facelinked.__file__)))
        env["PYTHONPATH"] = os.pathsep.join([pkg_root, env.get("PYTHONPATH", "")])
        tmp = path + ".part.vtu"
        run = subprocess.run(["bash", os.path.join(GENERATE, script), tmp, *args], env=env,
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if run.returncode != 0:
            raise RuntimeError(f"{script} {' '.join(args)} failed:\n{run.stdout[-3000:]}")
        os.replace(tmp, path)
    return read_mesh(path)


def warped_meshes(full=False):
    """name -> (description, maker): the real meshes with warped faces that
    issue 10's checks use. full: the stability report's larger versions."""
    import facelinked
    import facelinked_meshes as M
    from facelinked import read_mesh
    n = 40 if full else 10
    return {
        "flange": ("flange: OpenFOAM polyDualMesh (the embedded default)",
                   lambda: read_mesh(facelinked.DEFAULT_DATASET)),
        "snappy": ("snappy flange: OpenFOAM snappyHexMesh, hanging nodes",
                   lambda: generated("snappy_flange", "make_snappy_flange.sh")),
        "squarebend": (f"squareBend polyDualMesh: a curved duct (blockMesh / {2 if full else 4})",
                       lambda: generated(f"squarebend_dual_{2 if full else 4}", "make_squarebend_dual.sh",
                                         "--divisor", "2" if full else "4")),
        "moved_hexes": (f"{n ** 3:,} hexahedra, every point moved by up to 0.1 of a cell",
                        lambda: M.perturbed_hex_block(n, 0.1, seed=3, move_boundary=True)),
    }


def boundary_rays(grid, rng, count):
    """(kind, origins, directions): `count` each of rays through random
    boundary vertices (random directions) and along random boundary edges,
    starting two diagonals before their target point."""
    surf = vtkDataSetSurfaceFilter()
    surf.SetInputData(grid)
    surf.Update()
    poly = surf.GetOutput()
    pts = vtk_to_numpy(poly.GetPoints().GetData()).astype(float)
    offs = vtk_to_numpy(poly.GetPolys().GetOffsetsArray())
    conn = vtk_to_numpy(poly.GetPolys().GetConnectivityArray())
    diag = diagonal(grid)
    used = np.unique(conn)
    targets = pts[used[rng.integers(len(used), size=count)]]
    dirs = rng.normal(size=(count, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    out = [("boundary vertex", targets - 2 * diag * dirs, dirs)]
    faces = rng.integers(len(offs) - 1, size=count)
    a_list, b_list = [], []
    for f in faces:
        b, e = offs[f], offs[f + 1]
        k = int(rng.integers(e - b))
        a_list.append(pts[conn[b + k]])
        b_list.append(pts[conn[b + (k + 1) % (e - b)]])
    a, b = np.array(a_list), np.array(b_list)
    d = (b - a) / np.linalg.norm(b - a, axis=1, keepdims=True)
    target = a + rng.uniform(size=(count, 1)) * (b - a)
    out.append(("boundary edge", target - 2 * diag * d, d))
    return out


def random_rays_through_bounds(grid, rng, count):
    """Rays from two diagonals away towards random points of the bounds
    (grown by 5 %), random directions."""
    b = np.array(grid.GetBounds()).reshape(3, 2)
    lo, hi = b[:, 0], b[:, 1]
    diag = np.linalg.norm(hi - lo)
    d = rng.normal(size=(count, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    target = lo + (hi - lo) * rng.uniform(-0.05, 1.05, size=(count, 3))
    return target - 2 * diag * d, d


def segment_chords(tracer, origins, directions):
    """Sum of segment lengths per ray (NaN where the trace failed) and the
    segments (cells, (n, 2) t) per ray."""
    cells, ts = vtkIdList(), vtkDoubleArray()
    chords = np.empty(len(origins))
    segments = []
    for i in range(len(origins)):
        n = tracer.TraceRay(origins[i].tolist(), directions[i].tolist(), cells, ts)
        if n < 0:
            chords[i] = np.nan
            segments.append(None)
            continue
        seg = vtk_to_numpy(ts).reshape(-1, 2).copy() if n > 0 else np.zeros((0, 2))
        chords[i] = float((seg[:, 1] - seg[:, 0]).sum())
        segments.append(([cells.GetId(k) for k in range(n)], seg))
    return chords, segments

