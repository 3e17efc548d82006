#!/usr/bin/env bash
# ctest driver of the ParaView plugin checks: renders with pvbatch (under
# Xvfb, which pvbatch needs here) on NP ranks, then compares the image with
# the baseline. Usage: run_pv_check.sh NP PLUGIN MESH BASELINE OUTDIR
set -euo pipefail
np="$1" plugin="$2" mesh="$3" baseline="$4" outdir="$5"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
mkdir -p "$outdir"
out="$outdir/pv_flange_np$np.png"
rm -f "$out"
if [ "$np" -gt 1 ]; then
  launch=(mpiexec --allow-run-as-root --oversubscribe -np "$np" pvbatch)
else
  launch=(pvbatch)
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
    "${launch[@]}" "$here/pv_plugin_check.py" "$plugin" "$mesh" "$out" \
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
/usr/bin/python3 "$here/compare_images.py" "$out" "$baseline"
