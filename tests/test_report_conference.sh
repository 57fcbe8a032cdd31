#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# report.html of a real closed scene, run by ctest: the shared Conference room (331 k triangles,
# 2449 tiles) opens as a closed box from outside. Its report must start cut above the contents,
# the tile picked at the canvas centre must not be a wall (floor, ceiling, wall: spans half the
# room along two axes), and the same ray without the cut must meet one
# (tests/browser/report_check.js ... closed, which also runs every other check of the page).
# Skips (77) when ../shared/data/scenes/conference.obj.xz is absent, in builds other than Release, or without chromium or the
# node modules unless TESSERA_REQUIRE_BROWSER=1.
set -euo pipefail
: "${TESSERA_BIN:?}" "${TESSERA_SOURCE_DIR:?}"
src="${TESSERA_SHARED_DATA:-/nonexistent}/scenes/conference.obj.xz"
if [ ! -f "$src" ]; then
  echo "test_report_conference: $src absent; skipped"
  exit 77
fi
if [ "${TESSERA_BUILD_TYPE:-}" != Release ]; then
  # the same page code runs under the sanitizers on the generated scenes of test_report
  echo "test_report_conference: checked in the Release build only (this is '${TESSERA_BUILD_TYPE:-}'); skipped"
  exit 77
fi
fail() { echo "test_report_conference: FAIL: $*"; exit 1; }
w="$PWD/report_conference_work"
artefacts="$PWD/artefacts/report_conference"
rm -rf "$w" && mkdir -p "$w" "$artefacts"
cache="${TESSERA_SHARED_CACHE:-$w}"
mkdir -p "$cache"
obj="$cache/conference.obj"
[ -s "$obj" ] || { xz -dc "$src" >"$obj.tmp" && mv "$obj.tmp" "$obj"; }
"$TESSERA_BIN" analyze "$obj" -o "$w/out" --quiet 2>"$w/stderr" || fail "analyze: $(cat "$w/stderr")"
grep -q 'id="tessera-data"' "$w/out/report.html" || fail "the report has no 3D view"
chromium="${TESSERA_CHROMIUM:-/usr/bin/chromium}"
modules="${TESSERA_NODE_MODULES:-}"
if ! command -v node >/dev/null || [ ! -x "$chromium" ] || [ ! -d "$modules/puppeteer-core" ]; then
  [ "${TESSERA_REQUIRE_BROWSER:-0}" = 1 ] && fail "node, $chromium or $modules/puppeteer-core missing"
  echo "test_report_conference: node, chromium or puppeteer-core missing; skipped"
  exit 77
fi
export HOME="$w/home" && mkdir -p "$HOME"
NODE_PATH="$modules" TESSERA_CHROMIUM="$chromium" timeout 800 node "$TESSERA_SOURCE_DIR/tests/browser/report_check.js" "$w/out" \
  "$artefacts" closed || fail "browser check (screenshots in $artefacts)"
rm -rf "$w/out"
echo "test_report_conference: ok"
