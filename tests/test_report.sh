#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# report.html, run by ctest: a generated scene (tessera-gen scene, fresh seed
# each run, printed; TESSERA_TEST_SEED replays) with mirrored and re-meshed copies is analyzed,
# then tests/browser/report_check.js opens its report.html in headless Chromium and checks the
# page (no network, no console error, canvas drawn, colour switch, clicks select the tile its own
# ray hits, boxes and the large-scene rule). Static parts are checked here: one file, beside the
# others, with the charts, the tolerances and the command line, no external reference. Then
# tests/report_html_probe.c writes a report with patterns and a hierarchy of a generated
# hierarchical scene (and checks the argument errors), and the browser check runs on it too,
# against the probe's truth.json (pattern and level colourings, the panel's patterns and node).
# Then a closed room (tests/make_closed_scene.py), whose view must start cut, and the bundled
# example (a fixed case).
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
grep -q 'tile check tolerance' "$h" || fail "tolerances missing"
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

# patterns, hierarchy and the HAG's SVG (not fed by analyze yet) through the library, and the
# argument errors (tests/report_html_probe.c)
: "${REPORT_HTML_PROBE:?}"
"$TESSERA_GEN_BIN" scene "$w/h.ply" --hierarchy --levels 2 --chairs "$((2 + seed % 3))" --triangles 4000 --near-miss 0 \
  --seed "$seed" --quiet
mkdir -p "$w/probe"
"$REPORT_HTML_PROBE" "$w/h.ply" "$w/probe" || fail "report_html_probe"
grep -q 'id="hag-probe"' "$w/probe/report.html" || fail "the HAG's SVG is not in the page"
# a build without three.min.js: the page says so and keeps everything but the 3D view
: "${REPORT_HTML_PROBE_NO3D:?}"
mkdir -p "$w/probe_no3d"
"$REPORT_HTML_PROBE_NO3D" "$w/h.ply" "$w/probe_no3d" >/dev/null || fail "report_html_probe_no3d"
n3="$w/probe_no3d/report.html"
grep -q 'id="no-3d"' "$n3" || fail "no-3D report does not say it has no 3D view"
grep -q '<script' "$n3" && fail "no-3D report still holds a script"
grep -q 'id="chart-timings"' "$n3" && grep -q 'id="hag-probe"' "$n3" || fail "no-3D report lost its charts or SVG"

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
NODE_PATH="$modules" TESSERA_CHROMIUM="$chromium" timeout 600 node "$TESSERA_SOURCE_DIR/tests/browser/report_check.js" "$w/probe" "$artefacts/probe" \
  || fail "browser check of the patterns and hierarchy (screenshots in $artefacts/probe)"
# the probe scene of a seed CI met (1857385780: a tile shaded dark under the mirrored colouring)
fixed=1857385780
"$TESSERA_GEN_BIN" scene "$w/hf.ply" --hierarchy --levels 2 --chairs "$((2 + fixed % 3))" --triangles 4000 --near-miss 0 \
  --seed "$fixed" --quiet
mkdir -p "$w/probe_fixed"
"$REPORT_HTML_PROBE" "$w/hf.ply" "$w/probe_fixed" >/dev/null || fail "report_html_probe (seed $fixed)"
NODE_PATH="$modules" TESSERA_CHROMIUM="$chromium" timeout 600 node "$TESSERA_SOURCE_DIR/tests/browser/report_check.js" "$w/probe_fixed" \
  "$artefacts/probe_fixed" || fail "browser check of the probe scene of seed $fixed (screenshots in $artefacts/probe_fixed)"
# a closed room (tests/make_closed_scene.py): the view starts cut and shows the tables inside
python3 "$TESSERA_SOURCE_DIR/tests/make_closed_scene.py" "$w/room.obj" "$seed"
"$TESSERA_BIN" analyze "$w/room.obj" -o "$w/room" --quiet 2>"$w/stderr" || fail "analyze (room): $(cat "$w/stderr")"
NODE_PATH="$modules" TESSERA_CHROMIUM="$chromium" timeout 600 node "$TESSERA_SOURCE_DIR/tests/browser/report_check.js" "$w/room" \
  "$artefacts/room" closed || fail "browser check of the closed room (screenshots in $artefacts/room)"
# the bundled example, a fixed case: one of its click targets lay under the view's note, which
# took the click (the selection stayed on the tile before)
"$TESSERA_BIN" analyze "$TESSERA_SOURCE_DIR/data/example/scene.obj" -o "$w/example" --quiet 2>"$w/stderr" ||
  fail "analyze (example): $(cat "$w/stderr")"
NODE_PATH="$modules" TESSERA_CHROMIUM="$chromium" timeout 600 node "$TESSERA_SOURCE_DIR/tests/browser/report_check.js" "$w/example" \
  "$artefacts/example" || fail "browser check of the bundled example (screenshots in $artefacts/example)"
echo "test_report: ok"
