#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# report.html (issue 13, point 1), run by ctest: a generated scene (tessera-gen scene, fresh seed
# each run, printed; TESSERA_TEST_SEED replays) with mirrored and re-meshed copies is analyzed,
# then tests/browser/report_check.js opens its report.html in headless Chromium and checks the
# page (no network, no console error, canvas drawn, colour switch, clicks select the tile its own
# ray hits, boxes and the large-scene rule). Static parts are checked here: one file, beside the
# others, with the charts, the tolerances and the command line, no external reference.
# Skips (77) without chromium or node modules unless TESSERA_REQUIRE_BROWSER=1.
set -euo pipefail
: "${TESSERA_BIN:?}" "${TESSERA_GEN_BIN:?}" "${TESSERA_SOURCE_DIR:?}"
seed="${TESSERA_TEST_SEED:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}"
echo "test_report: seed $seed (TESSERA_TEST_SEED=$seed replays)"
trap 'echo "test_report: FAILED at line $LINENO (seed $seed)"' ERR
fail() { echo "test_report: FAIL: $*"; echo "test_report: seed $seed"; exit 1; }
w="$PWD/report_work"
artefacts="$PWD/artefacts/report"
rm -rf "$w" && mkdir -p "$w" "$artefacts"

"$TESSERA_GEN_BIN" scene "$w/s.ply" --triangles 6000 --shapes 5 --mirrored 0.4 --remeshed 0.15 --seed "$seed" --quiet
"$TESSERA_BIN" analyze "$w/s.ply" -o "$w/out" --quiet 2>"$w/stderr" || fail "analyze: $(cat "$w/stderr")"
h="$w/out/report.html"
[ -s "$h" ] || fail "no report.html beside report.json"
ls -A "$w/out" | grep -q '^\.tessera-tmp' && fail "temporary directory left in the output"
grep -q 'id="chart-timings"' "$h" || fail "no timing chart"
grep -q 'id="chart-compression"' "$h" || fail "no compression chart"
grep -q "tessera analyze $w/s.ply -o $w/out --quiet" "$h" || fail "command line missing"
grep -q 'check bound' "$h" || fail "tolerances missing"
# self-contained: nothing loaded from elsewhere (three.js minified code mentions URLs only in strings)
if grep -Eo '<(script|link|img|iframe)[^>]*(src|href)=' "$h" | grep -q .; then fail "external reference in report.html"; fi
# the timing chart has one bar per stage of report.json's timing_s (total excepted)
bars=$(sed -n '/id="chart-timings"/,/<\/svg>/p' "$h" | grep -o '<rect' | wc -l)
stages=$(python3 -c "import json,sys; print(len([k for k in json.load(open(sys.argv[1]))['timing_s'] if k != 'total']))" "$w/out/report.json")
[ "$bars" -eq "$stages" ] || fail "timing chart has $bars bars for $stages stages"

# a failed run leaves no report.html (nor anything else)
printf 'not a mesh\n' >"$w/bad.obj"
if "$TESSERA_BIN" analyze "$w/bad.obj" -o "$w/bad" --quiet 2>/dev/null; then fail "bad input accepted"; fi
[ ! -e "$w/bad/report.html" ] || fail "report.html written for a bad input"

if ! grep -q 'id="tessera-data"' "$h"; then
  [ "${TESSERA_REQUIRE_BROWSER:-0}" = 1 ] && fail "this build has no three.js (report without its 3D view)"
  echo "test_report: this build embeds no three.js; the browser part skipped"
  exit 77
fi
chromium="${TESSERA_CHROMIUM:-/usr/bin/chromium}"
modules="${TESSERA_NODE_MODULES:-}"
if ! command -v node >/dev/null || [ ! -x "$chromium" ] || [ ! -d "$modules/puppeteer-core" ]; then
  [ "${TESSERA_REQUIRE_BROWSER:-0}" = 1 ] && fail "node, $chromium or $modules/puppeteer-core missing"
  echo "test_report: node, chromium or puppeteer-core missing; the browser part skipped"
  exit 77
fi
export HOME="$w/home" && mkdir -p "$HOME" # chromium's profile and crash dumps stay in the build tree
NODE_PATH="$modules" TESSERA_CHROMIUM="$chromium" timeout 600 node "$TESSERA_SOURCE_DIR/tests/browser/report_check.js" "$w/out" "$artefacts" \
  || fail "browser check (screenshots in $artefacts)"
echo "test_report: ok"
