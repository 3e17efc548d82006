"""Runs under facelinked-pvbatch (and mpiexec -n N facelinked-pvbatch), or
under facelinked-pvpython as the client of a facelinked-pvserver (set
FACELINKED_PVSERVER to host:port): the launchers have loaded the FaceLinked
plugin; checks the Face-Linked Grid filter's statistics, renders the flange
with the Face-Linked Volume representation and writes a screenshot.

    facelinked-pvbatch pv_plugin_check.py MESH.vtu OUT.png
"""

import os
import sys

import paraview.simple
from paraview.simple import (
    ColorBy,
    GetActiveCamera,
    GetDisplayProperties,
    GetColorTransferFunction,
    GetOpacityTransferFunction,
    Render,
    ResetCamera,
    SaveScreenshot,
    Show,
    XMLUnstructuredGridReader,
    GetRenderView,
)
from paraview import servermanager
from paraview.simple import GroupDatasets, RedistributeDataSet

mesh, out = sys.argv[1:3]
if os.environ.get("FACELINKED_PVSERVER"):
    host, port = os.environ["FACELINKED_PVSERVER"].rsplit(":", 1)
    paraview.simple.Connect(host, int(port))
# Loaded at start-up by the launcher (PV_PLUGIN_PATH), not by this script.
assert hasattr(paraview.simple, "FaceLinkedGrid"), "the launcher did not load the FaceLinked plugin"
FaceLinkedGrid = paraview.simple.FaceLinkedGrid
reader = XMLUnstructuredGridReader(FileName=[mesh])

# The filter, and its statistics as field data.
grid = FaceLinkedGrid(Input=reader)
grid.UpdatePipeline()
stats = grid.GetFieldDataInformation().GetArray("FaceLinked.Statistics")
assert stats is not None, "no FaceLinked.Statistics on the filter's output"
assert stats.GetNumberOfComponents() == 18
# Component 0 is the number of cells; with several ranks, each rank's own.
# A serial .vtu is read whole by the first rank, so the largest piece is the
# whole flange (16,785 cells, every one of them usable).
cells = stats.GetComponentRange(0)[1]
print("FaceLinked.Statistics: cells (largest piece)", cells)
assert cells == 16785, cells
assert grid.GetDataInformation().GetNumberOfCells() == 16785

# Several ranks: partition the grid for real first (RedistributeDataSet
# duplicates the cells on partition boundaries and marks the copies as
# ghost cells, which the mapper must not draw twice).
ranks = servermanager.ActiveConnection.GetNumberOfDataPartitions()
print("data ranks:", ranks)
# A multiblock input (as the OpenFOAM reader gives) must render the same:
# the representation takes the union of its unstructured-grid blocks.
shown = GroupDatasets(Input=[reader])
if ranks > 1:
    shown = RedistributeDataSet(Input=shown)
    shown.UpdatePipeline()
    print("partitioned over", ranks, "ranks")

view = GetRenderView()
# ParaView decides at start-up, by opening a test window on every rank,
# whether the server ranks can render; it failed now and then under Xvfb
# until Xvfb ran with -noreset (run_pv_check.sh says why). Fail clearly if
# it does.
assert ranks == 1 or view.GetClientSideObject().GetRemoteRenderingAvailable(), (
    "ParaView's start-up rendering probe failed on a rank (no usable X display there)")
view.ViewSize = [320, 240]
view.Background = [0.1, 0.1, 0.12]
try:
    view.UseColorPaletteForBackground = 0
except AttributeError:
    pass
display = Show(shown, view)
display.SetRepresentationType("Face-Linked Volume")
ColorBy(display, ("POINTS", "T"))
lut = GetColorTransferFunction("T")
lut.ApplyPreset("Cool to Warm", True)
pwf = GetOpacityTransferFunction("T")
pwf.Points = [273.0, 0.05, 0.5, 0.0, 573.0, 0.6, 0.5, 0.0]
display.ScalarOpacityUnitDistance = 0.004
ResetCamera(view)
cam = GetActiveCamera()
cam.Azimuth(30)
cam.Elevation(30)
Render(view)
SaveScreenshot(out, view, ImageResolution=[320, 240])
print("representation:", display.GetRepresentationType() if hasattr(display, "GetRepresentationType") else display.Representation)
print("wrote", out)

# The modes of the representation: mean value interpolation, sampled. On the
# flange it differs from the default (segment-linear, pre-integrated) by a
# little (README: RMSE ~2e-4 on the CPU), so the two images must be close
# but not identical (the property reached the mapper).
display.FaceLinkedInterpolation = "Mean Value"
display.FaceLinkedIntegration = "Sampled"
Render(view)
out_mvc = out.replace(".png", "_meanvalue.png")
SaveScreenshot(out_mvc, view, ImageResolution=[320, 240])


def _read_png(path):
    from vtkmodules.vtkIOImage import vtkPNGReader
    from vtkmodules.util.numpy_support import vtk_to_numpy
    r = vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    return vtk_to_numpy(r.GetOutput().GetPointData().GetScalars()).astype(float) / 255.0


a, b = _read_png(out), _read_png(out_mvc)
rmse = float(((a - b) ** 2).mean() ** 0.5)
print(f"mean value sampled against the default: RMSE {rmse:.4f}, max {abs(a - b).max():.3f}")
assert 0.0 < abs(a - b).max() and rmse < 0.01, rmse

# Interactive renders (ParaView asks for 5 frames per second while the user
# drags): the representation subsamples (Face-Linked Interactive
# Subsampling, on by default) once a frame has taken longer than that, and
# the still render that follows is the full-resolution picture again. At
# 640 x 480 a frame of the flange takes about a second on llvmpipe.
display.FaceLinkedInterpolation = "Automatic"
display.FaceLinkedIntegration = "Pre-Integrated"
view.ViewSize = [640, 480]
# With several ranks ParaView composites interactive renders at half
# resolution itself (Image Reduction Factor, 2): off, so that any
# subsampling seen is the mapper's.
view.ImageReductionFactor = 1
# A client of a pvserver gets interactive images compressed with loss
# (Squirt at level 3): lossless here, for the same reason.
if os.environ.get("FACELINKED_PVSERVER"):
    view.CompressorConfig = "vtkSquirtCompressor 0 0"


def _grab():
    from vtkmodules.vtkRenderingCore import vtkWindowToImageFilter
    from vtkmodules.util.numpy_support import vtk_to_numpy
    g = vtkWindowToImageFilter()
    g.SetInput(view.GetRenderWindow())
    g.ReadFrontBufferOff()
    g.ShouldRerenderOff()  # the picture of the last render, not of a new one
    g.Update()
    return vtk_to_numpy(g.GetOutput().GetPointData().GetScalars()).astype(float) / 255.0


Render(view)
still = _grab()
view.SMProxy.InteractiveRender()  # its time is the still frame's: it subsamples already
view.SMProxy.InteractiveRender()
interactive = _grab()
Render(view)
still_again = _grab()
d = abs(interactive - still)
print(f"interactive against still: RMSE {float((d ** 2).mean() ** 0.5):.4f}, max {d.max():.3f}; "
      f"still again against still: max {abs(still_again - still).max():.3f}")
assert d.max() > 0.0, "the interactive render was not subsampled"
assert float((d ** 2).mean() ** 0.5) < 0.05
assert abs(still_again - still).max() == 0.0, "the still render after interaction is not full resolution"
# Off: interactive renders are the still picture.
display.FaceLinkedAutoAdjustSampleDistances = 0
Render(view)
view.SMProxy.InteractiveRender()
view.SMProxy.InteractiveRender()
off = abs(_grab() - still)
print(f"interactive without subsampling against still: RMSE {float((off ** 2).mean() ** 0.5):.4f}, max {off.max():.3f}")
assert off.max() == 0.0, "Interactive Subsampling off still subsampled"
print("interactive subsampling: ok")

# Face-Linked Sample Distance reaches the mapper on every rank: with a
# narrow opacity peak (3 K wide) in the transfer function, sampled
# integration with a step of 5 unit distances misses much of it where a
# step of 1/8 unit distance is close to the pre-integrated picture (the
# segment-linear model both integrate). Face-Linked Maximum Crossings: a
# bound of 16 crossings (its least) gives rays up (magenta; the flange's
# hitting rays cross 17 cells on average), the default (16384) none.
view.ViewSize = [320, 240]


def _magenta(img):
    # Near magenta, not exactly: a pvserver's client gets its pictures through
    # ParaView's image compression. No colour of the flange's transfer
    # function over its background comes near it.
    return int(((img[:, 0] >= 0.9) & (img[:, 1] <= 0.1) & (img[:, 2] >= 0.9)).sum())


ramp = list(pwf.Points)
pwf.Points = [273.0, 0.0, 0.5, 0.0, 420.0, 0.0, 0.5, 0.0, 423.0, 0.9, 0.5, 0.0,
              426.0, 0.0, 0.5, 0.0, 573.0, 0.0, 0.5, 0.0]
Render(view)
default = _grab()
display.FaceLinkedIntegration = "Sampled"
steps = {}
for step in (0.02, 0.0005):
    display.FaceLinkedSampleDistance = step
    Render(view)
    steps[step] = _grab()
display.FaceLinkedIntegration = "Pre-Integrated"
display.FaceLinkedSampleDistance = 0.0
pwf.Points = ramp
coarse = abs(steps[0.02] - steps[0.0005])
fine = abs(steps[0.0005] - default)
print(f"sample distance 0.02 against 0.0005: max {coarse.max():.3f}; "
      f"0.0005 against pre-integrated: RMSE {float((fine ** 2).mean() ** 0.5):.4f}")
assert coarse.max() > 0.02, "Face-Linked Sample Distance did not reach the mapper"
assert float((fine ** 2).mean() ** 0.5) < 0.007  # 0.0044 measured on 1 rank
display.FaceLinkedMaximumCrossings = 16
Render(view)
bounded = _magenta(_grab())
display.FaceLinkedMaximumCrossings = 16384
Render(view)
unbounded = _magenta(_grab())
print(f"magenta pixels with Face-Linked Maximum Crossings 16: {bounded}, with the default: {unbounded}")
assert bounded > 100 and unbounded == 0, "Face-Linked Maximum Crossings did not reach the mapper"
print("sample distance and maximum crossings: ok")
