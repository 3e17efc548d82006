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
timeout 120 xvfb-run -a -n $((130 + np)) -s "-noreset -screen 0 640x480x24" "$launchers/facelinked-pvpython" \
  -c "from paraview.simple import *; SaveData('$saved', proxy=XMLUnstructuredGridReader(FileName=['$mesh']))"
grep -q 'format="appended"' "$saved" || { echo "ParaView did not write appended data"; exit 1; }
if [ "$np" -gt 1 ]; then
  launch=(mpiexec --allow-run-as-root --oversubscribe -np "$np" "$launchers/facelinked-pvbatch")
else
  launch=("$launchers/facelinked-pvbatch")
fi
# Xvfb runs with -noreset: by default an X server resets when its last
# client disconnects, and a connection opened during that reset fails
# ("bad X server connection", EAGAIN in xcb_connect). ParaView's start-up
# rendering probe opens and closes a window on every rank, so on several
# ranks one rank's probe often closed the last connection while another
# connected (3 of 10 runs of a bare pvbatch on 2 ranks here). With -noreset
# no run failed in 10, and XOpenDisplay from 4 processes at once failed 0
# times in 800 (instead of 320). The run is bounded so that a hang fails in
# minutes rather than at ctest's limit.
log="$outdir/pv_flange_np$np.log"
rc=0
timeout 180 xvfb-run -a -n $((120 + np)) -s "-noreset -screen 0 1024x768x24" \
  "${launch[@]}" "$here/pv_plugin_check.py" "$saved" "$out" > "$log" 2>&1 || rc=$?
cat "$log"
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
