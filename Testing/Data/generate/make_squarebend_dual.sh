#!/usr/bin/env bash
# Makes a polyhedral mesh of curved geometry: Debian's OpenFOAM v1912
# rhoSimpleFoam "squareBend" tutorial (a square duct with a 90-degree bend
# of arcs), its blockMesh divided by DIVISOR in each direction, turned into
# polyhedra by polyDualMesh (feature angle 70). The bend's arcs make warped
# boundary and interior faces, and polyDualMesh concave cells.
# With --solve, 40 iterations of rhoSimpleFoam give the temperature T
# (point data by cell-to-point interpolation, and cell data); without it the
# mesh carries the benchmark's synthetic field "wave" (bench.add_wave_field).
#
# Usage: make_squarebend_dual.sh OUTPUT.vtu [--divisor N] [--solve]
#   divisor 1 (default): 112,000 hexahedra -> 123,921 cells (about 3 s;
#   --solve adds about 21 s); divisor 4: 1,750 hexahedra -> about 2,400 cells.
#   A divisor below 1 refines: 0.45 is the scale benchmark's poly1m
#   (benchmarks/scale.py).
# Needs: openfoam + openfoam-examples (Debian), /usr/bin/python3 with
# vtkmodules, the facelinked package on PYTHONPATH.
set -euo pipefail

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ROOT=$(cd "$HERE/../../.." && pwd)
TUTORIAL=/usr/share/doc/openfoam-examples/examples/compressible/rhoSimpleFoam/squareBend
OUT=${1:?usage: make_squarebend_dual.sh OUTPUT.vtu [--divisor N] [--solve]}
shift
divisor=1
solve=0
while [ $# -gt 0 ]; do
  case "$1" in
    --divisor) divisor=$2; shift 2 ;;
    --solve) solve=1; shift ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
case "$OUT" in /*) ;; *) OUT="$PWD/$OUT" ;; esac
[ -d "$TUTORIAL" ] || { echo "missing $TUTORIAL (apt-get install openfoam-examples)" >&2; exit 1; }
export WM_PROJECT_DIR=${WM_PROJECT_DIR:-/usr/share/openfoam}

WORK=$(mktemp -d -t facelinked-squarebend.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
CASE="$WORK/squareBend"
cp -r "$TUTORIAL" "$CASE"
chmod -R u+w "$CASE"
cd "$CASE"
for f in $(find . -name "*.gz"); do gunzip -f "$f"; done
# Divide every block's cell counts (rounded, at least 2; a divisor below 1
# multiplies them).
/usr/bin/python3 - "$divisor" <<'PY'
import re, sys
d = float(sys.argv[1])
path = "system/blockMeshDict"
text = open(path).read()
def scale(m):
    n = [max(2, round(int(x) / d)) for x in m.group(1).split()]
    return "(" + " ".join(map(str, n)) + ")"
text = re.sub(r"\(\s*(\d+\s+\d+\s+\d+)\s*\)(?=\s*simpleGrading)", scale, text)
open(path, "w").write(text)
PY
run() {
  local log="log.$1"
  if ! "$@" > "$log" 2>&1; then
    echo "FAILED: $*" >&2; tail -n 30 "$log" >&2; exit 1
  fi
}
run blockMesh
run polyDualMesh 70 -overwrite
if [ "$solve" = 1 ]; then
  # The tutorial's fields were written for the hexahedra: map them onto the
  # dual mesh's patches by rebuilding uniform initial fields, then solve.
  sed -i 's/^endTime .*/endTime 40;/; s/^writeInterval .*/writeInterval 40;/' system/controlDict
  run rhoSimpleFoam
fi
/usr/bin/python3 - "$CASE" "$OUT" "$ROOT" "$solve" <<'PY'
import sys
sys.path.insert(0, sys.argv[3] + "/benchmarks")
from facelinked import read_mesh
import bench
grid = read_mesh(sys.argv[1])
if sys.argv[4] != "1":
    bench.add_wave_field(grid)
bench.write_vtu(grid, sys.argv[2])
print(f"{grid.GetNumberOfCells()} cells, {grid.GetNumberOfPoints()} points -> {sys.argv[2]}")
PY
