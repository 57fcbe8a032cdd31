#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Result files of two tessera binaries, compared byte for byte apart from clocks: the guard for
# changes that must not change behaviour (refactors). Runs analyze (mesh and surface mode, and
# with a neighbour distance that joins parts), local-symmetries, patterns (both methods),
# hierarchy and symmetry on the bundled example, generated scenes and, when ../shared is
# present, the Conference room; then diffs every file of every run.
#
#   bench/compare_outputs.sh OLD_TESSERA NEW_TESSERA [WORKDIR]
#
# TESSERA_COMPARE_QUICK=1 leaves the Conference room out; TESSERA_COMPARE_ONLY=1 compares the runs
# already in WORKDIR without running again. TESSERA_GEN names tessera-gen (default build/bench/gen/tessera-gen). Clocks are the JSON keys
# timing_s, seconds, *_s and peak_memory_bytes, wherever they sit (report.html embeds
# report.json), and report.html's stage-timings chart; every other byte must agree. Exit 0 when all agree, 1 with the differing files.
set -euo pipefail
OLD="$1"; NEW="$2"; W="${3:-$(mktemp -d)}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
GEN="${TESSERA_GEN:-$ROOT/build/bench/gen/tessera-gen}"
mkdir -p "$W/in"
[ -f "$W/in/h.ply" ] || "$GEN" scene "$W/in/h.ply" --hierarchy --triangles 60000 --seed 7 --quiet >/dev/null
[ -f "$W/in/s.ply" ] || "$GEN" scene "$W/in/s.ply" --triangles 40000 --seed 3 --soup --quiet >/dev/null
[ -f "$W/in/f.obj" ] || "$GEN" scene "$W/in/f.obj" --hierarchy --furniture --quiet >/dev/null
[ -f "$W/in/t.ply" ] || "$GEN" shape tube "$W/in/t.ply" --segments 40 >/dev/null
inputs=("$ROOT/data/example/scene.obj" "$W/in/h.ply" "$W/in/s.ply" "$W/in/f.obj" "$W/in/t.ply")
XZ="$ROOT/../shared/data/scenes/conference.obj.xz"
if [ -f "$XZ" ] && [ -z "${TESSERA_COMPARE_QUICK:-}" ]; then [ -f "$W/in/conference.obj" ] || xz -dc "$XZ" > "$W/in/conference.obj"; inputs+=("$W/in/conference.obj"); fi

run_all() { # binary tag
  local T="$1" tag="$2" i=0
  for f in "${inputs[@]}"; do
    i=$((i + 1)); local o="$W/$tag/$i"
    mkdir -p "$o"
    "$T" analyze "$f" -o "$o/mesh" --quiet
    "$T" analyze "$f" -o "$o/surface" --quiet --match surface
    case "$f" in *f.obj) "$T" analyze "$f" -o "$o/joined" --quiet --neighbour-distance 0.0068 ;; esac
    "$T" local-symmetries "$f" --json "$o/ls.json" >/dev/null
    "$T" patterns "$f" --json "$o/pat_sym.json" >/dev/null
    case "$f" in */h.ply) ;; *) "$T" patterns "$f" --json "$o/pat_agg.json" --method agglomerative --sigma 4 --time-limit 120 >/dev/null ;; esac
    "$T" hierarchy "$f" --json "$o/hier.json" --dot "$o/hier.dot" >/dev/null
    "$T" symmetry "$f" --json "$o/sym.json" --per-tile >/dev/null
  done
}
[ -d "$W/old" ] || run_all "$OLD" old
[ -n "${TESSERA_COMPARE_ONLY:-}" ] || { rm -rf "$W/new"; run_all "$NEW" new; }
python3 - "$W/old" "$W/new" <<'PY'
import os, re, sys
old, new = sys.argv[1:3]
clock = re.compile(rb'("(?:timing_s|seconds|peak_memory_bytes|[a-z_]*_s)"\s*:\s*)(\{[^{}]*\}|[-0-9.eE+]+)')
timing_chart = re.compile(rb'label="stage timings">.*?</svg>', re.S)
bad = 0
for d, _, fs in os.walk(old):
    for f in sorted(fs):
        a = os.path.join(d, f); b = os.path.join(new, os.path.relpath(a, old))
        if not os.path.exists(b):
            print("missing in new:", os.path.relpath(a, old)); bad += 1; continue
        x, y = open(a, "rb").read(), open(b, "rb").read()
        if f.endswith(".html"): # the stage-timings chart draws the clocks; the command line names the run's folder
            x, y = (timing_chart.sub(b"", v) for v in (x.replace(old.encode(), new.encode()), y))
        if x != y and clock.sub(rb"\1 0", x) != clock.sub(rb"\1 0", y):
            print("differs:", os.path.relpath(a, old)); bad += 1
print("compare_outputs: %d differing file(s)" % bad)
sys.exit(1 if bad else 0)
PY
