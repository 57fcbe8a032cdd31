#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# `tessera analyze` with the hierarchy of instances (default --hierarchy ray-tracing, thesis
# ch. 9) on generated hierarchical scenes (levels 2 and 3, mirrored groups; fresh seed each run,
# printed; TESSERA_TEST_SEED replays): lossless through the hierarchy (tests/check_analyze.py
# expands the nested DEF/USE groups and node trees itself), hierarchy.json/.dot/.svg written with
# the rest, the hierarchical scene.x3d smaller than the one-level one (--hierarchy none, which
# writes no hierarchy files), --gpu-instancing and --no-colors through the Khronos validator
# (0 errors, 0 warnings) and tests/check_x3d_client.py (grey, the same colour per triangle in
# X3D and glTF), a bad --hierarchy value refused with one line, and the furniture scene's rows
# and chairs.
set -euo pipefail
: "${TESSERA_BIN:?}" "${TESSERA_GEN_BIN:?}" "${TESSERA_SOURCE_DIR:?}"
seed="${TESSERA_TEST_SEED:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}"
echo "test_analyze_hierarchy: seed $seed (TESSERA_TEST_SEED=$seed replays)"
trap 'echo "test_analyze_hierarchy: FAILED at line $LINENO (seed $seed)"' ERR
check="python3 $TESSERA_SOURCE_DIR/tests/check_analyze.py"
w="$PWD/analyze_hierarchy_work"
rm -rf "$w" && mkdir -p "$w"
fail() { echo "test_analyze_hierarchy: FAIL: $*"; echo "test_analyze_hierarchy: seed $seed"; exit 1; }

validator_strict() {
  if [ -f "${TESSERA_NODE_MODULES:-}/gltf-validator/package.json" ] && command -v node >/dev/null; then
    NODE_PATH="$TESSERA_NODE_MODULES" node "$TESSERA_SOURCE_DIR/tests/gltf_validate.js" --strict "$@" || fail "the glTF validator reports errors or warnings"
  fi
}
xcheck="python3 $TESSERA_SOURCE_DIR/tests/check_x3d_client.py"
for levels in 2 3; do
  n="h$levels"
  "$TESSERA_GEN_BIN" scene "$w/$n.ply" --hierarchy --levels "$levels" --rows 2 --cols 3 --chairs 3 --triangles 9000 \
    --mirrored-groups 0.5 --seed "$((seed + 10 + levels))" --obj --quiet
  "$TESSERA_BIN" analyze "$w/$n.obj" -o "$w/$n" --quiet
  $check "$w/$n" "$w/$n.obj"
  python3 -c '
import json, sys
r = json.load(open(sys.argv[1]))
h = r["hierarchy"]
if not (h["depth"] >= 2 and h["nodes"] >= 2 and h["arcs"] >= 2 and h["compression"] > 1):
    sys.exit("hierarchy of a scene of repeated groups: %r" % h)' "$w/$n/report.json" || fail "$n: no hierarchy found"
  "$TESSERA_BIN" analyze "$w/$n.obj" -o "$w/${n}_none" --quiet --hierarchy none
  $check "$w/${n}_none" "$w/$n.obj"
  [ ! -e "$w/${n}_none/hierarchy.json" ] || fail "--hierarchy none wrote hierarchy.json"
  hb=$(stat -c %s "$w/$n/scene.x3d") ob=$(stat -c %s "$w/${n}_none/scene.x3d")
  [ "$hb" -lt "$ob" ] || fail "$n: hierarchical scene.x3d $hb bytes, one-level $ob: not smaller"
  echo "test_analyze_hierarchy: $n: scene.x3d hierarchical $hb bytes, one-level $ob bytes"
  "$TESSERA_BIN" analyze "$w/$n.obj" -o "$w/${n}_gpu" --quiet --gpu-instancing --no-colors
  $check "$w/${n}_gpu" "$w/$n.obj"
  t=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["lossless"]["tolerance"])' "$w/$n/report.json")
  $xcheck grey "$w/$n.obj" "$t" "$w/${n}_gpu/scene.x3d" "$w/${n}_gpu/scene.glb" "$w/${n}_gpu/flat.x3d" "$w/${n}_gpu/flat.glb"
  $xcheck colours "$w/$n.obj" "$t" "$w/$n/scene.x3d" "$w/$n/scene.glb"
  validator_strict "$w/$n/scene.glb" "$w/${n}_gpu/scene.glb" "$w/${n}_none/scene.glb"
done
# Mesh-mode variants put the re-meshed copies under arcs too, so on these scenes no HAG node may
# keep two own copies of one mesh; the extension is then required of the one-level scene.
if ! grep -q EXT_mesh_gpu_instancing "$w/h3_gpu/scene.glb"; then
  "$TESSERA_BIN" analyze "$w/h3.obj" -o "$w/h3_gpu_none" --quiet --gpu-instancing --hierarchy none
  grep -q EXT_mesh_gpu_instancing "$w/h3_gpu_none/scene.glb" || fail "--gpu-instancing: no EXT_mesh_gpu_instancing in scene.glb"
fi
if "$TESSERA_BIN" analyze "$w/h2.obj" -o "$w/badopt" --hierarchy flat 2>"$w/bad.stderr"; then fail "--hierarchy flat accepted"; fi
[ "$(wc -l <"$w/bad.stderr")" = 1 ] || fail "--hierarchy flat: $(cat "$w/bad.stderr")"

# The furniture scene (tessera-gen --furniture: 3 rows of 4 chiral table groups, the last row
# mirrored, 6 digits, a random rigid motion from the seed) at the neighbour distance that joins
# its parts: rows are 116-tile components of G_N, related by a half-turn and a mirror. A map
# from one tile's frame is off by that frame's rounding error times the lever, so across a row
# only the local symmetries that grew the row find its copies: the hierarchy must draw the scene
# as 3 rows (one by a mirrored arc) and the chairs as 48 instances of one node, losslessly.
"$TESSERA_GEN_BIN" scene "$w/furniture.obj" --hierarchy --furniture --seed "$seed" --quiet
d=$(python3 -c 'import json,sys; g=json.load(open(sys.argv[1]))["geometry"]; print(repr(g["neighbour_distance"] / g["diagonal"]))' \
  "$w/furniture.hierarchy.json")
"$TESSERA_BIN" analyze "$w/furniture.obj" -o "$w/furniture" --quiet --neighbour-distance "$d"
$check "$w/furniture" "$w/furniture.obj"
python3 - "$w/furniture/hierarchy.json" <<'PY' || fail "furniture: the hierarchy lacks the rows or the chairs"
import json, sys
h = json.load(open(sys.argv[1]))
nodes = h["nodes"]
root = nodes[0]
rows = [a for a in root["arcs"] if nodes[a["child"]]["tiles"] == root["tiles"] // 3]
if len(rows) != 3 or len({a["child"] for a in rows}) != 1 or sum(a["mirrored"] for a in rows) != 1:
    sys.exit("root arcs %s: not 3 rows of one node, one mirrored" % [(nodes[a["child"]]["tiles"], a["mirrored"]) for a in root["arcs"]])
# a chair is 6 tiles (seat, back, 4 legs); its node may also hold the table leg its seat comes
# within the neighbour distance of
chairs = [n for n in nodes if n["tiles"] in (6, 7) and n["paths"] == 48]
if not chairs:
    sys.exit("no chair node drawn 48 times: %s" % [(n["tiles"], n["paths"]) for n in nodes])
print("test_analyze_hierarchy: furniture: %s (tiles, paths)" % [(n["tiles"], n["paths"]) for n in nodes])
PY

rm -rf "$w"
echo "test_analyze_hierarchy: all checks passed (seed $seed)"
