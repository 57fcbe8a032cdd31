#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Scenes made of parts with large symmetry groups, side by side for two binaries: the furniture
# scene of `tessera-gen scene --hierarchy --furniture` (rows of pinwheel table groups, the last
# row mirrored, legs 40-sided chiral tubes of group D40h, boxes of 3 x 3 cells a face, a soup
# after a random rigid motion, 6 significant digits) at 3 x 4 groups (88 k triangles), 6 x 8
# (354 k) and larger, `tessera analyze` at the default options and with a neighbour distance of
# 0.1 absolute (which joins a row's parts into one component). One markdown row per run: scene,
# triangles, options, binary, exit code, wall s, the stage clocks of report.json (isometries,
# local symmetries, patterns, hierarchy), classes, hierarchy references, left-out classes.
# usage: bench/bench_large_groups.sh WORK_DIR GEN NEW_TESSERA [OLD_TESSERA] [SIZES]
#   SIZES: "rows x cols" pairs, default "3x4 6x8"; OLD runs are skipped above OLD_MAX_TRIANGLES
#   (default 400000: the old isometry stage is quadratic in the legs).
set -u
W="${1:?work dir}"; G="${2:?tessera-gen}"; NEW="${3:?new tessera}"; OLD="${4:-}"; SIZES="${5:-3x4 6x8}"
OLD_MAX="${OLD_MAX_TRIANGLES:-400000}"
mkdir -p "$W"
echo "| scene | triangles | options | binary | rc | wall s | isometries s | local symmetries s | patterns s | hierarchy s | classes | references | left out |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for size in $SIZES; do
  rows="${size%x*}"; cols="${size#*x}"
  scene="$W/furniture_${rows}x${cols}.obj"
  [ -s "$scene" ] || "$G" scene "$scene" --hierarchy --furniture --top "$rows" --cols "$cols" --obj --quiet >/dev/null ||
    { echo "generator failed for $size" >&2; exit 1; }
  tri=$(grep -c '^f ' "$scene")
  diag=$(python3 -c "
import sys
lo=[1e300]*3; hi=[-1e300]*3
for l in open(sys.argv[1]):
    if l.startswith('v '):
        p=[float(x) for x in l.split()[1:4]]
        for k in range(3): lo[k]=min(lo[k],p[k]); hi[k]=max(hi[k],p[k])
print(sum((h-l)**2 for h,l in zip(hi,lo))**0.5)" "$scene")
  nd=$(python3 -c "print(0.1/$diag)")
  for opts in "" "--neighbour-distance $nd"; do
    for which in new old; do
      bin="$NEW"; [ "$which" = old ] && bin="$OLD"
      [ -n "$bin" ] || continue
      if [ "$which" = old ] && [ "$tri" -gt "$OLD_MAX" ]; then continue; fi
      out="$W/out_${which}_${rows}x${cols}"
      rm -rf "$out"
      t0=$(date +%s.%N)
      "$bin" analyze "$scene" -o "$out" $opts >"$W/log_${which}.txt" 2>&1
      rc=$?
      t1=$(date +%s.%N)
      python3 - "$out/report.json" "$(basename "$scene")" "$tri" "${opts:-default}" "$which" "$rc" "$(python3 -c "print($t1 - $t0)")" <<'PY'
import json, os, sys
path, scene, tri, opts, which, rc, wall = sys.argv[1:]
if opts.startswith("--neighbour-distance"): opts = "neighbour distance 0.1"
row = [scene, tri, opts, which, rc, "%.2f" % float(wall)]
if rc == "0" and os.path.exists(path):
    r = json.load(open(path)); t = r["timing_s"]; h = r.get("hierarchy", {})
    row += ["%.2f" % t.get(k, 0) for k in ("isometries", "local_symmetries", "patterns", "hierarchy")]
    row += [str(r["figures"]["classes"]), str(h.get("references", "-")), str(len(h.get("left_out_classes", [])))]
else:
    row += ["-"] * 7
print("| " + " | ".join(row) + " |")
PY
    done
  done
done
