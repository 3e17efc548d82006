#!/usr/bin/env bash
# ctest driver: the paraview GUI (under Xvfb) loads the plugin and lists the
# Face-Linked Volume representation. Usage: run_gui_check.sh PLUGIN MESH OUTDIR
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
mkdir -p "$3"
result="$3/gui_result.txt"
rm -f "$result"
FACELINKED_GUI_RESULT="$result" FACELINKED_PLUGIN="$1" FACELINKED_MESH="$2" \
  timeout 300 xvfb-run -a -n 140 -s "-screen 0 1280x1024x24" \
  paraview --script="$here/gui_load_check.py" --exit
cat "$result" 2>/dev/null || echo "the GUI wrote no result"
grep -qx ok "$result"
