#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The test command of the README (and of .ci/run), for a fresh Debian 12 machine:
#   installs the packages, builds (Release), runs every test, then builds again with
#   AddressSanitizer + UndefinedBehaviorSanitizer and runs every test there, then runs the
#   loader fuzzer for a short smoke run. Fails on the first failure.
# Environment: TESSERA_SKIP_SETUP=1 skips the apt-get step (the packages are already there),
#   TESSERA_FUZZ_SECONDS (default 30), TESSERA_SKIP_SANITIZERS=1, TESSERA_SKIP_FUZZ=1.
# The glTF validator (npm gltf-validator) is installed into build-node/ and required.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
if [ "${TESSERA_SKIP_SETUP:-0}" != 1 ]; then bash scripts/setup-debian.sh; fi
jobs="$(nproc)"
# The Khronos glTF validator for test_analyze, from the npm registry (pinned); its absence is a
# failure here, not a skip.
# The browser tests' scripts (three.js, X_ITE, puppeteer-core driving Debian's chromium: nothing
# downloads a browser) come from the same place, pinned.
NODE_PACKAGES="gltf-validator@2.0.0-dev.3.10 three@0.149.0 x_ite@11.6.6 puppeteer-core@22.15.0"
need_npm=0
for p in gltf-validator three x_ite puppeteer-core; do
  [ -f "build-node/node_modules/$p/package.json" ] || need_npm=1
done
if [ "$need_npm" = 1 ]; then
  echo "== npm install $NODE_PACKAGES"
  mkdir -p build-node
  # shellcheck disable=SC2086
  PUPPETEER_SKIP_DOWNLOAD=1 npm install --prefix build-node --no-audit --no-fund --silent $NODE_PACKAGES
fi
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
  (cd build-sanitize && ctest --output-on-failure -j"$jobs" --timeout 1800)
fi
if [ "${TESSERA_SKIP_FUZZ:-0}" != 1 ]; then
  echo "== fuzz smoke run (libFuzzer, ${TESSERA_FUZZ_SECONDS:-30} s)"
  CC=clang cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=Debug -DTESSERA_FUZZ=ON -DTESSERA_TESTS=OFF -DTESSERA_BENCH=OFF >/dev/null
  cmake --build build-fuzz -j"$jobs" --target fuzz_load
  rm -rf build-fuzz/corpus && mkdir -p build-fuzz/corpus
  bash tests/fuzz/make_corpus.sh build-fuzz/corpus
  (cd build-fuzz && ./tests/fuzz/fuzz_load -max_total_time="${TESSERA_FUZZ_SECONDS:-30}" -rss_limit_mb=4096 corpus)
fi
echo "== all tests passed"
