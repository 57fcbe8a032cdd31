#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The agglomerative baseline (thesis §8.2, Fig. 8.9) next to the symmetry method, side by side:
# `tessera patterns IN --sigma S --method M --time-limit L` on a family of generated scenes where
# σ prunes the lattice (tables with two chairs: T whole objects and N near-miss objects (N/2 per
# moved chair), each holding the table with one intact chair: a table with one chair occurs T + N times, with both
# T times, a near-miss object N/2 times), on h1000 and optionally on other scenes. Prints one markdown row per run: scene,
# tiles, σ, method, frequent, closed, pattern stage s, total s (or where the budget stopped it).
# usage: bench/bench_agglomerative.sh BUILD_DIR WORK_DIR [SIGMAS] [LIMIT_S] [EXTRA_SCENE...]
set -u
B="${1:?build dir}"; W="${2:?work dir}"; SIGMAS="${3:-2 4 5 8 10 20}"; LIMIT="${4:-60}"; shift 4 2>/dev/null || shift $#
T="$B/tessera"; G="$B/bench/gen/tessera-gen"
mkdir -p "$W"
scenes=()
gen() { "$G" scene "$W/$1.ply" --hierarchy --quiet "${@:2}" && scenes+=("$W/$1.ply"); }
# the family: T objects and N near-miss objects (--top, --near-miss; seeds vary the placements,
# mirrors, re-meshing), next to C standalone chairs (a chairs-only scene, 7 tiles each, 25 units
# away along x): 300-600 tiles, chairs x (2 T + 2 N + C)
here="$(cd "$(dirname "$0")" && pwd)"
fam() { # name T N C seed
  "$G" scene "$W/$1.a.ply" --hierarchy --quiet --obj --levels 2 --chairs 2 --top "$2" --near-miss "$3" --triangles 1000 \
    --seed "$5" --mirrored-groups 0.3 --remeshed 0.1 &&
    "$G" scene "$W/$1.b.ply" --hierarchy --quiet --obj --levels 1 --top "$4" --near-miss 0 --triangles 1000 \
      --seed "$(($5 + 100))" --mirrored-groups 0.3 --remeshed 0.1 &&
    python3 "$here/merge_obj.py" "$W/$1.obj" "$W/$1.a.obj" 0 "$W/$1.b.obj" 25 && scenes+=("$W/$1.obj")
}
fam fam_t2_n6_c30 2 6 30 11
fam fam_t3_n6_c40 3 6 40 12
fam fam_t3_n4_c60 3 4 60 13
gen h1000 --seed 1 --triangles 1000
scenes+=("$@")
echo "| scene | tiles | σ | method | frequent | closed | pattern stage s | total s |"
echo "|---|---|---|---|---|---|---|---|"
for f in "${scenes[@]}"; do
  name="$(basename "${f%.*}")"
  for s in $SIGMAS; do
    for m in symmetry agglomerative; do
      out="$W/$name.$s.$m.json"
      rm -f "$out"
      t0=$(date +%s.%N)
      if "$T" patterns "$f" --json "$out" --sigma "$s" --method "$m" --time-limit "$LIMIT" --quiet 2>"$W/err"; then
        python3 - "$out" "$name" "$s" "$m" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
c, t = d["counts"], d["timing_s"]
print(f"| {sys.argv[2]} | {d['tiles']} | {sys.argv[3]} | {sys.argv[4]} | {c['frequent']} | {c['closed']} | "
      f"{t['patterns']:.3f} | {t['total']:.2f} |")
PY
      else
        t1=$(date +%s.%N)
        echo "| $name | | $s | $m | $(sed -n "s/.*after \([0-9]*\) frequent patterns (\([0-9]*\) evaluated).*/stopped at the ${LIMIT} s budget: \1 frequent (\2 evaluated)/p" "$W/err" | head -1) | | | $(python3 -c "print(f'{$t1-$t0:.1f}')") |"
      fi
    done
  done
done
