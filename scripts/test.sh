#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The test command of the README (and of .ci/run), for a fresh Debian 12 machine:
#   installs the packages, builds (Release), runs every test, then builds again with
#   AddressSanitizer + UndefinedBehaviorSanitizer and runs every test there, then runs every
#   libFuzzer harness for a short smoke run, then builds tessera with TESSERA_REPORT_3D=OFF to see
#   analyze warn that its report has no 3D view. Fails on the first failure.
# Environment: TESSERA_SKIP_SETUP=1 skips the apt-get step (the packages are already there),
#   TESSERA_FUZZ_SECONDS (all harnesses together, default 90), TESSERA_SKIP_SANITIZERS=1, TESSERA_SKIP_FUZZ=1,
#   TESSERA_SKIP_NO3D=1 (the build without the report's 3D view).
# The glTF validator (npm gltf-validator) is installed into build-node/ and required.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
if [ "${TESSERA_SKIP_SETUP:-0}" != 1 ]; then bash scripts/setup-debian.sh; fi
jobs="$(nproc)"
# The pinned npm packages (scripts/node-packages.txt) into build-node/: three.js, which the build
# embeds into report.html, the Khronos glTF validator for test_analyze, and the browser tests'
# scripts (three.js, X_ITE, puppeteer-core driving Debian's chromium: nothing downloads a
# browser). setup-debian.sh installed them already; this covers TESSERA_SKIP_SETUP=1. Their
# absence is a failure here, not a skip.
bash scripts/setup-node.sh
export TESSERA_REQUIRE_GLTF_VALIDATOR=1
# test_render and test_report draw the outputs in headless Chromium (Debian chromium + the npm modules above);
# their absence is a failure here, not a skip.
export TESSERA_REQUIRE_BROWSER=1
# test_blender_import imports scene.glb with Debian's blender (and python3-numpy); their absence is a
# failure here, not a skip.
export TESSERA_REQUIRE_BLENDER=1
echo "== release build and tests"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DTESSERA_TESTS=ON -DTESSERA_BENCH=ON >/dev/null
cmake --build build -j"$jobs"
(cd build && ctest --output-on-failure -j"$jobs")
if [ "${TESSERA_SKIP_SANITIZERS:-0}" != 1 ]; then
  echo "== AddressSanitizer + UndefinedBehaviorSanitizer build and tests"
  cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=Debug -DTESSERA_SANITIZE=address,undefined \
        -DTESSERA_TESTS=ON -DTESSERA_BENCH=OFF -DTESSERA_NATIVE=OFF >/dev/null
  cmake --build build-sanitize -j"$jobs"
  if ! (cd build-sanitize && ctest --output-on-failure -j"$jobs" --timeout 1800); then
    # LeakSanitizer's own tracer sometimes crashes at a process's exit (not a leak, not a test
    # failure; google/sanitizers#1353): tests that failed only so are run once more, and must pass
    if again="$(python3 scripts/lsan_tracer_failures.py build-sanitize)"; then
      echo "== LeakSanitizer's tracer crashed at exit in: $again; running those once more"
      (cd build-sanitize && ctest --output-on-failure --rerun-failed --timeout 1800)
    else
      exit 1
    fi
  fi
fi
if [ "${TESSERA_SKIP_FUZZ:-0}" != 1 ]; then
  # a short smoke run of every harness (docs/fuzzing.md) from fresh copies of the committed seeds:
  # a third of the time to the pipeline (one run is ~0.5 s), the rest split between the loaders
  total="${TESSERA_FUZZ_SECONDS:-90}"
  pipeline=$((total / 3)) loader=$(((total - total / 3) / 5))
  [ "$pipeline" -ge 5 ] || pipeline=5
  [ "$loader" -ge 2 ] || loader=2
  echo "== fuzz smoke run (libFuzzer, $total s: the five loaders $loader s each, the pipeline $pipeline s)"
  TESSERA_FUZZ_JOBS="$jobs" bash scripts/fuzz-long.sh --fresh -c build-fuzz/corpus-smoke fuzz_load_obj="$loader" \
    fuzz_load_ply="$loader" fuzz_load_stl="$loader" fuzz_load_off="$loader" fuzz_load_gltf="$loader" fuzz_pipeline="$pipeline" ||
    { echo "fuzz smoke run: a finding (build-fuzz/corpus-smoke/logs/, artifacts/)" >&2; exit 1; }
fi
if [ "${TESSERA_SKIP_NO3D:-0}" != 1 ]; then
  # The one build whose report lacks the 3D view is the one asked for: analyze says so on stderr
  # (even with --quiet), and the page says why.
  echo "== a build with TESSERA_REPORT_3D=OFF: analyze warns that report.html has no 3D view"
  cmake -S . -B build-no3d -DCMAKE_BUILD_TYPE=Release -DTESSERA_REPORT_3D=OFF -DTESSERA_TESTS=OFF \
        -DTESSERA_BENCH=OFF >/dev/null
  cmake --build build-no3d -j"$jobs" --target tessera
  rm -rf build-no3d/example
  ./build-no3d/tessera analyze data/example/scene.obj -o build-no3d/example --quiet 2>build-no3d/analyze.err
  grep -q 'build-no3d/example/report.html has no 3D view' build-no3d/analyze.err ||
    { echo "no warning on stderr:" >&2; cat build-no3d/analyze.err >&2; exit 1; }
  grep -q 'id="no-3d"' build-no3d/example/report.html || { echo "report.html lacks its no-3D note" >&2; exit 1; }
  if grep -q 'id="view-canvas"' build-no3d/example/report.html; then echo "report.html has a canvas" >&2; exit 1; fi
fi
echo "== all tests passed"
