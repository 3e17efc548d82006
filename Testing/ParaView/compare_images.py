"""Compares a rendered PNG with its baseline: RMSE over RGB in [0, 1] below
0.01 and fewer than 0.5% of the pixels off by more than 0.1. A missing
baseline fails. FACELINKED_GENERATE_BASELINES=1 writes it instead (refused
where CI is set)."""

import os
import shutil
import sys

import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOImage import vtkPNGReader


def read(path):
    r = vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    w, h, _ = r.GetOutput().GetDimensions()
    return vtk_to_numpy(r.GetOutput().GetPointData().GetScalars()).reshape(h, w, -1)[..., :3] / 255.0


def main(image, baseline):
    if os.environ.get("FACELINKED_GENERATE_BASELINES"):
        if os.environ.get("CI"):
            print("FACELINKED_GENERATE_BASELINES is refused where CI is set")
            return 1
        shutil.copyfile(image, baseline)
        return 0
    if not os.path.exists(baseline):
        print(f"missing baseline {baseline}")
        return 1
    a, b = read(image), read(baseline)
    if a.shape != b.shape:
        print(f"size {a.shape} differs from the baseline's {b.shape}")
        return 1
    d = np.abs(a - b)
    rmse = float(np.sqrt((d ** 2).mean()))
    off = float((d.max(axis=2) > 0.1).mean())
    print(f"{image}: RMSE {rmse:.4f} against {baseline}, {100 * off:.2f}% of pixels off by > 0.1")
    return 0 if rmse < 0.01 and off < 0.005 else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
