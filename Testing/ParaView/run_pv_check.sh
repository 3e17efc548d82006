#!/usr/bin/env bash
# ctest driver of the ParaView plugin checks: renders with pvbatch (under
# Xvfb, which pvbatch needs here) on NP ranks, started the way the README
# tells users to start ParaView (the facelinked-pvbatch launcher, on every
# rank), then compares the image with the baseline. The mesh is first saved
# by ParaView with its default settings (appended data), the file a user has.
# Usage: run_pv_check.sh NP LAUNCHER_DIR MESH BASELINE OUTDIR
set -euo pipefail
np="$1" launchers="$2" mesh="$3" baseline="$4" outdir="$5"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
mkdir -p "$outdir"
out="$outdir/pv_flange_np$np.png"
saved="$outdir/pv_flange_np${np}_appended.vtu"
rm -f "$out" "$saved"
timeout 120 xvfb-run -a -n $((130 + np)) -s "-screen 0 640x480x24" "$launchers/facelinked-pvpython" \
  -c "from paraview.simple import *; SaveData('$saved', proxy=XMLUnstructuredGridReader(FileName=['$mesh']))"
grep -q 'format="appended"' "$saved" || { echo "ParaView did not write appended data"; exit 1; }
if [ "$np" -gt 1 ]; then
  launch=(mpiexec --allow-run-as-root --oversubscribe -np "$np" "$launchers/facelinked-pvbatch")
else
  launch=("$launchers/facelinked-pvbatch")
fi
# ParaView's own start-up rendering probe (a test window on every rank)
# fails now and then under Xvfb here: either it reports that the ranks
# cannot render (the check script then exits with status 75, see
# pv_plugin_check.py) or Xlib refuses the connection and the rank aborts
# with "bad X server connection". Neither is what this check tests, so start
# again, at most three times. Each attempt is bounded so that a hang fails
# the test in minutes rather than at ctest's limit. A display number of its
# own per rank count, so that concurrent xvfb-run calls cannot race for one.
log="$outdir/pv_flange_np$np.log"
for attempt in 1 2 3; do
  rc=0
  timeout 180 xvfb-run -a -n $((120 + np)) -s "-screen 0 1024x768x24" \
    "${launch[@]}" "$here/pv_plugin_check.py" "$saved" "$out" \
    > "$log" 2>&1 || rc=$?
  cat "$log"
  if [ "$rc" -ne 75 ] && ! { [ "$rc" -ne 0 ] && grep -q "bad X server connection" "$log"; }; then
    break
  fi
  echo "attempt $attempt: ParaView's rendering probe failed under Xvfb; starting again"
done
if [ "$rc" -ne 0 ]; then
  echo "pvbatch on $np rank(s) failed with status $rc" >&2
  exit "$rc"
fi
# An error on any rank (a grid a rank could not read, say) fails the check
# even where the picture still looks plausible.
if grep -E "ERR\||ERROR:" "$log"; then
  echo "pvbatch on $np rank(s) logged errors" >&2
  exit 1
fi
/usr/bin/python3 "$here/compare_images.py" "$out" "$baseline"
