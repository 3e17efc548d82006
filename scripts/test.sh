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

# Reports of an earlier run must not be counted again.
rm -f "$here"/build/Testing/Python/junit-*.xml "$here"/build*/junit-ctest.xml
cmake -S "$here" -B "$here/build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DFACELINKED_REQUIRE_EGL=ON || exit 1
cmake --build "$here/build" || exit 1
cmake --install "$here/build" > /dev/null || exit 1

step "ctest (core, VTK, Python)" ctest --test-dir "$here/build" --output-on-failure -j "$jobs" \
  --output-junit "$here/build/junit-ctest.xml"
step "installed package imports in a clean environment" \
  bash -c 'cd /tmp && env -u PYTHONPATH -u LD_LIBRARY_PATH /usr/bin/python3 -c "
import facelinked, sys
from facelinked import vtkFaceLinkedGrid, vtkFaceLinkedRayTracer
assert \"dist-packages\" in facelinked.__file__, facelinked.__file__
print(\"imported\", facelinked.__file__)"'

step "installed ParaView plugin loads in pvpython" bash -c 'cd /tmp && env -u PYTHONPATH -u LD_LIBRARY_PATH \
  xvfb-run -a -n 160 -s "-noreset -screen 0 640x480x24" pvpython -c "
from paraview.simple import LoadPlugin
import glob
plugin = glob.glob(\"/usr/local/lib/paraview-*/plugins/FaceLinked/FaceLinked.so\")[0]
LoadPlugin(plugin, ns=globals())
assert \"FaceLinkedGrid\" in globals()
print(\"loaded\", plugin)"'

cmake -S "$here" -B "$here/build-sanitize" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFACELINKED_REQUIRE_EGL=ON \
  -DFACELINKED_SANITIZE=ON -DFACELINKED_WRAP_PYTHON=OFF -DFACELINKED_BUILD_PARAVIEW_PLUGIN=OFF > /dev/null || exit 1
cmake --build "$here/build-sanitize" > /dev/null || exit 1
step "ctest under ASan+UBSan (C++ tests)" env ASAN_OPTIONS=detect_leaks=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir "$here/build-sanitize" --output-on-failure -j "$jobs" \
  --output-junit "$here/build-sanitize/junit-ctest.xml"

# Individual test counts: the pytest cases (their JUnit reports) and the
# C++ test executables of both ctest runs (ctest's JUnit reports, without
# the python.* entries, which are the pytest files).
read -r n_pass n_fail < <(/usr/bin/python3 - "$here" <<'PY'
import glob, sys, xml.etree.ElementTree as ET
root = sys.argv[1]
ok = bad = 0
for f in glob.glob(root + "/build/Testing/Python/junit-*.xml"):
    for s in ET.parse(f).getroot().iter("testsuite"):
        n, e, fl, sk = (int(s.get(k, 0)) for k in ("tests", "errors", "failures", "skipped"))
        ok += n - e - fl - sk
        bad += e + fl
for f in (root + "/build/junit-ctest.xml", root + "/build-sanitize/junit-ctest.xml"):
    try:
        cases = ET.parse(f).getroot().iter("testcase")
    except (OSError, ET.ParseError):
        continue
    for c in cases:
        if c.get("name", "").startswith("python."):
            continue
        failed = c.get("status") == "fail" or c.find("failure") is not None
        bad += failed
        ok += not failed
print(ok, bad)
PY
)
echo
echo "steps: $passed passed, $failed failed"
echo "$n_pass passed, $((n_fail + failed)) failed"
[ "$failed" -eq 0 ]
