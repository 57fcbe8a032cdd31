#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Pictures of `tessera analyze`'s outputs in headless Chromium (docs/rendering.md).
#  1. a generated scene with mirrored copies (< 50k triangles) and a generated hierarchical scene
#     (`--hierarchy --levels 2 --triangles 20000`), fresh seed each run (printed;
#     TESSERA_TEST_SEED replays), analyzed;
#  2. tests/browser/render.js draws scene.glb and flat.glb with three.js and scene.x3d and flat.x3d
#     with X_ITE from one camera and checks every picture (shown, agreeing instanced vs flat, no
#     console error; the bounds are in render.js and docs/rendering.md);
#  3. broken copies of the first scene's files (tests/browser/make_bad_cases.py) must fail, each for
#     its own reason: the checks can fail;
#  4. the mirrored copies of the first scene are drawn mirrored in both formats.
# The PNGs stay in build/tests/artefacts/render/. Skips (77) when chromium, node or the npm
# modules (three, x_ite, puppeteer-core in $TESSERA_NODE_MODULES) are missing, unless
# TESSERA_REQUIRE_BROWSER=1 (scripts/test.sh sets it), where that is a failure.
set -euo pipefail
: "${TESSERA_BIN:?}" "${TESSERA_GEN_BIN:?}" "${TESSERA_SOURCE_DIR:?}"
seed="${TESSERA_TEST_SEED:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}"
echo "test_render: seed $seed (TESSERA_TEST_SEED=$seed replays)"
fail() { echo "test_render: FAIL: $*"; echo "test_render: seed $seed"; exit 1; }
trap 'echo "test_render: FAILED at line $LINENO (seed $seed)"' ERR

chromium="${TESSERA_CHROMIUM:-/usr/bin/chromium}"
modules="${TESSERA_NODE_MODULES:-}"
missing=""
command -v node >/dev/null || missing+=" node"
[ -x "$chromium" ] || missing+=" chromium ($chromium)"
for m in three x_ite puppeteer-core; do [ -f "$modules/$m/package.json" ] || missing+=" $m"; done
if [ -n "$missing" ]; then
  [ "${TESSERA_REQUIRE_BROWSER:-0}" = 1 ] && fail "missing:$missing (TESSERA_NODE_MODULES=${modules:-unset}; scripts/test.sh installs the npm modules)"
  echo "test_render: skipped, missing:$missing (set TESSERA_REQUIRE_BROWSER=1 to make this a failure)"
  exit 77
fi

w="$PWD/render_work"
art="$PWD/artefacts/render"
rm -rf "$w" "$art" && mkdir -p "$w" "$art"

# ---- 1. the scenes
"$TESSERA_GEN_BIN" scene "$w/mirrored.ply" --triangles 20000 --shapes 6 --mirrored 0.4 --seed "$seed" --quiet
# mirrored: every mesh whole (--symmetry-compression off), so that both formats mirror the same
# copies (render.js step 5); hierarchy: the default, meshes written as symmetry parts drawn too
"$TESSERA_BIN" analyze "$w/mirrored.ply" -o "$w/mirrored" --quiet --symmetry-compression off 2>"$w/mirrored.stderr" \
  || fail "analyze mirrored.ply: $(cat "$w/mirrored.stderr")"
"$TESSERA_GEN_BIN" scene "$w/hierarchy.ply" --hierarchy --levels 2 --triangles 20000 --seed "$((seed + 1))" --quiet
"$TESSERA_BIN" analyze "$w/hierarchy.ply" -o "$w/hierarchy" --quiet 2>"$w/hierarchy.stderr" \
  || fail "analyze hierarchy.ply: $(cat "$w/hierarchy.stderr")"
python3 -c 'import json, sys; sys.exit(0 if json.load(open(sys.argv[1]))["figures"]["symmetry_compressed_meshes"] else 1)' \
  "$w/hierarchy/report.json" || fail "hierarchy.ply: no mesh written as a symmetry part to draw"

# ---- 3. the broken copies
python3 "$TESSERA_SOURCE_DIR/tests/browser/make_bad_cases.py" "$w/mirrored" "$w/bad"

# ---- 2. + 3. one browser for every case
TESSERA_NODE_MODULES="$modules" TESSERA_CHROMIUM="$chromium" \
node "$TESSERA_SOURCE_DIR/tests/browser/render.js" --out "$art" \
  mirrored="$w/mirrored" hierarchy="$w/hierarchy" \
  --expect moved_gltf="instanced and flat glTF pictures differ" moved_gltf="$w/bad/moved_gltf" \
  --expect winding_gltf="instanced and flat glTF pictures differ|black faces" winding_gltf="$w/bad/winding_gltf" \
  --expect moved_x3d="instanced and flat X3D pictures differ" moved_x3d="$w/bad/moved_x3d" \
  --expect blank_x3d="scene.x3d: blank picture" blank_x3d="$w/bad/blank_x3d" \
  --expect truncated_glb="scene.glb: " truncated_glb="$w/bad/truncated_glb" \
  || fail "the pictures (in $art)"

# ---- 4. mirrored copies drawn mirrored
python3 - "$w/mirrored/report.json" "$art/render.json" <<'PY' || fail "mirrored copies"
import json, sys
report, render = (json.load(open(f)) for f in sys.argv[1:])
mirrored = report['figures']['mirrored_instances']
pages = render['cases']['mirrored']['pictures']
gltf, x3d = pages['gltf_scene']['page']['mirrored_meshes'], pages['x3d_scene']['page']['mirrored_shapes']
print(f'test_render: {mirrored} mirrored instances in the report; drawn under a negative determinant: {gltf} glTF meshes, {x3d} X3D shapes')
if mirrored > 0 and (gltf == 0 or x3d == 0):
    sys.exit('test_render: the report has mirrored instances but a file draws none')
PY
echo "test_render: pictures in $art"
