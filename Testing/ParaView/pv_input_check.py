"""Runs under facelinked-pvbatch (mpiexec -n N facelinked-pvbatch too):
the inputs users hand ParaView, beyond a single .vtu.

1. An OpenFOAM case read with its boundary patches selected: a multiblock
   of the internal mesh and polygonal patches, shown by ParaView's Geometry
   representation. "Face-Linked Volume" must be offered, and draw the same
   picture as the internal mesh alone (the patches are left out).
2. A mesh with a non-manifold face (a third cell on a face two cells
   share): the same verdict on every rank count: it renders, the third cell
   is skipped with a warning (the driver checks the log).

    facelinked-pvbatch pv_input_check.py CASE.foam NONMANIFOLD.vtu OUTDIR
"""

import os
import sys

import paraview.simple as ps
from paraview import servermanager

case, nonmanifold, outdir = sys.argv[1:4]
ranks = servermanager.vtkProcessModule.GetProcessModule().GetNumberOfLocalPartitions()
view = ps.GetRenderView()
view.ViewSize = [160, 120]
view.Background = [0.1, 0.1, 0.12]
try:
    view.UseColorPaletteForBackground = 0
except AttributeError:
    pass


def render_volume(source, array, path):
    display = ps.Show(source, view)
    available = display.GetProperty("Representation").Available
    assert "Face-Linked Volume" in available, (source, available)
    display.SetRepresentationType("Face-Linked Volume")
    ps.ColorBy(display, ("POINTS", array))
    lut = ps.GetColorTransferFunction(array)
    lut.ApplyPreset("Cool to Warm", True)
    lut.RescaleTransferFunction(0.0, 1.0)
    pwf = ps.GetOpacityTransferFunction(array)
    pwf.Points = [0.0, 0.1, 0.5, 0.0, 1.0, 0.8, 0.5, 0.0]
    pwf.RescaleTransferFunction(0.0, 1.0)
    display.ScalarOpacityUnitDistance = 0.05
    view.CameraPosition = [0.05, -0.25, 0.25]
    view.CameraFocalPoint = [0.05, 0.05, 0.005]
    view.CameraViewUp = [0, 0, 1]
    ps.ResetCamera(view)
    ps.Render(view)
    ps.SaveScreenshot(path, view, ImageResolution=[160, 120])
    ps.Hide(source, view)
    return display


def read_png(path):
    from vtkmodules.vtkIOImage import vtkPNGReader
    from vtkmodules.util.numpy_support import vtk_to_numpy
    r = vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    return vtk_to_numpy(r.GetOutput().GetPointData().GetScalars()).astype(float) / 255.0


# 1. OpenFOAM with patches. The field: x over the cavity's width (0.1 m),
# from a Calculator, so that the picture has structure.
foam = ps.OpenFOAMReader(FileName=case)
foam.MeshRegions = ["internalMesh", "patch/movingWall", "patch/fixedWalls", "patch/frontAndBack"]
foam.UpdatePipeline()
field = ps.Calculator(Input=foam, ResultArrayName="x01", Function="coordsX/0.1")
with_patches = os.path.join(outdir, f"pv_foam_patches_np{ranks}.png")
display = render_volume(field, "x01", with_patches)
assert display.GetXMLName() == "GeometryRepresentation", display.GetXMLName()
foam_internal = ps.OpenFOAMReader(FileName=case)
foam_internal.MeshRegions = ["internalMesh"]
field_internal = ps.Calculator(Input=foam_internal, ResultArrayName="x01", Function="coordsX/0.1")
internal_only = os.path.join(outdir, f"pv_foam_internal_np{ranks}.png")
render_volume(field_internal, "x01", internal_only)
a, b = read_png(with_patches), read_png(internal_only)
background = (abs(a - [0.1, 0.1, 0.12]).max(axis=1) > 0.05).mean()
rmse = float(((a - b) ** 2).mean() ** 0.5)
print(f"OpenFOAM with patches: {100 * background:.0f}% of pixels show the volume; "
      f"RMSE {rmse:.4f} against the internal mesh alone")
assert background > 0.2, background
assert rmse < 0.005, rmse

# 2. A non-manifold face, distributed like any grid when there are ranks.
grid = ps.XMLUnstructuredGridReader(FileName=[nonmanifold])
shown = ps.RedistributeDataSet(Input=grid) if ranks > 1 else grid
path = os.path.join(outdir, f"pv_nonmanifold_np{ranks}.png")
render_volume(ps.Calculator(Input=shown, ResultArrayName="z01", Function="coordsZ/2"), "z01", path)
c = read_png(path)
shows = (abs(c - [0.1, 0.1, 0.12]).max(axis=1) > 0.05).mean()
print(f"non-manifold mesh: {100 * shows:.0f}% of pixels show the volume")
assert shows > 0.1, shows
print("pv_input_check: ok")
