#!/usr/bin/env bash
# The README's first command: install every dependency (Debian 12 packages),
# build, install (default prefix /usr/local; the Python package lands where
# /usr/bin/python3 finds it), then run the main job on the embedded default
# dataset: build the face-linked structure of the OpenFOAM flange, print its
# statistics and write a GPU volume rendering to facelinked.png.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
prefix="${FACELINKED_PREFIX:-/usr/local}"
bash "$here/scripts/install-deps.sh"
cmake -S "$here" -B "$here/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_INSTALL_PREFIX="$prefix"
cmake --build "$here/build"
cmake --install "$here/build"
out="${1:-$PWD/facelinked.png}"
# A fresh environment: no PYTHONPATH or LD_LIBRARY_PATH needed. The GPU
# mapper renders headless through EGL (Mesa llvmpipe without a GPU); if no
# EGL context can be made, say so and fall back to the CPU reference.
cd /tmp
if ! env -u PYTHONPATH -u LD_LIBRARY_PATH /usr/bin/python3 -m facelinked render --out "$out"; then
  echo "GPU rendering failed; rendering with the CPU reference instead" >&2
  env -u PYTHONPATH -u LD_LIBRARY_PATH /usr/bin/python3 -m facelinked render --backend cpu --out "$out"
fi
