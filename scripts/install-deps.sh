#!/usr/bin/env bash
# Installs every Debian 12 package FaceLinked needs to build, test and run.
# Idempotent: apt-get skips what is already there. Run as root (or via sudo).
set -euo pipefail
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO=sudo; fi
PKGS=(
  build-essential cmake ninja-build pkg-config
  paraview paraview-dev python3-paraview      # VTK 9.2 (ParaView's) SDK, pvbatch, vtkmodules
  libfreetype-dev                             # ParaView's VTK config needs Freetype::Freetype
  libexpat1-dev                               # FaceLinked's XML readers switch expat's reparse deferral off
  libcgal-dev libglm-dev                      # CGAL (test meshes), GLM (core math)
  libegl-dev libegl-mesa0 libgl1-mesa-dri      # headless EGL on Mesa llvmpipe
  libglew-dev libgl-dev                        # VTK::RenderingOpenGL2's CMake config needs GLEW
  xvfb xauth                                  # X for pvbatch and the GUI checks
  libopenmpi-dev openmpi-bin                  # ParaView's VTK links MPI
  python3-pytest python3-numpy
  python3-matplotlib                          # the benchmark's speed-against-error plots
  openfoam openfoam-examples                  # fixtures and bench datasets (polyDualMesh, laplacianFoam, snappyHexMesh)
)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# A user's up-to-date Debian 12 has libexpat1 2.5.0-1+deb12u2 or later (the
# CVE-2023-52425 fix, with which VTK 9.2 cannot read appended XML data on
# its own). Bring an older one up to date, so that this machine and its
# tests see what users see.
expat=$(dpkg-query -W -f='${Version}' libexpat1 2>/dev/null || true)
if [ -z "$expat" ] || dpkg --compare-versions "$expat" lt 2.5.0-1+deb12u2; then
  missing+=(libexpat1)
fi
if [ ${#missing[@]} -gt 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
