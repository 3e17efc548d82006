#!/usr/bin/env bash
# Installs every Debian 12 package FaceLinked needs to build, test and run.
# Idempotent: apt-get skips what is already there. Run as root (or via sudo).
set -euo pipefail
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO=sudo; fi
PKGS=(
  build-essential cmake ninja-build pkg-config
  paraview paraview-dev python3-paraview      # VTK 9.2 (ParaView's) SDK, pvbatch, vtkmodules
  libcgal-dev libglm-dev                      # CGAL (test meshes), GLM (core math)
  libegl-dev libegl-mesa0 libgl1-mesa-dri      # headless EGL on Mesa llvmpipe
  libglew-dev libgl-dev                        # VTK::RenderingOpenGL2's CMake config needs GLEW
  libosmesa6-dev xvfb xauth                   # X fallback for pvbatch / GUI checks
  libopenmpi-dev openmpi-bin                  # ParaView's VTK links MPI
  python3-pytest python3-numpy
  python3-matplotlib                          # the benchmark's speed-against-error plots
  openfoam openfoam-examples                  # fixtures and bench datasets (polyDualMesh, laplacianFoam, snappyHexMesh)
)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
