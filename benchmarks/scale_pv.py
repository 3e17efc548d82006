"""Runs under facelinked-pvbatch, on one rank or several (mpiexec -np N):
the scale benchmark's block through ParaView's own distribution. Reads a
.pvtu (ParaView hands its pieces to the ranks), shows it with the
Face-Linked Volume representation (which asks for ordered compositing, so
ParaView redistributes the cells over a k-d tree), renders SIZE x SIZE and
writes, per rank, OUTDIR/rank<r>.json with that rank's peak resident memory
and, on rank 0, the frame times and OUTDIR/image.png.

    facelinked-pvbatch scale_pv.py BLOCK.pvtu OUTDIR SIZE FRAMES
"""

import json
import os
import resource
import sys
import time

import paraview.simple as ps
from paraview import servermanager

path, outdir, size, frames = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
pm = servermanager.vtkProcessModule.GetProcessModule()
rank, ranks = pm.GetPartitionId(), pm.GetNumberOfLocalPartitions()
os.makedirs(outdir, exist_ok=True)

reader = ps.XMLPartitionedUnstructuredGridReader(FileName=[path])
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
info = reader.GetDataInformation()
n = round(info.GetBounds()[1])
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
row = dict(rank=rank, ranks=ranks, peak_gb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 / 1e9,
           cells=info.GetNumberOfCells())
if rank == 0:
    times.sort()
    row.update(first_frame_s=first, frame_s=times[len(times) // 2] if times else None)
with open(os.path.join(outdir, f"rank{rank}.json"), "w") as f:
    json.dump(row, f)
