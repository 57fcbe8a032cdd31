#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# `tessera analyze --match mesh` vs `--match surface` side by side, one run, on generated scenes
# with re-meshed (and mirrored) copies: the CAD example (one part, 10 copies, 6
# triangulations, 3 mirror images) and tessera-gen scenes with 30 % re-meshed copies.
#   bash bench/bench_surface.sh BUILD_DIR WORK_DIR      (prints a markdown table)
# TESSERA_BENCH_SURFACE_SIZES (default "100000 1000000") sets the generated scene sizes.
set -euo pipefail
build="${1:?usage: bench_surface.sh BUILD_DIR WORK_DIR}" work="${2:?usage: bench_surface.sh BUILD_DIR WORK_DIR}"
tessera="$build/tessera" gen="$build/bench/gen/tessera-gen"
mkdir -p "$work"
inputs=()
"$gen" cad "$work/cad.ply" --copies 10 --triangulations 6 --mirrored 3 --seed 1 --quiet
inputs+=("cad:$work/cad.ply")
for n in ${TESSERA_BENCH_SURFACE_SIZES:-100000 1000000}; do
  "$gen" scene "$work/remeshed_$n.ply" --triangles "$n" --mirrored 0.25 --remeshed 0.3 --seed 7 --quiet
  inputs+=("remeshed_$n:$work/remeshed_$n.ply")
done
echo "| input | match | triangles | tiles | classes | stored meshes | tiles per mesh | triangle compression | X3D ratio | GLB ratio | check | max error (GLB) | bound | wall s | check s |"
echo "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|"
for item in "${inputs[@]}"; do
  name="${item%%:*}" file="${item#*:}"
  for match in mesh surface; do
    out="$work/out_${name}_$match"
    t0=$(date +%s.%N)
    "$tessera" analyze "$file" -o "$out" --match "$match" --quiet
    t1=$(date +%s.%N)
    python3 - "$out/report.json" "$name" "$match" "$t0" "$t1" <<'EOF'
import json, sys
r = json.load(open(sys.argv[1]))
f, name, match, wall = r["figures"], sys.argv[2], sys.argv[3], float(sys.argv[5]) - float(sys.argv[4])
c = r[r["check"]]
err = c["max_distance_glb"] if r["check"] == "surface" else c["max_deviation_glb"]
check_s = r["timing_s"].get("surface_check", r["timing_s"].get("lossless_check", 0))
print("| %s | %s | %d | %d | %d | %d | %.2f | %.3f | %.2f | %.2f | %s | %.3g | %.3g | %.2f | %.2f |" % (
    name, match, r["input"]["triangles"], f["tiles"], f["classes"], f["stored_meshes"], f["tiles"] / f["stored_meshes"],
    f["triangle_compression"], f["x3d"]["ratio"], f["glb"]["ratio"], r["check"], err, c["tolerance"], wall, check_s))
EOF
  done
done
for item in "${inputs[@]}"; do
  name="${item%%:*}"
  python3 -c '
import json, sys
t = json.load(open(sys.argv[1]))["counts"]
print("ground truth of %s: %d copies, %d distinct meshes, %d re-meshed, %d mirrored, %d near misses" %
      (sys.argv[2], t["copies"], t["distinct_meshes"], t["remeshed"], t["mirrored"], t["near_miss"]))' "$work/$name.truth.json" "$name"
done
