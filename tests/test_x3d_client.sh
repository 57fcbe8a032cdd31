#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The written X3D read by a real X3D implementation: `tovrmlx3d` (Debian's
# view3dscene, Castle Game Engine) parses every .x3d file and writes it back in the XML
# encoding; it must exit 0 with no "Warning" or "Error" on stderr, and the re-written file must
# expand (tests/check_x3d_client.py: DEF/USE of any node, Transform in X3D order) to the input's
# triangles, one to one within the tolerance, as the original does. Inputs:
#  1. the hand-built three-level hierarchy of tests/test_export_hierarchy.c (a mirrored pattern,
#     patterns inside patterns): hierarchical, one-level, flat and grey X3D; its GLBs (plain and
#     EXT_mesh_gpu_instancing) through the Khronos validator with 0 errors and 0 warnings and the
#     same expansion; the same colour for every triangle in X3D and glTF; the hierarchical X3D
#     smaller than the one-level one; a negative control (the mirror removed) that must fail;
#  2. `tessera analyze` outputs (hierarchical, the default) of generated scenes (a shape scene
#     with mirrored and re-meshed copies, hierarchical scenes of levels 2 and 3 with mirrored
#     groups) and of the shared scrub_pine scene when present.
# Fresh seed each run (printed; TESSERA_TEST_SEED replays).
set -euo pipefail
: "${TESSERA_BIN:?}" "${TESSERA_GEN_BIN:?}" "${TESSERA_SOURCE_DIR:?}" "${TESSERA_EXPORT_HIERARCHY_BIN:?}"
seed="${TESSERA_TEST_SEED:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}"
echo "test_x3d_client: seed $seed (TESSERA_TEST_SEED=$seed replays)"
trap 'echo "test_x3d_client: FAILED at line $LINENO (seed $seed)"' ERR
fail() { echo "test_x3d_client: FAIL: $*"; echo "test_x3d_client: seed $seed"; exit 1; }
command -v tovrmlx3d >/dev/null || fail "tovrmlx3d is not installed (Debian package view3dscene, scripts/debian-packages.txt)"
check="python3 $TESSERA_SOURCE_DIR/tests/check_x3d_client.py"
w="$PWD/x3d_client_work"
rm -rf "$w" && mkdir -p "$w"

# client FILE: tovrmlx3d reads FILE without a warning and writes FILE.rt.x3d
client() {
  local f="$1"
  tovrmlx3d "$f" --encoding xml >"$f.rt.x3d" 2>"$f.rt.err" || fail "tovrmlx3d $f: exit $?: $(head -3 "$f.rt.err")"
  if grep -qiE 'warning|error' "$f.rt.err"; then fail "tovrmlx3d $f: $(grep -iE 'warning|error' "$f.rt.err" | head -3)"; fi
  [ -s "$f.rt.x3d" ] || fail "tovrmlx3d $f wrote nothing"
}
# the coordinates' float32 spacing (tovrmlx3d keeps single precision) on top of the tolerance
slack() { python3 -c '
import sys
m = 0.0
for line in open(sys.argv[1]):
    if line.startswith("v "):
        m = max([m] + [abs(float(x)) for x in line.split()[1:4]])
print(float(sys.argv[2]) + 16 * 2.0 ** -24 * m)' "$1" "$2"; }

# ---- 1. the hand-built hierarchy
h="$w/hand"
TESSERA_TEST_SEED="$seed" "$TESSERA_EXPORT_HIERARCHY_BIN" "$h" >"$w/hand.log" || fail "test_export_hierarchy: $(cat "$w/hand.log")"
tol=$(slack "$h/input.obj" 1e-6)
for f in scene one flat grey; do
  client "$h/$f.x3d"
  $check match "$h/input.obj" "$tol" "$h/$f.x3d" "$h/$f.x3d.rt.x3d"
done
[ "$(grep -c "<Group DEF='P" "$h/scene.x3d")" = 2 ] || fail "hand: not every pattern defined once"
grep -q 'USE="P' "$h/scene.x3d.rt.x3d" || fail "hand: tovrmlx3d dropped the pattern USEs"
[ "$(stat -c %s "$h/scene.x3d")" -lt "$(stat -c %s "$h/one.x3d")" ] || fail "hand: the hierarchical X3D is not smaller than the one-level one"
$check match "$h/input.obj" "$tol" "$h/scene.glb" "$h/scene_gpu.glb" "$h/one_gpu.glb" "$h/one.glb" "$h/flat.glb" "$h/grey.glb"
$check colours "$h/input.obj" "$tol" "$h/scene.x3d.rt.x3d" "$h/scene_gpu.glb"
$check colours "$h/input.obj" "$tol" "$h/one.x3d" "$h/scene.glb"
$check grey "$h/input.obj" "$tol" "$h/grey.x3d.rt.x3d" "$h/grey.glb"
# negative control: without the mirror's scale the expansion must no longer match
sed "s/ scale='1 1 -1'//" "$h/scene.x3d" >"$h/broken.x3d"
if $check match "$h/input.obj" "$tol" "$h/broken.x3d" >/dev/null; then fail "the checker accepts a scene without its mirror"; fi
glb_validator() {
  if [ -f "${TESSERA_NODE_MODULES:-}/gltf-validator/package.json" ] && command -v node >/dev/null; then
    NODE_PATH="$TESSERA_NODE_MODULES" node "$TESSERA_SOURCE_DIR/tests/gltf_validate.js" --strict "$@" || fail "the glTF validator reports errors or warnings"
  elif [ "${TESSERA_REQUIRE_GLTF_VALIDATOR:-0}" = 1 ]; then
    fail "gltf-validator is not installed in ${TESSERA_NODE_MODULES:-?}"
  else
    echo "test_x3d_client: gltf-validator not installed; validator step skipped"
  fi
}
glb_validator "$h"/*.glb

# ---- 2. analyze outputs of generated scenes
analyzed() { # analyzed NAME INPUT.obj [analyze options]: every X3D through the client, expanded
  local name="$1" obj="$2"
  shift 2
  "$TESSERA_BIN" analyze "$obj" -o "$w/$name" --quiet "$@" || fail "analyze $name: exit $?"
  local t
  t=$(python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); print(r["lossless"]["tolerance"] if "lossless" in r else r["surface"]["tolerance"])' "$w/$name/report.json")
  t=$(slack "$obj" "$t")
  for f in scene flat; do
    client "$w/$name/$f.x3d"
    $check match "$obj" "$t" "$w/$name/$f.x3d.rt.x3d"
  done
  $check colours "$obj" "$t" "$w/$name/scene.x3d.rt.x3d" "$w/$name/scene.glb"
  glb_validator "$w/$name/scene.glb"
}
"$TESSERA_GEN_BIN" scene "$w/shapes.ply" --obj --triangles 8000 --shapes 5 --mirrored 0.4 --remeshed 0.15 --seed "$seed" --quiet
analyzed shapes "$w/shapes.obj"
for levels in 2 3; do
  "$TESSERA_GEN_BIN" scene "$w/hier$levels.ply" --hierarchy --levels "$levels" --rows 2 --cols 2 --chairs 3 --triangles 6000 \
    --mirrored-groups 0.5 --seed "$((seed + levels))" --obj --quiet
  analyzed "hier$levels" "$w/hier$levels.obj"
done
# a real scene when the shared data is there (the small pine; the others are covered by test_analyze)
src="${TESSERA_SHARED_DATA:-/nonexistent}/scenes/scrub_pine.obj.xz"
if [ -f "$src" ]; then
  xz -dc "$src" >"$w/scrub_pine.obj"
  analyzed scrub_pine "$w/scrub_pine.obj"
else
  echo "test_x3d_client: $src absent, skipped"
fi
rm -rf "$w"
echo "test_x3d_client: all checks passed (seed $seed)"
