#!/usr/bin/env bash
# Makes FaceLinked's embedded default dataset, Python/facelinked/data/flange.vtu,
# from Debian's OpenFOAM v1912 laplacianFoam "flange" tutorial:
#   ansysToFoam (hex/prism mesh, mm -> m) -> polyDualMesh (polyhedral cells)
#   -> laplacianFoam (temperature T, t = 3) -> foam_to_vtu.py (VTK 9.2 .vtu).
# Works in a temporary copy of the tutorial; the installed tutorial is untouched.
#
# Usage: make_flange.sh [--no-concave-multi-cells] [--keep] [OUTPUT.vtu]
#   --no-concave-multi-cells  run polyDualMesh without -concaveMultiCells
#                             (on this mesh both give the same cells; see README)
#   --keep                    keep the OpenFOAM case and print its path
# Needs: openfoam + openfoam-examples (Debian), /usr/bin/python3 with vtkmodules.
set -euo pipefail

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ROOT=$(cd "$HERE/../../.." && pwd)
TUTORIAL=/usr/share/doc/openfoam-examples/examples/basic/laplacianFoam/flange
FEATURE_ANGLE=70
CONCAVE=(-concaveMultiCells)
KEEP=0
OUT="$ROOT/Python/facelinked/data/flange.vtu"
for arg in "$@"; do
  case "$arg" in
    --no-concave-multi-cells) CONCAVE=() ;;
    --keep) KEEP=1 ;;
    -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
    -*) echo "unknown option $arg" >&2; exit 2 ;;
    *) OUT=$arg ;;
  esac
done
case "$OUT" in /*) ;; *) OUT="$PWD/$OUT" ;; esac

[ -d "$TUTORIAL" ] || { echo "missing $TUTORIAL (apt-get install openfoam-examples)" >&2; exit 1; }
# OpenFOAM's tools refuse to start without their etc/ directory.
export WM_PROJECT_DIR=${WM_PROJECT_DIR:-/usr/share/openfoam}

WORK=$(mktemp -d -t facelinked-flange.XXXXXX)
if [ "$KEEP" = 1 ]; then trap 'echo "case kept in $WORK"' EXIT; else trap 'rm -rf "$WORK"' EXIT; fi
CASE="$WORK/flange"
cp -r "$TUTORIAL" "$CASE"
chmod -R u+w "$CASE"
cd "$CASE"
gunzip -f flange.ans.gz

# Runs an OpenFOAM tool with its output in log.<tool>; shows the log on failure.
run() {
  local log="log.$1"
  if ! "$@" > "$log" 2>&1; then
    echo "FAILED: $*" >&2; tail -n 30 "$log" >&2; exit 1
  fi
}

SECONDS=0
# The tutorial writes 6 significant digits: the dual mesh's new points (face
# and cell centres) would be rounded by ~3e-5 of a cell, making planar faces
# non-planar.  10 digits leave only the float32 rounding of vtkOpenFOAMReader.
sed -i 's/^writePrecision .*/writePrecision  10;/' system/controlDict
# The tutorial's own scale: the ANSYS file is in millimetres.
run ansysToFoam flange.ans -scale 0.001
# Dual mesh: the cells around irregular points become VTK polyhedra.
# -overwrite keeps the mesh in constant/ and maps 0/T onto it.
run polyDualMesh "$FEATURE_ANGLE" "${CONCAVE[@]}" -overwrite
run checkMesh
grep -q "^Mesh OK" log.checkMesh || { echo "checkMesh reports problems:" >&2; grep -E '\*\*\*|Failed' log.checkMesh >&2; exit 1; }
# Write only the final time (t = 3) instead of every 0.1 s.
sed -i 's/^writeInterval .*/writeInterval   3;/' system/controlDict
run laplacianFoam
echo "OpenFOAM part: ${SECONDS}s ($(grep -c '^Time = ' log.laplacianFoam) time steps)"
sed -n '/^Overall number of cells/,/^Checking topology/p' log.checkMesh | sed '$d'

# Must be this machine's VTK 9.2 (see PLATFORM.md, Data).
/usr/bin/python3 "$HERE/foam_to_vtu.py" "$CASE" "$OUT"
echo "total: ${SECONDS}s"
