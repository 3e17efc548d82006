"""Shared helpers of the Python tests: building the structure, tracing rays,
and the independent references the tests compare against (chords through
the VTK-extracted boundary surface by brute-force ray/triangle intersection,
point-in-cell by the generalized winding number of VTK's own cell faces).
None of the references uses FaceLinked code."""

import math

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

    def __init__(self, grid, planarize=False):
        """planarize: project each boundary polygon onto its Newell plane
        through its centroid before fan-triangulating it, i.e. model warped
        faces by planes, as the face-linked structure does. Without it,
        VTK's triangulation of warped faces is used."""
        surf = vtkDataSetSurfaceFilter()
        surf.SetInputData(grid)
        if planarize:
            surf.Update()
            poly = surf.GetOutput()
            pts = vtk_to_numpy(poly.GetPoints().GetData()).astype(float)
            offs = vtk_to_numpy(poly.GetPolys().GetOffsetsArray())
            conn = vtk_to_numpy(poly.GetPolys().GetConnectivityArray())
            tris = []
            for b, e in zip(offs[:-1], offs[1:]):
                q = pts[conn[b:e]]
                n = newell_normal(q)
                centre = q.mean(axis=0)
                q = q - np.outer((q - centre) @ n, n)
                tris.extend((q[0], q[k], q[k + 1]) for k in range(1, len(q) - 1))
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
    VTK's own cell classes give them (fan-triangulated): about 1 inside,
    about 0 outside, for convex and non-convex closed cells alike."""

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
                p = [self.grid.GetPoint(i) for i in ids]
                for k in range(1, len(p) - 1):
                    tris.append((p[0], p[k], p[k + 1]))
            self.cache[cell_id] = np.array(tris, dtype=float)
        return self.cache[cell_id]

    def _planes(self, cell_id):
        """Per face of the cell: unit Newell normal, centroid, warp (largest
        distance of a face vertex from that plane)."""
        key = ("planes", cell_id)
        if key not in self.cache:
            cell = self.grid.GetCell(int(cell_id))
            out = []
            for f in range(cell.GetNumberOfFaces()):
                face = cell.GetFace(f)
                q = np.array([self.grid.GetPoint(face.GetPointId(k)) for k in range(face.GetNumberOfPoints())])
                if face.GetCellType() == VTK_PIXEL:
                    q = q[[0, 1, 3, 2]]
                n = newell_normal(q)
                centre = q.mean(axis=0)
                out.append((n, centre, np.abs((q - centre) @ n).max()))
            self.cache[key] = out
        return self.cache[key]

    def near_warped_face(self, cell_id, x):
        """Whether x lies within twice a face's warp of that face's plane: the
        band where a warped face's planar model and VTK's triangulation of it
        disagree about which cell holds x."""
        return any(abs(n @ (np.asarray(x) - c)) <= 2.0 * warp for n, c, warp in self._planes(cell_id))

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
