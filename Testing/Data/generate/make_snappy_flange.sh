#!/usr/bin/env bash
# Makes the benchmark's hanging-node dataset: Debian's OpenFOAM v1912
# snappyHexMesh "flange" tutorial (blockMesh -> surfaceFeatureExtract ->
# snappyHexMesh -overwrite), read with polyhedra kept (refinement interfaces
# give polyhedra with coplanar faces: hanging nodes; snapping gives warped,
# partly non-convex cells), with the benchmark's synthetic point field
# "wave" and its cell average "wave_cell" (added by bench.py's
# add_wave_field; the mesh itself has no solution).
#
# Usage: make_snappy_flange.sh OUTPUT.vtu      (about 10 s here)
# Needs: openfoam + openfoam-examples (Debian), /usr/bin/python3 with vtkmodules,
# the facelinked package on PYTHONPATH.
set -euo pipefail

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ROOT=$(cd "$HERE/../../.." && pwd)
EXAMPLES=/usr/share/doc/openfoam-examples/examples
TUTORIAL=$EXAMPLES/mesh/snappyHexMesh/flange
OUT=${1:?usage: make_snappy_flange.sh OUTPUT.vtu}
case "$OUT" in /*) ;; *) OUT="$PWD/$OUT" ;; esac
[ -d "$TUTORIAL" ] || { echo "missing $TUTORIAL (apt-get install openfoam-examples)" >&2; exit 1; }
export WM_PROJECT_DIR=${WM_PROJECT_DIR:-/usr/share/openfoam}

WORK=$(mktemp -d -t facelinked-snappy.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
CASE="$WORK/flange"
cp -r "$TUTORIAL" "$CASE"
chmod -R u+w "$CASE"
cd "$CASE"
cp "$EXAMPLES/resources/geometry/flange.stl.gz" constant/triSurface/
[ -f system/snappyHexMeshDict.gz ] && gunzip -f system/snappyHexMeshDict.gz

run() {
  local log="log.$1"
  if ! "$@" > "$log" 2>&1; then
    echo "FAILED: $*" >&2; tail -n 30 "$log" >&2; exit 1
  fi
}
run blockMesh
run surfaceFeatureExtract
run snappyHexMesh -overwrite
/usr/bin/python3 - "$CASE" "$OUT" "$ROOT" <<'PY'
import sys
sys.path.insert(0, sys.argv[3] + "/benchmarks")
from facelinked import scene
import bench
grid = scene.read_mesh(sys.argv[1])
bench.add_wave_field(grid)
bench.write_vtu(grid, sys.argv[2])
print(f"{grid.GetNumberOfCells()} cells, {grid.GetNumberOfPoints()} points -> {sys.argv[2]}")
PY
