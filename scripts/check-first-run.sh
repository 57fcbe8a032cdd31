#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The first run of a newcomer, checked (.ci/run runs it on a clean clone before the tests): the
# README's main command, `bash scripts/run-example.sh`, must give out/example/report.html its
# 3D view (three.js embedded, the viewer's canvas present) and must not warn that it lacks one.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
bash scripts/run-example.sh 2> >(tee "$log" >&2)
report=out/example/report.html
fail() { echo "check-first-run: $report: $*" >&2; exit 1; }
[ -s "$report" ] || fail "missing"
grep -q 'id="view-canvas"' "$report" || fail "no 3D view canvas ($(wc -c <"$report") bytes)"
grep -q 'Three.js Authors' "$report" || fail "three.js is not embedded"
grep -q 'id="no-3d"' "$report" && fail "says it has no 3D view"
if grep -q 'has no 3D view' "$log"; then fail "analyze warned: $(grep 'has no 3D view' "$log")"; fi
echo "check-first-run: $report has its 3D view ($(wc -c <"$report") bytes)"
