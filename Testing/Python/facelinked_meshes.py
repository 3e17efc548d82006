"""Deterministic in-memory test meshes for FaceLinked.

Pure Python (vtkmodules + numpy only; no FaceLinked code), so the meshes can
be built by the tests of any layer, and by the data generators.

Every builder returns a ``vtkUnstructuredGrid`` with float64 points and two
float64 arrays, both set as active scalars:

* point array ``pscalar``: an affine function of position,
  ``(u + 2 v - w + 1) / 4`` where ``(u, v, w)`` are the coordinates normalised
  to the grid's bounding box, so it spans [0, 1] over the box.  It is affine on
  purpose: every interpolant with linear precision (barycentric on tets,
  trilinear on hexes, mean value coordinates on polyhedra) reproduces it
  exactly, so a test may compare a sample anywhere inside any cell with the
  analytic value (``pscalar_reference``).  The coefficients are stored in the
  field-data array ``pscalar_affine`` = (ax, ay, az, b), pscalar = a.x + b.
* cell array ``cscalar``: the same function at the mean of the cell's points.

Builders of *bad* input (``two_cubes_nonmanifold``, ``open_polyhedron``,
``nan_points_grid``, ``only_2d_cells``, ``empty_grid``) return what their name
says and make no promise beyond that.

Checks usable on any grid: ``cell_faces``, ``check_conformity``,
``convexity_excursions``, ``nonconvex_cells``.

Run this file to build every mesh and check it (``/usr/bin/python3``: the
pyenv ``python3`` on PATH lacks VTK).
"""

import math
import os

import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkIdList, vtkPoints
from vtkmodules.vtkCommonDataModel import (
    VTK_HEXAGONAL_PRISM,
    VTK_HEXAHEDRON,
    VTK_PENTAGONAL_PRISM,
    VTK_PIXEL,
    VTK_POLYHEDRON,
    VTK_PYRAMID,
    VTK_QUAD,
    VTK_TETRA,
    VTK_TRIANGLE,
    VTK_VOXEL,
    VTK_WEDGE,
    vtkUnstructuredGrid,
)

# Repository root: this file lives in <root>/Testing/Python.
REPO_ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
# Shared public data sit next to the checkout (see PLATFORM.md, "Data");
# the CTest environment may point elsewhere with FACELINKED_SHARED_DATA.
PUBLIC_DATA_DIR = os.environ.get("FACELINKED_SHARED_DATA") or os.path.join(
    REPO_ROOT, "..", "shared", "data", "public")

# Local hexahedron corner order (VTK_HEXAHEDRON) as integer offsets.
_HEX_CORNERS = ((0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0),
                (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1))
# Outward faces of a VTK_HEXAHEDRON in local corner indices (VTK's own table).
_HEX_FACES = ((0, 4, 7, 3), (1, 2, 6, 5), (0, 1, 5, 4),
              (3, 7, 6, 2), (0, 3, 2, 1), (4, 5, 6, 7))


# --------------------------------------------------------------------------
# Grid assembly helpers
# --------------------------------------------------------------------------

class _PointPool:
    """Hands out one point id per distinct coordinate key.

    The meshes built on integer lattices use integer tuples as keys, so shared
    faces get identical point ids by construction (that is what conformity
    means for the ray caster's face matching)."""

    def __init__(self):
        self.ids = {}
        self.coords = []

    def __call__(self, key, coord=None):
        pid = self.ids.get(key)
        if pid is None:
            pid = len(self.coords)
            self.ids[key] = pid
            self.coords.append(key if coord is None else coord)
        return pid

    def array(self):
        return np.asarray(self.coords, dtype=np.float64).reshape(-1, 3)


def _make_grid(points, cells):
    """Builds a grid from an (n, 3) array and a list of (cell_type, data).

    ``data`` is the point-id list for linear cells and, for VTK_POLYHEDRON, a
    list of faces (each a list of point ids ordered counter-clockwise seen from
    outside).  Polyhedra go in through VTK 9.2's face-stream form of
    InsertNextCell: a vtkIdList [nfaces, n0, ids..., n1, ids...]; the
    (npts, ptIds, nfaces, faces) overload is mis-wrapped in 9.2's Python (it
    expects a faces sequence of length nfaces)."""
    grid = vtkUnstructuredGrid()
    pts = vtkPoints()
    pts.SetDataTypeToDouble()
    arr = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 3))
    pts.SetData(numpy_to_vtk(arr, deep=True))
    grid.SetPoints(pts)
    grid.Allocate(max(len(cells), 1))
    ids = vtkIdList()
    for ctype, data in cells:
        ids.Reset()
        if ctype == VTK_POLYHEDRON:
            ids.InsertNextId(len(data))
            for face in data:
                ids.InsertNextId(len(face))
                for v in face:
                    ids.InsertNextId(int(v))
        else:
            for v in data:
                ids.InsertNextId(int(v))
        grid.InsertNextCell(ctype, ids)
    return grid


def _cell_point_lists(grid):
    """Point ids of every cell (for polyhedra: the unique point ids)."""
    n = grid.GetNumberOfCells()
    if n == 0:
        return np.zeros(0, np.int64), np.zeros(1, np.int64)
    cells = grid.GetCells()
    offsets = vtk_to_numpy(cells.GetOffsetsArray()).astype(np.int64)
    conn = vtk_to_numpy(cells.GetConnectivityArray()).astype(np.int64)
    return conn, offsets


def _cell_centroids(grid):
    """Mean of each cell's points (not the volume centroid; cheap and enough
    to place a cell value)."""
    pts = _points(grid)
    conn, offsets = _cell_point_lists(grid)
    if len(offsets) < 2:
        return np.zeros((0, 3))
    counts = np.diff(offsets)
    sums = np.add.reduceat(pts[conn], offsets[:-1], axis=0)
    return sums / counts[:, None]


def _points(grid):
    if grid.GetPoints() is None or grid.GetNumberOfPoints() == 0:
        return np.zeros((0, 3))
    return vtk_to_numpy(grid.GetPoints().GetData()).astype(np.float64)


def _set_array(attrs, name, values):
    arr = numpy_to_vtk(np.ascontiguousarray(values, dtype=np.float64), deep=True)
    arr.SetName(name)
    attrs.AddArray(arr)
    attrs.SetActiveScalars(name)


def _affine_coefficients(pts):
    """(a, b) with a.x + b = (u + 2v - w + 1)/4 over the bounding box of pts.

    NaN coordinates are ignored for the box; a degenerate extent counts as 1
    so flat grids still get a finite function."""
    finite = pts[np.all(np.isfinite(pts), axis=1)] if len(pts) else pts
    if len(finite) == 0:
        lo, ext = np.zeros(3), np.ones(3)
    else:
        lo = finite.min(axis=0)
        ext = finite.max(axis=0) - lo
        ext[ext <= 0] = 1.0
    w = np.array([1.0, 2.0, -1.0]) / 4.0
    a = w / ext
    b = 0.25 - float(np.dot(a, lo))
    return a, b


def _attach_scalars(grid):
    """Adds pscalar, cscalar and the pscalar_affine field data; returns grid."""
    pts = _points(grid)
    a, b = _affine_coefficients(pts)
    pvals = pts @ a + b if len(pts) else np.zeros(0)
    # A NaN coordinate must not leak into the scalars: only the geometry of
    # nan_points_grid is meant to be bad.
    pvals = np.nan_to_num(pvals, nan=0.0)
    cent = _cell_centroids(grid)
    cvals = np.nan_to_num(cent @ a + b, nan=0.0) if len(cent) else np.zeros(0)
    _set_array(grid.GetPointData(), "pscalar", pvals)
    _set_array(grid.GetCellData(), "cscalar", cvals)
    _store_affine(grid, a, b)
    return grid


def _store_affine(grid, a, b):
    fd = grid.GetFieldData()
    fd.RemoveArray("pscalar_affine")
    arr = numpy_to_vtk(np.array([a[0], a[1], a[2], b], dtype=np.float64), deep=True)
    arr.SetName("pscalar_affine")
    fd.AddArray(arr)


def pscalar_reference(grid, xyz):
    """Analytic pscalar at positions xyz ((n, 3) or (3,)) for a grid built here."""
    coef = vtk_to_numpy(grid.GetFieldData().GetArray("pscalar_affine"))
    return np.asarray(xyz, dtype=np.float64) @ coef[:3] + coef[3]


def _order_face(pts, face_ids, outward):
    """Orders a planar convex face's point ids counter-clockwise about outward.

    Sorting by angle around the face centre also handles collinear vertices
    (hanging nodes on an edge) as long as the centre is inside the face."""
    face_ids = list(face_ids)
    p = pts[face_ids]
    c = p.mean(axis=0)
    n = np.asarray(outward, dtype=np.float64)
    n = n / np.linalg.norm(n)
    # Any direction not parallel to n gives a basis of the face plane.
    ref = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(n, ref)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    d = p - c
    ang = np.arctan2(d @ e2, d @ e1)
    return [face_ids[k] for k in np.argsort(ang, kind="stable")]


def _convex_faces(pts, face_sets):
    """Orders each face (a set of point ids) of a convex cell outward."""
    centre = pts[sorted({v for f in face_sets for v in f})].mean(axis=0)
    faces = []
    for f in face_sets:
        fc = pts[list(f)].mean(axis=0)
        faces.append(_order_face(pts, f, fc - centre))
    return faces


# --------------------------------------------------------------------------
# Single cells
# --------------------------------------------------------------------------

def _dodecahedron():
    """Regular dodecahedron scaled into [0, 1]^3: 20 points, 12 pentagons."""
    phi = (1.0 + math.sqrt(5.0)) / 2.0
    v = [(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
    for s in (-1, 1):
        for t in (-1, 1):
            v += [(0, s / phi, t * phi), (s / phi, t * phi, 0), (s * phi, 0, t / phi)]
    pts = np.array(v, dtype=np.float64)
    # Face normals are the 12 icosahedron vertices (0, +-1, +-phi) cycled; the
    # 5 points furthest along a normal form that face.
    normals = []
    for s in (-1, 1):
        for t in (-1, 1):
            normals += [(s, 0, t * phi), (t * phi, s, 0), (0, t * phi, s)]
    face_sets = []
    for nrm in normals:
        h = pts @ np.asarray(nrm, dtype=np.float64)
        face_sets.append(list(np.argsort(-h)[:5]))
    pts = pts / (2.0 * phi) + 0.5
    return pts, _convex_faces(pts, face_sets)


def _regular_polygon(n, radius=0.5, centre=(0.5, 0.5)):
    """Counter-clockwise (seen from +z) regular n-gon in the z = 0 plane."""
    a = 2.0 * math.pi * np.arange(n) / n
    return np.column_stack([centre[0] + radius * np.cos(a),
                            centre[1] + radius * np.sin(a), np.zeros(n)])


def single_cell(cell_type):
    """One convex, unit-sized cell of the given VTK type in VTK point order.

    Supported: VTK_TETRA, VTK_HEXAHEDRON, VTK_VOXEL, VTK_WEDGE, VTK_PYRAMID,
    VTK_PENTAGONAL_PRISM, VTK_HEXAGONAL_PRISM, VTK_POLYHEDRON (a regular
    dodecahedron in [0,1]^3: 20 points, 12 pentagonal faces)."""
    cube = np.array(_HEX_CORNERS, dtype=np.float64)
    if cell_type == VTK_TETRA:
        pts = np.array([(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)], np.float64)
        cells = [(VTK_TETRA, range(4))]
    elif cell_type == VTK_HEXAHEDRON:
        pts, cells = cube, [(VTK_HEXAHEDRON, range(8))]
    elif cell_type == VTK_VOXEL:
        # Voxel order: x varies fastest, then y, then z (not the hex loop).
        pts = np.array([(i, j, k) for k in (0, 1) for j in (0, 1) for i in (0, 1)],
                       np.float64)
        cells = [(VTK_VOXEL, range(8))]
    elif cell_type == VTK_WEDGE:
        # VTK's wedge face (0,1,2) points away from (3,4,5), i.e. the bottom
        # triangle is clockwise seen from the top: the opposite of the
        # pentagonal/hexagonal prisms' convention.
        tri = np.array([(0, 0, 0), (0, 1, 0), (1, 0, 0)], np.float64)
        pts = np.vstack([tri, tri + (0, 0, 1)])
        cells = [(VTK_WEDGE, range(6))]
    elif cell_type == VTK_PYRAMID:
        pts = np.vstack([cube[:4], [(0.5, 0.5, 1.0)]])
        cells = [(VTK_PYRAMID, range(5))]
    elif cell_type in (VTK_PENTAGONAL_PRISM, VTK_HEXAGONAL_PRISM):
        n = 5 if cell_type == VTK_PENTAGONAL_PRISM else 6
        base = _regular_polygon(n)
        pts = np.vstack([base, base + (0, 0, 1)])
        cells = [(cell_type, range(2 * n))]
    elif cell_type == VTK_POLYHEDRON:
        pts, faces = _dodecahedron()
        cells = [(VTK_POLYHEDRON, faces)]
    else:
        raise ValueError("single_cell: unsupported cell type %r" % (cell_type,))
    return _attach_scalars(_make_grid(pts, cells))


def polygon_prism(n):
    """One VTK_POLYHEDRON: a unit-high prism over a regular n-gon (n + 2
    faces, about 4n triangles). Mean value coordinates in it cost O(n) per
    sample: the cell the GPU's loop budget cannot afford at a small step."""
    base = _regular_polygon(n)
    pts = np.vstack([base, base + (0, 0, 1)])
    faces = [list(range(n - 1, -1, -1)), list(range(n, 2 * n))]
    faces += [[i, (i + 1) % n, n + (i + 1) % n, n + i] for i in range(n)]
    return _attach_scalars(_make_grid(pts, [(VTK_POLYHEDRON, faces)]))


# --------------------------------------------------------------------------
# Conforming blocks
# --------------------------------------------------------------------------

def _lattice_points(nx, ny, nz, origin, spacing):
    """Points of an (nx+1)(ny+1)(nz+1) lattice, x fastest."""
    ii, jj, kk = np.meshgrid(np.arange(nx + 1), np.arange(ny + 1), np.arange(nz + 1),
                             indexing="ij")
    ijk = np.column_stack([ii.ravel(order="F"), jj.ravel(order="F"), kk.ravel(order="F")])
    return np.asarray(origin, np.float64) + ijk * np.asarray(spacing, np.float64)


def _hex_block_cells(nx, ny, nz):
    def pid(i, j, k):
        return i + (nx + 1) * (j + (ny + 1) * k)
    cells = []
    for k in range(nz):
        for j in range(ny):
            for i in range(nx):
                cells.append((VTK_HEXAHEDRON,
                              [pid(i + a, j + b, k + c) for a, b, c in _HEX_CORNERS]))
    return cells


def hex_block(nx, ny, nz, origin=(0.0, 0.0, 0.0), spacing=(1.0, 1.0, 1.0)):
    """nx*ny*nz VTK_HEXAHEDRON cells on a lattice, sharing points.

    Point (i, j, k) has id i + (nx+1)(j + (ny+1)k); cells are ordered x
    fastest, then y, then z."""
    pts = _lattice_points(nx, ny, nz, origin, spacing)
    return _attach_scalars(_make_grid(pts, _hex_block_cells(nx, ny, nz)))


def perturbed_hex_block(n, amplitude, seed=0, move_boundary=False):
    """hex_block(n, n, n) (unit spacing) with interior points moved randomly.

    Each interior point moves by amplitude * U(-1, 1) per axis (spacing is 1),
    from numpy's default_rng(seed), so quad faces are no longer planar while
    the boundary stays the flat box [0, n]^3.  amplitude <= 0.25 keeps every
    hex's corners in their own octant (no inverted cells).  move_boundary:
    every point moves, the boundary's too, so that boundary faces are warped
    as well (rays can slip between planar models of neighbouring boundary
    faces there)."""
    pts = _lattice_points(n, n, n, (0, 0, 0), (1, 1, 1))
    rng = np.random.default_rng(seed)
    disp = amplitude * rng.uniform(-1.0, 1.0, size=pts.shape)
    interior = np.all((pts > 0.5) & (pts < n - 0.5), axis=1)
    if move_boundary:
        interior[:] = True
    pts[interior] += disp[interior]
    return _attach_scalars(_make_grid(pts, _hex_block_cells(n, n, n)))


def _hex_ids(pool, i, j, k):
    return [pool((i + a, j + b, k + c)) for a, b, c in _HEX_CORNERS]


def mixed_block():
    """A conforming 2 x 2 x 3 block (unit cells, [0,2]x[0,2]x[0,3]) of mixed types.

    Layer z in [0,1]: cells (0,0) and (1,0) are each split into 6 pyramids
      whose apex is the cell centre (every hex face stays a whole quad); the two
      pyramids on the shared face x = 1 are each split into 2 tets along the
      same diagonal of that face.  Cells (0,1), (1,1) are hexes.
    Layer z in [1,2]: every hex split into 2 wedges (axis along x) by the plane
      through its edges (y=j, z=1) and (y=j+1, z=2).  All cells of the layer use
      the same diagonal, so the triangles on x-faces match their x
      neighbours, and the bottom, top and y-faces stay whole quads.
    Layer z in [2,3]: (0,0) hex, (1,0) VTK_VOXEL, (0,1) a hex written as a
      VTK_POLYHEDRON, (1,1) hex.
    28 cells: 10 pyramids, 4 tets, 8 wedges, 4 hexes, 1 voxel, 1 polyhedron."""
    pool = _PointPool()
    cells = []
    # Layer 0.
    for j in range(2):
        for i in range(2):
            h = _hex_ids(pool, i, j, 0)
            if j == 1:
                cells.append((VTK_HEXAHEDRON, h))
                continue
            centre = pool(("centre", i, j, 0), (i + 0.5, j + 0.5, 0.5))
            for f, local in enumerate(_HEX_FACES):
                # Pyramid base must face the apex: reverse the outward hex face.
                base = [h[v] for v in reversed(local)]
                shared = (i == 0 and f == 1) or (i == 1 and f == 0)  # x = 1 face
                if not shared:
                    cells.append((VTK_PYRAMID, base + [centre]))
                    continue
                # Start the base at its smallest id so both pyramids cut the
                # shared quad along the same diagonal.
                r = base.index(min(base))
                q = base[r:] + base[:r]
                cells.append((VTK_TETRA, [q[0], q[1], q[2], centre]))
                cells.append((VTK_TETRA, [q[0], q[2], q[3], centre]))
    # Layer 1: wedges; their triangle (0,1,2) sits at x = i and must point away
    # from the x = i+1 triangle (VTK wedge convention, see single_cell).
    for j in range(2):
        for i in range(2):
            h = _hex_ids(pool, i, j, 1)
            cells.append((VTK_WEDGE, [h[0], h[7], h[3], h[1], h[6], h[2]]))
            cells.append((VTK_WEDGE, [h[0], h[4], h[7], h[1], h[5], h[6]]))
    # Layer 2.
    for j in range(2):
        for i in range(2):
            h = _hex_ids(pool, i, j, 2)
            if (i, j) == (1, 0):
                vox = [pool((i + a, j + b, 2 + c))
                       for c in (0, 1) for b in (0, 1) for a in (0, 1)]
                cells.append((VTK_VOXEL, vox))
            elif (i, j) == (0, 1):
                cells.append((VTK_POLYHEDRON, [[h[v] for v in f] for f in _HEX_FACES]))
            else:
                cells.append((VTK_HEXAHEDRON, h))
    return _attach_scalars(_make_grid(pool.array(), cells))


def hanging_node_mesh():
    """Coarse cells next to a refined layer, hanging nodes resolved by polyhedra.

    Domain [0,4] x [0,4] x [0,6]:
      z in [0,2]: 2 x 2 coarse hexes of size 2 (VTK_HEXAHEDRON).
      z in [2,4]: 2 x 2 coarse cells of size 2 written as VTK_POLYHEDRON with
        9 faces: the top face (z = 4) split into 4 coplanar unit quads (it
        touches 4 refined cells), the 4 side faces as pentagons that carry
        the hanging node at the midpoint of their top edge (so the shared side
        faces between coarse cells, and the edges, match), and the bottom quad.
      z in [4,6]: 4 x 4 x 2 refined hexes of size 1.
    40 cells, conforming: every interior face is one polygon with identical
    point ids in both cells."""
    pool = _PointPool()
    cells = []
    for j in range(2):
        for i in range(2):
            cells.append((VTK_HEXAHEDRON,
                          [pool((2 * (i + a), 2 * (j + b), 2 * c)) for a, b, c in _HEX_CORNERS]))
    for j in range(2):
        for i in range(2):
            x0, y0 = 2 * i, 2 * j
            face_sets = [[pool((x0 + a, y0 + b, 2)) for a, b in ((0, 0), (2, 0), (2, 2), (0, 2))]]
            for a in (0, 1):
                for b in (0, 1):
                    face_sets.append([pool((x0 + a + da, y0 + b + db, 4))
                                      for da, db in ((0, 0), (1, 0), (1, 1), (0, 1))])
            # Side faces: corners at z=2 and z=4 plus the midpoint of the top edge.
            for axis in (0, 1):
                for side in (0, 2):
                    f = []
                    for t, z in ((0, 2), (2, 2), (2, 4), (1, 4), (0, 4)):
                        xy = (x0 + side, y0 + t) if axis == 0 else (x0 + t, y0 + side)
                        f.append(pool((xy[0], xy[1], z)))
                    face_sets.append(f)
            pts = pool.array()
            cells.append((VTK_POLYHEDRON, _convex_faces(pts, face_sets)))
    for k in range(4, 6):
        for j in range(4):
            for i in range(4):
                cells.append((VTK_HEXAHEDRON, _hex_ids(pool, i, j, k)))
    return _attach_scalars(_make_grid(pool.array(), cells))


def concave_block():
    """A U-shaped block of unit hexes (non-convex boundary).

    Cells (i, j, k), i in 0..4, j in 0..1, k in 0..3, minus the notch
    i in 1..3, k in 1..3: a base slab z in [0,1] with two arms x in [0,1] and
    x in [4,5] up to z = 4.  A ray along x at z > 1 leaves the first arm and
    re-enters the mesh in the second.  22 hexes; unused lattice points are
    not stored."""
    pool = _PointPool()
    cells = []
    for k in range(4):
        for j in range(2):
            for i in range(5):
                if 1 <= i <= 3 and k >= 1:
                    continue
                cells.append((VTK_HEXAHEDRON, _hex_ids(pool, i, j, k)))
    return _attach_scalars(_make_grid(pool.array(), cells))


# --------------------------------------------------------------------------
# Voronoi polyhedra
# --------------------------------------------------------------------------

_BOX_POINTS = np.array(_HEX_CORNERS, dtype=np.float64)
# Outward faces of the unit box, labelled -1..-6 (x0, x1, y0, y1, z0, z1);
# labels >= 0 name the neighbouring seed.
_BOX_FACES = [[0, 4, 7, 3], [1, 2, 6, 5], [0, 1, 5, 4], [3, 7, 6, 2], [0, 3, 2, 1], [4, 5, 6, 7]]
_BOX_LABELS = [-1, -2, -3, -4, -5, -6]


def _clip_convex(V, faces, labels, normal, offset, label, eps):
    """Keeps the part of a convex polyhedron with normal.x <= offset.

    V: (m, 3) array; faces: lists of indices into V, outward ordered.  Points
    within eps of the plane count as on it (no new point is made), which keeps
    planes through existing vertices from creating duplicate points or
    zero-length edges.  The cap face gets the given label."""
    d = V @ normal - offset
    if d.max() <= eps:
        return V, faces, labels
    newV = list(V)
    edge_point = {}
    out_faces, out_labels = [], []
    for face, lab in zip(faces, labels):
        poly = []
        m = len(face)
        for k in range(m):
            a, b = face[k], face[(k + 1) % m]
            da, db = d[a], d[b]
            if da <= eps:
                poly.append(a)
            if (da < -eps and db > eps) or (da > eps and db < -eps):
                key = (a, b) if a < b else (b, a)
                idx = edge_point.get(key)
                if idx is None:
                    t = da / (da - db)
                    idx = len(newV)
                    newV.append(V[a] + t * (V[b] - V[a]))
                    edge_point[key] = idx
                poly.append(idx)
        if len(poly) >= 3:
            out_faces.append(poly)
            out_labels.append(lab)
    newV = np.asarray(newV)
    cap = set(edge_point.values())
    cap.update(int(i) for i in np.nonzero(np.abs(d) <= eps)[0])
    used = {v for f in out_faces for v in f}
    cap &= used
    if len(cap) >= 3 and not any(set(f) == cap for f in out_faces):
        out_faces.append(_order_face(newV, sorted(cap), normal))
        out_labels.append(label)
    # Compact: drop the points cut away.
    used = sorted({v for f in out_faces for v in f})
    remap = {v: k for k, v in enumerate(used)}
    return (newV[used], [[remap[v] for v in f] for f in out_faces], out_labels)


def _voronoi_cell(i, seeds, order, eps):
    """Cell of seed i: the unit box clipped by bisectors, nearest seeds first,
    until the next seed is beyond twice the cell's radius (no later bisector
    can cut it)."""
    V, faces, labels = _BOX_POINTS.copy(), [list(f) for f in _BOX_FACES], list(_BOX_LABELS)
    s = seeds[i]
    for j in order:
        if j == i:
            continue
        n = seeds[j] - s
        dist = np.linalg.norm(n)
        radius = np.sqrt(((V - s) ** 2).sum(axis=1).max())
        if dist > 2.0 * radius:
            break
        n = n / dist
        V, faces, labels = _clip_convex(V, faces, labels, n, n @ (s + seeds[j]) / 2.0,
                                        int(j), eps)
    return V, faces, labels


def _merge_points(P, tol):
    """Union of points closer than tol (hash grid with 27-cell lookup)."""
    q = 2.0 * tol
    keys = np.floor(P / q).astype(np.int64)
    parent = list(range(len(P)))

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    buckets = {}
    offsets = [(a, b, c) for a in (-1, 0, 1) for b in (-1, 0, 1) for c in (-1, 0, 1)]
    for idx in range(len(P)):
        kx, ky, kz = keys[idx]
        p = P[idx]
        for a, b, c in offsets:
            for other in buckets.get((kx + a, ky + b, kz + c), ()):
                if np.abs(P[other] - p).max() <= tol:
                    ra, rb = find(idx), find(other)
                    if ra != rb:
                        parent[ra] = rb
        buckets.setdefault((kx, ky, kz), []).append(idx)
    roots = np.array([find(i) for i in range(len(P))], dtype=np.int64)
    uniq, new_id = np.unique(roots, return_inverse=True)
    return P[uniq], new_id


def voronoi_box(n_seeds, seed=0, seeds=None):
    """Voronoi cells of n_seeds uniform random points in [0,1]^3, clipped to
    the box, as conforming VTK_POLYHEDRON cells (cell i belongs to seed i).

    Each cell is the box clipped by bisector half-spaces (numpy).  Points of
    all cells are then merged with a 1e-9 tolerance, so a face shared by two
    cells uses identical point ids; faces that collapse below 3 points are
    dropped.  The result is checked (raises RuntimeError otherwise): every
    interior face appears in exactly its two cells with the same point set
    and opposite orientation, every boundary face lies on the box, every
    cell is closed, and the volumes sum to 1.  Points are random from
    numpy's default_rng(seed), or the given (n, 3) `seeds` in [0,1]^3;
    n_seeds = 500 takes about 2 s."""
    if seeds is None:
        rng = np.random.default_rng(seed)
        seeds = rng.random((n_seeds, 3))
    seeds = np.asarray(seeds, dtype=float)
    n_seeds = len(seeds)
    eps, tol = 1e-12, 1e-9
    dist2 = ((seeds[:, None, :] - seeds[None, :, :]) ** 2).sum(axis=2)
    raw = []
    for i in range(n_seeds):
        raw.append(_voronoi_cell(i, seeds, np.argsort(dist2[i], kind="stable"), eps))
    # Merge points of all cells.
    P = np.vstack([V for V, _, _ in raw])
    merged, new_id = _merge_points(P, tol)
    cells, cell_labels = [], []
    base = 0
    for V, faces, labels in raw:
        fl, ll = [], []
        for f, lab in zip(faces, labels):
            g = [int(new_id[base + v]) for v in f]
            # Remove cyclically repeated points left by the merge.
            g = [v for k, v in enumerate(g) if v != g[k - 1]] if len(g) > 1 else g
            if len(g) >= 3:
                if len(set(g)) != len(g):
                    raise RuntimeError("voronoi_box: face folds onto itself after merge")
                fl.append(g)
                ll.append(lab)
        base += len(V)
        cells.append(fl)
        cell_labels.append(ll)
    _check_voronoi(merged, cells, cell_labels)
    grid = _make_grid(merged, [(VTK_POLYHEDRON, f) for f in cells])
    return _attach_scalars(grid)


def _check_voronoi(P, cells, cell_labels):
    faces_by_pair = {}
    for i, (faces, labels) in enumerate(zip(cells, cell_labels)):
        for f, lab in zip(faces, labels):
            if lab < 0:
                axis, side = divmod(-lab - 1, 2)
                if np.abs(P[f, axis] - side).max() > 1e-9:
                    raise RuntimeError("voronoi_box: boundary face off the box")
            else:
                faces_by_pair.setdefault((min(i, lab), max(i, lab)), []).append((i, f))
    for (a, b), lst in faces_by_pair.items():
        if len(lst) != 2 or lst[0][0] == lst[1][0] or set(lst[0][1]) != set(lst[1][1]):
            raise RuntimeError("voronoi_box: face between cells %d and %d does not "
                               "match (%d copies)" % (a, b, len(lst)))
    total = 0.0
    for i, faces in enumerate(cells):
        if not _is_closed(faces):
            raise RuntimeError("voronoi_box: cell %d is not closed" % i)
        total += _volume(P, faces)
    if abs(total - 1.0) > 1e-9:
        raise RuntimeError("voronoi_box: volumes sum to %.12g, not 1" % total)


# --------------------------------------------------------------------------
# Transformations
# --------------------------------------------------------------------------

def near_degenerate_voronoi(n=4, jitter=1e-5, seed=0):
    """Voronoi cells of an n^3 lattice of cell centres jittered by `jitter`
    (relative to the spacing): a lattice's Voronoi vertices are shared by 8
    cells, and the jitter splits each into a cluster of vertices about
    jitter apart, so the cells get faces and edges of that tiny size
    (near-degenerate faces) next to faces of ordinary size."""
    rng = np.random.default_rng(seed)
    c = (np.stack(np.meshgrid(*(np.arange(n),) * 3, indexing="ij"), -1).reshape(-1, 3) + 0.5) / n
    return voronoi_box(len(c), seeds=c + (jitter / n) * rng.uniform(-1, 1, size=c.shape))


def transformed(grid, scale=1.0, offset=(0.0, 0.0, 0.0)):
    """Deep copy with points p -> p * scale + offset (float64), arrays kept.

    pscalar keeps its values (it moves with the points), and pscalar_affine
    is rewritten so pscalar_reference still holds on the copy."""
    out = vtkUnstructuredGrid()
    out.DeepCopy(grid)
    if grid.GetNumberOfPoints():
        p = _points(grid) * float(scale) + np.asarray(offset, np.float64)
        pts = vtkPoints()
        pts.SetDataTypeToDouble()
        pts.SetData(numpy_to_vtk(np.ascontiguousarray(p), deep=True))
        out.SetPoints(pts)
    coef_arr = grid.GetFieldData().GetArray("pscalar_affine")
    if coef_arr is not None:
        coef = vtk_to_numpy(coef_arr)
        a = coef[:3] / float(scale)
        _store_affine(out, a, coef[3] - float(np.dot(a, offset)))
    return out


# --------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------

def two_cubes_nonmanifold():
    """Non-manifold: 3 cells share one face.  Hexes [0,1]^2x[0,1] and
    [0,1]^2x[1,2], plus a pyramid on their common face z = 1 with its apex
    (0.5, 0.5, 1.5) inside the upper cube."""
    pool = _PointPool()
    cells = [(VTK_HEXAHEDRON, _hex_ids(pool, 0, 0, 0)), (VTK_HEXAHEDRON, _hex_ids(pool, 0, 0, 1))]
    apex = pool("apex", (0.5, 0.5, 1.5))
    base = [pool((0, 0, 1)), pool((1, 0, 1)), pool((1, 1, 1)), pool((0, 1, 1))]
    cells.append((VTK_PYRAMID, base + [apex]))
    return _attach_scalars(_make_grid(pool.array(), cells))


def duplicate_cells():
    """Two hexes [0,1]^3 and [1,2]x[0,1]^2, and a third cell listing the
    first one's 8 points again (same cell, other point order)."""
    pool = _PointPool()
    a, b = _hex_ids(pool, 0, 0, 0), _hex_ids(pool, 1, 0, 0)
    cells = [(VTK_HEXAHEDRON, a), (VTK_HEXAHEDRON, b), (VTK_HEXAHEDRON, a[4:] + a[:4])]
    return _attach_scalars(_make_grid(pool.array(), cells))


def degenerate_faces_polyhedron():
    """A unit cube as VTK_POLYHEDRON whose face stream also lists a face of
    2 vertices and one of 0 (written by a broken exporter)."""
    pts = np.array(_HEX_CORNERS, dtype=np.float64)
    faces = [list(f) for f in _HEX_FACES] + [[0, 1], []]
    return _attach_scalars(_make_grid(pts, [(VTK_POLYHEDRON, faces)]))


def overlapping_blocks(shift=(2.0, 0.3, 0.4)):
    """Two 4x2x2 hex blocks with points of their own, the second shifted by
    `shift` so that they overlap without sharing a face (as appended or
    overset blocks do). Returns (grid, cells of the first block)."""
    pa = _lattice_points(4, 2, 2, (0.0, 0.0, 0.0), (1, 1, 1))
    pb = _lattice_points(4, 2, 2, shift, (1, 1, 1))
    cells = _hex_block_cells(4, 2, 2)
    n = len(pa)
    both = cells + [(t, [i + n for i in ids]) for t, ids in cells]
    return _attach_scalars(_make_grid(np.vstack([pa, pb]), both)), len(cells)


def open_polyhedron():
    """A unit cube as VTK_POLYHEDRON whose face stream lacks the top face."""
    pts = np.array(_HEX_CORNERS, dtype=np.float64)
    faces = [list(f) for f in _HEX_FACES[:5]]
    return _attach_scalars(_make_grid(pts, [(VTK_POLYHEDRON, faces)]))


def nan_points_grid():
    """A unit hex whose point 6 has x = NaN (its pscalar is set to 0)."""
    pts = np.array(_HEX_CORNERS, dtype=np.float64)
    pts[6, 0] = np.nan
    return _attach_scalars(_make_grid(pts, [(VTK_HEXAHEDRON, range(8))]))


def only_2d_cells():
    """Two triangles and a quad in the z = 0 plane; no 3D cell."""
    pts = np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (2, 0, 0), (2, 1, 0)],
                   np.float64)
    cells = [(VTK_TRIANGLE, [0, 1, 2]), (VTK_TRIANGLE, [0, 2, 3]), (VTK_QUAD, [1, 4, 5, 2])]
    return _attach_scalars(_make_grid(pts, cells))


def empty_grid():
    """No points, no cells; pscalar and cscalar exist with 0 tuples."""
    return _attach_scalars(_make_grid(np.zeros((0, 3)), []))


# --------------------------------------------------------------------------
# Files
# --------------------------------------------------------------------------

def torus_mesh(fix_orientation=True):
    """The public torus tet mesh (9,216 tets, 1,800 points, non-convex) from
    ../shared/data/public/torus.vtk next to the repository root.

    The file stores 4,653 of its tets with negative orientation (point 3 on
    the outer side of face (0,1,2)).  With fix_orientation (default) those
    tets get points 1 and 2 swapped so every face in VTK's face table points
    outward; pass False for the file as it is.  30 tets are flat (four
    coplanar points, zero volume); they are kept, as real data have such
    cells.  Points are converted to
    float64; its own point array "scalars" is kept, pscalar/cscalar are added
    and made active."""
    from vtkmodules.vtkIOLegacy import vtkUnstructuredGridReader
    path = os.path.join(PUBLIC_DATA_DIR, "torus.vtk")
    if not os.path.isfile(path):
        raise FileNotFoundError(path)
    reader = vtkUnstructuredGridReader()
    reader.SetFileName(path)
    reader.Update()
    src = reader.GetOutput()
    P = _points(src)
    conn, offsets = _cell_point_lists(src)
    if not np.all(np.diff(offsets) == 4):
        raise RuntimeError("torus.vtk: expected tets only")
    tets = conn.reshape(-1, 4).copy()
    if fix_orientation:
        p0, p1, p2, p3 = (P[tets[:, k]] for k in range(4))
        det = np.einsum("ij,ij->i", np.cross(p1 - p0, p2 - p0), p3 - p0)
        neg = det < 0
        tets[neg, 1], tets[neg, 2] = tets[neg, 2].copy(), tets[neg, 1].copy()
    grid = _make_grid(P, [(VTK_TETRA, t) for t in tets])
    scal = src.GetPointData().GetArray("scalars")
    if scal is not None:
        grid.GetPointData().AddArray(scal)
    return _attach_scalars(grid)


# --------------------------------------------------------------------------
# Checks (used by the self-check below and by Testing/Data/generate)
# --------------------------------------------------------------------------

_LOCAL_FACES = {}


def _local_faces(cell_type, n_points):
    """VTK's outward face table of a linear cell type, in local indices.

    Taken from VTK itself (GetFace of a prototype cell) so the checks use
    exactly the faces VTK, and hence FaceLinked, see."""
    key = (cell_type, n_points)
    if key not in _LOCAL_FACES:
        g = _make_grid(np.zeros((n_points, 3)), [(cell_type, range(n_points))])
        c = g.GetCell(0)
        faces = []
        for k in range(c.GetNumberOfFaces()):
            f = c.GetFace(k)
            ids = [f.GetPointId(m) for m in range(f.GetNumberOfPoints())]
            if f.GetCellType() == VTK_PIXEL:
                # Voxel faces are pixels (x-fastest order), not polygon loops.
                ids = [ids[0], ids[1], ids[3], ids[2]]
            faces.append(ids)
        _LOCAL_FACES[key] = faces
    return _LOCAL_FACES[key]


def cell_faces(grid):
    """Faces (lists of point ids, outward as stored) of every cell.

    For polyhedra the face stream is read straight from the grid's legacy
    Faces/FaceLocations arrays (VTK 9.2 layout); 0D-2D cells get []."""
    n = grid.GetNumberOfCells()
    conn, offsets = _cell_point_lists(grid)
    types = [grid.GetCellType(i) for i in range(n)]
    stream = grid.GetFaces()
    locs = grid.GetFaceLocations()
    stream = vtk_to_numpy(stream).astype(np.int64) if stream is not None else None
    locs = vtk_to_numpy(locs).astype(np.int64) if locs is not None else None
    out = []
    for i in range(n):
        t = types[i]
        if t == VTK_POLYHEDRON:
            pos = locs[i]
            nf = stream[pos]
            pos += 1
            faces = []
            for _ in range(nf):
                m = stream[pos]
                faces.append(stream[pos + 1:pos + 1 + m].tolist())
                pos += 1 + m
            out.append(faces)
        else:
            if t not in _DIM3:
                out.append([])
                continue
            ids = conn[offsets[i]:offsets[i + 1]]
            out.append([[int(ids[v]) for v in f] for f in _local_faces(t, len(ids))])
    return out


_DIM3 = {VTK_TETRA, VTK_HEXAHEDRON, VTK_VOXEL, VTK_WEDGE, VTK_PYRAMID,
         VTK_PENTAGONAL_PRISM, VTK_HEXAGONAL_PRISM}


def _is_closed(faces):
    """Every directed edge appears once and its reverse once (closed and
    consistently oriented)."""
    edges = {}
    for f in faces:
        for k in range(len(f)):
            e = (f[k], f[(k + 1) % len(f)])
            edges[e] = edges.get(e, 0) + 1
    return all(c == 1 and edges.get((b, a)) == 1 for (a, b), c in edges.items())


def _volume(P, faces):
    """Signed volume by the divergence theorem (faces fanned about their mean
    point, so non-planar faces are handled consistently on both sides)."""
    vol = 0.0
    for f in faces:
        p = P[f]
        c = p.mean(axis=0)
        q = np.roll(p, -1, axis=0)
        vol += np.einsum("ij,ij->", np.cross(p - c, q - c), np.broadcast_to(c, p.shape)) / 6.0
    return vol


def check_conformity(grid):
    """Topology report of the 3D cells of grid.

    Returns a dict: faces (distinct point sets), boundary (used once),
    interior (used twice), overused (more than twice), same_orientation
    (interior faces stored with the same orientation in both cells; should be
    0), open_cells (cells whose faces do not close up consistently),
    nonpositive (cells with volume <= 0) and off_box (boundary faces not
    lying in a plane of the grid's bounding box: 0 for box-shaped meshes,
    where anything else is a crack between non-matching faces)."""
    P = _points(grid)
    use = {}
    rep = dict(faces=0, boundary=0, interior=0, overused=0, same_orientation=0,
               open_cells=0, nonpositive=0, off_box=0)
    if len(P):
        lo, hi = np.nanmin(P, axis=0), np.nanmax(P, axis=0)
        box_tol = 1e-9 * max(float(np.linalg.norm(hi - lo)), 1e-300)
    for i, faces in enumerate(cell_faces(grid)):
        if not faces:
            continue
        if not _is_closed(faces):
            rep["open_cells"] += 1
        if _volume(P, faces) <= 0:
            rep["nonpositive"] += 1
        for f in faces:
            use.setdefault(frozenset(f), []).append(f)
    for key, lst in use.items():
        rep["faces"] += 1
        if len(lst) == 1:
            rep["boundary"] += 1
            p = P[lst[0]]
            if not any(np.all(np.abs(p[:, a] - side[a]) <= box_tol)
                       for a in range(3) for side in (lo, hi)):
                rep["off_box"] += 1
        elif len(lst) == 2:
            rep["interior"] += 1
            a, b = lst
            # Same orientation: some directed edge of a appears in b too.
            ea = {(a[k], a[(k + 1) % len(a)]) for k in range(len(a))}
            eb = {(b[k], b[(k + 1) % len(b)]) for k in range(len(b))}
            if ea & eb:
                rep["same_orientation"] += 1
        else:
            rep["overused"] += 1
    return rep


def convexity_excursions(grid):
    """How far each 3D cell's points stick out of its own faces' planes.

    The plane of a face goes through its mean point with its Newell normal,
    oriented away from the cell's point mean.  Returns two arrays over the
    cells, in units of the cell's bounding-box diagonal and clamped at 0:
    the largest distance of any cell point beyond any face plane, and the
    same counting only points that are not on that face (so a non-planar
    face of an otherwise convex cell scores 0 there).  Cells without 3D
    faces score 0."""
    P = _points(grid)
    all_pts = np.zeros(grid.GetNumberOfCells())
    others = np.zeros(grid.GetNumberOfCells())
    for i, faces in enumerate(cell_faces(grid)):
        if not faces:
            continue
        ids = np.array(sorted({v for f in faces for v in f}))
        cp = P[ids]
        size = np.linalg.norm(cp.max(axis=0) - cp.min(axis=0))
        centre = cp.mean(axis=0)
        worst_all = worst_other = 0.0
        for f in faces:
            p = P[f]
            c = p.mean(axis=0)
            n = np.cross(p - c, np.roll(p, -1, axis=0) - c).sum(axis=0)  # Newell (x2)
            nn = np.linalg.norm(n)
            if nn == 0 or size == 0:
                continue
            n /= nn
            if np.dot(n, c - centre) < 0:
                n = -n
            dist = (cp - c) @ n / size
            worst_all = max(worst_all, dist.max())
            off_face = ~np.isin(ids, f)
            if off_face.any():
                worst_other = max(worst_other, dist[off_face].max())
        all_pts[i], others[i] = worst_all, worst_other
    return all_pts, others


def nonconvex_cells(grid, rel_tol=1e-6):
    """Cells with a point more than rel_tol (of the cell's bounding-box
    diagonal) outside one of their own faces' planes.

    Returns (ids, warped_only, worst): ids of failing cells, the subset that
    fails only through points of the face itself (non-planar faces of an
    otherwise convex cell), and the largest relative excursion found."""
    all_pts, others = convexity_excursions(grid)
    bad = np.nonzero(all_pts > rel_tol)[0]
    warped = bad[others[bad] <= rel_tol]
    return bad.tolist(), warped.tolist(), float(all_pts.max()) if len(all_pts) else 0.0


# --------------------------------------------------------------------------
# Self-check
# --------------------------------------------------------------------------

def _cell_type_counts(grid):
    counts = {}
    for i in range(grid.GetNumberOfCells()):
        t = grid.GetCellType(i)
        counts[t] = counts.get(t, 0) + 1
    return counts


def _flat_tets(grid):
    P = _points(grid)
    conn, _ = _cell_point_lists(grid)
    t = conn.reshape(-1, 4)
    det = np.einsum("ij,ij->i", np.cross(P[t[:, 1]] - P[t[:, 0]], P[t[:, 2]] - P[t[:, 0]]),
                    P[t[:, 3]] - P[t[:, 0]])
    return np.nonzero(det == 0.0)[0]


def _without_cells(grid, drop):
    """Copy of a linear-cell grid without the given cells (same points)."""
    conn, offsets = _cell_point_lists(grid)
    keep = np.setdiff1d(np.arange(grid.GetNumberOfCells()), drop)
    cells = [(grid.GetCellType(int(i)), conn[offsets[i]:offsets[i + 1]]) for i in keep]
    return _attach_scalars(_make_grid(_points(grid), cells))


def _main():
    import time
    from vtkmodules.vtkCommonDataModel import vtkCellTypes
    # (name, builder, box_shaped): in a box-shaped mesh every boundary face
    # must lie on the bounding box, so a crack between non-matching interior
    # faces cannot pass as boundary.
    good = [("single_cell(%s)" % vtkCellTypes.GetClassNameFromTypeId(t)[3:],
             lambda t=t: single_cell(t), t in (VTK_HEXAHEDRON, VTK_VOXEL))
            for t in (VTK_TETRA, VTK_HEXAHEDRON, VTK_VOXEL, VTK_WEDGE, VTK_PYRAMID,
                      VTK_PENTAGONAL_PRISM, VTK_HEXAGONAL_PRISM, VTK_POLYHEDRON)]
    good += [
        ("hex_block(3,2,2)", lambda: hex_block(3, 2, 2, (1, 2, 3), (0.5, 1, 2)), True),
        ("mixed_block()", mixed_block, True),
        ("voronoi_box(1)", lambda: voronoi_box(1), True),
        ("voronoi_box(50)", lambda: voronoi_box(50), True),
        ("voronoi_box(500)", lambda: voronoi_box(500), True),
        ("hanging_node_mesh()", hanging_node_mesh, True),
        ("perturbed_hex_block(4,0.25)", lambda: perturbed_hex_block(4, 0.25), True),
        ("transformed(mixed,1e-6)", lambda: transformed(mixed_block(), 1e-6), True),
        ("transformed(mixed,1e6)", lambda: transformed(mixed_block(), 1e6), True),
        ("transformed(mixed,1,+1e6)",
         lambda: transformed(mixed_block(), 1.0, (1e6, 1e6, 1e6)), True),
        ("transformed(voronoi,1e-6,+1e6)",
         lambda: transformed(voronoi_box(50), 1e-6, (1e6, 1e6, 1e6)), True),
        ("concave_block()", concave_block, False),
        ("torus_mesh()", torus_mesh, False),
    ]
    bad = [
        ("two_cubes_nonmanifold()", two_cubes_nonmanifold),
        ("open_polyhedron()", open_polyhedron),
        ("nan_points_grid()", nan_points_grid),
        ("only_2d_cells()", only_2d_cells),
        ("empty_grid()", empty_grid),
    ]
    failures = 0
    for name, build, box_shaped in good + [(n, b, None) for n, b in bad]:
        t0 = time.perf_counter()
        g = build()
        dt = time.perf_counter() - t0
        types = ", ".join("%s:%d" % (vtkCellTypes.GetClassNameFromTypeId(t)[3:], c)
                          for t, c in sorted(_cell_type_counts(g).items()))
        line = "%-30s cells %5d points %5d [%s] %.2fs" % (
            name, g.GetNumberOfCells(), g.GetNumberOfPoints(), types, dt)
        if box_shaped is None:
            print(line + "  (bad input) " + str(check_conformity(g)))
            continue
        if name == "torus_mesh()":
            # Check the torus without its 30 known flat tets, whose
            # orientation (and that of their faces) is undefined.
            flat = _flat_tets(g)
            line += " flat tets %d," % len(flat)
            g = _without_cells(g, flat)
        rep = check_conformity(g)
        ok = (rep["overused"] == 0 and rep["same_orientation"] == 0
              and rep["open_cells"] == 0 and rep["nonpositive"] == 0
              and (rep["off_box"] == 0 or not box_shaped))
        # The affine pscalar at the points.  A 1e6 offset on 1e-6 cells
        # leaves float64 ~1e-4 of a cell, and the affine reference then
        # cancels ~1e12 against ~1e12.
        tol = 1e-3 if "1e-6,+1e6" in name else 1e-9
        pv = vtk_to_numpy(g.GetPointData().GetArray("pscalar"))
        ok = ok and np.allclose(pv, pscalar_reference(g, _points(g)), atol=tol)
        nc, warped, _ = nonconvex_cells(g)
        line += " faces %d interior %d nonconvex %d (warped only %d)  %s" % (
            rep["faces"], rep["interior"], len(nc), len(warped), "OK" if ok else "FAIL")
        failures += not ok
        print(line)
    # Expected defects of the bad inputs.
    assert check_conformity(two_cubes_nonmanifold())["overused"] == 1
    assert check_conformity(open_polyhedron())["open_cells"] == 1
    if failures:
        raise SystemExit("%d mesh(es) failed" % failures)
    print("all good meshes conforming, closed, outward-oriented")


if __name__ == "__main__":
    _main()
