"""Scene helpers shared by the CLI, the tests and the benchmarks: reading
meshes, a default transfer function and camera, and the CPU reference
rendering written to PNG.

Assumptions (stated, not hidden):
- The default transfer function maps the array's range to a cool-to-warm
  colour ramp (linear RGB through three nodes) and to an opacity ramp from
  0.05 to 0.6; the ScalarOpacityUnitDistance is 1/20 of the grid's diagonal
  (the CLI's --opacity-scale multiplies it).
- The default camera looks at the centre of the bounds from azimuth 30 and
  elevation 30 degrees after vtkRenderer.ResetCamera(bounds), zoomed 1.2x.
- Images are composited over the renderer's background (default dark grey).
"""

from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction, vtkImageData
from vtkmodules.vtkRenderingCore import (
    vtkColorTransferFunction,
    vtkRenderer,
    vtkVolume,
    vtkVolumeProperty,
)

from . import vtkFaceLinkedReferenceRenderer
from .reading import read_mesh, vtk_messages  # noqa: F401  (facelinked.read_mesh; kept here for callers of scene)

BACKGROUND = (0.1, 0.1, 0.12)

# Interpolation and integration modes by name (Module/RenderModes.h).
INTERPOLATION = {"auto": 0, "cell": 1, "linear": 2, "meanvalue": 3}
INTEGRATION = {"pre": 0, "sampled": 1}

SCALAR_MODES = {
    "default": 0,  # VTK_SCALAR_MODE_DEFAULT
    "point": 3,  # VTK_SCALAR_MODE_USE_POINT_FIELD_DATA
    "cell": 4,  # VTK_SCALAR_MODE_USE_CELL_FIELD_DATA
}


def pick_array(grid, name=None, association=None):
    """Returns (name, association) of the array to render: the named one, or
    the active point scalars, else the first point array, else the first
    cell array. association is 'point' or 'cell'; when given, only arrays of
    that association are taken. Raises UsageError (a ValueError) naming what
    the mesh has instead."""
    from .cli import UsageError

    pd, cd = grid.GetPointData(), grid.GetCellData()
    kinds = [(pd, "point"), (cd, "cell")]
    if association:
        kinds = [k for k in kinds if k[1] == association]
    if name:
        for data, assoc in kinds:
            if data.GetArray(name) is not None:
                return name, assoc
        where = [a for d, a in ((pd, "point"), (cd, "cell")) if d.GetArray(name) is not None]
        if where:
            raise UsageError(f"--association {association}: the array {name!r} is {where[0]} data, "
                             f"not {association} data")
        raise UsageError(f"--array {name}: the mesh has no point or cell array named {name!r} "
                         f"(it has {_array_names(grid) or 'none'})")
    for data, assoc in kinds:
        if data.GetScalars() is not None and data.GetScalars().GetName():
            return data.GetScalars().GetName(), assoc
    for data, assoc in kinds:
        for i in range(data.GetNumberOfArrays()):
            arr = data.GetArray(i)
            if arr is not None and arr.GetName() and not arr.GetName().startswith("vtk"):
                return arr.GetName(), assoc
    if association:
        raise UsageError(f"--association {association}: the mesh has no {association} array "
                         f"(it has {_array_names(grid) or 'none'})")
    raise ValueError("the mesh has no scalar array to render")


def _array_names(grid):
    names = []
    for data, assoc in ((grid.GetPointData(), "point"), (grid.GetCellData(), "cell")):
        for i in range(data.GetNumberOfArrays()):
            if data.GetArrayName(i):
                names.append(f"{assoc} array {data.GetArrayName(i)!r}")
    return ", ".join(names)


class ArraySummary:
    """The finite range of an array's first component, and how many of its
    values are NaN or infinite."""

    def __init__(self, values):
        import numpy as np

        finite = np.isfinite(values)
        self.finite = int(finite.sum())
        self.nan = int(np.isnan(values).sum())
        self.infinite = int(values.size - self.finite - self.nan)
        self.lo = float(values[finite].min()) if self.finite else 0.0
        self.hi = float(values[finite].max()) if self.finite else 0.0


def array_summary(grid, name, association):
    from vtkmodules.util.numpy_support import vtk_to_numpy

    data = grid.GetPointData() if association == "point" else grid.GetCellData()
    values = vtk_to_numpy(data.GetArray(name))
    return ArraySummary(values.reshape(len(values), -1)[:, 0].astype(float))


def array_range(grid, name, association):
    """The finite range of the array's first component."""
    s = array_summary(grid, name, association)
    return s.lo, s.hi


def finite_bounds(grid):
    """(bounds, number of points left out): the bounds of the points whose
    coordinates are all finite. A point at infinity would frame the camera
    on infinite bounds and draw a blank picture."""
    import numpy as np
    from vtkmodules.util.numpy_support import vtk_to_numpy

    if grid.GetPoints() is None or grid.GetNumberOfPoints() == 0:
        return grid.GetBounds(), 0
    pts = vtk_to_numpy(grid.GetPoints().GetData()).astype(float)
    ok = np.isfinite(pts).all(axis=1)
    if ok.all():
        return grid.GetBounds(), 0
    if not ok.any():
        return (0.0, 1.0, 0.0, 1.0, 0.0, 1.0), int(len(pts))
    lo, hi = pts[ok].min(axis=0), pts[ok].max(axis=0)
    return (lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]), int((~ok).sum())


def diagonal(grid):
    b, _ = finite_bounds(grid)
    return ((b[1] - b[0]) ** 2 + (b[3] - b[2]) ** 2 + (b[5] - b[4]) ** 2) ** 0.5


def default_property(lo, hi, unit_distance, max_opacity=0.6):
    """Cool-to-warm colours and an opacity ramp from 0.05 to max_opacity
    over [lo, hi]. A constant array (hi == lo) gets a range centred on its
    value, so that it shows in the middle colour at the middle opacity."""
    if hi <= lo:
        half = max(abs(lo) * 1e-6, 1e-12)
        lo, hi = lo - half, lo + half
    color = vtkColorTransferFunction()
    color.AddRGBPoint(lo, 0.23, 0.30, 0.75)
    color.AddRGBPoint(0.5 * (lo + hi), 0.87, 0.87, 0.87)
    color.AddRGBPoint(hi, 0.71, 0.02, 0.15)
    opacity = vtkPiecewiseFunction()
    opacity.AddPoint(lo, 0.05)
    opacity.AddPoint(hi, max_opacity)
    prop = vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(unit_distance)
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOff()
    return prop


def default_renderer(grid, azimuth=30.0, elevation=30.0, parallel=False, zoom=1.2):
    """A renderer whose camera frames the grid's bounds (ResetCamera fits the
    bounding sphere; zoom then tightens the frame)."""
    ren = vtkRenderer()
    ren.SetBackground(*BACKGROUND)
    cam = ren.GetActiveCamera()
    cam.SetParallelProjection(bool(parallel))
    bounds, _ = finite_bounds(grid)
    ren.ResetCamera(bounds)
    cam.Azimuth(azimuth)
    cam.Elevation(elevation)
    cam.OrthogonalizeViewUp()
    ren.ResetCamera(bounds)
    cam.Zoom(zoom)
    ren.ResetCameraClippingRange(bounds)
    return ren


def _set_up(renderer, grid, prop, array, association, volume, interpolation=0, integration=0,
            sample_distance=0.0):
    """Input, scalar selection and modes shared by the GPU mapper and the
    CPU reference (both take them the vtkVolumeMapper way); returns the
    volume to render, a new one with prop unless one is given.
    interpolation / integration: RenderModes.h values or INTERPOLATION /
    INTEGRATION names."""
    renderer.SetInputData(grid)
    renderer.SetInterpolationMode(INTERPOLATION.get(interpolation, interpolation))
    renderer.SetIntegrationMode(INTEGRATION.get(integration, integration))
    renderer.SetSampleDistance(sample_distance)
    if array:
        renderer.SetScalarMode(SCALAR_MODES[association])
        renderer.SelectScalarArray(array)
    if volume is None:
        volume = vtkVolume()
        volume.SetProperty(prop)
    return volume


def reference_image(grid, renderer, prop, width, height, array=None, association="point",
                    sample_distance=0.0, volume=None, opaque_depth=None, clipping_planes=None,
                    interpolation=0, integration=0):
    """Renders with vtkFaceLinkedReferenceRenderer; returns (vtkImageData
    RGBA float premultiplied, the renderer object for its counters).
    opaque_depth: a vtkFloatArray of window depths (GetZbufferData) where
    rays stop."""
    ref = vtkFaceLinkedReferenceRenderer()
    if opaque_depth is not None:
        ref.SetOpaqueDepth(opaque_depth)
    if clipping_planes is not None:
        ref.SetClippingPlanes(clipping_planes)
    volume = _set_up(ref, grid, prop, array, association, volume, interpolation, integration,
                     sample_distance)
    image = vtkImageData()
    if not ref.Render(renderer, volume, width, height, image):
        raise RuntimeError("reference rendering failed (see the VTK error above)")
    return image, ref


def gpu_image(grid, renderer, prop, width, height, array=None, association="point",
              sample_distance=0.0, volume=None, window=None, extra_props=(), interpolation=0,
              integration=0):
    """Renders with vtkFaceLinkedVolumeMapper in a headless EGL window (no X
    server). Returns (RGB float array (h, w, 3) composited over the
    renderer's background, mapper, window). Raises RuntimeError when no
    EGL context can be made or the mapper reports an error."""
    from . import vtkFaceLinkedEGLRenderWindow, vtkFaceLinkedVolumeMapper

    win = window or vtkFaceLinkedEGLRenderWindow()
    if not win.InitializeEGL():
        raise RuntimeError("no EGL OpenGL context: " + win.GetEGLError())
    win.SetSize(width, height)
    if not win.HasRenderer(renderer):
        win.AddRenderer(renderer)
    mapper = vtkFaceLinkedVolumeMapper()
    volume = _set_up(mapper, grid, prop, array, association, volume, interpolation, integration,
                     sample_distance)
    volume.SetMapper(mapper)
    renderer.AddVolume(volume)
    for p in extra_props:
        renderer.AddActor(p)
    win.Render()
    if mapper.GetLastError():
        raise RuntimeError("GPU rendering failed: " + mapper.GetLastError())
    return grab_rgb(win), mapper, win


def grab_rgb(window):
    """The window's image (its render framebuffer) as an (h, w, 3) float
    array in [0, 1], row 0 at the bottom."""
    from vtkmodules.vtkRenderingCore import vtkWindowToImageFilter
    from vtkmodules.util.numpy_support import vtk_to_numpy

    grab = vtkWindowToImageFilter()
    grab.SetInput(window)
    grab.ReadFrontBufferOff()
    grab.SetInputBufferTypeToRGB()
    grab.Update()
    w, h, _ = grab.GetOutput().GetDimensions()
    return vtk_to_numpy(grab.GetOutput().GetPointData().GetScalars()).reshape(h, w, 3) / 255.0


def rgba_to_numpy(image):
    """(height, width, 4) float array of a premultiplied RGBA vtkImageData."""
    from vtkmodules.util.numpy_support import vtk_to_numpy

    w, h, _ = image.GetDimensions()
    return vtk_to_numpy(image.GetPointData().GetScalars()).reshape(h, w, 4)


def composite_over(rgba, background=BACKGROUND):
    """Premultiplied RGBA over an opaque background -> RGB float."""
    import numpy as np

    bg = np.asarray(background, dtype=float)
    return rgba[..., :3] + (1.0 - rgba[..., 3:4]) * bg


def read_png(path):
    """An 8-bit PNG as an (h, w, 3) float RGB array in [0, 1] (row 0 at the
    bottom, as write_png writes it); alpha, if any, is dropped."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOImage import vtkPNGReader

    r = vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    w, h, _ = r.GetOutput().GetDimensions()
    pixels = vtk_to_numpy(r.GetOutput().GetPointData().GetScalars())
    return pixels.reshape(h, w, -1)[..., :3] / 255.0


def write_png(rgb, path):
    """Writes an (h, w, 3) float image in [0, 1] as an 8-bit PNG (row 0 at
    the bottom, as VTK images are)."""
    import numpy as np
    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.vtkIOImage import vtkPNGWriter

    h, w, _ = rgb.shape
    data = np.clip(np.rint(rgb * 255.0), 0, 255).astype(np.uint8).reshape(-1, 3)
    img = vtkImageData()
    img.SetDimensions(w, h, 1)
    arr = numpy_to_vtk(data, deep=True)
    arr.SetName("PNG")
    img.GetPointData().SetScalars(arr)
    writer = vtkPNGWriter()
    writer.SetFileName(path)
    writer.SetInputData(img)
    with vtk_messages() as lines:
        writer.Write()
    return writer.GetErrorCode() == 0 and not any("ERROR" in line for line in lines())
