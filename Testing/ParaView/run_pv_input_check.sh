#!/usr/bin/env bash
# ctest driver of pv_input_check.py on NP ranks, started the way the README
# tells users to start ParaView. Makes its inputs first: the icoFoam cavity
# (blockMesh, with case.foam as ParaView opens it) and a .vtu with a
# non-manifold face; then checks that the non-manifold cell was named.
# Usage: run_pv_input_check.sh NP LAUNCHER_DIR PYTHONPATH OUTDIR
set -euo pipefail
np="$1" launchers="$2" pythonpath="$3" outdir="$4"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
mkdir -p "$outdir"
case="$outdir/cavity_np$np"
rm -rf "$case"
cp -r /usr/share/doc/openfoam-examples/examples/incompressible/icoFoam/cavity/cavity "$case"
WM_PROJECT_DIR=/usr/share/openfoam blockMesh -case "$case" > "$case/blockMesh.log" 2>&1 \
  || { echo "blockMesh failed (OpenFOAM installed?)"; cat "$case/blockMesh.log"; exit 1; }
touch "$case/case.foam"
mesh="$outdir/nonmanifold.vtu"
PYTHONPATH="$pythonpath:$here/../Python" /usr/bin/python3 -c "
import facelinked_meshes as M
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridWriter
w = vtkXMLUnstructuredGridWriter(); w.SetFileName('$mesh'); w.SetInputData(M.two_cubes_nonmanifold())
assert w.Write() == 1"
if [ "$np" -gt 1 ]; then
  launch=(mpiexec --allow-run-as-root --oversubscribe -np "$np" "$launchers/facelinked-pvbatch")
else
  launch=("$launchers/facelinked-pvbatch")
fi
log="$outdir/pv_input_np$np.log"
rc=0
# -noreset: see run_pv_check.sh.
timeout 240 xvfb-run -a -n $((150 + np)) -s "-noreset -screen 0 1024x768x24" \
  "${launch[@]}" "$here/pv_input_check.py" "$case/case.foam" "$mesh" "$outdir" > "$log" 2>&1 || rc=$?
cat "$log"
[ "$rc" -eq 0 ] || { echo "pvbatch on $np rank(s) failed with status $rc" >&2; exit "$rc"; }
grep -q "pv_input_check: ok" "$log" || { echo "the check did not finish" >&2; exit 1; }
# The same verdict on every rank count: rendered (above), and the third cell
# on the shared face named by the rank that holds it.
grep -q "cell 2 skipped: it names face .* that cell 0 and cell 1 already share (non-manifold" "$log" \
  || { echo "no rank named the non-manifold cell" >&2; exit 1; }
if grep -E "ERR\||ERROR:" "$log"; then
  echo "pvbatch on $np rank(s) logged errors" >&2
  exit 1
fi
