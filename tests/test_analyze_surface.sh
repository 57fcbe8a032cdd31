#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# `tessera analyze --match surface` end to end (run by ctest; environment from tests/CMakeLists.txt;
# a script of its own beside test_analyze.sh so that neither nears ctest's timeout on a loaded host):
#  1. the CAD example (tessera-gen cad: one chiral part, 10 copies, 6 triangulations, 3
#     mirror images): 6 stored meshes by default, 1 with --match surface; both outputs re-read by
#     tests/check_analyze.py (with surface: its own two-sided surface distance) and against the truth;
#  2. a generated scene of re-meshed and mirrored copies and near misses: one stored mesh per true
#     congruence class; the same decisions and bytes on the C path with one thread;
#  3. --match mesh is the default byte for byte; the glTF validator on the surface files;
#  4. a tile above the device threshold measured alike on the default device and the C path;
#  5. a failed check (a tolerance below the glTF float32 rounding) exits 1 and writes nothing;
#     --match foo is a usage error (exit 2) naming the option;
#  6. the small shared scenes (../shared/data/scenes) in surface mode, when present.
set -euo pipefail
: "${TESSERA_BIN:?}" "${TESSERA_GEN_BIN:?}" "${TESSERA_SOURCE_DIR:?}"
seed="${TESSERA_TEST_SEED:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}"
echo "test_analyze_surface: seed $seed (TESSERA_TEST_SEED=$seed replays)"
trap 'echo "test_analyze_surface: FAILED at line $LINENO (seed $seed)"' ERR
check="python3 $TESSERA_SOURCE_DIR/tests/check_analyze.py"
w="$PWD/analyze_surface_work"
rm -rf "$w" && mkdir -p "$w"
fail() { echo "test_analyze_surface: FAIL: $*"; echo "test_analyze_surface: seed $seed"; exit 1; }
structure() { python3 -c '
import json, sys
r = json.load(open(sys.argv[1]))
print(json.dumps([r["figures"]["stored_meshes"], r["figures"]["mirrored_instances"],
                  [(t["class"], t["mesh"], t["mirrored"]) for t in r["tiles"]], [m["tile"] for m in r["meshes"]]]))' "$1/report.json"; }

# the CAD example: one CAD part, 10 copies, 6 triangulations, 3 of them mirror images
"$TESSERA_GEN_BIN" cad "$w/cad.ply" --obj --copies 10 --triangulations 6 --mirrored 3 --seed "$seed" --quiet
"$TESSERA_BIN" analyze "$w/cad.obj" -o "$w/cad_mesh" --quiet
"$TESSERA_BIN" analyze "$w/cad.obj" -o "$w/cad_surface" --match surface --quiet
$check "$w/cad_mesh" "$w/cad.obj" "$w/cad.truth.json"
$check "$w/cad_surface" "$w/cad.obj" "$w/cad.truth.json"
python3 -c '
import json, sys
m, s = (json.load(open(d + "/report.json")) for d in sys.argv[1:3])
fm, fs = m["figures"], s["figures"]
want = {"mesh": (6, "lossless"), "surface": (1, "surface")}
for name, r in (("mesh", m), ("surface", s)):
    f = r["figures"]
    # mirror images of the representative: the 3 mirrored copies, or the 7 others when the
    # representative (the first tile) is itself one of the mirrored copies
    if (f["stored_meshes"], r["check"]) != want[name] or f["tiles"] != 10 or f["classes"] != 1 or f["mirror_image_copies"] not in (3, 7):
        sys.exit("cad, match %s: %d stored meshes, check %s, %d tiles, %d classes, %d mirror images; expected %r, 10, 1, 3 or 7"
                 % (name, f["stored_meshes"], r["check"], f["tiles"], f["classes"], f["mirror_image_copies"], want[name]))
if fs["mirrored_instances"] != fs["mirror_image_copies"] or not s["surface"]["max_distance_glb"] <= s["surface"]["tolerance"]:
    sys.exit("cad, match surface: %d mirrored instances (expected %d), d_A %.3g, bound %.3g"
             % (fs["mirrored_instances"], fs["mirror_image_copies"], s["surface"]["max_distance_glb"], s["surface"]["tolerance"]))
print("test_analyze_surface: cad part x10, 6 triangulations: mesh %d meshes (%.2f:1), surface %d mesh (%.0f:1), max d_A %.3g <= %.3g"
      % (fm["stored_meshes"], fm["tiles"] / fm["stored_meshes"], fs["stored_meshes"], fs["tiles"] / fs["stored_meshes"],
         max(s["surface"]["max_distance_x3d"], s["surface"]["max_distance_glb"]), s["surface"]["tolerance"]))' "$w/cad_mesh" "$w/cad_surface" \
  || fail "the CAD example"
# a scene with many re-meshed and mirrored copies and near misses, against its truth
"$TESSERA_GEN_BIN" scene "$w/r.ply" --obj --triangles 15000 --shapes 5 --mirrored 0.4 --remeshed 0.5 --near-miss 2 --seed "$((seed + 2))" --quiet
"$TESSERA_BIN" analyze "$w/r.obj" -o "$w/r_surface" --match surface --quiet
$check "$w/r_surface" "$w/r.obj" "$w/r.truth.json"
# the same decisions on every device and thread count, the same bytes on the C path whatever the
# thread count (as in test_analyze: OpenCL moments differ from the C path's in the last bits,
# which may move a printed digit of a transform)
"$TESSERA_BIN" analyze "$w/r.obj" -o "$w/r_surface_cpu" --match surface --quiet --device cpu
OMP_NUM_THREADS=1 "$TESSERA_BIN" analyze "$w/r.obj" -o "$w/r_surface_1t" --match surface --quiet --device cpu
[ "$(structure "$w/r_surface")" = "$(structure "$w/r_surface_cpu")" ] || fail "--match surface: default device and --device cpu disagree"
[ "$(structure "$w/r_surface_cpu")" = "$(structure "$w/r_surface_1t")" ] || fail "--match surface: 1 thread and all threads disagree"
cmp -s "$w/r_surface_cpu/scene.x3d" "$w/r_surface_1t/scene.x3d" || fail "--match surface: scene.x3d differs with the thread count"
cmp -s "$w/r_surface_cpu/scene.glb" "$w/r_surface_1t/scene.glb" || fail "--match surface: scene.glb differs with the thread count"
cmp -s "$w/r_surface_cpu/report.json" "$w/r_surface_1t/report.json" 2>/dev/null || python3 -c '
import json, sys
a, b = (json.load(open(d + "/report.json"))["surface"] for d in sys.argv[1:3])
if any(a[k] != b[k] for k in ("max_distance_exact", "max_distance_x3d", "max_distance_glb")):
    sys.exit("surface distances differ with the thread count: %r / %r" % (a, b))' "$w/r_surface_cpu" "$w/r_surface_1t" \
  || fail "--match surface: the surface check depends on the thread count"
"$TESSERA_BIN" analyze "$w/r.obj" -o "$w/r_default" --quiet
"$TESSERA_BIN" analyze "$w/r.obj" -o "$w/r_mesh" --match mesh --quiet
for f in scene.x3d scene.glb flat.x3d flat.glb; do cmp -s "$w/r_default/$f" "$w/r_mesh/$f" || fail "--match mesh changes $f"; done
$check "$w/r_mesh" "$w/r.obj" "$w/r.truth.json"
# the flat references do not depend on the mode
for f in flat.x3d flat.glb; do cmp -s "$w/r_mesh/$f" "$w/r_surface/$f" || fail "--match surface changes $f"; done
if [ -f "${TESSERA_NODE_MODULES:-}/gltf-validator/package.json" ] && command -v node >/dev/null; then
  NODE_PATH="$TESSERA_NODE_MODULES" node "$TESSERA_SOURCE_DIR/tests/gltf_validate.js" "$w/cad_surface/scene.glb" "$w/r_surface/scene.glb" \
    || fail "the glTF validator reports errors on the --match surface files"
fi
# a tile of more than 8192 triangles is measured on the OpenCL device (when there is one): the
# same distances as the C path
"$TESSERA_GEN_BIN" shape uv_sphere "$w/sphere.ply" --segments 96 --rings 48 >/dev/null
"$TESSERA_BIN" analyze "$w/sphere.ply" -o "$w/sphere_dev" --match surface --quiet
"$TESSERA_BIN" analyze "$w/sphere.ply" -o "$w/sphere_cpu" --match surface --quiet --device cpu
python3 -c '
import json, sys
a, b = (json.load(open(d + "/report.json"))["surface"] for d in sys.argv[1:3])
for k in ("max_distance_exact", "max_distance_x3d", "max_distance_glb"):
    if abs(a[k] - b[k]) > 1e-12 * a["tolerance"] / 1e-6 or not a[k] <= a["tolerance"]:
        sys.exit("sphere: %s %.17g on the default device, %.17g on the C path (bound %.3g)" % (k, a[k], b[k], a["tolerance"]))' \
  "$w/sphere_dev" "$w/sphere_cpu" || fail "--match surface: device and C path measure differently"
# a bad value is a usage error naming the option
rc=0
"$TESSERA_BIN" analyze "$w/cad.obj" -o "$w/bad_match" --match foo 2>"$w/bad.stderr" || rc=$?
[ "$rc" = 2 ] || fail "--match foo: exit status $rc, not 2"
grep -q -- '--match' "$w/bad.stderr" || fail "--match foo: the message does not name the option: $(cat "$w/bad.stderr")"
[ ! -e "$w/bad_match" ] || fail "--match foo: output written"
# ε far below the float32 rounding of scene.glb: each tile's check tolerance includes the rounding
# of the file's numbers (docs/tolerances.md, Tile tolerance), so the output is written, re-read and
# found within it, and scene.glb's distance is above ε x the diagonal (what the check allowed before)
"$TESSERA_BIN" analyze "$w/cad.obj" -o "$w/too_tight" --match surface --tolerance 1e-10 --quiet 2>"$w/tight.stderr" ||
  fail "--tolerance 1e-10: exit $?: $(cat "$w/tight.stderr")"
$check "$w/too_tight" "$w/cad.obj"
python3 -c 'import json, sys
r = json.load(open(sys.argv[1])); s = r["surface"]
sys.exit(0 if s["max_distance_glb"] > r["options"]["tolerance"] * r["input"]["diagonal"] and s["flat_tiles"] == 0 else
         "--tolerance 1e-10: %r" % s)' "$w/too_tight/report.json" || fail "--tolerance 1e-10: the rounding was not what the check allowed"

# ---- the small shared scenes
if [ -d "${TESSERA_SHARED_DATA:-/nonexistent}/scenes" ]; then
  cache="${TESSERA_SHARED_CACHE:-$w}"
  mkdir -p "$cache"
  for name in scrub_pine mori_knob; do # (the Conference room is too large for the Python check)
    src="$TESSERA_SHARED_DATA/scenes/$name.obj.xz"
    [ -f "$src" ] || { echo "test_analyze_surface: $src absent, skipped"; continue; }
    obj="$cache/$name.obj"
    [ -s "$obj" ] || { xz -dc "$src" >"$obj.tmp.$$" && mv "$obj.tmp.$$" "$obj"; }
    "$TESSERA_BIN" analyze "$obj" -o "$w/$name" --match surface --quiet
    $check "$w/$name" "$obj"
  done
else
  echo "test_analyze_surface: ../shared/data/scenes absent; shared scenes skipped"
fi
rm -rf "$w"
echo "test_analyze_surface: all checks passed (seed $seed)"

