#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The scene stages at scale (the local symmetries and the patterns): `tessera local-symmetries` and `tessera patterns`
# on generated hierarchical scenes (tessera-gen scene --hierarchy --triangles N --seed 11) and on
# the shared Conference room when ../shared/data has it, with the reference mapping (default)
# and the thesis's all-pairs mapping (§8.3.5) side by side in one run, up to ALLPAIRS_MAX
# triangles for all-pairs. Each run under `timeout $TIMEOUT` and `ulimit -v $VMEM_KB`.
# Prints one markdown row per run; the patterns rows also say whether the closed patterns equal
# the generator's ground truth (tests/check_patterns.py).
# Usage: bench/bench_local_symmetries.sh BUILD_DIR WORK_DIR [N ...]
#        (default N: 10000 30000 100000 1000000 10000000; CONFERENCE=0 skips the Conference room)
set -u
B="${1:?build dir}"
W="${2:?work dir}"
shift 2
sizes="${*:-10000 30000 100000 1000000 10000000}"
ALLPAIRS_MAX="${ALLPAIRS_MAX:-100000}"
TIMEOUT="${TIMEOUT:-400}"
VMEM_KB="${VMEM_KB:-7000000}"
here="$(cd "$(dirname "$0")/.." && pwd)"
T="$B/tessera"
G="$B/bench/gen/tessera-gen"
mkdir -p "$W"
echo "bench_local_symmetries: $(date -u '+%Y-%m-%d %H:%M:%S UTC'), load average $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
echo
echo "| scene | triangles | tiles | command | mapping | components / classes | mappings basic → computed | Γ points | local symmetries | frequent / closed (truth) | graph s | mapping + mean shift s | patterns s | stage s | total s | peak GB |"
echo "|---|---:|---:|---|---|---|---|---:|---:|---|---:|---:|---:|---:|---:|---:|"

run() { # name file truth command mapping [extra options]
  local name="$1" in="$2" truth="$3" cmd="$4" mapping="$5"
  shift 5
  local out="$W/$name.$cmd.$mapping.json" tm="$W/$name.$cmd.$mapping.time"
  rm -f "$out"
  (ulimit -v "$VMEM_KB"; /usr/bin/time -f "%e %M" -o "$tm" timeout "$TIMEOUT" "$T" "$cmd" "$in" --json "$out" \
    --mapping "$mapping" --quiet "$@") >/dev/null 2>"$W/$name.$cmd.$mapping.err"
  local rc=$?
  if [ ! -s "$out" ]; then
    echo "| $name | | | $cmd | $mapping | | | | | | | | | | did not finish (exit $rc, limit ${TIMEOUT} s / $((VMEM_KB / 1000000)) GB): $(tail -c 150 "$W/$name.$cmd.$mapping.err" | tr '\n|' '  ') | |"
    return
  fi
  local verdict="–"
  if [ "$cmd" = patterns ] && [ -n "$truth" ]; then
    if python3 "$here/tests/check_patterns.py" "$out" "$truth" >"$W/$name.check" 2>&1; then verdict="= truth"; else verdict="≠ truth"; fi
  fi
  python3 - "$out" "$tm" "$name" "$cmd" "$mapping" "$verdict" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
wall, kb = open(sys.argv[2]).read().split()[-2:]
name, cmd, mapping, verdict = sys.argv[3:7]
t = d["timing_s"]
if cmd == "local-symmetries":
    g, m, rm = d["graph"], d["mappings"], d.get("reference_mapping", {})
    comps = "%d / %s" % (g["components"], rm.get("component_classes", "–"))
    maps = "%d → %d" % (m["basic"], m["reduced"])
    points = m["proper_points"] + m["improper_points"]
    nls = len(d["local_symmetries"])
    fc = "–"
    graph = t["graph"]
    ms = t["labels"] + t.get("component_classes", 0) + t["points"] + t["meanshift"] + t.get("merge", 0) + t["join"]
    pat = 0
    tiles = g["tiles"]
else:
    comps, maps, points = "", "", ""
    nls = d["counts"]["local_symmetries"]
    fc = "%d / %d (%s)" % (d["counts"]["frequent"], d["counts"]["closed"], verdict)
    graph = t["graph"]
    ms = t["local_symmetries"]
    pat = t["patterns"]
    tiles = d["tiles"]
stage = graph + ms + pat
print("| %s | %d | %d | %s | %s | %s | %s | %s | %d | %s | %.2f | %.2f | %.2f | %.2f | %s | %.2f |" %
      (name, d["triangles"], tiles, cmd, mapping, comps, maps, points, nls, fc, graph, ms, pat, stage, wall,
       int(kb) / 1e6))
PY
}

for n in $sizes; do
  f="$W/h$n.ply"
  [ -s "$f" ] || "$G" scene "$f" --hierarchy --triangles "$n" --seed 11 --quiet || { echo "tessera-gen failed for $n"; exit 1; }
  for cmd in local-symmetries patterns; do
    run "h$n" "$f" "$W/h$n.hierarchy.json" "$cmd" reference
    [ "$n" -le "$ALLPAIRS_MAX" ] && run "h$n" "$f" "$W/h$n.hierarchy.json" "$cmd" all-pairs
  done
done
conf="$here/../shared/data/scenes/conference.obj.xz"
[ -f "$conf" ] || conf="/work/shared/data/scenes/conference.obj.xz"
if [ "${CONFERENCE:-1}" = 1 ] && [ -f "$conf" ]; then
  [ -s "$W/conference.obj" ] || xz -dc "$conf" >"$W/conference.obj"
  for cmd in local-symmetries patterns; do
    run conference "$W/conference.obj" "" "$cmd" reference
    run conference "$W/conference.obj" "" "$cmd" all-pairs
  done
fi
echo
echo "bench_local_symmetries: done $(date -u '+%Y-%m-%d %H:%M:%S UTC'), load average $(cut -d' ' -f1-3 /proc/loadavg)"
