#!/usr/bin/env bash
# Does the suite catch a broken mapper? Builds the committed tree four times,
# each with one deliberate fault in the GPU mapper (issue 14's list), runs
# the tests that render through the mapper, and reports which failed. A
# mutant that no test fails is a hole in the suite: the script then exits 1.
#
#   bash scripts/mutants.sh [WORKDIR] [ctest -R regex]
#
# WORKDIR (default /tmp/facelinked-mutants) holds a git worktree of HEAD and
# its build; the repository's own build/ is not touched. The faults:
#   opacity     the mapper's transfer function's opacity nodes times 1.1
#   plane       one planar boundary face's plane moved by 1 % of its size
#               along its normal in the GPU records (PackForGPU)
#   termination the shaders stop compositing at opacity 0.9, not 0.999
#   channels    the shader writes its colour as blue, green, red
# Takes about 6 minutes per mutant on 2 cores (after a first build of 3).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
work="${1:-/tmp/facelinked-mutants}"
tests="${2:-python.test_gpu|gl.xvfb_mapper|bench.quick}"
tree="$work/src"
build="$work/build"

mkdir -p "$work"
if [ ! -d "$tree/.git" ] && [ ! -f "$tree/.git" ]; then
  git -C "$here" worktree add --detach "$tree" HEAD > /dev/null
fi
git -C "$tree" checkout --detach -q "$(git -C "$here" rev-parse HEAD)"

# Each fault as a Python edit that must match exactly once (so that a
# change of the source makes the script fail instead of testing nothing).
mutate() { # name
  /usr/bin/python3 - "$tree" "$1" << 'EOF'
import sys
tree, name = sys.argv[1], sys.argv[2]
edits = {
    "opacity": ("Rendering/vtkFaceLinkedVolumeMapper.cxx",
                "  // The active scalars decide what the geometry carries (see PackForGPU).\n",
                "  for (double& y : optics.Function.OpacityY)\n  {\n    y = std::min(1.0, 1.1 * y);\n  }\n"
                "  // The active scalars decide what the geometry carries (see PackForGPU).\n"),
    "plane": ("Module/FaceLinkedGPULayout.cxx",
              "    const glm::dvec4 p = (s.Flags[f] & Fanned)",
              "    glm::dvec4 p = (s.Flags[f] & Fanned)",
              "    out.Planes[f] = { static_cast<float>(p.x),",
              "    static bool moved = false;\n"
              "    if (!moved && s.BackLink[f] == NoFace && !(s.Flags[f] & Fanned))\n"
              "    {\n"
              "      moved = true;\n"
              "      double size = 0.0;\n"
              "      const glm::dvec3 a = tracer.LocalPoint(s.VertexIds[s.VertexOffsets[f]]);\n"
              "      for (std::int64_t k = s.VertexOffsets[f]; k < s.VertexOffsets[f + 1]; ++k)\n"
              "      {\n"
              "        size = std::max(size, glm::length(tracer.LocalPoint(s.VertexIds[k]) - a));\n"
              "      }\n"
              "      p.w += 0.01 * size;\n"
              "    }\n"
              "    out.Planes[f] = { static_cast<float>(p.x),"),
    "termination": ("Module/FaceLinkedConstants.cxx",
                    'f("TERMINATION_ALPHA", TerminationAlpha);',
                    'f("TERMINATION_ALPHA", 0.9);'),
    "channels": ("Rendering/shaders/vtkFaceLinkedVolumeMapperFS.glsl",
                 "complete && !overBudget ? acc :",
                 "complete && !overBudget ? acc.bgra :"),
}
path, *pairs = edits[name]
full = f"{tree}/{path}"
text = open(full).read()
for old, new in zip(pairs[::2], pairs[1::2]):
    if text.count(old) != 1:
        sys.exit(f"mutant {name}: {path} no longer has the line to change exactly once")
    text = text.replace(old, new)
open(full, "w").write(text)
print(f"mutant {name}: {path} changed")
EOF
}

cmake -S "$tree" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DFACELINKED_REQUIRE_EGL=ON \
  -DFACELINKED_BUILD_PARAVIEW_PLUGIN=OFF > "$work/cmake.log"
holes=0
report=()
for m in opacity plane termination channels; do
  git -C "$tree" checkout -q -- .
  mutate "$m"
  cmake --build "$build" > "$work/build-$m.log" 2>&1 || { echo "mutant $m: build failed ($work/build-$m.log)"; exit 1; }
  log="$work/ctest-$m.log"
  if ctest --test-dir "$build" -R "$tests" --output-on-failure -j 1 > "$log" 2>&1; then
    report+=("$m: NOT caught (every test passed)")
    holes=$((holes + 1))
  else
    failing=$(grep -E '^\s+[0-9]+ - ' "$log" | sed -E 's/^\s+[0-9]+ - //; s/ \(.*//' | paste -sd, -)
    report+=("$m: caught by $failing (failing pytest cases: $(grep -oE 'FAILED [^ ]+' "$log" | sort -u | wc -l))")
  fi
done
git -C "$tree" checkout -q -- .
printf '%s\n' "${report[@]}"
[ "$holes" -eq 0 ]
