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
# Generating baselines turns every image comparison into a pass.
if [ -n "${FACELINKED_GENERATE_BASELINES:-}" ]; then
  echo "FACELINKED_GENERATE_BASELINES is set: the test suite does not run while baselines are written"
  exit 1
fi

# Reports of an earlier run must not be counted again.
rm -f "$here"/build/Testing/Python/junit-*.xml "$here"/build*/junit-ctest.xml
cmake -S "$here" -B "$here/build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DFACELINKED_REQUIRE_EGL=ON \
  -DFACELINKED_REQUIRE_TEST_TOOLS=ON || exit 1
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

# Counts of test cases, apart from the steps: the pytest cases (their JUnit
# reports) and the other ctest tests (C++ executables, GL, benchmark and
# ParaView checks) of the main run; a pytest file that crashed or timed out
# writes no report (or one without its failure) and counts as one failed
# case; ctest tests that did not run are skipped, not passed. The sanitizer
# rerun of the C++ tests is counted on its own line.
read -r n_pass n_fail n_skip s_pass s_fail s_skip < <(/usr/bin/python3 - "$here" <<'PY'
import os, sys, xml.etree.ElementTree as ET
root = sys.argv[1]


def ctest_cases(path):
    try:
        return list(ET.parse(path).getroot().iter("testcase"))
    except (OSError, ET.ParseError):
        return None


def status(case):
    s = case.get("status", "")
    if s in ("notrun", "disabled"):
        return "skip"
    return "fail" if s == "fail" or case.find("failure") is not None else "pass"


ok = bad = skip = 0
main = ctest_cases(root + "/build/junit-ctest.xml")
if main is None:
    bad += 1  # ctest wrote no report: nothing can be counted
for case in main or []:
    name, st = case.get("name", ""), status(case)
    if not name.startswith("python."):
        ok, bad, skip = ok + (st == "pass"), bad + (st == "fail"), skip + (st == "skip")
        continue
    report = root + "/build/Testing/Python/junit-" + name[len("python."):] + ".xml"
    reported_failures = 0
    if os.path.exists(report):
        try:
            for s in ET.parse(report).getroot().iter("testsuite"):
                n, e, fl, sk = (int(s.get(k, 0)) for k in ("tests", "errors", "failures", "skipped"))
                ok += n - e - fl - sk
                bad += e + fl
                skip += sk
                reported_failures += e + fl
        except ET.ParseError:
            pass
    if st == "fail" and reported_failures == 0:
        bad += 1  # the file crashed or timed out: its report is missing or silent
    elif st == "skip" and not os.path.exists(report):
        skip += 1
s_ok = s_bad = s_skip = 0
for case in ctest_cases(root + "/build-sanitize/junit-ctest.xml") or []:
    st = status(case)
    s_ok, s_bad, s_skip = s_ok + (st == "pass"), s_bad + (st == "fail"), s_skip + (st == "skip")
print(ok, bad, skip, s_ok, s_bad, s_skip)
PY
)
skipped() { [ "$1" -gt 0 ] && echo ", $1 skipped"; }
echo
echo "steps: $passed passed, $failed failed"
echo "tests: $n_pass passed, $n_fail failed$(skipped "$n_skip")"
echo "C++ tests under the sanitizers: $s_pass passed, $s_fail failed$(skipped "$s_skip")"
[ "$failed" -eq 0 ] && [ "$n_fail" -eq 0 ]
