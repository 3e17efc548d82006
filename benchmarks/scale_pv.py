"""Runs under facelinked-pvbatch, on one rank or several (mpiexec -np N):
the scale benchmark's block through ParaView's own distribution. Reads a
.vtu (on rank 0), shows it with the Face-Linked Volume representation (which
asks for ordered compositing, so ParaView redistributes the cells over a k-d
tree), renders SIZE x SIZE and
writes, per rank, OUTDIR/rank<r>.json with that rank's peak resident memory
and, on rank 0, the frame times and OUTDIR/image.png.

    facelinked-pvbatch --symmetric scale_pv.py BLOCK.vtu N OUTDIR SIZE FRAMES

N is the block's edge in cells (its bounds are [0, N]^3). It is given, not
read from the data: under --symmetric a rank's data information is its own
(rank 1 saw bounds of -1 and set a negative unit distance, which the mapper
refused).
"""

import json
import os
import resource
import statistics
import sys
import time

import paraview.simple as ps
from paraview import servermanager

path, n, outdir = sys.argv[1], int(sys.argv[2]), sys.argv[3]
size, frames = int(sys.argv[4]), int(sys.argv[5])
pm = servermanager.vtkProcessModule.GetProcessModule()
rank, ranks = pm.GetPartitionId(), pm.GetNumberOfLocalPartitions()
os.makedirs(outdir, exist_ok=True)

reader = ps.XMLUnstructuredGridReader(FileName=[path])
reader.PointArrayStatus = ["wave"]
view = ps.GetRenderView()
view.ViewSize = [size, size]
view.OrientationAxesVisibility = 0
view.Background = [0.0, 0.0, 0.0]
try:
    view.UseColorPaletteForBackground = 0
except AttributeError:
    pass
display = ps.Show(reader, view)
display.SetRepresentationType("Face-Linked Volume")
ps.ColorBy(display, ("POINTS", "wave"))
lut = ps.GetColorTransferFunction("wave")
lut.ApplyPreset("Cool to Warm", True)
lut.RescaleTransferFunction(0.2, 1.0)
pwf = ps.GetOpacityTransferFunction("wave")
pwf.Points = [0.2, 0.0, 0.5, 0.0, 1.0, 0.6, 0.5, 0.0]
pwf.RescaleTransferFunction(0.2, 1.0)
display.ScalarOpacityUnitDistance = n * 3 ** 0.5 / 20.0
camera = view.GetActiveCamera()
camera.SetFocalPoint(n / 2.0, n / 2.0, n / 2.0)
camera.SetPosition(n / 2.0 + 1.6 * n, n / 2.0 - 2.2 * n, n / 2.0 + 1.4 * n)
camera.SetViewUp(0, 0, 1)
ps.ResetCamera(view)

t0 = time.perf_counter()
ps.Render(view)
first = time.perf_counter() - t0
times = []
for _ in range(frames):
    t0 = time.perf_counter()
    ps.Render(view)
    times.append(time.perf_counter() - t0)
ps.SaveScreenshot(os.path.join(outdir, "image.png"), view, ImageResolution=[size, size])
row = dict(rank=rank, ranks=ranks, peak_gb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 / 1e9)
if rank == 0:
    row.update(first_frame_s=first, frame_s=statistics.median(times) if times else None)
with open(os.path.join(outdir, f"rank{rank}.json"), "w") as f:
    json.dump(row, f)
