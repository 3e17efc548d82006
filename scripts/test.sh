#!/usr/bin/env bash
# The README's second command: the whole test suite on a fresh Debian 12
# machine. Installs the dependencies, builds and installs FaceLinked, runs
# ctest (C++ core and VTK tests, pytest), checks that the installed package
# imports in a clean environment, and runs the C++ tests again under
# AddressSanitizer and UndefinedBehaviorSanitizer.
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
jobs="$(nproc)"
passed=0
failed=0
step() { # name, command...
  local name="$1"; shift
  echo "=== $name"
  if "$@"; then passed=$((passed + 1)); echo "--- $name: ok"
  else failed=$((failed + 1)); echo "--- $name: FAILED"; fi
}

bash "$here/scripts/install-deps.sh" || { echo "dependency installation failed"; exit 1; }

cmake -S "$here" -B "$here/build" -G Ninja -DCMAKE_BUILD_TYPE=Release || exit 1
cmake --build "$here/build" || exit 1
cmake --install "$here/build" > /dev/null || exit 1

step "ctest (core, VTK, Python)" ctest --test-dir "$here/build" --output-on-failure -j "$jobs"
step "installed package imports in a clean environment" \
  bash -c 'cd /tmp && env -u PYTHONPATH -u LD_LIBRARY_PATH /usr/bin/python3 -c "
import facelinked, sys
from facelinked import vtkFaceLinkedGrid, vtkFaceLinkedRayTracer
assert \"dist-packages\" in facelinked.__file__, facelinked.__file__
print(\"imported\", facelinked.__file__)"'

cmake -S "$here" -B "$here/build-sanitize" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DFACELINKED_SANITIZE=ON -DFACELINKED_WRAP_PYTHON=OFF > /dev/null || exit 1
cmake --build "$here/build-sanitize" > /dev/null || exit 1
step "ctest under ASan+UBSan (C++ tests)" env ASAN_OPTIONS=detect_leaks=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir "$here/build-sanitize" --output-on-failure -j "$jobs"

echo
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
