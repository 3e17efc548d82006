#!/usr/bin/env bash
# ctest driver: ParaView client and server, started the way the README says:
# facelinked-pvserver on NP ranks (mpiexec), facelinked-pvpython as the
# client running pv_plugin_check.py against it. The server reads a .vtu that
# ParaView saved with its default settings (appended data); the picture must
# match the pvbatch baseline.
# Usage: run_pvserver_check.sh NP LAUNCHER_DIR MESH BASELINE OUTDIR
set -euo pipefail
np="$1" launchers="$2" mesh="$3" baseline="$4" outdir="$5"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
mkdir -p "$outdir"
out="$outdir/pvserver_flange_np$np.png"
saved="$outdir/pvserver_flange_np${np}_appended.vtu"
rm -f "$out" "$saved"
display=$((170 + np))
port=$((11170 + np))
# One X server for client and server ranks, -noreset (see run_pv_check.sh).
Xvfb ":$display" -screen 0 1024x768x24 -noreset -nolisten tcp > "$outdir/pvserver_xvfb_np$np.log" 2>&1 &
xvfb=$!
server=""
cleanup() {
  [ -n "$server" ] && kill "$server" 2> /dev/null || true
  kill "$xvfb" 2> /dev/null || true
  wait 2> /dev/null || true
}
trap cleanup EXIT
export DISPLAY=":$display"
for _ in $(seq 50); do [ -e "/tmp/.X11-unix/X$display" ] && break; sleep 0.1; done
timeout 120 "$launchers/facelinked-pvpython" \
  -c "from paraview.simple import *; SaveData('$saved', proxy=XMLUnstructuredGridReader(FileName=['$mesh']))"
grep -q 'format="appended"' "$saved" || { echo "ParaView did not write appended data"; exit 1; }
slog="$outdir/pvserver_server_np$np.log"
if [ "$np" -gt 1 ]; then
  mpiexec --allow-run-as-root --oversubscribe -np "$np" "$launchers/facelinked-pvserver" \
    --server-port="$port" > "$slog" 2>&1 &
else
  "$launchers/facelinked-pvserver" --server-port="$port" > "$slog" 2>&1 &
fi
server=$!
for _ in $(seq 300); do grep -q "Accepting connection" "$slog" && break; sleep 0.1; done
grep -q "Accepting connection" "$slog" || { echo "pvserver did not start"; cat "$slog"; exit 1; }
clog="$outdir/pvserver_client_np$np.log"
rc=0
# 127.0.0.1, not localhost: a fresh Debian root may have no /etc/hosts entry
# for localhost, and the client then fails with "Unknown host".
FACELINKED_PVSERVER="127.0.0.1:$port" timeout 240 "$launchers/facelinked-pvpython" \
  "$here/pv_plugin_check.py" "$saved" "$out" > "$clog" 2>&1 || rc=$?
cat "$clog"
echo "--- server log"
cat "$slog"
[ "$rc" -eq 0 ] || { echo "the client failed with status $rc" >&2; exit "$rc"; }
grep -q "data ranks: $np" "$clog" || { echo "the server did not run on $np ranks" >&2; exit 1; }
if grep -E "ERR\||ERROR:" "$clog" "$slog"; then
  echo "client or server logged errors" >&2
  exit 1
fi
/usr/bin/python3 "$here/compare_images.py" "$out" "$baseline"
