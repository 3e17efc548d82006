#!/usr/bin/env bash
# ctest driver: the paraview GUI (under Xvfb), started the way the README
# says (the facelinked-paraview launcher), has the plugin loaded, reads a
# .vtu that ParaView saved with its default settings (appended data), and
# offers the Face-Linked Volume representation.
# Usage: run_gui_check.sh LAUNCHER_DIR MESH OUTDIR
set -uo pipefail
launchers="$1" mesh="$2" outdir="$3"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
mkdir -p "$outdir"
result="$outdir/gui_result.txt"
saved="$outdir/gui_flange_appended.vtu"
rm -f "$result" "$saved"
timeout 120 xvfb-run -a -n 139 -s "-noreset -screen 0 640x480x24" "$launchers/facelinked-pvpython" \
  -c "from paraview.simple import *; SaveData('$saved', proxy=XMLUnstructuredGridReader(FileName=['$mesh']))" \
  || { echo "pvpython could not save the appended copy"; exit 1; }
FACELINKED_GUI_RESULT="$result" FACELINKED_MESH="$saved" \
  timeout 300 xvfb-run -a -n 140 -s "-noreset -screen 0 1280x1024x24" \
  "$launchers/facelinked-paraview" --script="$here/gui_load_check.py" --exit
rc=$?
cat "$result" 2>/dev/null || echo "the GUI wrote no result"
if [ "$rc" -ne 0 ]; then
  echo "paraview exited with status $rc"
  exit 1
fi
grep -qx ok "$result"
