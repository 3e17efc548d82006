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
xvfb-run -a -s "-screen 0 1024x768x24" "${launch[@]}" "$here/pv_plugin_check.py" "$plugin" "$mesh" "$out"
/usr/bin/python3 "$here/compare_images.py" "$out" "$baseline"
