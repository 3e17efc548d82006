"""Runs under xvfb-run (ctest gl.xvfb_mapper): vtkFaceLinkedVolumeMapper in
an ordinary X render window (vtkRenderWindow, GLX on Xvfb) must give the
same image as the CPU reference, like it does in the EGL window."""

import sys

import numpy as np
from vtkmodules.vtkRenderingCore import vtkRenderWindow, vtkVolume

import facelinked
import facelinked_meshes as M
from facelinked import scene
from fltest import build


def main():
    out = build(M.voronoi_box(80, seed=3))[0].GetOutput()
    prop = scene.default_property(0.0, 1.0, scene.diagonal(out) / 20.0)
    ren = scene.default_renderer(out)
    win = vtkRenderWindow()
    win.SetOffScreenRendering(0)
    win.SetSize(128, 96)
    win.AddRenderer(ren)
    mapper = facelinked.vtkFaceLinkedVolumeMapper()
    mapper.SetInputData(out)
    mapper.SetScalarModeToUsePointFieldData()
    mapper.SelectScalarArray("pscalar")
    vol = vtkVolume()
    vol.SetMapper(mapper)
    vol.SetProperty(prop)
    ren.AddVolume(vol)
    win.Render()
    print(win.GetClassName(), "errors:", mapper.GetLastError() or "none",
          "incomplete:", mapper.GetNumberOfIncompleteRays())
    gpu = scene.grab_rgb(win)
    image, _ = scene.reference_image(out, ren, prop, 128, 96, "pscalar", "point")
    cpu = scene.composite_over(scene.rgba_to_numpy(image), ren.GetBackground())
    rmse = float(np.sqrt(((gpu - cpu) ** 2).mean()))
    print(f"RMSE against the CPU reference: {rmse:.4f}")
    ok = not mapper.GetLastError() and mapper.GetNumberOfIncompleteRays() == 0 and rmse < 0.006 \
        and "X" in win.GetClassName()
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
