"""vtkFaceLinkedVolumeMapper on the GPU (Mesa llvmpipe here and in CI, EGL,
no X server): each scene against the double-precision CPU reference with
asserted error bounds, and against a regression baseline (real PNGs under
Testing/Data/Baseline; a missing baseline fails), compared in numpy
(baseline_difference) and by vtkTesting. The module
exits with code 125 (ctest's skip) when no EGL OpenGL context exists.

FACELINKED_GENERATE_BASELINES=1 writes the baselines instead of comparing
(refused where CI is set)."""

import math
import os

import numpy as np
import pytest
from vtkmodules.vtkCommonCore import vtkFloatArray, vtkPoints
from vtkmodules.vtkCommonDataModel import VTK_WEDGE, vtkPiecewiseFunction, vtkUnstructuredGrid
from vtkmodules.vtkFiltersSources import vtkCubeSource
from vtkmodules.vtkRenderingCore import (
    vtkActor,
    vtkPolyDataMapper,
    vtkRenderer,
    vtkVolume,
)
from vtkmodules.vtkTestingRendering import vtkTesting
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy

import facelinked
import facelinked_meshes as M
from facelinked import scene
from fltest import build

_probe = facelinked.vtkFaceLinkedEGLRenderWindow()
if not _probe.InitializeEGL():
    pytest.exit("no EGL OpenGL context: " + _probe.GetEGLError(), returncode=125)
del _probe

HERE = os.path.dirname(os.path.abspath(__file__))
BASELINES = os.path.join(HERE, "..", "Data", "Baseline")
W, H = 160, 120


def figure3_cells():
    """The paper's figure 3 cells A, B, C as three triangular prisms around
    the z axis (cell order B, C, A), with point and cell scalars."""
    xy = [(0, 0), (0, 1), (-0.866, -0.5), (0.866, -0.5)]
    pts = vtkPoints()
    for z in (0.0, 1.0):
        for x, y in xy:
            pts.InsertNextPoint(x, y, z)
    g = vtkUnstructuredGrid()
    g.SetPoints(pts)
    for a, b, c in ((0, 1, 3), (0, 2, 3), (0, 1, 2)):
        g.InsertNextCell(VTK_WEDGE, 6, [a, b, c, a + 4, b + 4, c + 4])
    p = np.array([pts.GetPoint(i) for i in range(8)])
    ps = numpy_to_vtk((p[:, 0] + p[:, 1] + 0.5 * p[:, 2] + 1.0) / 3.0, deep=True)
    ps.SetName("pscalar")
    g.GetPointData().SetScalars(ps)
    cs = numpy_to_vtk(np.array([0.2, 0.5, 0.8]), deep=True)
    cs.SetName("cscalar")
    g.GetCellData().SetScalars(cs)
    return g


def camera(ren, position, focal, up=(0, 0, 1), parallel=False, scale=1.0, clip=None, angle=30.0):
    cam = ren.GetActiveCamera()
    cam.SetPosition(*position)
    cam.SetFocalPoint(*focal)
    cam.SetViewUp(*up)
    cam.SetParallelProjection(parallel)
    cam.SetParallelScale(scale)
    cam.SetViewAngle(angle)
    if clip:
        cam.SetClippingRange(*clip)
    return ren


def default_scene(grid, array, assoc, azimuth=30.0, elevation=30.0, parallel=False, unit=20.0):
    out = build(grid)[0].GetOutput()
    lo, hi = scene.array_range(out, array, assoc)
    prop = scene.default_property(lo, hi, scene.diagonal(out) / unit)
    ren = scene.default_renderer(out, azimuth, elevation, parallel)
    return out, prop, ren


def scene_figure3():
    return default_scene(figure3_cells(), "pscalar", "point") + ("pscalar", "point")


def scene_hex_point():
    return default_scene(M.hex_block(6, 6, 6), "pscalar", "point") + ("pscalar", "point")


def scene_voronoi_cell():
    return default_scene(M.voronoi_box(150, seed=5), "cscalar", "cell") + ("cscalar", "cell")


def scene_torus():
    return default_scene(M.torus_mesh(), "pscalar", "point", elevation=50.0) + ("pscalar", "point")


def scene_flange():
    return default_scene(scene.read_mesh(facelinked.DEFAULT_DATASET), "T", "point") + ("T", "point")


def scene_parallel():
    return default_scene(M.voronoi_box(100, seed=3), "pscalar", "point", parallel=True) + ("pscalar", "point")


def scene_camera_inside():
    out, prop, ren = default_scene(M.hex_block(6, 6, 6), "pscalar", "point", unit=6.0)
    camera(ren, (2.0, 2.5, 3.0), (6.0, 3.5, 3.5), clip=(0.05, 50.0), angle=70.0)
    return out, prop, ren, "pscalar", "point"


def scene_hanging_nodes():
    # Cell data: the coplanar faces of the coarse cells keep their polygons.
    out, prop, ren = default_scene(M.hanging_node_mesh(), "cscalar", "cell", unit=5.0)
    return out, prop, ren, "cscalar", "cell"


def scene_offset_1e6():
    grid = M.transformed(M.voronoi_box(100, seed=6), offset=(1e6, -1e6, 1e6))
    return default_scene(grid, "pscalar", "point") + ("pscalar", "point")


def scene_perturbed_hexes():
    return default_scene(M.perturbed_hex_block(6, 0.25, seed=2), "pscalar", "point") + ("pscalar", "point")


def scene_lattice_rays():
    """Pixel rays exactly along the lattice lines of a hex block (through
    its edges and vertices) and through its faces: a parallel view down z
    whose pixel centres sit on the lattice every 8 pixels."""
    out, prop, ren = default_scene(M.hex_block(4, 4, 4), "cscalar", "cell", unit=4.0)
    delta = 1.0 / 8.0  # pixel spacing in world units
    scale = delta * H / 2.0
    camera(ren, (2.0 + delta / 2, 2.0 + delta / 2, 20.0), (2.0 + delta / 2, 2.0 + delta / 2, 2.0),
           up=(0, 1, 0), parallel=True, scale=scale, clip=(1.0, 40.0))
    return out, prop, ren, "cscalar", "cell"


SCENES = {
    "hanging_nodes_cell": scene_hanging_nodes,
    "offset_1e6": scene_offset_1e6,
    "perturbed_hexes": scene_perturbed_hexes,
    "lattice_rays": scene_lattice_rays,
    "figure3": scene_figure3,
    "hex_point": scene_hex_point,
    "voronoi_cell": scene_voronoi_cell,
    "torus_nonconvex": scene_torus,
    "flange_nonconvex_cells": scene_flange,
    "parallel": scene_parallel,
    "camera_inside": scene_camera_inside,
}


def compare(gpu, cpu, ties=False):
    """(RMSE, 99.9th percentile, max) of the per-pixel difference.

    ties: the pixel rays run exactly along faces (lattice_rays): such a ray
    lies between two columns of cells, or on the boundary between the
    mesh and the outside, and either side is a right answer; which one a
    walk takes depends on the last bit of the ray (the GPU's float ray and
    the CPU's double ray differ there). In that parallel view with cell
    scalars every pixel of a column of cells has its column's colour, so
    the pixel's right answers are the reference's colours of the pixel and
    its 8 neighbours: the smallest difference to them is compared."""
    if not ties:
        d = np.abs(gpu - cpu).max(axis=2)
        return float(np.sqrt(((gpu - cpu) ** 2).mean())), float(np.percentile(d, 99.9)), float(d.max())
    h, w, _ = cpu.shape
    padded = np.pad(cpu, ((1, 1), (1, 1), (0, 0)), mode="edge")
    best = None
    for dy in (0, 1, 2):
        for dx in (0, 1, 2):
            diff = np.abs(gpu - padded[dy:dy + h, dx:dx + w])
            key = diff.max(axis=2)
            if best is None:
                best, best_key = diff, key
            else:
                take = key < best_key
                best = np.where(take[..., None], diff, best)
                best_key = np.where(take, key, best_key)
    return float(np.sqrt((best ** 2).mean())), float(np.percentile(best_key, 99.9)), float(best_key.max())


# The GPU picture against the CPU reference (compare): RMSE below
# GPU_CPU_RMSE and a 99.9th-percentile pixel below GPU_CPU_P999. Measured on
# llvmpipe over every scene and mode here: RMSE at most 0.0019, 99.9th
# percentile at most 0.0053 (8-bit output alone gives an RMSE of about
# 0.0012 and a worst pixel near 1.4/255). The bounds were 0.006 and 0.08
# (20/255) before: loose enough to let a systematic error of a few 1/255
# or a visibly wrong 0.1 % of the pixels pass.
GPU_CPU_RMSE = 0.003
GPU_CPU_P999 = 0.012

# A picture matches its baseline with an RMSE below BASELINE_RMSE and at most
# BASELINE_OFF_SHARE of its pixels off by more than 4/255 in a channel.
# Measured against the baselines on this machine: RMSE at most 0.0024, no
# pixel off by more than 4/255. The perturbations that vtkTesting's
# RegressionTest(0.15) lets pass (it ignores per-channel differences below
# 105/255, allows a 2-pixel shift and averages 3x3) all fail here
# (test_baseline_check_catches_perturbations): +64/255 on every channel
# (RMSE 0.24), opacity times 1.5, 0.6 or 1.1 (5-100 % of pixels off), a
# 2-pixel shift (1.2-39 % off).
BASELINE_RMSE = 0.004
BASELINE_OFF_SHARE = 0.005


def read_png(path):
    """A PNG as an (h, w, 3) float array in [0, 1], row 0 at the bottom."""
    from vtkmodules.vtkIOImage import vtkPNGReader
    from vtkmodules.util.numpy_support import vtk_to_numpy
    r = vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    w, h, _ = r.GetOutput().GetDimensions()
    return vtk_to_numpy(r.GetOutput().GetPointData().GetScalars()).reshape(h, w, -1)[..., :3] / 255.0


def baseline_difference(image, baseline):
    """(RMSE, share of pixels off by more than 4/255 in some channel); a
    size mismatch is (inf, 1)."""
    if image.shape != baseline.shape:
        return math.inf, 1.0
    d = np.abs(image - baseline)
    return float(np.sqrt((d ** 2).mean())), float((d.max(axis=2) > 4.0 / 255.0 + 1e-9).mean())


def matches_baseline(image, baseline):
    rmse, off = baseline_difference(image, baseline)
    return rmse < BASELINE_RMSE and off <= BASELINE_OFF_SHARE


def regression(win, name, tmp_path):
    """The window against Testing/Data/Baseline/gpu_<name>.png: in numpy
    (matches_baseline), then by vtkTesting."""
    baseline = os.path.join(BASELINES, f"gpu_{name}.png")
    if os.environ.get("FACELINKED_GENERATE_BASELINES"):
        # Writing a baseline passes the comparison: never on CI.
        assert not os.environ.get("CI"), "FACELINKED_GENERATE_BASELINES is refused where CI is set"
        from vtkmodules.vtkIOImage import vtkPNGWriter
        from vtkmodules.vtkRenderingCore import vtkWindowToImageFilter
        grab = vtkWindowToImageFilter()
        grab.SetInput(win)
        grab.ReadFrontBufferOff()
        writer = vtkPNGWriter()
        writer.SetFileName(baseline)
        writer.SetInputConnection(grab.GetOutputPort())
        writer.Write()
        return
    assert os.path.exists(baseline), f"missing baseline {baseline}"
    rmse, off = baseline_difference(scene.grab_rgb(win), read_png(baseline))
    print(f"{name} against its baseline: RMSE {rmse:.4f}, {100 * off:.2f} % of pixels off by > 4/255")
    assert rmse < BASELINE_RMSE and off <= BASELINE_OFF_SHARE, f"{name} differs from its baseline"
    t = vtkTesting()
    for arg in ("-V", baseline, "-T", str(tmp_path)):
        t.AddArgument(arg)
    t.SetRenderWindow(win)
    assert t.RegressionTest(0.15) == vtkTesting.PASSED, f"{name} differs from its baseline"


def test_mesh_with_few_fans_matches_cpu_reference():
    """A mesh with a few fanned faces (squareBend's polyDualMesh, as the
    watertightness checks generate it) takes the walk's loop for cells of
    planar faces first (FL_PLANAR_LOOP: at most 5 % of its faces fanned),
    which no scene above does, with a transparent transfer function so that
    rays cross many cells in and out of cells with fans: against the CPU
    reference, which has one walk and no such loops."""
    import fltest
    grid = fltest.warped_meshes()["squarebend"][1]()
    filt = build(grid)[0]
    share = filt.GetNumberOfFannedFaces() / filt.GetNumberOfFaces()
    assert 0 < share <= 0.05, share  # the planar loop is compiled in
    b = grid.GetBounds()
    p = vtk_to_numpy(grid.GetPoints().GetData()).astype(float)
    u = (p - [b[0], b[2], b[4]]) / [max(b[1] - b[0], 1e-30), max(b[3] - b[2], 1e-30), max(b[5] - b[4], 1e-30)]
    ps = numpy_to_vtk(0.2 + 0.6 * (0.5 * u[:, 0] + 0.3 * u[:, 1] + 0.2 * np.sin(3.0 * u[:, 2])), deep=True)
    ps.SetName("pscalar")
    grid.GetPointData().AddArray(ps)
    out, prop, ren = default_scene(grid, "pscalar", "point", unit=5.0)
    gpu, mapper, win = scene.gpu_image(out, ren, prop, W, H, "pscalar", "point")
    assert mapper.GetNumberOfIncompleteRays() == 0
    image, ref = scene.reference_image(out, ren, prop, W, H, "pscalar", "point")
    assert ref.GetNumberOfIncompleteRays() == 0
    cpu = scene.composite_over(scene.rgba_to_numpy(image), ren.GetBackground())
    rmse, p999, worst = compare(gpu, cpu)
    off = int((np.abs(gpu - cpu).max(axis=2) > 0.01).sum())
    print(f"squareBend ({100 * share:.2f} % fanned): RMSE {rmse:.4f}, 99.9th percentile {p999:.4f}, "
          f"max {worst:.4f}, {off} pixels off by more than 0.01")
    assert rmse < GPU_CPU_RMSE
    assert p999 < GPU_CPU_P999
    # Measured: max 0.0056, none off by 0.01. With the planar loop walking
    # on through cells with fans (their fans taken for planes) the RMSE
    # and the 99.9th percentile did not move, but single pixels did.
    assert off == 0
    assert (np.abs(gpu - scene.composite_over(np.zeros((H, W, 4)), ren.GetBackground())).max(axis=2)
            > 0.05).sum() > 0.05 * W * H  # the volume is in the picture
    _finish(win, ren)


@pytest.mark.parametrize("name", sorted(SCENES))
def test_scene_matches_cpu_reference_and_baseline(name, tmp_path):
    out, prop, ren, array, assoc = SCENES[name]()
    gpu, mapper, win = scene.gpu_image(out, ren, prop, W, H, array, assoc)
    assert mapper.GetNumberOfIncompleteRays() == 0
    image, ref = scene.reference_image(out, ren, prop, W, H, array, assoc)
    assert ref.GetNumberOfIncompleteRays() == 0
    cpu = scene.composite_over(scene.rgba_to_numpy(image), ren.GetBackground())
    rmse, p999, worst = compare(gpu, cpu, ties=name == "lattice_rays")
    print(f"{name}: RMSE {rmse:.4f}, 99.9th percentile {p999:.4f}, max {worst:.4f}, "
          f"{mapper.GetBytesPerFace():.1f} GPU bytes/face")
    # 8-bit output alone gives RMSE ~0.0012; float32 and the tabulated
    # transfer function add a little; a few pixels may take another path.
    assert rmse < GPU_CPU_RMSE
    assert p999 < GPU_CPU_P999
    assert (np.abs(gpu - scene.composite_over(np.zeros((H, W, 4)), ren.GetBackground())).max(axis=2)
            > 0.05).sum() > 0.05 * W * H  # the volume is in the picture
    regression(win, name, tmp_path)


def scaled_opacity(prop, factor):
    """Multiplies the property's scalar opacity by factor (clamped to 1);
    returns a function that restores it."""
    op = prop.GetScalarOpacity()
    nodes = []
    for i in range(op.GetSize()):
        v = [0.0] * 4
        op.GetNodeValue(i, v)
        nodes.append(v)
    op.RemoveAllPoints()
    for x, y, m, s in nodes:
        op.AddPoint(x, min(1.0, y * factor), m, s)

    def restore():
        op.RemoveAllPoints()
        for x, y, m, s in nodes:
            op.AddPoint(x, y, m, s)
    return restore


@pytest.mark.parametrize("name", ["flange_nonconvex_cells", "voronoi_cell", "camera_inside"])
def test_baseline_check_catches_perturbations(name):
    """The baseline comparison passes the scene as rendered and fails each
    perturbation that vtkTesting's RegressionTest(0.15) passes: +64/255 on
    every channel, the volume's opacity times 1.5, 0.6 or 1.1, and the
    picture shifted by 2 pixels."""
    out, prop, ren, array, assoc = SCENES[name]()
    gpu, mapper, win = scene.gpu_image(out, ren, prop, W, H, array, assoc)
    baseline = read_png(os.path.join(BASELINES, f"gpu_{name}.png"))
    image = scene.grab_rgb(win)
    assert matches_baseline(image, baseline), baseline_difference(image, baseline)
    perturbed = {"+64/255": np.clip(image + 64.0 / 255.0, 0.0, 1.0),
                 "shifted 2 pixels": np.roll(image, 2, axis=1)}
    for factor in (1.5, 0.6, 1.1):
        restore = scaled_opacity(prop, factor)
        win.Render()
        perturbed[f"opacity x {factor}"] = scene.grab_rgb(win)
        restore()
    for what, picture in perturbed.items():
        rmse, off = baseline_difference(picture, baseline)
        print(f"{name}, {what}: RMSE {rmse:.4f}, {100 * off:.1f} % of pixels off by > 4/255")
        assert not matches_baseline(picture, baseline), (name, what)


def test_opaque_geometry_stops_rays(tmp_path):
    """A box intersecting the volume: rays end at its depth. The reference
    gets the same depth buffer, and is composited over the opaque image."""
    out, prop, ren = default_scene(M.voronoi_box(120, seed=7), "pscalar", "point", unit=8.0)
    cube = vtkCubeSource()
    cube.SetCenter(0.5, 0.5, 0.5)
    cube.SetXLength(0.5)
    cube.SetYLength(1.4)
    cube.SetZLength(0.4)
    cm = vtkPolyDataMapper()
    cm.SetInputConnection(cube.GetOutputPort())
    actor = vtkActor()
    actor.SetMapper(cm)
    actor.GetProperty().SetColor(0.9, 0.8, 0.1)
    actor.GetProperty().LightingOff()
    ren.ResetCameraClippingRange(-1, 2, -1, 2, -1, 2)
    gpu, mapper, win = scene.gpu_image(out, ren, prop, W, H, "pscalar", "point", extra_props=[actor])
    depth = vtkFloatArray()
    win.GetZbufferData(0, 0, W - 1, H - 1, depth)
    # The opaque image alone.
    ren.RemoveAllViewProps()
    ren.AddActor(actor)
    win.Render()
    opaque = scene.grab_rgb(win)
    image, ref = scene.reference_image(out, ren, prop, W, H, "pscalar", "point", opaque_depth=depth)
    rgba = scene.rgba_to_numpy(image)
    cpu = rgba[..., :3] + (1.0 - rgba[..., 3:4]) * opaque
    rmse, p999, worst = compare(gpu, cpu)
    print(f"opaque: RMSE {rmse:.4f}, 99.9th percentile {p999:.4f}, max {worst:.4f}")
    assert rmse < GPU_CPU_RMSE and p999 < GPU_CPU_P999
    # Without the depth the volume behind the box would show: make sure the
    # test can tell.
    image2, _ = scene.reference_image(out, ren, prop, W, H, "pscalar", "point")
    rgba2 = scene.rgba_to_numpy(image2)
    wrong = rgba2[..., :3] + (1.0 - rgba2[..., 3:4]) * opaque
    assert compare(gpu, wrong)[0] > 2 * rmse
    ren.RemoveAllViewProps()
    vol = vtkVolume()
    vol.SetMapper(mapper)
    vol.SetProperty(prop)
    ren.AddVolume(vol)
    ren.AddActor(actor)
    win.Render()
    regression(win, "opaque_box", tmp_path)


def test_state_changes_upload_no_geometry():
    out, prop, ren = default_scene(M.voronoi_box(60, seed=1), "pscalar", "point")
    gpu, mapper, win = scene.gpu_image(out, ren, prop, 64, 48, "pscalar", "point")
    assert mapper.GetNumberOfGeometryUploads() == 1
    prop.GetScalarOpacity().AddPoint(0.5, 0.9)       # transfer function
    win.Render()
    ren.GetActiveCamera().Azimuth(40)                  # camera
    win.Render()
    win.SetSize(96, 80)                                # window size
    win.Render()
    assert mapper.GetNumberOfGeometryUploads() == 1
    assert not mapper.GetLastError()
    out.GetPoints().Modified()                         # the input changes
    win.Render()
    assert mapper.GetNumberOfGeometryUploads() == 2


def test_scalar_association_switches_on_one_mapper():
    """The mapper frees its copy of the structure once the GPU holds the
    records, and obtains it again when it must pack anew: switching one
    mapper from point to cell scalars and back gives the pictures fresh
    mappers give, with one geometry upload per switch (not per frame)."""
    out, prop, ren = default_scene(M.voronoi_box(60, seed=1), "pscalar", "point")
    fresh = {}
    for assoc, array in (("point", "pscalar"), ("cell", "cscalar")):
        fresh[assoc], m, w = scene.gpu_image(out, ren, prop, 64, 48, array, assoc)
        ren.RemoveAllViewProps()
        w.Finalize()
    gpu, mapper, win = scene.gpu_image(out, ren, prop, 64, 48, "pscalar", "point")
    for k, (assoc, array) in enumerate((("cell", "cscalar"), ("point", "pscalar"), ("cell", "cscalar"))):
        mapper.SetScalarMode(scene.SCALAR_MODES[assoc])
        mapper.SelectScalarArray(array)
        win.Render()
        win.Render()
        assert not mapper.GetLastError()
        assert mapper.GetNumberOfGeometryUploads() == k + 2
        assert np.array_equal(scene.grab_rgb(win), fresh[assoc]), assoc
    assert mapper.GetBytesPerFace() > 0


def test_volume_matrix_and_two_volumes():
    """Two volumes of one grid side by side, one rotated by its user matrix:
    each matches the reference rendered with its own matrix."""
    from vtkmodules.vtkCommonMath import vtkMatrix4x4
    from vtkmodules.vtkCommonTransforms import vtkTransform
    out, prop, _ = default_scene(M.voronoi_box(80, seed=4), "pscalar", "point", unit=6.0)
    ren = camera(vtkRenderer(), (1.5, -6.0, 2.0), (1.5, 0.5, 0.5), clip=(0.1, 50.0))
    left, right = vtkVolume(), vtkVolume()
    left.SetProperty(prop)
    right.SetProperty(prop)
    t = vtkTransform()
    t.Translate(2.5, 0.0, 0.0)
    t.RotateZ(30.0)
    right.SetUserMatrix(t.GetMatrix())
    gpu, mapper, win = scene.gpu_image(out, ren, prop, W, H, "pscalar", "point", volume=left)
    m2 = facelinked.vtkFaceLinkedVolumeMapper()
    m2.SetInputData(out)
    m2.SetScalarModeToUsePointFieldData()
    m2.SelectScalarArray("pscalar")
    right.SetMapper(m2)
    ren.AddVolume(right)
    win.Render()
    both = scene.grab_rgb(win)
    a, _ = scene.reference_image(out, ren, prop, W, H, "pscalar", "point", volume=left)
    b, _ = scene.reference_image(out, ren, prop, W, H, "pscalar", "point", volume=right)
    ra, rb = scene.rgba_to_numpy(a), scene.rgba_to_numpy(b)
    assert (ra[..., 3] * rb[..., 3]).max() < 1e-6  # they do not overlap on screen
    cpu = scene.composite_over(ra + rb, ren.GetBackground())
    rmse, p999, _ = compare(both, cpu)
    print(f"two volumes: RMSE {rmse:.4f}, 99.9th percentile {p999:.4f}")
    assert rmse < GPU_CPU_RMSE and p999 < GPU_CPU_P999
    assert rb[..., 3].max() > 0.2 and ra[..., 3].max() > 0.2


def test_errors_are_reported_not_fatal():
    from vtkmodules.vtkCommonCore import vtkCommand
    out, prop, ren = default_scene(M.hex_block(2, 2, 2), "pscalar", "point")
    win = facelinked.vtkFaceLinkedEGLRenderWindow()
    win.SetSize(32, 32)
    win.AddRenderer(ren)
    mapper = facelinked.vtkFaceLinkedVolumeMapper()
    errors = []
    mapper.AddObserver(vtkCommand.ErrorEvent, lambda o, e: errors.append(e))
    vol = vtkVolume()
    vol.SetMapper(mapper)
    vol.SetProperty(prop)
    ren.AddVolume(vol)
    mapper.SetInputData(vtkUnstructuredGrid())           # empty input: nothing drawn
    win.Render()
    assert not errors and not mapper.GetLastError()
    mapper.SetInputData(M.only_2d_cells())               # cannot build
    win.Render()
    assert "cannot build" in mapper.GetLastError()
    mapper.SetInputData(out)
    mapper.SetScalarModeToUsePointFieldData()
    mapper.SelectScalarArray("no such array")            # no scalars
    win.Render()
    assert "no scalars" in mapper.GetLastError()
    mapper.SelectScalarArray("pscalar")
    win.Render()
    assert not mapper.GetLastError()
    mapper.SetMaximumTextureBufferTexels(10)             # a "GPU" too small
    out.GetPoints().Modified()
    win.Render()
    assert "GL_MAX_TEXTURE_BUFFER_SIZE" in mapper.GetLastError()
    assert "split the grid" in mapper.GetLastError()


def test_vertex_ids_four_per_texel():
    """Hexahedra with point scalars: 4 vertex ids per face, F planes and F
    link records, no offsets (every face has 4 vertices). Without a limit
    the ids go one to a texel; under a texel limit of F they fit only four
    to a texel (as the 194M ids of a 16M-cell block fit llvmpipe's 2^27
    texels), and the picture is the same to the bit."""
    grid = M.perturbed_hex_block(6, 0.2, seed=4)
    faces = build(grid)[0].GetNumberOfFaces()
    out, prop, ren = default_scene(grid, "pscalar", "point")
    free, free_mapper, _ = scene.gpu_image(out, ren, prop, 48, 48, "pscalar", "point")
    assert free_mapper.GetVertexIdsPerTexel() == 1  # where they fit: one

    def limited(texels):
        out2, prop2, ren2 = default_scene(M.perturbed_hex_block(6, 0.2, seed=4), "pscalar", "point")
        win = facelinked.vtkFaceLinkedEGLRenderWindow()
        win.SetSize(48, 48)
        win.AddRenderer(ren2)
        mapper = facelinked.vtkFaceLinkedVolumeMapper()
        mapper.SetMaximumTextureBufferTexels(texels)
        mapper.SetInputData(out2)
        mapper.SetScalarModeToUsePointFieldData()
        mapper.SelectScalarArray("pscalar")
        vol = vtkVolume()
        vol.SetMapper(mapper)
        vol.SetProperty(prop2)
        ren2.AddVolume(vol)
        win.Render()
        return scene.grab_rgb(win), mapper, win
    image, mapper, win = limited(faces)
    assert not mapper.GetLastError(), mapper.GetLastError()
    assert mapper.GetNumberOfIncompleteRays() == 0
    assert mapper.GetImplicitVertexOffsets() and mapper.GetVertexIdBits() == 16
    assert mapper.GetVertexIdsPerTexel() == 4
    assert np.array_equal(image, free)
    _, mapper, _ = limited(faces - 1)  # the planes no longer fit
    assert "GL_MAX_TEXTURE_BUFFER_SIZE" in mapper.GetLastError()


def test_gpu_memory_per_face():
    out, prop, ren = default_scene(M.voronoi_box(100, seed=2), "cscalar", "cell")
    _, cell_mapper, win1 = scene.gpu_image(out, ren, prop, 32, 32, "cscalar", "cell")
    out2, prop2, ren2 = default_scene(M.voronoi_box(100, seed=2), "pscalar", "point")
    _, point_mapper, win2 = scene.gpu_image(out2, ren2, prop2, 32, 32, "pscalar", "point")
    faces = build(M.voronoi_box(100, seed=2))[0].GetNumberOfFaces()
    for m in (cell_mapper, point_mapper):
        assert m.GetBytesPerFace() >= 24  # the per-face records at least
        # The colour/opacity table (16 bytes per entry) and its visible-entry
        # prefix counts (4 bytes per entry); nothing else besides the grid's
        # buffers in the default mode (pre-integration does not apply to the
        # cell scalars, and the point mapper's psi table is counted below).
        table = 20 * m.GetTransferFunctionSize()
        if m is point_mapper:
            assert m.GetNumberOfPreIntegrationNodes() >= 3  # the function's nodes at least
            table += 4 * 512 * 512 + 20 * m.GetNumberOfPreIntegrationNodes()
        else:
            assert m.GetNumberOfPreIntegrationNodes() == 0
        # The boundary triangles of the entry pass: 40 bytes each, at least
        # one per boundary face and at most one per vertex of one.
        hints = m.GetRasterizedEntryBytes()
        boundary = build(M.voronoi_box(100, seed=2))[0].GetNumberOfBoundaryFaces()
        assert hints % 40 == 0 and boundary <= hints // 40 <= 12 * boundary, hints
        assert abs(m.GetBytesPerFace() * faces + table + hints - m.GetGPUMemoryBytes()) < 1e-6
    # The grid's buffers from the layout (FaceLinkedGPULayout.h) and the
    # structure's own counts, not from the mapper's sums: per face a plane
    # and a link record (16 + 8 bytes), a vertex offset (4 bytes, one more
    # for the end: Voronoi faces differ in size), two bytes per vertex id
    # (fewer than 65,536 points: 16-bit ids in one brick, whose base the
    # shader does not read but which takes its texel; padded to a multiple
    # of four), 16 per point the faces name, and a BVH of the B boundary
    # faces: 4 bytes per face and 32 per node, of which a binary tree with
    # a face or more per leaf has 1 to 2B - 1. Point scalars keep every
    # polygon (and their empty buffer of cell values holds one 8-byte
    # texel, as every empty buffer does); cell scalars add 8 bytes per face
    # and keep at most that.
    f = build(M.voronoi_box(100, seed=2))[0]
    fd = f.GetOutput().GetFieldData()
    offsets = vtk_to_numpy(fd.GetAbstractArray("FaceLinked.VertexOffsets"))
    ids = vtk_to_numpy(fd.GetAbstractArray("FaceLinked.VertexIds"))
    refs, boundary = int(offsets[-1]), f.GetNumberOfBoundaryFaces()
    points = len(np.unique(ids))
    assert points < 65536
    fixed = 28 * faces + 4 + 2 * (-(-refs // 4) * 4) + 4 + 16 * points + 4 * boundary
    grid_bytes = {m: round(m.GetBytesPerFace() * faces) for m in (cell_mapper, point_mapper)}
    print("point mapper:", grid_bytes[point_mapper], "bytes; records and points", fixed,
          "; BVH nodes at most", 32 * (2 * boundary - 1))
    assert point_mapper.GetVertexIdBits() == 16 and not point_mapper.GetImplicitVertexOffsets()
    nodes, rest = divmod(grid_bytes[point_mapper] - fixed - 8, 32)
    assert rest == 0 and 1 <= nodes <= 2 * boundary - 1, (nodes, rest)
    assert 36 * faces + 4 + 4 * boundary + 32 <= grid_bytes[cell_mapper] <= \
        fixed + 8 * faces + 32 * (2 * boundary - 1)
    # Cell scalars add 8 bytes per face but drop the polygons of the faces
    # that never need a polygon test (interior faces of convex cells).
    assert cell_mapper.GetBytesPerFace() < point_mapper.GetBytesPerFace() - 4.0
    win1.Finalize()
    assert cell_mapper.GetGPUMemoryBytes() == 0  # released with the context


@pytest.mark.parametrize("name", ["flange_nonconvex_cells", "lattice_rays", "hanging_nodes_cell",
                                  "offset_1e6"])
def test_many_rays_complete(name):
    """120,000 rays per hard scene (400x300): none given up, image still
    within the bounds of the reference."""
    out, prop, ren, array, assoc = SCENES[name]()
    if name == "lattice_rays":  # keep pixel centres on the lattice at this size
        ren.GetActiveCamera().SetParallelScale(ren.GetActiveCamera().GetParallelScale() * 300 / H)
    gpu, mapper, win = scene.gpu_image(out, ren, prop, 400, 300, array, assoc)
    assert mapper.GetNumberOfIncompleteRays() == 0
    image, _ = scene.reference_image(out, ren, prop, 400, 300, array, assoc)
    cpu = scene.composite_over(scene.rgba_to_numpy(image), ren.GetBackground())
    rmse, p999, worst = compare(gpu, cpu, ties=name == "lattice_rays")
    print(f"{name} at 400x300: RMSE {rmse:.4f}, 99.9th percentile {p999:.4f}, max {worst:.4f}")
    assert rmse < GPU_CPU_RMSE and p999 < GPU_CPU_P999


def render_and_compare(out, prop, ren, array, assoc, w=W, h=H):
    gpu, mapper, win = scene.gpu_image(out, ren, prop, w, h, array, assoc)
    image, _ = scene.reference_image(out, ren, prop, w, h, array, assoc)
    cpu = scene.composite_over(scene.rgba_to_numpy(image), ren.GetBackground())
    return compare(gpu, cpu), mapper, win


def test_extreme_clipping_range():
    """far / near = 1e8: the ray set-up stays exact (it is computed in
    double; a float unprojection through w lost 0.06-0.2 RMSE here)."""
    for make, array, assoc in ((lambda: scene.read_mesh(facelinked.DEFAULT_DATASET), "T", "point"),
                               (lambda: M.voronoi_box(100, seed=8), "cscalar", "cell")):
        out, prop, ren = default_scene(make(), array, assoc)
        d = scene.diagonal(out)
        ren.GetActiveCamera().SetClippingRange(1e-4 * d, 1e4 * d)
        (rmse, p999, _), mapper, _ = render_and_compare(out, prop, ren, array, assoc)
        print(f"clip ratio 1e8: RMSE {rmse:.4f}, 99.9th percentile {p999:.4f}")
        assert mapper.GetNumberOfIncompleteRays() == 0
        assert rmse < GPU_CPU_RMSE and p999 < GPU_CPU_P999


def test_ray_with_a_hundred_entries():
    """100 disjoint cells in a row: a ray enters the mesh 100 times."""
    from vtkmodules.vtkFiltersCore import vtkAppendFilter
    app = vtkAppendFilter()
    app.MergePointsOff()
    for i in range(100):
        app.AddInputData(M.transformed(M.hex_block(1, 1, 1), scale=1.0, offset=(2.0 * i, 0, 0)))
    app.Update()
    out = build(app.GetOutput())[0].GetOutput()
    prop = scene.default_property(0.0, 1.0, 5.0, max_opacity=0.05)
    ren = camera(vtkRenderer(), (-10.0, 0.5, 0.5), (0.0, 0.5, 0.5), clip=(1.0, 500.0), angle=8.0)
    (rmse, p999, _), mapper, _ = render_and_compare(out, prop, ren, "cscalar", "cell", 64, 48)
    assert mapper.GetNumberOfIncompleteRays() == 0
    assert rmse < GPU_CPU_RMSE and p999 < GPU_CPU_P999


def test_clamping_off_and_gray_transfer_functions():
    from vtkmodules.vtkRenderingCore import vtkColorTransferFunction
    out, prop, ren = default_scene(M.voronoi_box(80, seed=2), "pscalar", "point")
    narrow = vtkColorTransferFunction()
    narrow.AddRGBPoint(0.3, 0.1, 0.9, 0.2)
    narrow.AddRGBPoint(0.6, 0.9, 0.2, 0.1)
    narrow.ClampingOff()
    op = vtkPiecewiseFunction()
    op.AddPoint(0.3, 0.2)
    op.AddPoint(0.6, 0.8)
    op.ClampingOff()
    prop.SetColor(narrow)
    prop.SetScalarOpacity(op)
    (rmse, p999, _), _, _ = render_and_compare(out, prop, ren, "pscalar", "point")
    print(f"clamping off: RMSE {rmse:.4f}")
    assert rmse < GPU_CPU_RMSE and p999 < GPU_CPU_P999
    gray = vtkPiecewiseFunction()
    gray.AddPoint(0.0, 0.1)
    gray.AddPoint(1.0, 1.0)
    prop.SetColor(gray)
    op.ClampingOn()
    ren.RemoveAllViewProps()  # gpu_image adds a volume each time
    (rmse, p999, _), _, _ = render_and_compare(out, prop, ren, "pscalar", "point")
    print(f"gray transfer function: RMSE {rmse:.4f}")
    assert rmse < GPU_CPU_RMSE and p999 < GPU_CPU_P999


def test_new_scalar_values_update_the_image_without_a_geometry_upload():
    out, prop, ren = default_scene(M.voronoi_box(60, seed=3), "pscalar", "point")
    gpu0, mapper, win = scene.gpu_image(out, ren, prop, 64, 48, "pscalar", "point")
    arr = out.GetPointData().GetArray("pscalar")
    for i in range(arr.GetNumberOfTuples()):
        arr.SetValue(i, 1.0 - arr.GetValue(i))
    arr.Modified()
    win.Render()
    gpu1 = scene.grab_rgb(win)
    assert mapper.GetNumberOfGeometryUploads() == 1
    assert np.abs(gpu1 - gpu0).max() > 0.1
    image, _ = scene.reference_image(out, ren, prop, 64, 48, "pscalar", "point")
    cpu = scene.composite_over(scene.rgba_to_numpy(image), ren.GetBackground())
    assert compare(gpu1, cpu)[0] < GPU_CPU_RMSE


def test_incomplete_rays_are_counted_per_mapper():
    """Mapper A gives up (a crossing bound of 16 on a 40-cell row); mapper B
    in the same renderer must not count A's magenta pixels as its own."""
    long_row = build(M.hex_block(40, 2, 2))[0].GetOutput()
    other = build(M.transformed(M.voronoi_box(40, seed=1), offset=(0, 5, 0)))[0].GetOutput()
    prop = scene.default_property(0.0, 1.0, 20.0)
    ren = camera(vtkRenderer(), (-30.0, 3.0, 1.0), (20.0, 3.0, 1.0), clip=(1.0, 200.0))
    win = facelinked.vtkFaceLinkedEGLRenderWindow()
    win.SetSize(64, 48)
    win.AddRenderer(ren)
    mappers = []
    for grid, limit in ((long_row, 16), (other, 0)):
        m = facelinked.vtkFaceLinkedVolumeMapper()
        m.SetInputData(grid)
        m.SetScalarModeToUsePointFieldData()
        m.SelectScalarArray("pscalar")
        if limit:
            m.SetMaximumNumberOfCrossings(limit)
        v = vtkVolume()
        v.SetMapper(m)
        v.SetProperty(prop)
        ren.AddVolume(v)
        mappers.append(m)
    from fltest import Messages
    Messages(mappers[0])  # its warning is expected
    win.Render()
    assert mappers[0].GetNumberOfIncompleteRays() > 0
    assert mappers[1].GetNumberOfIncompleteRays() == 0


def test_egl_window_can_be_finalized_and_reused():
    win = facelinked.vtkFaceLinkedEGLRenderWindow()
    assert win.InitializeEGL()
    win.Finalize()
    assert win.InitializeEGL(), win.GetEGLError()
    out, prop, ren = default_scene(M.hex_block(2, 2, 2), "pscalar", "point")
    gpu, mapper, _ = scene.gpu_image(out, ren, prop, 32, 32, "pscalar", "point", window=win)
    assert not mapper.GetLastError() and gpu.max() > 0.2


def test_clipping_planes():
    """vtkAbstractMapper clipping planes cut every ray exactly, on the GPU as
    in the reference; with constant transfer functions the alpha follows the
    clipped chord in closed form."""
    from vtkmodules.vtkCommonDataModel import vtkPlane, vtkPlaneCollection
    from test_reference_render import camera_rays, constant_property
    from fltest import box_chord
    out = build(M.hex_block(2, 2, 2))[0].GetOutput()  # the box [0, 2]^3
    a, unit = 0.3, 0.5
    prop = constant_property(a, (1.0, 0.5, 0.25), unit)
    ren = camera(vtkRenderer(), (5.0, -4.0, 3.0), (1.0, 1.0, 1.0), clip=(0.1, 50.0))
    plane = vtkPlane()
    plane.SetOrigin(1.2, 1.0, 1.0)
    plane.SetNormal(1.0, 0.0, 0.0)  # keep x >= 1.2
    planes = vtkPlaneCollection()
    planes.AddItem(plane)
    win = facelinked.vtkFaceLinkedEGLRenderWindow()
    mapper_volume = vtkVolume()
    mapper_volume.SetProperty(prop)
    gpu, mapper, win = scene.gpu_image(out, ren, prop, 64, 48, "cscalar", "cell", volume=mapper_volume,
                                       window=win)
    mapper.AddClippingPlane(plane)
    win.Render()
    gpu = scene.grab_rgb(win)
    image, _ = scene.reference_image(out, ren, prop, 64, 48, "cscalar", "cell", clipping_planes=planes)
    rgba = scene.rgba_to_numpy(image)
    cpu = scene.composite_over(rgba, ren.GetBackground())
    rmse, p999, _ = compare(gpu, cpu)
    print(f"clipping plane: RMSE {rmse:.4f}, 99.9th percentile {p999:.4f}")
    assert rmse < GPU_CPU_RMSE and p999 < GPU_CPU_P999
    origins, dirs, _ = camera_rays(ren.GetActiveCamera(), 64, 48)
    err = 0.0
    for j in range(48):
        for i in range(64):
            L = box_chord(origins[j, i], dirs[j, i], (1.2, 0, 0), (2, 2, 2))
            err = max(err, abs(rgba[j, i, 3] - (1 - (1 - a) ** (L / unit))))
    assert err < 1e-5
    assert (rgba[..., 3] > 0.05).sum() > 100  # part of the box remains


# --- closed forms on the GPU picture itself (issue 14) ------------------------

# Constant transfer functions on the box [0, 2]^3: each pixel's alpha is
# 1 - (1 - a)^(L / unit) for the exact chord L of its ray (fltest.box_chord,
# from the camera's parameters, not VTK's matrices), its colour alpha * rgb
# over the background. No CPU reference is involved. Measured worst pixel
# 1.42/255 in every case (8-bit output alone allows 0.5/255; the rest is the
# tabulated transfer function and float32), so the bound is 2/255.
CLOSED_FORM_MAX = 2.0 / 255.0
# The linear field against quadrature: measured worst pixel 1.44/255
# (pre-integrated) and 1.46/255 (sampled at 0.002), the same bound.
LINEAR_FIELD_MAX = CLOSED_FORM_MAX
CLOSED_FORM_CASES = {
    # name: (camera position, focal point, parallel, clipping plane (origin, normal) or None)
    "perspective": ((5.0, -4.0, 3.0), (1.0, 1.0, 1.0), False, None),
    "parallel": ((5.0, -4.0, 3.0), (1.0, 1.0, 1.0), True, None),
    "camera inside": ((0.7, 0.4, 1.3), (2.0, 1.8, 0.9), False, None),
    "clipped": ((5.0, -4.0, 3.0), (1.0, 1.0, 1.0), False, ((1.2, 1.0, 1.0), (1.0, 0.0, 0.0))),
}


def box_closed_form(ren, w, h, lo, hi, a, rgb, unit):
    """The picture of the box [lo, hi] with constant opacity a (per unit)
    and colour rgb over the renderer's background, from each pixel ray's
    exact chord (fltest.box_chord, rays from the camera's parameters)."""
    from test_reference_render import camera_rays
    from fltest import box_chord
    origins, dirs, _ = camera_rays(ren.GetActiveCamera(), w, h)
    background = np.array(ren.GetBackground())
    expect = np.empty((h, w, 3))
    for j in range(h):
        for i in range(w):
            L = box_chord(origins[j, i], dirs[j, i], lo, hi) or 0.0
            alpha = 1.0 - (1.0 - a) ** (L / unit)
            expect[j, i] = alpha * np.asarray(rgb) + (1.0 - alpha) * background
    return expect


@pytest.mark.parametrize("case", sorted(CLOSED_FORM_CASES))
@pytest.mark.parametrize("assoc", ["point", "cell"])
def test_gpu_box_against_closed_form(case, assoc):
    from vtkmodules.vtkCommonDataModel import vtkPlane
    from test_reference_render import constant_property
    position, focal, parallel, clip = CLOSED_FORM_CASES[case]
    out = build(M.hex_block(2, 2, 2))[0].GetOutput()  # the box [0, 2]^3
    a, rgb, unit = 0.3, np.array([1.0, 0.5, 0.25]), 0.5
    prop = constant_property(a, tuple(rgb), unit)
    ren = camera(vtkRenderer(), position, focal, parallel=parallel, scale=1.6, clip=(0.01, 50.0))
    ren.SetBackground(0.1, 0.2, 0.3)
    w, h = 64, 48
    win = facelinked.vtkFaceLinkedEGLRenderWindow()
    volume = vtkVolume()
    volume.SetProperty(prop)
    lo = (0.0, 0.0, 0.0)
    if clip is not None:
        plane = vtkPlane()
        plane.SetOrigin(*clip[0])
        plane.SetNormal(*clip[1])
        lo = (clip[0][0], 0.0, 0.0)  # keep x >= 1.2
    gpu, mapper, win = scene.gpu_image(out, ren, prop, w, h, "pscalar" if assoc == "point" else "cscalar",
                                       assoc, volume=volume, window=win)
    if clip is not None:
        mapper.AddClippingPlane(plane)
        win.Render()
        gpu = scene.grab_rgb(win)
    assert mapper.GetNumberOfIncompleteRays() == 0
    background = np.array(ren.GetBackground())
    expect = box_closed_form(ren, w, h, lo, (2.0, 2.0, 2.0), a, rgb, unit)
    err = np.abs(gpu - expect).max(axis=2)
    print(f"{case}, {assoc}: worst pixel {err.max() * 255:.2f}/255, "
          f"{(err > 1.0 / 255).sum()} of {w * h} off by more than 1/255")
    assert (np.abs(expect - background).max(axis=2) > 0.05).sum() > 0.1 * w * h  # the box shows
    assert err.max() <= CLOSED_FORM_MAX, err.max() * 255


def emission_absorption_along(origins, dirs, lo, hi, field, nodes_s, nodes_rgb, nodes_a, unit, steps=800):
    """The emission-absorption integral of each ray through the box [lo, hi]
    in closed geometry (the exact chord) and fine numerical quadrature:
    scalar field(x), colour and opacity piecewise linear in the scalar
    (numpy.interp over the nodes, as vtkColorTransferFunction and
    vtkPiecewiseFunction interpolate them), extinction -ln(1 - a) / unit
    (the vtkVolumeProperty meaning of ScalarOpacityUnitDistance). Shares no
    code with the mapper or the CPU reference. Returns premultiplied RGBA
    (h, w, 4)."""
    h, w, _ = dirs.shape
    o = np.broadcast_to(origins, dirs.shape).reshape(-1, 3)
    d = dirs.reshape(-1, 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        a = (np.asarray(lo) - o) / d
        b = (np.asarray(hi) - o) / d
    t0 = np.maximum(np.nanmax(np.minimum(a, b), axis=1), 0.0)
    t1 = np.nanmin(np.maximum(a, b), axis=1)
    length = np.maximum(t1 - t0, 0.0)
    dt = length / steps
    rgba = np.zeros((len(d), 4))
    transmittance = np.ones(len(d))
    for k in range(steps):
        t = t0 + (k + 0.5) * dt
        s = field(o + t[:, None] * d)
        alpha = 1.0 - np.exp(np.log1p(-np.interp(s, nodes_s, nodes_a)) * dt / unit)
        colour = np.stack([np.interp(s, nodes_s, nodes_rgb[:, c]) for c in range(3)], axis=1)
        rgba[:, :3] += (transmittance * alpha)[:, None] * colour
        rgba[:, 3] += transmittance * alpha
        transmittance *= 1.0 - alpha
    return rgba.reshape(h, w, 4)


@pytest.mark.parametrize("integration", ["pre", "sampled"])
def test_gpu_linear_field_against_quadrature(integration):
    """A linear point field through the box [0, 2]^3, colour and opacity
    varying along it: the GPU picture against emission_absorption_along
    (exact chords, fine quadrature), not against the CPU reference. Segment
    linear interpolation is exact for a linear field, so what remains is the
    tabulated transfer function, the pre-integration table or the sampling
    step, float32 and 8-bit output."""
    from vtkmodules.vtkRenderingCore import vtkColorTransferFunction, vtkVolumeProperty
    from test_reference_render import camera_rays
    out = build(M.hex_block(2, 2, 2))[0].GetOutput()
    coeff = [out.GetFieldData().GetArray("pscalar_affine").GetValue(i) for i in range(4)]
    lo_s, hi_s = out.GetPointData().GetArray("pscalar").GetRange()
    nodes_s = np.array([lo_s, lo_s + 0.6 * (hi_s - lo_s), hi_s])
    nodes_rgb = np.array([[0.1, 0.2, 1.0], [0.9, 0.9, 0.2], [1.0, 0.1, 0.1]])
    nodes_a = np.array([0.02, 0.3, 0.7])
    color = vtkColorTransferFunction()
    opacity = vtkPiecewiseFunction()
    for si, c, al in zip(nodes_s, nodes_rgb, nodes_a):
        color.AddRGBPoint(si, *c)
        opacity.AddPoint(si, al)
    prop = vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    unit = 0.5
    prop.SetScalarOpacityUnitDistance(unit)
    ren = camera(vtkRenderer(), (5.0, -4.0, 3.0), (1.0, 1.0, 1.0), clip=(0.01, 50.0))
    ren.SetBackground(0.1, 0.2, 0.3)
    w, h = 64, 48
    gpu, mapper, _ = scene.gpu_image(out, ren, prop, w, h, "pscalar", "point", interpolation="linear",
                                     integration=integration, sample_distance=0.002)
    assert mapper.GetNumberOfIncompleteRays() == 0
    origins, dirs, _ = camera_rays(ren.GetActiveCamera(), w, h)
    rgba = emission_absorption_along(origins, dirs, (0.0, 0.0, 0.0), (2.0, 2.0, 2.0),
                                     lambda x: x @ np.array(coeff[:3]) + coeff[3],
                                     nodes_s, nodes_rgb, nodes_a, unit)
    expect = scene.composite_over(rgba, ren.GetBackground())
    err = np.abs(gpu - expect).max(axis=2)
    print(f"linear field, {integration}: worst pixel {err.max() * 255:.2f}/255, "
          f"RMSE {float(np.sqrt(((gpu - expect) ** 2).mean())):.4f}")
    assert (rgba[..., 3] > 0.1).sum() > 0.1 * w * h  # the box shows
    assert err.max() <= LINEAR_FIELD_MAX, err.max() * 255


def test_opaque_plane_stops_rays_at_its_closed_form_depth():
    """An opaque plane through the box [0, 2]^3, larger than the view, drawn
    without lighting: each ray's volume chord ends where the ray meets the
    plane (ray-plane intersection in closed form, not the depth buffer read
    back), and the pixel is the box's alpha over the plane's colour. The
    depth the mapper reads is 24-bit: at these distances that moves an
    alpha by about 1e-4."""
    from vtkmodules.vtkFiltersSources import vtkPlaneSource
    from test_reference_render import camera_rays, constant_property
    out = build(M.hex_block(2, 2, 2))[0].GetOutput()
    a, rgb, unit = 0.3, np.array([1.0, 0.5, 0.25]), 0.5
    prop = constant_property(a, tuple(rgb), unit)
    ren = camera(vtkRenderer(), (5.0, -4.0, 3.0), (1.0, 1.0, 1.0), clip=(0.5, 50.0))
    ren.SetBackground(0.1, 0.2, 0.3)
    # Tilted from the view direction, so that the depth varies over the
    # picture; 20 x 20, so that it fills the view.
    normal = np.array([4.0, -5.0, 2.0]) / np.linalg.norm([4.0, -5.0, 2.0]) + np.array([0.4, 0.0, 0.0])
    centre, normal = np.array([1.0, 1.0, 1.0]), normal / np.linalg.norm(normal)
    u = np.cross(normal, [0.0, 0.0, 1.0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    plane = vtkPlaneSource()
    plane.SetOrigin(*(centre - 10 * u - 10 * v))
    plane.SetPoint1(*(centre + 10 * u - 10 * v))
    plane.SetPoint2(*(centre - 10 * u + 10 * v))
    pm = vtkPolyDataMapper()
    pm.SetInputConnection(plane.GetOutputPort())
    actor = vtkActor()
    actor.SetMapper(pm)
    plane_rgb = np.array([0.9, 0.8, 0.1])
    actor.GetProperty().SetColor(*plane_rgb)
    actor.GetProperty().LightingOff()
    w, h = 64, 48
    gpu, mapper, _ = scene.gpu_image(out, ren, prop, w, h, "cscalar", "cell", extra_props=[actor])
    assert mapper.GetNumberOfIncompleteRays() == 0
    origins, dirs, _ = camera_rays(ren.GetActiveCamera(), w, h)
    from fltest import box_chord
    expect = np.empty((h, w, 3))
    ignored = np.empty((h, w, 3))
    for j in range(h):
        for i in range(w):
            o, d = np.asarray(origins[j, i]), np.asarray(dirs[j, i])
            t_plane = float(np.dot(centre - o, normal) / np.dot(d, normal))
            assert t_plane > 0.0  # the plane fills the view
            with np.errstate(divide="ignore", invalid="ignore"):
                ta, tb = (0.0 - o) / d, (2.0 - o) / d
            t0 = max(np.nanmax(np.minimum(ta, tb)), 0.0)
            t1 = min(np.nanmin(np.maximum(ta, tb)), t_plane)
            L = max(t1 - t0, 0.0)
            alpha = 1.0 - (1.0 - a) ** (L / unit)
            expect[j, i] = alpha * rgb + (1.0 - alpha) * plane_rgb
            # Rays that ignored the depth would take the whole chord.
            whole = 1.0 - (1.0 - a) ** ((box_chord(o, d, (0, 0, 0), (2, 2, 2)) or 0.0) / unit)
            ignored[j, i] = whole * rgb + (1.0 - whole) * plane_rgb
    err = np.abs(gpu - expect).max(axis=2)
    print(f"opaque plane: worst pixel {err.max() * 255:.2f}/255")
    # Part of the box lies in front of the plane and part behind it: the
    # picture tells the depth from no depth.
    assert (np.abs(expect - plane_rgb).max(axis=2) > 0.05).sum() > 0.05 * w * h
    assert (np.abs(ignored - expect).max(axis=2) > 0.05).sum() > 0.05 * w * h
    assert err.max() <= CLOSED_FORM_MAX, err.max() * 255


def test_two_clipping_planes_and_a_seventh_ignored_with_a_warning():
    """Two planes (x >= 1.2 and y <= 1.5) leave the box [1.2, 2] x [0, 1.5] x
    [0, 2], whose chords are known in closed form; four copies of them make
    six, and a seventh (z <= 0.5) is past the limit of six: ignored, with a
    warning that says so, and the picture stays the two planes' one."""
    from vtkmodules.vtkCommonDataModel import vtkPlane
    from test_reference_render import constant_property
    from fltest import Messages
    out = build(M.hex_block(2, 2, 2))[0].GetOutput()
    a, rgb, unit = 0.3, np.array([1.0, 0.5, 0.25]), 0.5
    prop = constant_property(a, tuple(rgb), unit)
    ren = camera(vtkRenderer(), (5.0, -4.0, 3.0), (1.0, 1.0, 1.0), clip=(0.01, 50.0))
    ren.SetBackground(0.1, 0.2, 0.3)
    w, h = 64, 48
    volume = vtkVolume()
    volume.SetProperty(prop)
    gpu, mapper, win = scene.gpu_image(out, ren, prop, w, h, "cscalar", "cell", volume=volume)
    messages = Messages(mapper)

    def plane(origin, normal):
        p = vtkPlane()
        p.SetOrigin(*origin)
        p.SetNormal(*normal)
        return p

    for _ in range(3):
        mapper.AddClippingPlane(plane((1.2, 1.0, 1.0), (1.0, 0.0, 0.0)))
        mapper.AddClippingPlane(plane((1.0, 1.5, 1.0), (0.0, -1.0, 0.0)))
    mapper.AddClippingPlane(plane((1.0, 1.0, 0.5), (0.0, 0.0, -1.0)))
    win.Render()
    gpu = scene.grab_rgb(win)
    assert any("only the first 6 of 7 clipping planes" in m for m in messages.warnings), messages.warnings
    # Said once, not every frame.
    warned = len(messages.warnings)
    win.Render()
    assert len(messages.warnings) == warned, messages.warnings
    assert mapper.GetNumberOfIncompleteRays() == 0
    background = np.array(ren.GetBackground())
    expect = box_closed_form(ren, w, h, (1.2, 0.0, 0.0), (2.0, 1.5, 2.0), a, rgb, unit)
    err = np.abs(gpu - expect).max(axis=2)
    print(f"two clipping planes: worst pixel {err.max() * 255:.2f}/255")
    assert (np.abs(expect - background).max(axis=2) > 0.05).sum() > 0.05 * w * h
    assert err.max() <= CLOSED_FORM_MAX, err.max() * 255


# --- interpolation and integration modes -------------------------------------

POINT_MODES = [("linear", "pre"), ("linear", "sampled"), ("meanvalue", "pre"),
               ("meanvalue", "sampled")]
MODE_SCENES = {"flange_nonconvex_cells": scene_flange, "torus_nonconvex": scene_torus,
               "perturbed_hexes": scene_perturbed_hexes}


@pytest.mark.parametrize("name", sorted(MODE_SCENES))
@pytest.mark.parametrize("interpolation,integration", POINT_MODES)
def test_mode_matches_cpu_reference(name, interpolation, integration):
    """Every point-scalar mode on the GPU against the same mode on the CPU
    (the same model: the difference is float32, the tables and 8 bits)."""
    w, h = 96, 72
    out, prop, ren, array, assoc = MODE_SCENES[name]()
    gpu, mapper, win = scene.gpu_image(out, ren, prop, w, h, array, assoc,
                                       interpolation=interpolation, integration=integration)
    assert mapper.GetNumberOfIncompleteRays() == 0
    assert mapper.GetLastInterpolationMode() == scene.INTERPOLATION[interpolation]
    image, ref = scene.reference_image(out, ren, prop, w, h, array, assoc,
                                       interpolation=interpolation, integration=integration)
    assert ref.GetNumberOfIncompleteRays() == 0
    cpu = scene.composite_over(scene.rgba_to_numpy(image), ren.GetBackground())
    rmse, p999, worst = compare(gpu, cpu)
    print(f"{name} {interpolation} {integration}: RMSE {rmse:.4f}, 99.9th percentile {p999:.4f}, "
          f"max {worst:.4f}")
    assert rmse < GPU_CPU_RMSE
    assert p999 < GPU_CPU_P999
    # Two empty images would agree too: the volume must be in the picture.
    background = np.asarray(ren.GetBackground())
    assert (np.abs(gpu - background).max(axis=2) > 0.05).sum() > 0.05 * w * h
    win.Finalize()


def test_modes_differ_where_the_model_differs():
    """On a field that is not linear inside the cells, segment-linear and
    mean value interpolation give different images, and the GPU draws the
    model it was asked for: each GPU image is much nearer the CPU reference
    of its own model than the two models are to each other. Pre-integration
    and sampling of the same model agree to the node tolerance. (Until
    issue 10 the first check passed on magenta pixels: mean value rays cut
    off by llvmpipe's loop budget. Every render now asserts complete rays.)"""
    grid = M.voronoi_box(40, seed=8)
    pts = vtk_to_numpy_points(grid)
    field = numpy_to_vtk(np.sin(6.0 * pts[:, 0]) * np.cos(5.0 * pts[:, 1]) + pts[:, 2], deep=True)
    field.SetName("wave")
    grid.GetPointData().AddArray(field)
    out, prop, ren = default_scene(grid, "wave", "point", unit=6.0)
    images = {}
    for interpolation, integration in POINT_MODES:
        gpu, mapper, win = scene.gpu_image(out, ren, prop, 64, 48, "wave", "point",
                                           interpolation=interpolation, integration=integration)
        assert mapper.GetNumberOfIncompleteRays() == 0
        images[interpolation, integration] = gpu
        ren.RemoveAllViewProps()
        win.RemoveRenderer(ren)  # a renderer must not stay in two windows
        win.Finalize()
    cpu = {}
    for interpolation in ("linear", "meanvalue"):
        image, ref = scene.reference_image(out, ren, prop, 64, 48, "wave", "point",
                                           interpolation=interpolation, integration="sampled")
        assert ref.GetNumberOfIncompleteRays() == 0
        cpu[interpolation] = scene.composite_over(scene.rgba_to_numpy(image), ren.GetBackground())
    d_model = np.abs(cpu["linear"] - cpu["meanvalue"]).max()
    d_gpu = {m: np.abs(images[m, "sampled"] - cpu[m]).max() for m in cpu}
    d_integration = np.abs(images["linear", "sampled"] - images["linear", "pre"]).max()
    print(f"linear vs mean value (CPU): {d_model:.3f}; GPU vs CPU: linear {d_gpu['linear']:.4f}, "
          f"mean value {d_gpu['meanvalue']:.4f}; sampled vs pre-integrated: {d_integration:.4f}")
    assert d_model > 0.03
    assert max(d_gpu.values()) < d_model / 4
    assert d_integration < 0.02


def vtk_to_numpy_points(grid):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    return vtk_to_numpy(grid.GetPoints().GetData())


@pytest.mark.parametrize("interpolation,integration",
                         [("linear", "sampled"), ("linear", "pre"), ("meanvalue", "sampled")])
def test_transparent_cell_skipping_changes_nothing(interpolation, integration):
    """An opacity function that is zero over the lower half of the range:
    skipped segments and cells (SkipTransparentCells) leave the image
    exactly as sampling them does."""
    out, prop, ren = default_scene(M.voronoi_box(80, seed=12), "pscalar", "point", unit=6.0)
    lo, hi = scene.array_range(out, "pscalar", "point")
    opacity = vtkPiecewiseFunction()
    opacity.AddPoint(lo, 0.0)
    opacity.AddPoint(0.5 * (lo + hi), 0.0)
    opacity.AddPoint(hi, 0.7)
    prop.SetScalarOpacity(opacity)
    images = []
    # A coarser step than the default keeps the mean value rays inside
    # llvmpipe's loop budget (the mapper's @warning).
    step = scene.diagonal(out) / 200.0
    for skip in (True, False):
        win = facelinked.vtkFaceLinkedEGLRenderWindow()
        gpu, mapper, _ = scene.gpu_image(out, ren, prop, 64, 48, "pscalar", "point", step,
                                         window=win, interpolation=interpolation,
                                         integration=integration)
        mapper.SetSkipTransparentCells(skip)
        win.Render()
        assert mapper.GetNumberOfIncompleteRays() == 0
        images.append(scene.grab_rgb(win))
        ren.RemoveAllViewProps()
        win.RemoveRenderer(ren)  # a renderer must not stay in two windows
        win.Finalize()
    assert np.abs(images[0] - images[1]).max() == 0.0
    assert (images[0].max(axis=2) > 0.2).sum() > 50  # the upper half is visible


def test_fan_records_change_the_memory_not_the_picture():
    """Fan records (MaximumFanRecordBytes; FaceLinkedGPULayout.h:
    uFanRecords) copy the points of the fanned faces' vertices so that the
    fan test fetches one texel per vertex: the same picture to the bit, in
    point and cell mode, with and without them and where a limit below
    their size leaves them out; the bytes they take are 16 per fanned
    vertex and show in GetBytesPerFace."""
    grid = M.perturbed_hex_block(6, 0.25, seed=2, move_boundary=True)
    faces = build(grid)[0].GetNumberOfFaces()
    for array, assoc in (("pscalar", "point"), ("cscalar", "cell")):
        out, prop, ren = default_scene(grid, array, assoc)
        img, mapper, win = scene.gpu_image(out, ren, prop, 96, 96, array, assoc)
        on_bytes, on_per_face = mapper.GetLastFanRecordBytes(), mapper.GetBytesPerFace()
        assert on_bytes > 0 and on_bytes % 16 == 0, on_bytes
        pictures = {"with": img}
        for label, limit in (("without", 0), ("limit below their size", on_bytes - 1)):
            mapper.SetMaximumFanRecordBytes(limit)
            win.Render()
            assert not mapper.GetLastError(), mapper.GetLastError()
            assert mapper.GetLastFanRecordBytes() == 0, label
            assert abs((on_per_face - mapper.GetBytesPerFace()) * faces - on_bytes) < 1e-6 * on_bytes, label
            pictures[label] = scene.grab_rgb(win)
        assert mapper.GetNumberOfIncompleteRays() == 0
        for label, picture in pictures.items():
            assert np.array_equal(picture, img), (assoc, label)
        assert (np.abs(img - np.array(ren.GetBackground())).max(axis=2) > 0.05).sum() > 500  # it shows


def test_mode_fallback_and_bytes_per_face():
    """A mode the scalars cannot serve falls back to the automatic one with a
    warning; cell-constant uploads fewer bytes per face than the point modes,
    which upload the same."""
    from vtkmodules.vtkCommonCore import vtkCommand

    warnings = []
    out, prop, ren = default_scene(M.voronoi_box(60, seed=2), "cscalar", "cell")
    win = facelinked.vtkFaceLinkedEGLRenderWindow()
    _, mapper, _ = scene.gpu_image(out, ren, prop, 32, 32, "cscalar", "cell", window=win)
    assert mapper.GetLastInterpolationMode() == 1  # automatic: cell-constant
    cell_bytes = mapper.GetBytesPerFace()
    mapper.AddObserver(vtkCommand.WarningEvent, lambda obj, ev: warnings.append(ev))
    mapper.SetInterpolationModeToMeanValue()
    win.Render()
    assert mapper.GetLastInterpolationMode() == 1 and len(warnings) == 1
    ren.RemoveAllViewProps()
    win.RemoveRenderer(ren)
    win.Finalize()
    per_mode = {}
    out2, prop2, ren2 = default_scene(M.voronoi_box(60, seed=2), "pscalar", "point")
    for interpolation in ("cell", "linear", "meanvalue"):
        win = facelinked.vtkFaceLinkedEGLRenderWindow()
        _, mapper, _ = scene.gpu_image(out2, ren2, prop2, 32, 32, "pscalar", "point", window=win,
                                       interpolation=interpolation)
        per_mode[interpolation] = (mapper.GetLastInterpolationMode(), mapper.GetBytesPerFace())
        ren2.RemoveAllViewProps()
        win.RemoveRenderer(ren2)
        win.Finalize()
    assert per_mode["cell"][0] == 2  # point data: cell-constant is not possible
    assert per_mode["meanvalue"] == (3, per_mode["linear"][1])
    # 8 bytes of cell values per face, but the polygons of interior faces
    # of convex cells dropped (2 bytes per vertex id at 16 bits).
    assert cell_bytes < per_mode["linear"][1]


def _is_llvmpipe(win):
    """Decided by the driver's own name, not by the mapper under test."""
    renderer = [l for l in win.ReportCapabilities().splitlines() if "renderer string" in l]
    return any("llvmpipe" in l for l in renderer), renderer


def _magenta(rgb):
    return (rgb[..., 0] > 0.99) & (rgb[..., 1] < 0.01) & (rgb[..., 2] > 0.99)


def _mean_value_scene(step_fraction, w, h, passes=None, grid=None):
    """Mean value sampling at diagonal / step_fraction on 40 Voronoi cells
    (or `grid`): (GPU image, mapper, CPU reference image composited,
    window, renderer)."""
    grid = M.voronoi_box(40, seed=3) if grid is None else grid
    out, prop, ren = default_scene(grid, "pscalar", "point", unit=6.0)
    win = facelinked.vtkFaceLinkedEGLRenderWindow()
    step = scene.diagonal(out) / step_fraction
    gpu, mapper, _ = scene.gpu_image(out, ren, prop, w, h, "pscalar", "point", step, window=win,
                                     interpolation="meanvalue", integration="sampled")
    if passes is not None:
        mapper.SetMaximumNumberOfPasses(passes)
        win.Render()
        gpu = scene.grab_rgb(win)
    image, _ = scene.reference_image(out, ren, prop, w, h, "pscalar", "point", step,
                                     interpolation="meanvalue", integration="sampled")
    cpu = scene.composite_over(scene.rgba_to_numpy(image), ren.GetBackground())
    return gpu, mapper, cpu, win, ren


def _finish(win, ren):
    ren.RemoveAllViewProps()
    win.RemoveRenderer(ren)
    win.Finalize()


def test_long_rays_complete_over_several_passes():
    """Mesa's llvmpipe ends a shader invocation's loops after 65535
    iterations in all. Mean value sampling at diagonal/1000 needs more on
    most rays of this scene: they stop at a checkpoint and go on in further
    passes. None is given up, and every pixel matches the CPU reference.
    (In one pass, before the passes were resumable, 264 of these 1,728
    rays were given up; 3 passes now.)"""
    gpu, mapper, cpu, win, ren = _mean_value_scene(1000.0, 48, 36)
    llvmpipe, renderer = _is_llvmpipe(win)
    print(f"{mapper.GetLastNumberOfPasses()} passes, {mapper.GetNumberOfIncompleteRays()} rays given up")
    assert mapper.GetNumberOfIncompleteRays() == 0 and not _magenta(gpu).any()
    if llvmpipe:
        assert mapper.GetLoopBudget() > 0, "llvmpipe, but the mapper applies no loop budget"
        assert mapper.GetLastNumberOfPasses() > 1  # the scene needs them there
    d = np.abs(gpu - cpu).max(axis=2)
    assert d.max() < 0.03, d.max()
    _finish(win, ren)


def test_rays_beyond_the_loop_budget_are_given_up_not_wrong():
    """A ray that cannot reach its next checkpoint within the driver's count
    (one cell segment sampled 512 times over the 400 triangles of a prism
    over a 100-gon) or within MaximumNumberOfPasses (1 here) is given up:
    magenta, counted apart as over the loop budget, with a warning; every
    other pixel is right, not silently cut off."""
    from fltest import Messages

    for fraction, passes, grid in ((3000.0, None, M.polygon_prism(100)), (1000.0, 1, None)):
        gpu, mapper, cpu, win, ren = _mean_value_scene(fraction, 48, 36, passes, grid)
        llvmpipe, renderer = _is_llvmpipe(win)
        if not llvmpipe:
            pytest.skip(f"the loop budget applies to llvmpipe only, not {renderer}")
        messages = Messages(mapper)
        win.Render()
        magenta = _magenta(scene.grab_rgb(win))
        print(f"diagonal/{fraction:.0f}, at most {mapper.GetMaximumNumberOfPasses()} passes: "
              f"{mapper.GetNumberOfIncompleteRays()} rays given up of {48 * 36}")
        assert mapper.GetNumberOfIncompleteRays() == mapper.GetNumberOfRaysOverLoopBudget()
        assert mapper.GetNumberOfIncompleteRays() == magenta.sum() > 0
        assert any("loop iterations" in w for w in messages.warnings), messages.warnings
        d = np.abs(gpu - cpu).max(axis=2)[~_magenta(gpu)]
        assert d.max() < 0.03, d.max()
        _finish(win, ren)


@pytest.mark.parametrize("name", ["flange_nonconvex_cells", "camera_inside", "hanging_nodes_cell",
                                  "perturbed_hexes", "torus_nonconvex", "offset_1e6"])
def test_resumed_passes_give_the_same_image(name):
    """A ray's state between passes must be all of it: with 40 loop
    iterations per pass a frame takes many passes (every ray stops at
    checkpoints within walks and between runs), and the image is the single
    pass's, bit for bit, at full resolution and subsampled. Any field the
    state dropped (the cell, the walk's memory of the cell behind, the
    carried entry scalar, the last entry) changes pixels."""
    out, prop, ren, array, assoc = SCENES[name]()
    images = {}
    for budget in (0, 40):
        for distance in (1.0, 2.0):
            win, mapper, _ = subsampled_scene(out, ren, prop, array, assoc, W, H, distance)
            if budget:
                mapper.SetLoopIterationsPerPass(budget)
                mapper.SetMaximumNumberOfPasses(4096)
            win.Render()
            assert not mapper.GetLastError() and mapper.GetNumberOfIncompleteRays() == 0
            images[budget, distance] = (scene.grab_rgb(win), mapper.GetLastNumberOfPasses())
            _finish(win, ren)
    for distance in (1.0, 2.0):
        (one, n1), (many, n) = images[0, distance], images[40, distance]
        print(f"{name} at distance {distance}: {n1} and {n} passes, "
              f"{(one != many).any(axis=2).sum()} pixels differ")
        assert n >= 2 and n >= 2 * n1
        assert np.array_equal(one, many)


@pytest.mark.parametrize("name", ["flange_nonconvex_cells", "torus_nonconvex", "lattice_rays",
                                  "perturbed_hexes", "offset_1e6", "camera_inside", "parallel"])
def test_rasterized_entries_change_no_pixel(name):
    """The entry pass only stands for BVH queries whose answer it knows (the
    first entry, confirmed by the exact test through the face it names; no
    entry after the farthest boundary face): the image is the BVH's, bit for
    bit, on non-convex meshes (re-entries), on rays exactly through the
    lattice's edges and vertices (an edge the rasterizer gives to the
    neighbouring face), far from the origin, and with the camera inside.
    And it is used: most rays that reach the mesh start at a rasterized
    entry, none where the camera is inside (their lines meet the mesh
    behind the near plane)."""
    out, prop, ren, array, assoc = SCENES[name]()
    images, hinted = {}, {}
    for on in (True, False):
        win, mapper, _ = subsampled_scene(out, ren, prop, array, assoc, W, H, 1.0)
        mapper.SetRasterizedEntries(on)
        win.Render()
        assert not mapper.GetLastError() and mapper.GetNumberOfIncompleteRays() == 0
        images[on] = scene.grab_rgb(win)
        assert mapper.GetRasterizedEntryBytes() > 0
        hinted[on] = mapper.GetNumberOfRasterizedEntries()
        _finish(win, ren)
    assert hinted[False] == 0
    hinted = hinted[True]
    mesh = (np.abs(images[True] - images[True][0, 0]).max(axis=2) > 0.0).sum()
    differ = (images[True] != images[False]).any(axis=2)
    print(f"{name}: {differ.sum()} pixels differ; {hinted} of about {mesh} rays entered by the hint")
    assert not differ.any()
    if name == "camera_inside":
        assert hinted == 0
    else:
        assert hinted > 0.75 * mesh


def upsampled(rgba, width, height):
    """An (h, w, 4) premultiplied image drawn over width x height pixels as
    OpenGL draws a linearly filtered texture over a full-viewport quad
    (texel centres at (i + 0.5) / w, clamped at the edges): the oracle of
    the subsampled pass, computed here without OpenGL."""
    h, w, _ = rgba.shape

    def weights(n_out, n_in):
        u = np.clip((np.arange(n_out) + 0.5) * n_in / n_out - 0.5, 0.0, n_in - 1.0)
        i0 = np.floor(u).astype(int)
        i1 = np.minimum(i0 + 1, n_in - 1)
        return i0, i1, u - i0

    y0, y1, fy = weights(height, h)
    x0, x1, fx = weights(width, w)
    rows = rgba[y0] * (1 - fy)[:, None, None] + rgba[y1] * fy[:, None, None]
    return rows[:, x0] * (1 - fx)[None, :, None] + rows[:, x1] * fx[None, :, None]


def subsampled_scene(out, ren, prop, array, assoc, width, height, distance=None):
    """A window with one face-linked volume; distance: a fixed
    ImageSampleDistance (automatic when None)."""
    win = facelinked.vtkFaceLinkedEGLRenderWindow()
    win.SetSize(width, height)
    win.AddRenderer(ren)
    mapper = facelinked.vtkFaceLinkedVolumeMapper()
    if distance is not None:
        mapper.AutoAdjustSampleDistancesOff()
        mapper.SetImageSampleDistance(distance)
    vol = scene._set_up(mapper, out, prop, array, assoc, None)
    vol.SetMapper(mapper)
    ren.AddVolume(vol)
    return win, mapper, vol


@pytest.mark.parametrize("distance,offset", [(2.0, False), (4.0, False), (2.0, True)])
def test_subsampled_image_matches_the_upsampled_reference(distance, offset):
    """ImageSampleDistance d casts one ray per d x d pixels: the picture must
    be the CPU reference rendered at (W/d, H/d), upsampled as a linear
    texture is. A ray off by half a low-resolution pixel, or an image cut by
    the renderer's scissor box (a viewport that does not start at the
    window's origin: offset), fails."""
    out, prop, ren, array, assoc = scene_voronoi_cell()
    if offset:
        ren.SetViewport(0.5, 0.0, 1.0, 1.0)
    win, mapper, _ = subsampled_scene(out, ren, prop, array, assoc, 2 * W if offset else W, H, distance)
    win.Render()
    assert not mapper.GetLastError()
    w, h = int(W / distance), int(H / distance)
    assert mapper.GetLastImageSize() == (w, h)
    assert mapper.GetNumberOfIncompleteRays() == 0
    gpu = scene.grab_rgb(win)
    background = scene.composite_over(np.zeros((H, W, 4)), ren.GetBackground())
    if offset:
        # Left of the viewport nothing is drawn (the window's clear colour).
        assert np.abs(gpu[:, :W] - gpu[0, 0]).max() == 0.0
        gpu = gpu[:, W:]
    image, _ = scene.reference_image(out, ren, prop, w, h, array, assoc)
    cpu = scene.composite_over(upsampled(scene.rgba_to_numpy(image), W, H), ren.GetBackground())
    rmse, p999, worst = compare(gpu, cpu)
    print(f"ImageSampleDistance {distance}{' (offset viewport)' if offset else ''}: RMSE {rmse:.4f}, "
          f"99.9th percentile {p999:.4f}, max {worst:.4f}")
    # The bounds of test_scene_matches_cpu_reference_and_baseline.
    assert rmse < GPU_CPU_RMSE and p999 < GPU_CPU_P999
    assert (np.abs(gpu - background).max(axis=2) > 0.05).sum() > 0.05 * W * H
    # The full-resolution reference is further away: the test sees the
    # subsampling (and a pass that ignored the distance would fail).
    full, _ = scene.reference_image(out, ren, prop, W, H, array, assoc)
    assert compare(gpu, scene.composite_over(scene.rgba_to_numpy(full), ren.GetBackground()))[0] > 1.5 * rmse


def test_automatic_image_sample_distance_follows_the_desired_update_rate():
    """AutoAdjustSampleDistances (on by default), vtkUnstructuredGrid-
    VolumeRayCastMapper's rule: a first render, with no time measured yet,
    is at full resolution; a desired update rate the frames cannot reach
    raises the distance (within MaximumImageSampleDistance); the still rate
    (VTK's default 1e-4 frames per second) brings back the full-resolution
    picture, pixel for pixel. So does a modest still budget (ParaView's is
    83 s per prop): a still render adjusts from the last still render, not
    from the interactive one just before it, whose distance (20 here)
    scaled by the root of its time over a 1 s budget would leave the
    still frame just above 1 (blurred) whenever that interactive frame took
    more than 2.5 ms."""
    out, prop, ren, array, assoc = scene_flange()
    win, mapper, vol = subsampled_scene(out, ren, prop, array, assoc, W, H)
    assert mapper.GetAutoAdjustSampleDistances() and mapper.GetImageSampleDistance() == 1.0
    assert (mapper.GetMinimumImageSampleDistance(), mapper.GetMaximumImageSampleDistance()) == (1.0, 10.0)
    win.Render()
    assert mapper.GetImageSampleDistance() == 1.0 and mapper.GetLastImageSize() == (W, H)
    still = scene.grab_rgb(win)
    # 1000 frames per second: a millisecond for the volume, which no frame
    # here takes (the full frame takes about 0.1 s on llvmpipe).
    win.SetDesiredUpdateRate(1000.0)
    mapper.SetMaximumImageSampleDistance(4.0)
    win.Render()
    assert mapper.GetTimeToDraw() > vol.GetAllocatedRenderTime()
    first = mapper.GetImageSampleDistance()
    assert 1.0 < first <= 4.0, first
    win.Render()
    assert mapper.GetImageSampleDistance() >= first
    assert mapper.GetLastImageSize()[0] <= W / first + 1
    assert mapper.GetNumberOfIncompleteRays() == 0
    interactive = scene.grab_rgb(win)
    assert 0.0 < np.abs(interactive - still).max()
    win.SetDesiredUpdateRate(0.0001)
    win.Render()
    assert mapper.GetImageSampleDistance() == 1.0 and mapper.GetLastImageSize() == (W, H)
    assert np.array_equal(scene.grab_rgb(win), still)
    still_time = mapper.GetTimeToDraw()
    mapper.SetMaximumImageSampleDistance(20.0)
    win.SetDesiredUpdateRate(1000.0)
    win.Render()
    win.Render()
    assert mapper.GetImageSampleDistance() == 20.0
    interactive_time = mapper.GetTimeToDraw()
    budget = max(1.0, 2.0 * still_time)  # one prop: the volume gets it all
    win.SetDesiredUpdateRate(1.0 / budget)
    win.Render()
    assert vol.GetAllocatedRenderTime() >= 1.0
    print(f"still {still_time:.4f} s, interactive at 20 {interactive_time:.4f} s, still budget {budget:.2f} s")
    assert mapper.GetImageSampleDistance() == 1.0 and mapper.GetLastImageSize() == (W, H)
    assert np.array_equal(scene.grab_rgb(win), still)


def test_incomplete_rays_are_counted_in_a_subsampled_image():
    """A ray given up in the subsampled pass is counted once (not once per
    pixel it covers), and so are its magenta pixels shown."""
    long_row = build(M.hex_block(40, 2, 2))[0].GetOutput()
    prop = scene.default_property(0.0, 1.0, 20.0)
    counts = []
    for distance in (1.0, 2.0):
        ren = camera(vtkRenderer(), (-30.0, 3.0, 1.0), (20.0, 3.0, 1.0), clip=(1.0, 200.0))
        win, mapper, _ = subsampled_scene(long_row, ren, prop, "pscalar", "point", 64, 48, distance)
        mapper.SetMaximumNumberOfCrossings(16)
        from fltest import Messages
        Messages(mapper)  # its warning is expected
        win.Render()
        counts.append(mapper.GetNumberOfIncompleteRays())
        rgb = scene.grab_rgb(win)
        magenta = (rgb[..., 0] == 1.0) & (rgb[..., 1] <= 1.0 / 255.0) & (rgb[..., 2] == 1.0)
        assert magenta.sum() > 0
    print("incomplete rays at distance 1 and 2:", counts)
    assert counts[0] > 0 and 0 < counts[1] <= counts[0] / 4 + 32


def _eroded(mask, pixels):
    """mask without the pixels within `pixels` (8-neighbourhood) of its
    outside: the interior, away from silhouettes."""
    out = mask.copy()
    for _ in range(pixels):
        m = np.pad(out, 1, constant_values=False)
        out = np.logical_and.reduce([m[1 + dy:m.shape[0] - 1 + dy, 1 + dx:m.shape[1] - 1 + dx]
                                     for dy in (-1, 0, 1) for dx in (-1, 0, 1)])
    return out


def test_agrees_with_vtk_bunyk_on_tetrahedra():
    """An oracle that shares no code with this project: VTK's Bunyk ray
    caster (vtkUnstructuredGridVolumeRayCastMapper) on a pure tetrahedral
    mesh (spx.vtk, 12,936 tetrahedra), where both are emission-absorption
    with the point scalar linear along each cell segment. The models differ
    only in the opacity unit: Bunyk reads opacity a as extinction a / u,
    this mapper as -ln(1 - a) / u (PLATFORM.md). With an opacity constant
    in the scalar, Bunyk is given -ln(1 - a) and the two integrals are the
    same; the colour varies over the field. Bunyk's rays sit about half a
    pixel off this mapper's, so silhouettes differ: compared are the image
    means and the pixels 2 away from the silhouettes. Measured here (200 x
    200, a = 0.3): interior RMSE 0.0073, largest 0.055, means 0.0765
    against 0.0767; without the conversion the interior RMSE is 0.034,
    the largest 0.098 and the means differ by 9 %. Bounds 1.5 times the
    measured errors, the means within 1 %."""
    import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401  (Bunyk's image display)
    from vtkmodules.vtkRenderingVolume import vtkUnstructuredGridVolumeRayCastMapper

    grid = scene.read_mesh(os.path.join(M.PUBLIC_DATA_DIR, "spx.vtk"))
    scalars = grid.GetPointData().GetScalars()
    lo, hi = scalars.GetRange()
    diag = scene.diagonal(grid)
    a = 0.3

    def prop(opacity):
        p = scene.default_property(lo, hi, diag / 10.0)
        f = p.GetScalarOpacity()
        f.RemoveAllPoints()
        f.AddPoint(lo, opacity)
        f.AddPoint(hi, opacity)
        return p

    size = 200
    ren = scene.default_renderer(grid)
    ren.SetBackground(0.0, 0.0, 0.0)
    ours, mapper, win = scene.gpu_image(grid, ren, prop(a), size, size, scalars.GetName(), "point")
    assert mapper.GetNumberOfIncompleteRays() == 0
    ren.RemoveAllViewProps()
    bunyk = vtkUnstructuredGridVolumeRayCastMapper()
    bunyk.SetInputData(grid)
    bunyk.SetScalarModeToUsePointFieldData()
    bunyk.SelectScalarArray(scalars.GetName())
    volume = vtkVolume()
    volume.SetMapper(bunyk)
    volume.SetProperty(prop(-math.log(1.0 - a)))
    ren.AddVolume(volume)
    win.Render()
    theirs = scene.grab_rgb(win)
    win.Finalize()
    inside = _eroded((ours.sum(axis=2) > 0.02) & (theirs.sum(axis=2) > 0.02), 2)
    d = np.abs(ours - theirs)[inside]
    rmse = float(np.sqrt(np.mean(d ** 2)))
    print(f"interior pixels {inside.sum()}, RMSE {rmse:.4f}, largest {d.max():.3f}, "
          f"means {ours.mean():.5f} against Bunyk's {theirs.mean():.5f}")
    assert inside.sum() > 0.15 * size * size  # the mesh fills the view
    assert rmse <= 0.011
    assert d.max() <= 0.083
    assert abs(ours.mean() - theirs.mean()) <= 0.01 * theirs.mean()


def test_cli_render_on_the_gpu_follows_its_flags(tmp_path):
    """The CLI's render on the GPU (its default backend) with the flags a
    user changes: array, association, interpolation, projection, view,
    opacity scale. Its picture matches the CPU backend's with the same flags
    (within the GPU-against-CPU bound) and differs from the default
    picture: the flags reached the mapper."""
    import subprocess
    import sys

    flags = ["--size", "80", "60", "--array", "T", "--association", "cell", "--interpolation", "cell",
             "--parallel", "--azimuth", "0", "--elevation", "90", "--opacity-scale", "2"]
    images = {}
    for name, extra in (("gpu", flags), ("cpu", flags + ["--backend", "cpu"]),
                        ("default", ["--size", "80", "60"])):
        out = tmp_path / f"{name}.png"
        r = subprocess.run([sys.executable, "-m", "facelinked", "render", "--out", str(out)] + extra,
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        assert "incomplete    0 rays" in r.stdout, r.stdout
        if name != "cpu":
            assert "backend       gpu (vtkFaceLinkedVolumeMapper, EGL), 80x60" in r.stdout, r.stdout
        if name != "default":
            assert "array         T (cell data" in r.stdout and "interpolation cell" in r.stdout, r.stdout
        images[name] = scene.read_png(str(out))
    rmse = float(np.sqrt(np.mean((images["gpu"] - images["cpu"]) ** 2)))
    other = float(np.sqrt(np.mean((images["gpu"] - images["default"]) ** 2)))
    print(f"GPU against CPU: RMSE {rmse:.4f}; against the default flags: {other:.4f}")
    assert rmse < 0.003 and other > 0.05

