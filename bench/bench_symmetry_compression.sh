#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Symmetry-based compression (thesis §5.1–5.2, Table 5.2's form): for each scene, `tessera
# analyze` with --symmetry-compression off and auto, in mesh mode and with --match surface
# (re-meshed fundamental regions), side by side in one run: triangles, tiles, stored triangles,
# X3D and GLB bytes flat / instanced / instanced + symmetry, and the time the stage adds (its own
# clock, and the runs' totals). bench/RESULTS.md, "Symmetry compression".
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
echo "| scene | triangles | tiles | stored triangles, mesh: off -> auto | stored triangles, surface: off -> auto | meshes as parts: mesh / surface (re-meshed) | X3D flat / instanced / + symmetry, mesh / instanced / + symmetry, surface (bytes) | GLB likewise (bytes) | stage (s): mesh / surface | total (s): mesh off / auto, surface off / auto |"
echo "|---|---|---|---|---|---|---|---|---|---|"
row() { # name input
  local n="$1" in="$2"
  "$T" analyze "$in" -o "$w/${n}_off" --quiet --symmetry-compression off
  "$T" analyze "$in" -o "$w/${n}_auto" --quiet
  "$T" analyze "$in" -o "$w/${n}_soff" --quiet --match surface --symmetry-compression off
  "$T" analyze "$in" -o "$w/${n}_sauto" --quiet --match surface
  python3 - "$n" "$w/${n}_off/report.json" "$w/${n}_auto/report.json" "$w/${n}_soff/report.json" "$w/${n}_sauto/report.json" <<'PY'
import json, sys
n = sys.argv[1]
o, a, so, sa = (json.load(open(p)) for p in sys.argv[2:6])
fo, fa, fso, fsa = o["figures"], a["figures"], so["figures"], sa["figures"]
remeshed = sum(1 for m in sa["meshes"] if m.get("symmetry_part", {}).get("remeshed"))
print("| %s | %d | %d | %d -> %d (%.2fx) | %d -> %d (%.2fx) | %d of %d / %d of %d (%d) | %d / %d / %d, %d / %d | %d / %d / %d, %d / %d | %.3f / %.3f | %.2f / %.2f, %.2f / %.2f |" % (
    n, fa["input_triangles"], fa["tiles"], fo["stored_triangles"], fa["stored_triangles"],
    fa["stored_triangles"] / fo["stored_triangles"], fso["stored_triangles"], fsa["stored_triangles"],
    fsa["stored_triangles"] / fso["stored_triangles"], fa["symmetry_compressed_meshes"], fa["stored_meshes"],
    fsa["symmetry_compressed_meshes"], fsa["stored_meshes"], remeshed,
    fa["x3d"]["flat_bytes"], fo["x3d"]["instanced_bytes"], fa["x3d"]["instanced_bytes"], fso["x3d"]["instanced_bytes"],
    fsa["x3d"]["instanced_bytes"],
    fa["glb"]["flat_bytes"], fo["glb"]["instanced_bytes"], fa["glb"]["instanced_bytes"], fso["glb"]["instanced_bytes"],
    fsa["glb"]["instanced_bytes"],
    a["timing_s"]["symmetry_compression"], sa["timing_s"]["symmetry_compression"],
    o["timing_s"]["total"], a["timing_s"]["total"], so["timing_s"]["total"], sa["timing_s"]["total"]))
PY
}
row example "$here/data/example/scene.obj"
[ -s "$w/furniture.ply" ] || "$G" scene "$w/furniture.ply" --hierarchy --furniture --quiet
row furniture "$w/furniture.ply"
# the 40-gon tube alone (tessera-gen shape tube: 640 triangles, D40h), at the default reference
# cost and at 3, 2, 1 (the stage's targets: <= 160 in mesh mode, <= 40 in surface mode)
[ -s "$w/tube40.ply" ] || "$G" shape tube "$w/tube40.ply" --segments 40 >/dev/null
row tube40 "$w/tube40.ply"
for rc in 3 2 1; do
  for m in mesh surface; do
    "$T" analyze "$w/tube40.ply" -o "$w/tube_${m}_$rc" --quiet --match $m --ref-cost $rc
  done
  python3 - "$rc" "$w/tube_mesh_$rc/report.json" "$w/tube_surface_$rc/report.json" <<'PY'
import json, sys
def part(r):
    m = r["meshes"][0].get("symmetry_part")
    return "%d (%s%s)" % (r["figures"]["stored_triangles"], m["group"] if m else "whole", ", re-meshed" if m and m["remeshed"] else "") 
a, b = (json.load(open(p)) for p in sys.argv[2:4])
print("| tube40, --ref-cost %s | 640 | 1 | mesh: %s | surface: %s | | | | | |" % (sys.argv[1], part(a), part(b)))
PY
done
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
