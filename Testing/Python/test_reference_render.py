"""vtkFaceLinkedReferenceRenderer: exactness where the answer is known in
closed form, accuracy against an independent numerical integration, step
convergence, camera inside, parallel projection, volume matrices, the CLI
and a regression baseline of the default image."""

import math
import os
import subprocess
import sys

import numpy as np
import pytest
from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
from vtkmodules.vtkIOImage import vtkPNGReader
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkRenderingCore import (
    vtkColorTransferFunction,
    vtkRenderer,
    vtkVolume,
    vtkVolumeProperty,
)

import facelinked
import facelinked_meshes as M
from facelinked import scene
from fltest import box_chord, build

HERE = os.path.dirname(os.path.abspath(__file__))
BASELINES = os.path.join(HERE, "..", "Data", "Baseline")


def constant_property(a, rgb, unit):
    color = vtkColorTransferFunction()
    color.AddRGBPoint(-10.0, *rgb)
    color.AddRGBPoint(10.0, *rgb)
    opacity = vtkPiecewiseFunction()
    opacity.AddPoint(-10.0, a)
    opacity.AddPoint(10.0, a)
    prop = vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(unit)
    return prop


def camera_rays(cam, width, height):
    """Pixel-centre rays derived from the camera's parameters (not from VTK's
    matrices): (origins, unit directions), each (height, width, 3)."""
    p = np.array(cam.GetPosition())
    fwd = np.array(cam.GetFocalPoint()) - p
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, cam.GetViewUp())
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    aspect = width / height
    x = (2.0 * (np.arange(width) + 0.5) / width - 1.0)[None, :, None]
    y = (2.0 * (np.arange(height) + 0.5) / height - 1.0)[:, None, None]
    if cam.GetParallelProjection():
        s = cam.GetParallelScale()
        origins = p + x * s * aspect * right + y * s * up
        dirs = np.broadcast_to(fwd, origins.shape)
    else:
        h = math.tan(math.radians(cam.GetViewAngle()) / 2.0)
        d = fwd + x * h * aspect * right + y * h * up
        dirs = d / np.linalg.norm(d, axis=2, keepdims=True)
        origins = np.broadcast_to(p, dirs.shape)
    return origins, dirs, fwd


def render(grid, ren, prop, w, h, array=None, assoc="point", step=0.0, volume=None, **modes):
    image, ref = scene.reference_image(grid, ren, prop, w, h, array, assoc, step, volume, **modes)
    assert ref.GetNumberOfIncompleteRays() == 0
    return scene.rgba_to_numpy(image).astype(float)


def box_renderer(position, focal, view_up=(0, 0, 1), parallel=False, scale=1.5, clip=(0.01, 100.0)):
    ren = vtkRenderer()
    cam = ren.GetActiveCamera()
    cam.SetPosition(*position)
    cam.SetFocalPoint(*focal)
    cam.SetViewUp(*view_up)
    cam.SetParallelProjection(parallel)
    cam.SetParallelScale(scale)
    cam.SetClippingRange(*clip)
    return ren


@pytest.mark.parametrize("assoc", ["point", "cell"])
@pytest.mark.parametrize("parallel", [False, True])
def test_constant_opacity_is_exact(assoc, parallel):
    """Constant transfer functions: alpha = 1 - (1 - a)^(L / u) per pixel with
    the exact chord L, colour premultiplied."""
    grid = M.hex_block(2, 2, 2)  # the box [0, 2]^3
    out = build(grid)[0].GetOutput()
    a, rgb, unit = 0.3, (1.0, 0.5, 0.25), 0.5
    prop = constant_property(a, rgb, unit)
    ren = box_renderer((5.0, -4.0, 3.0), (1.0, 1.0, 1.0), parallel=parallel, scale=1.6)
    w, h = 48, 40
    img = render(out, ren, prop, w, h, "pscalar" if assoc == "point" else "cscalar", assoc)
    origins, dirs, _ = camera_rays(ren.GetActiveCamera(), w, h)
    err = 0.0
    for j in range(h):
        for i in range(w):
            L = box_chord(origins[j, i], dirs[j, i], (0, 0, 0), (2, 2, 2))
            alpha = 1.0 - (1.0 - a) ** (L / unit)
            expect = np.array([*(alpha * np.array(rgb)), alpha])
            err = max(err, np.abs(img[j, i] - expect).max())
    assert (img[..., 3] > 0.1).sum() > 0.3 * w * h  # the box fills the view
    assert err < 1e-5, err


def integrate_numerically(o, d, lo, hi, field, tf_opacity, tf_color, unit, n=4000, t_start=0.0):
    """Emission-absorption along o + t d (t >= t_start) through the box,
    scalar from the analytic field, by the midpoint rule on n steps
    (independent code)."""
    t0, t1 = t_start, math.inf
    for k in range(3):
        if d[k] != 0:
            a, b = sorted(((lo[k] - o[k]) / d[k], (hi[k] - o[k]) / d[k]))
            t0, t1 = max(t0, a), min(t1, b)
    if t1 <= t0:
        return np.zeros(4)
    h = (t1 - t0) / n
    t = t0 + (np.arange(n) + 0.5) * h
    s = field(o[None, :] + t[:, None] * d[None, :])
    alpha = 1.0 - (1.0 - tf_opacity(s)) ** (h / unit)
    trans = np.concatenate([[1.0], np.cumprod(1.0 - alpha)[:-1]])
    w = trans * alpha
    return np.array([*(w[:, None] * tf_color(s)).sum(axis=0), w.sum()])


def linear_field_setup():
    """A transfer function with an interior node, and its numpy twin."""
    color = vtkColorTransferFunction()
    color.AddRGBPoint(0.0, 0.0, 0.2, 1.0)
    color.AddRGBPoint(1.0, 1.0, 0.1, 0.0)
    opacity = vtkPiecewiseFunction()
    opacity.AddPoint(0.0, 0.05)
    opacity.AddPoint(0.6, 0.5)
    opacity.AddPoint(1.0, 0.9)
    prop = vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(0.3)
    op = lambda s: np.interp(s, [0.0, 0.6, 1.0], [0.05, 0.5, 0.9])  # noqa: E731
    col = lambda s: np.stack([np.interp(s, [0, 1], [0.0, 1.0]), np.interp(s, [0, 1], [0.2, 0.1]),  # noqa: E731
                              np.interp(s, [0, 1], [1.0, 0.0])], axis=1)
    return prop, op, col


def max_error_in_unit_box(img, ren, grid, tf_opacity, tf_color, near=0.0):
    """Largest RGBA difference between img and integrate_numerically of the
    linear field "pscalar" of grid (unit box, unit distance 0.3), pixel by
    pixel; near > 0 starts each ray at the near plane (camera inside)."""
    h, w = img.shape[:2]
    origins, dirs, fwd = camera_rays(ren.GetActiveCamera(), w, h)
    field = lambda x: M.pscalar_reference(grid, x)  # noqa: E731
    err = 0.0
    for j in range(h):
        for i in range(w):
            expect = integrate_numerically(origins[j, i], dirs[j, i], (0, 0, 0), (1, 1, 1), field,
                                           tf_opacity, tf_color, 0.3,
                                           t_start=near / (dirs[j, i] @ fwd))
            err = max(err, np.abs(img[j, i] - expect).max())
    return err


# Bounds per mode: sampled integration converges on the exact integral
# (2e-4 at the default step); pre-integration is exact for the
# piecewise-linear (colour, extinction) approximation of the transfer
# function, which deviates from it by at most 1e-3 (PreIntegration.h).
MODES = [("linear", "sampled", 2e-4), ("linear", "pre", 1.5e-3),
         ("meanvalue", "sampled", 2e-4), ("meanvalue", "pre", 1.5e-3)]


@pytest.mark.parametrize("interpolation,integration,bound", MODES)
def test_linear_point_field_matches_numerical_integration(interpolation, integration, bound):
    """Polyhedral cells (Voronoi), a field linear in space: mean value
    coordinates reproduce it on every face and (3D) inside every cell, so
    the segment-linear and mean value models are exact and the image must
    match a fine independent integration."""
    grid = M.voronoi_box(60, seed=9)
    out = build(grid)[0].GetOutput()
    prop, op, col = linear_field_setup()
    ren = box_renderer((2.5, -1.8, 1.6), (0.5, 0.5, 0.5))
    w, h = 24, 20
    img = render(out, ren, prop, w, h, "pscalar", "point", interpolation=interpolation,
                 integration=integration)
    err = max_error_in_unit_box(img, ren, out, op, col)
    print(f"{interpolation} {integration}: max RGBA error against the numerical integration: {err:.2e}")
    assert err < bound, err


@pytest.mark.parametrize("interpolation,integration,bound", MODES)
def test_linear_field_with_the_camera_inside(interpolation, integration, bound):
    """Segments clipped by the near plane: the scalar at the clipped end is
    interpolated along the segment, not read off the cell's face."""
    grid = M.voronoi_box(60, seed=4)
    out = build(grid)[0].GetOutput()
    prop, op, col = linear_field_setup()
    near = 0.02
    ren = box_renderer((0.45, 0.35, 0.55), (1.45, 0.6, 0.7), clip=(near, 10.0))
    ren.GetActiveCamera().SetViewAngle(50.0)
    w, h = 20, 16
    img = render(out, ren, prop, w, h, "pscalar", "point", interpolation=interpolation,
                 integration=integration)
    err = max_error_in_unit_box(img, ren, out, op, col, near=near)
    print(f"camera inside, {interpolation} {integration}: max RGBA error {err:.2e}")
    assert err < bound, err


def test_opacity_accumulates_over_world_lengths():
    """A volume scaled by 2 is twice as thick in the world: the unit distance
    is in world units, as in VTK's mappers."""
    grid = M.hex_block(1, 1, 1)  # the unit box
    out = build(grid)[0].GetOutput()
    a, unit = 0.3, 0.5
    prop = constant_property(a, (1.0, 1.0, 1.0), unit)
    vol = vtkVolume()
    vol.SetProperty(prop)
    vol.SetScale(2.0)
    ren = box_renderer((1.0, 1.0, 10.0), (1.0, 1.0, 0.0), view_up=(0, 1, 0), parallel=True, scale=0.5)
    img = render(out, ren, prop, 8, 8, "cscalar", "cell", volume=vol)
    expect = 1.0 - (1.0 - a) ** (2.0 / unit)  # world chord 2 along z
    assert np.abs(img[..., 3] - expect).max() < 1e-6  # float32 image


def test_nan_scalars_are_transparent_not_fatal():
    grid = M.voronoi_box(40, seed=6)
    out = build(grid)[0].GetOutput()
    arr = out.GetPointData().GetArray("pscalar")
    for i in range(0, arr.GetNumberOfTuples(), 7):
        arr.SetValue(i, float("nan"))
    prop = scene.default_property(0.0, 1.0, 0.2)
    ren = box_renderer((2.5, -2.0, 1.5), (0.5, 0.5, 0.5))
    img = render(out, ren, prop, 24, 24, "pscalar", "point")
    assert np.isfinite(img).all()
    assert img[..., 3].max() > 0.05  # the rest still shows


def test_scalar_array_of_the_wrong_length_is_refused():
    from vtkmodules.vtkCommonCore import vtkDoubleArray
    grid = M.hex_block(2, 1, 1)
    out = build(grid)[0].GetOutput()
    short = vtkDoubleArray()
    short.SetName("short")
    short.SetNumberOfTuples(3)
    out.GetPointData().AddArray(short)
    with pytest.raises(RuntimeError):
        scene.reference_image(out, box_renderer((5, 5, 5), (1, 0.5, 0.5)),
                              scene.default_property(0, 1, 1), 8, 8, "short", "point")


def test_transfer_function_clamping_off():
    """VTK's functions return zero outside their range when clamping is off."""
    grid = M.hex_block(1, 1, 1)
    out = build(grid)[0].GetOutput()
    prop = constant_property(0.5, (1, 1, 1), 0.5)
    prop.GetScalarOpacity().RemoveAllPoints()
    prop.GetScalarOpacity().AddPoint(10.0, 0.5)
    prop.GetScalarOpacity().AddPoint(20.0, 0.5)  # the scalars (0..1) are below
    ren = box_renderer((0.5, 0.5, 10.0), (0.5, 0.5, 0.0), view_up=(0, 1, 0), parallel=True, scale=0.4)
    on = render(out, ren, prop, 8, 8, "pscalar", "point")
    prop.GetScalarOpacity().ClampingOff()
    off = render(out, ren, prop, 8, 8, "pscalar", "point")
    assert np.abs(on[..., 3] - (1 - 0.5 ** 2)).max() < 1e-6
    assert off[..., 3].max() == 0.0


def flange_scene():
    grid = scene.read_mesh(facelinked.DEFAULT_DATASET)
    out = build(grid)[0].GetOutput()
    lo, hi = scene.array_range(out, "T", "point")
    prop = scene.default_property(lo, hi, scene.diagonal(out) / 20.0)
    ren = scene.default_renderer(out)
    return out, ren, prop


def test_step_refinement_converges_on_the_flange():
    out, ren, prop = flange_scene()
    diag = scene.diagonal(out)
    coarse = render(out, ren, prop, 48, 48, "T", "point", step=diag / 250, integration="sampled")
    default = render(out, ren, prop, 48, 48, "T", "point", integration="sampled")  # diag / 1000
    fine = render(out, ren, prop, 48, 48, "T", "point", step=diag / 4000, integration="sampled")
    d_coarse, d_default = np.abs(coarse - fine).max(), np.abs(default - fine).max()
    print(f"max change against diag/4000: diag/250 {d_coarse:.2e}, diag/1000 {d_default:.2e}")
    assert d_default < 1e-3
    # Midpoint rule: error ~ h^2, so 4x the step gives roughly 16x the error.
    assert d_coarse > 4 * d_default


def test_camera_inside_the_volume():
    grid = M.hex_block(2, 2, 2)
    out = build(grid)[0].GetOutput()
    a, unit = 0.2, 0.4
    prop = constant_property(a, (0.3, 0.6, 0.9), unit)
    near = 0.05
    ren = box_renderer((1.0, 0.9, 1.1), (3.0, 0.9, 1.1), clip=(near, 50.0))
    ren.GetActiveCamera().SetViewAngle(60.0)
    w, h = 32, 24
    img = render(out, ren, prop, w, h, "cscalar", "cell")
    origins, dirs, fwd = camera_rays(ren.GetActiveCamera(), w, h)
    err = 0.0
    for j in range(h):
        for i in range(w):
            d = dirs[j, i]
            t_near = near / (d @ fwd)  # rays start at the near plane
            L = box_chord(origins[j, i], d, (0, 0, 0), (2, 2, 2)) - t_near
            expect = 1.0 - (1.0 - a) ** (L / unit)
            err = max(err, abs(img[j, i, 3] - expect))
    assert img[..., 3].min() > 0.3  # every pixel sees the volume around it
    assert err < 1e-5, err


def test_volume_matrix_is_honoured():
    grid = M.voronoi_box(40, seed=1)
    out = build(grid)[0].GetOutput()
    prop = scene.default_property(0.0, 1.0, 0.2)
    ren = box_renderer((2.5, -2.0, 1.5), (0.5, 0.5, 0.5))
    base = render(out, ren, prop, 32, 32, "pscalar", "point")
    # Move the volume by (10, 0, 0) and the camera with it.
    vol = vtkVolume()
    vol.SetProperty(prop)
    vol.SetPosition(10.0, 0.0, 0.0)
    moved = box_renderer((12.5, -2.0, 1.5), (10.5, 0.5, 0.5))
    shifted = render(out, moved, prop, 32, 32, "pscalar", "point", volume=vol)
    assert np.abs(base - shifted).max() < 1e-6
    assert base[..., 3].max() > 0.2


def test_point_and_cell_scalars_differ_and_modes_select():
    grid = M.voronoi_box(40, seed=2)
    out = build(grid)[0].GetOutput()
    prop = scene.default_property(0.0, 1.0, 0.2)
    ren = box_renderer((2.5, -2.0, 1.5), (0.5, 0.5, 0.5))
    p = render(out, ren, prop, 24, 24, "pscalar", "point")
    c = render(out, ren, prop, 24, 24, "cscalar", "cell")
    assert np.abs(p - c).max() > 1e-3  # cell constants are not the linear field
    assert np.abs(p - c).mean() < 0.05  # but close: same function sampled per cell


def test_missing_array_is_a_clear_error():
    grid = M.hex_block(1, 1, 1)
    out = build(grid)[0].GetOutput()
    with pytest.raises(RuntimeError, match="reference rendering failed"):
        scene.reference_image(out, vtkRenderer(), scene.default_property(0, 1, 1), 8, 8,
                              "nope", "point")


def test_cli_render_writes_png(tmp_path):
    out = tmp_path / "flange.png"
    r = subprocess.run([sys.executable, "-m", "facelinked", "render", "--size", "64", "48",
                        "--out", str(out), "--backend", "cpu"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "incomplete    0 rays" in r.stdout
    reader = vtkPNGReader()
    reader.SetFileName(str(out))
    reader.Update()
    assert reader.GetOutput().GetDimensions()[:2] == (64, 48)
    px = vtk_to_numpy(reader.GetOutput().GetPointData().GetScalars())
    bg = np.rint(np.array(scene.BACKGROUND) * 255)
    assert (np.abs(px[:, :3] - bg).max(axis=1) > 10).sum() > 200  # the volume is visible


def test_default_image_matches_baseline(tmp_path):
    """Regression baseline of the CPU reference image of the embedded
    default (160x160, CLI defaults). Fails when the baseline is missing."""
    baseline = os.path.join(BASELINES, "flange_cpu_reference.png")
    assert os.path.exists(baseline), f"missing baseline {baseline}"
    out = tmp_path / "flange.png"
    r = subprocess.run([sys.executable, "-m", "facelinked", "render", "--size", "160", "160",
                        "--out", str(out), "--backend", "cpu"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    images = []
    for path in (baseline, str(out)):
        reader = vtkPNGReader()
        reader.SetFileName(path)
        reader.Update()
        images.append(vtk_to_numpy(reader.GetOutput().GetPointData().GetScalars()).astype(int))
    diff = np.abs(images[0] - images[1])
    print(f"baseline difference: max {diff.max()}, mean {diff.mean():.3f} (8-bit)")
    assert images[0].shape == images[1].shape
    assert diff.max() <= 3 and diff.mean() < 0.05
