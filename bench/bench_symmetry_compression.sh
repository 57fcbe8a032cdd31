#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Symmetry-based compression (thesis §5.1, Table 5.2's form): for each scene, `tessera analyze`
# with --symmetry-compression off and auto side by side, in one run: triangles, tiles, stored
# triangles, X3D and GLB bytes flat / instanced / instanced + symmetry, and the time the stage
# adds (its own clock, and the two runs' totals). bench/RESULTS.md, "Symmetry compression".
#   bench/bench_symmetry_compression.sh [WORKDIR]     (default /tmp/tessera-bench-symcomp)
# Scenes: the bundled example, the generated furniture scene (boxes and 40-gon tube legs), the
# solids catalogue as one scene, the shared Conference room (when ../shared is there), and the
# 12.7 M-triangle soup (--soup --shapes 16) when TESSERA_BENCH_BIG=1.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
T="${TESSERA_BIN:-$here/build/tessera}" G="${TESSERA_GEN_BIN:-$here/build/bench/gen/tessera-gen}"
w="${1:-/tmp/tessera-bench-symcomp}"
mkdir -p "$w"
echo "bench_symmetry_compression: $(date -u '+%Y-%m-%d %H:%M UTC'), $(git -C "$here" rev-parse --short HEAD), $(nproc) cores, load $(cut -d' ' -f1 /proc/loadavg)"
echo
echo "| scene | triangles | tiles | stored triangles off -> auto | meshes as parts | X3D flat / instanced / + symmetry (bytes) | GLB flat / instanced / + symmetry (bytes) | stage (s) | total off / auto (s) |"
echo "|---|---|---|---|---|---|---|---|---|"
row() { # name input
  local n="$1" in="$2"
  "$T" analyze "$in" -o "$w/${n}_off" --quiet --symmetry-compression off
  "$T" analyze "$in" -o "$w/${n}_auto" --quiet
  python3 - "$n" "$w/${n}_off/report.json" "$w/${n}_auto/report.json" <<'PY'
import json, sys
n, o, a = sys.argv[1], json.load(open(sys.argv[2])), json.load(open(sys.argv[3]))
fo, fa = o["figures"], a["figures"]
print("| %s | %d | %d | %d -> %d (%.2fx) | %d of %d | %d / %d / %d | %d / %d / %d | %.3f | %.2f / %.2f |" % (
    n, fa["input_triangles"], fa["tiles"], fo["stored_triangles"], fa["stored_triangles"],
    fa["stored_triangles"] / fo["stored_triangles"], fa["symmetry_compressed_meshes"], fa["stored_meshes"],
    fa["x3d"]["flat_bytes"], fo["x3d"]["instanced_bytes"], fa["x3d"]["instanced_bytes"],
    fa["glb"]["flat_bytes"], fo["glb"]["instanced_bytes"], fa["glb"]["instanced_bytes"],
    a["timing_s"]["symmetry_compression"], o["timing_s"]["total"], a["timing_s"]["total"]))
PY
}
row example "$here/data/example/scene.obj"
[ -s "$w/furniture.ply" ] || "$G" scene "$w/furniture.ply" --hierarchy --furniture --quiet
row furniture "$w/furniture.ply"
if [ ! -s "$w/catalogue.obj" ]; then
  "$G" catalogue "$w/cat" >/dev/null
  args=(); for f in "$w"/cat/*.obj; do args+=("$f" 0); done  # side by side as generated (moved randomly)
  python3 "$here/bench/merge_obj.py" "$w/catalogue.obj" "${args[@]}"
fi
row catalogue "$w/catalogue.obj"
conf="$here/../shared/data/scenes/conference.obj.xz"
if [ -f "$conf" ]; then
  [ -s "$w/conference.obj" ] || xz -dc "$conf" >"$w/conference.obj"
  row conference "$w/conference.obj"
fi
if [ "${TESSERA_BENCH_BIG:-0}" = 1 ]; then
  [ -s "$w/soup.ply" ] || "$G" scene "$w/soup.ply" --triangles 12700000 --soup --shapes 16 --quiet
  row "12.7 M soup" "$w/soup.ply"
fi
