"""Bad input to the renderers and the command line: every case gets a clear
message that names the problem, never a crash, a hang, a traceback or a
blank picture without a word, and the GPU mapper and the CPU reference
treat it alike (vtkFaceLinkedRenderChecks). Each case's time is bounded
(ctest's timeout, and explicit limits on the command-line runs).

Exits with ctest's skip code where no EGL context exists (as test_gpu)."""

import os
import subprocess
import sys
import time

import numpy as np
import pytest
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkCommand
from vtkmodules.vtkRenderingCore import vtkVolume

import facelinked
import facelinked_meshes as M
from facelinked import scene
from fltest import Messages, build

_probe = facelinked.vtkFaceLinkedEGLRenderWindow()
if not _probe.InitializeEGL():
    pytest.exit("no EGL OpenGL context: " + _probe.GetEGLError(), returncode=125)
del _probe

W, H = 96, 72
BACKGROUND = np.array(scene.BACKGROUND)


def _scene(grid, array="pscalar", assoc="point", lohi=None):
    out = build(grid)[0].GetOutput()
    lo, hi = lohi or scene.array_range(out, array, assoc)
    prop = scene.default_property(lo, hi, scene.diagonal(out) / 10.0)
    ren = scene.default_renderer(out)
    return out, prop, ren


def _set_point_scalars(grid, values, name="pscalar"):
    arr = numpy_to_vtk(np.ascontiguousarray(values, dtype=np.float64), deep=True)
    arr.SetName(name)
    grid.GetPointData().RemoveArray(name)
    grid.GetPointData().AddArray(arr)
    return grid


def _gpu(out, ren, prop, array="pscalar", assoc="point"):
    """(RGB image, mapper, its errors, its warnings)."""
    win = facelinked.vtkFaceLinkedEGLRenderWindow()
    win.SetSize(W, H)
    win.AddRenderer(ren)
    mapper = facelinked.vtkFaceLinkedVolumeMapper()
    msgs = Messages(mapper)
    mapper.SetInputData(out)
    mapper.SetScalarModeToUsePointFieldData() if assoc == "point" else mapper.SetScalarModeToUseCellFieldData()
    mapper.SelectScalarArray(array)
    vol = vtkVolume()
    vol.SetMapper(mapper)
    vol.SetProperty(prop)
    ren.AddVolume(vol)
    win.Render()
    rgb = scene.grab_rgb(win)
    ren.RemoveVolume(vol)
    return rgb, mapper, msgs


def _cpu(out, ren, prop, array="pscalar", assoc="point"):
    ref = facelinked.vtkFaceLinkedReferenceRenderer()
    msgs = Messages(ref)
    vol = scene._set_up(ref, out, prop, array, assoc, None)
    from vtkmodules.vtkCommonDataModel import vtkImageData

    image = vtkImageData()
    ok = ref.Render(ren, vol, W, H, image)
    rgb = scene.composite_over(scene.rgba_to_numpy(image), ren.GetBackground()) if ok else None
    return rgb, ok, msgs


def _visible(rgb):
    return float((np.abs(rgb - BACKGROUND).max(axis=2) > 0.05).mean())


def _rmse(a, b):
    return float(np.sqrt(((a - b) ** 2).mean()))


@pytest.mark.parametrize("offset, width", [(1e8, 12.0), (1e37, 1e36), (-3e38, 5e37)])
def test_scalars_far_from_zero_render_as_near_zero(offset, width):
    """Point scalars around 1e8 with a range of 12, and up to the float
    limit: normalised in double before the float upload, the GPU matches the
    CPU reference (and the same field near zero) within the usual bounds."""
    base = M.hex_block(5, 5, 5)
    field = vtk_to_numpy(base.GetPointData().GetArray("pscalar")).copy()
    u = (field - field.min()) / (field.max() - field.min())
    near = _set_point_scalars(M.hex_block(5, 5, 5), u)
    far = _set_point_scalars(M.hex_block(5, 5, 5), offset + width * u)
    out0, prop0, ren0 = _scene(near)
    gpu0, _, _ = _gpu(out0, ren0, prop0)
    out, prop, ren = _scene(far)
    gpu, mapper, msgs = _gpu(out, ren, prop)
    cpu, ok, _ = _cpu(out, ren, prop)
    assert ok and not msgs.errors and mapper.GetNumberOfIncompleteRays() == 0
    assert _visible(gpu) > 0.2
    assert _rmse(gpu, cpu) < 0.006, _rmse(gpu, cpu)
    assert _rmse(gpu, gpu0) < 0.006, _rmse(gpu, gpu0)


def test_infinite_scalars_are_treated_like_nan_on_both_backends():
    grid = M.hex_block(5, 5, 5)
    values = vtk_to_numpy(grid.GetPointData().GetArray("pscalar")).copy()
    lo, hi = values.min(), values.max()
    values[::7] = np.inf
    values[3::11] = -np.inf
    with_inf = _set_point_scalars(M.hex_block(5, 5, 5), values)
    values[~np.isfinite(values)] = np.nan
    with_nan = _set_point_scalars(M.hex_block(5, 5, 5), values)
    out, prop, ren = _scene(with_inf, lohi=(lo, hi))
    gpu, _, gmsgs = _gpu(out, ren, prop)
    cpu, ok, cmsgs = _cpu(out, ren, prop)
    assert ok
    for msgs in (gmsgs, cmsgs):
        assert any("infinite values: they are drawn as NaN values are" in w for w in msgs.warnings), msgs.warnings
    out2, prop2, ren2 = _scene(with_nan, lohi=(lo, hi))
    gpu_nan, _, _ = _gpu(out2, ren2, prop2)
    assert _rmse(gpu, cpu) < 0.006
    assert _rmse(gpu, gpu_nan) < 1e-6  # exactly as NaN
    assert _visible(gpu) > 0.05


def test_all_nan_scalars_are_said_not_drawn_silently():
    grid = _set_point_scalars(M.hex_block(3, 3, 3), np.full(64, np.nan))
    out, prop, ren = _scene(grid, lohi=(0.0, 1.0))
    gpu, _, gmsgs = _gpu(out, ren, prop)
    cpu, ok, cmsgs = _cpu(out, ren, prop)
    for msgs in (gmsgs, cmsgs):
        assert any("has no finite value (64 NaN, 0 infinite): nothing is drawn" in w
                   for w in msgs.warnings), msgs.warnings
    assert _visible(gpu) == 0.0


def test_window_beyond_the_texture_limit_is_an_error_not_a_crash():
    out, prop, ren = _scene(M.hex_block(2, 2, 2))
    win = facelinked.vtkFaceLinkedEGLRenderWindow()
    win.SetSize(64, 64)
    win.AddRenderer(ren)
    mapper = facelinked.vtkFaceLinkedVolumeMapper()
    msgs = Messages(mapper)
    mapper.SetInputData(out)
    vol = vtkVolume()
    vol.SetMapper(mapper)
    vol.SetProperty(prop)
    ren.AddVolume(vol)
    win.SetSize(20000, 8)
    win.Render()
    assert "GL_MAX_TEXTURE_SIZE" in mapper.GetLastError(), mapper.GetLastError()
    assert "20000 x 8" in mapper.GetLastError()
    win.SetSize(64, 64)
    win.Render()
    assert not mapper.GetLastError()
    assert _visible(scene.grab_rgb(win)) > 0.1


def test_one_mapper_in_two_egl_windows():
    """One mapper drawn in two EGL windows in turn (two OpenGL contexts):
    both pictures stay right (both went blank from the second render)."""
    out, prop, ren0 = _scene(M.hex_block(3, 3, 3))
    mapper = facelinked.vtkFaceLinkedVolumeMapper()
    msgs = Messages(mapper)
    mapper.SetInputData(out)
    mapper.SetScalarModeToUsePointFieldData()
    mapper.SelectScalarArray("pscalar")
    wins = []
    for _ in range(2):
        ren = scene.default_renderer(out)
        vol = vtkVolume()
        vol.SetMapper(mapper)
        vol.SetProperty(prop)
        ren.AddVolume(vol)
        win = facelinked.vtkFaceLinkedEGLRenderWindow()
        win.SetSize(W, H)
        win.AddRenderer(ren)
        wins.append(win)
    images = []
    for _ in range(3):
        for win in wins:
            win.Render()
            images.append(scene.grab_rgb(win))
    assert not msgs.errors, msgs.errors
    assert all(_visible(im) > 0.2 for im in images)
    assert all(_rmse(im, images[0]) < 1e-6 for im in images)


def _property_cases():
    def unit(prop, value):
        prop.SetScalarOpacityUnitDistance(value)
    return {
        "unit distance 0": (lambda p: unit(p, 0.0), "ScalarOpacityUnitDistance is 0"),
        "unit distance -1": (lambda p: unit(p, -1.0), "ScalarOpacityUnitDistance is -1"),
        "unit distance NaN": (lambda p: unit(p, float("nan")), "ScalarOpacityUnitDistance is nan"),
    }


@pytest.mark.parametrize("case", sorted(_property_cases()))
def test_bad_unit_distance_is_refused_alike(case):
    change, words = _property_cases()[case]
    out, prop, ren = _scene(M.hex_block(3, 3, 3))
    change(prop)
    gpu, mapper, gmsgs = _gpu(out, ren, prop)
    cpu, ok, cmsgs = _cpu(out, ren, prop)
    assert not ok
    assert words in mapper.GetLastError()
    assert any(words in e for e in cmsgs.errors) and any(words in e for e in gmsgs.errors)


def test_nan_transfer_function_node_is_dropped_alike():
    out, prop, ren = _scene(M.hex_block(4, 4, 4))
    gpu0, _, _ = _gpu(out, ren, prop)
    prop.GetScalarOpacity().AddPoint(float("nan"), 0.9)
    lo, hi = prop.GetRGBTransferFunction().GetRange()
    prop.GetRGBTransferFunction().AddRGBPoint(lo - (hi - lo), float("nan"), 0.0, 0.0)  # a new node
    gpu, _, gmsgs = _gpu(out, ren, prop)
    cpu, ok, cmsgs = _cpu(out, ren, prop)
    assert ok
    for msgs in (gmsgs, cmsgs):
        assert any("scalar opacity transfer function has 1 node(s) at a non-finite" in w for w in msgs.warnings)
        assert any("colour transfer function has 1 node(s)" in w for w in msgs.warnings)
    assert _rmse(gpu, cpu) < 0.006 and _rmse(gpu, gpu0) < 1e-6


def test_unimplemented_shading_gradient_opacity_and_blend_mode_are_said():
    """Shading, a gradient opacity function and maximum-intensity blending
    are not modelled: each is named in a warning (GPU and CPU alike, the
    blend mode on the mapper, which owns it), and the picture is the
    unshaded composite one, not a silently different one. VTK's default
    gradient opacity (1 everywhere) and DisableGradientOpacity warn not."""
    from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction

    out, prop, ren = _scene(M.hex_block(4, 4, 4))
    plain, _, msgs = _gpu(out, ren, prop)
    _, ok, cmsgs = _cpu(out, ren, prop)
    assert ok and not msgs.warnings and not cmsgs.warnings
    prop.ShadeOn()
    gradient = vtkPiecewiseFunction()
    gradient.AddPoint(0.0, 0.0)
    gradient.AddPoint(1.0, 1.0)
    prop.SetGradientOpacity(gradient)
    win = facelinked.vtkFaceLinkedEGLRenderWindow()
    win.SetSize(W, H)
    win.AddRenderer(ren)
    mapper = facelinked.vtkFaceLinkedVolumeMapper()
    gmsgs = Messages(mapper)
    vol = scene._set_up(mapper, out, prop, "pscalar", "point", None)
    vol.SetMapper(mapper)
    mapper.SetBlendModeToMaximumIntensity()
    ren.AddVolume(vol)
    win.Render()
    shaded = scene.grab_rgb(win)
    _, ok, cmsgs = _cpu(out, ren, prop)
    assert ok
    for m in (gmsgs, cmsgs):
        assert any("shading (ShadeOn)" in w and "drawn unshaded" in w for w in m.warnings), m.warnings
        assert any("gradient opacity function" in w for w in m.warnings), m.warnings
    assert any("blend mode 1 (maximum intensity) is not implemented" in w for w in gmsgs.warnings)
    assert not any("blend mode" in w for w in cmsgs.warnings)
    assert _rmse(shaded, plain) < 1e-6
    # Said once per change, not every frame.
    win.Render()
    assert len(gmsgs.warnings) == 1
    # Back to what is modelled: no more warnings.
    prop.ShadeOff()
    prop.DisableGradientOpacityOn()
    mapper.SetBlendModeToComposite()
    win.Render()
    _, ok, cmsgs = _cpu(out, ren, prop)
    assert len(gmsgs.warnings) == 1 and ok and not cmsgs.warnings
    ren.RemoveVolume(vol)


@pytest.mark.parametrize("case", ["NaN position", "near = far", "infinite far"])
def test_bad_camera_is_refused_alike(case):
    out, prop, ren = _scene(M.hex_block(3, 3, 3))
    cam = ren.GetActiveCamera()
    if case == "NaN position":
        cam.SetPosition(float("nan"), 0.0, 0.0)
        words = "the camera is not finite"
    elif case == "near = far":
        near, far = cam.GetClippingRange()
        cam.SetClippingRange(near, near)
        words = "clipping range"
    else:
        near, far = cam.GetClippingRange()
        cam.SetClippingRange(near, float("inf"))
        words = "the camera is not finite"
    gpu, mapper, gmsgs = _gpu(out, ren, prop)
    cpu, ok, cmsgs = _cpu(out, ren, prop)
    assert not ok
    assert words in mapper.GetLastError(), mapper.GetLastError()
    assert any(words in e for e in cmsgs.errors), cmsgs.errors


def test_infinite_point_is_named_and_left_out_of_the_framing():
    grid = M.hex_block(4, 4, 4)
    p = list(grid.GetPoint(0))
    grid.GetPoints().SetPoint(0, float("inf"), p[1], p[2])
    f, msgs = build(grid)
    assert any("point that is NaN or infinite (point 0)" in w for w in msgs.warnings)
    out = f.GetOutput()
    bounds, bad = scene.finite_bounds(out)
    assert bad == 1 and all(np.isfinite(bounds))
    mapper = facelinked.vtkFaceLinkedVolumeMapper()
    mmsgs = Messages(mapper)
    mapper.SetInputData(out)
    b = mapper.GetBounds()
    assert all(np.isfinite(b)) and b[1] == 4.0
    assert any("1 points are not finite (the first is point 0" in w for w in mmsgs.warnings)
    # VTK's own framing through the mapper's bounds: the mesh is in the picture.
    from vtkmodules.vtkRenderingCore import vtkRenderer

    lo, hi = scene.array_range(out, "pscalar", "point")
    prop = scene.default_property(lo, hi, 1.0)
    ren = vtkRenderer()
    vol = vtkVolume()
    vol.SetMapper(mapper)
    vol.SetProperty(prop)
    ren.AddVolume(vol)
    ren.ResetCamera()
    win = facelinked.vtkFaceLinkedEGLRenderWindow()
    win.SetSize(W, H)
    win.AddRenderer(ren)
    mapper.SetScalarModeToUsePointFieldData()
    mapper.SelectScalarArray("pscalar")
    win.Render()
    assert not mapper.GetLastError()
    rgb = scene.grab_rgb(win)
    assert (np.abs(rgb - np.array(ren.GetBackground())).max(axis=2) > 0.05).mean() > 0.1


# --------------------------------------------------------------------------
# The command line
# --------------------------------------------------------------------------

def _cli(*args, timeout=240):
    start = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "facelinked", *map(str, args)], capture_output=True,
                       text=True, timeout=timeout)
    r.seconds = time.perf_counter() - start
    return r


def _write(grid, path):
    from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridWriter

    w = vtkXMLUnstructuredGridWriter()
    w.SetFileName(str(path))
    w.SetInputData(grid)
    assert w.Write() == 1
    return str(path)


def test_cli_out_into_a_missing_folder(tmp_path):
    r = _cli("render", "--size", 32, 32, "--out", tmp_path / "nowhere" / "x.png")
    assert r.returncode == 2 and "does not exist" in r.stderr and "usage:" in r.stderr
    assert "wrote" not in r.stdout and "Traceback" not in r.stderr


@pytest.mark.parametrize("args, words", [
    (("--association", "cell", "--array", "pscalar"), "the array 'pscalar' is point data, not cell data"),
    (("--size", 0, 0), "argument --size: 0 is not a positive size"),
    (("--size", 32, -4), "argument --size: -4 is not a positive size"),
    (("--array", "nope"), "no point or cell array named 'nope'"),
    (("--step", "nan"), "argument --step"),
    (("--opacity-scale", 0), "argument --opacity-scale"),
])
def test_cli_argument_errors_as_argparse_gives(tmp_path, args, words):
    mesh = _write(M.hex_block(2, 2, 2), tmp_path / "m.vtu")
    r = _cli("render", mesh, *args, "--out", tmp_path / "x.png")
    assert r.returncode == 2, r.stdout + r.stderr
    assert words in r.stderr and "usage:" in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert not (tmp_path / "x.png").exists()


def test_cli_cpu_tiny_step_is_capped_per_segment(tmp_path):
    """--step 1e-7 on the CPU ran for hours (18 minutes extrapolated for 27
    cells at 32x32); capped per segment as on the GPU, it ends in seconds
    with a warning."""
    mesh = _write(M.hex_block(3, 3, 3), tmp_path / "m.vtu")
    r = _cli("render", mesh, "--backend", "cpu", "--step", "1e-7", "--integration", "sampled",
             "--size", 32, 32, "--out", tmp_path / "x.png", timeout=120)
    assert r.returncode == 0, r.stderr
    assert "samples in some cell segments; those were sampled 512 times, as on the GPU" in r.stderr
    assert r.seconds < 60


def test_cli_constant_field_renders_visibly_with_a_warning(tmp_path):
    grid = _set_point_scalars(M.hex_block(3, 3, 3), np.full(64, 7.5))
    mesh = _write(grid, tmp_path / "m.vtu")
    for backend in ("gpu", "cpu"):
        out = tmp_path / f"{backend}.png"
        r = _cli("render", mesh, "--array", "pscalar", "--backend", backend, "--size", 48, 48, "--out", out)
        assert r.returncode == 0, r.stderr
        assert "is constant (7.5)" in r.stderr
        from vtkmodules.vtkIOImage import vtkPNGReader

        png = vtkPNGReader()
        png.SetFileName(str(out))
        png.Update()
        rgb = vtk_to_numpy(png.GetOutput().GetPointData().GetScalars()).reshape(48, 48, 3) / 255.0
        assert _visible(rgb) > 0.2, backend


def test_cli_all_nan_field_is_an_error(tmp_path):
    grid = _set_point_scalars(M.hex_block(3, 3, 3), np.full(64, np.nan))
    mesh = _write(grid, tmp_path / "m.vtu")
    r = _cli("render", mesh, "--array", "pscalar", "--size", 32, 32, "--out", tmp_path / "x.png")
    assert r.returncode == 2 and "has no finite value (64 NaN, 0 infinite)" in r.stderr, r.stderr
    assert not (tmp_path / "x.png").exists()


def test_cli_infinite_point_is_named_and_the_mesh_framed(tmp_path):
    grid = M.hex_block(4, 4, 4)
    p = list(grid.GetPoint(0))
    grid.GetPoints().SetPoint(0, float("inf"), p[1], p[2])
    mesh = _write(grid, tmp_path / "m.vtu")
    out = tmp_path / "x.png"
    r = _cli("render", mesh, "--size", 48, 48, "--out", out)
    assert r.returncode == 0, r.stderr
    assert "1 points have an infinite or NaN coordinate" in r.stderr
    from vtkmodules.vtkIOImage import vtkPNGReader

    png = vtkPNGReader()
    png.SetFileName(str(out))
    png.Update()
    rgb = vtk_to_numpy(png.GetOutput().GetPointData().GetScalars()).reshape(48, 48, 3) / 255.0
    assert _visible(rgb) > 0.2
