#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# scene.glb read by a real client that keeps the instancing: Blender's own glTF importer
# (Debian's blender, `blender -b --factory-startup`, tests/blender/import_glb.py) must make one
# mesh datablock per stored mesh and one mesh object per tile, and the objects' world-space
# triangles must be the input's, winding included, less exactly the faces Blender's mesh
# validation drops, which tests/check_blender_import.py predicts from the input alone (a face with
# two equal welded corners, a face repeating another's welded corners); the mirrored objects'
# normals, as Blender computes them, must face like the input's (checks a-d in the checker). Inputs:
#  1. a fixed case: three copies (one translated, one mirrored) of a chiral tetrahedron carrying a
#     duplicate face of the other winding, a face with a repeated corner and a zero-area face;
#  2. generated scenes (fresh seed each run, printed; TESSERA_TEST_SEED replays): a hierarchical
#     one (levels 3, the last top-level instance mirrored, re-meshed tiles) and a flat one of
#     chiral shapes with mirrored and re-meshed copies; on these and on the fixed case the
#     checker's negative controls (its input broken in memory) must each fail their check;
#  3. the shared Conference scene (../shared/data/scenes/conference.obj.xz) when present.
# Skips (exit 77) without blender or numpy unless TESSERA_REQUIRE_BLENDER=1 (scripts/test.sh sets
# it), and when ../shared/data is absent, after the other parts.
set -euo pipefail
: "${TESSERA_BIN:?}" "${TESSERA_GEN_BIN:?}" "${TESSERA_SOURCE_DIR:?}"
seed="${TESSERA_TEST_SEED:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}"
skipped="" # whole parts left out (the shared scene): the test then exits 77
echo "test_blender_import: seed $seed (TESSERA_TEST_SEED=$seed replays)"
trap 'echo "test_blender_import: FAILED at line $LINENO (seed $seed)"' ERR
fail() { echo "test_blender_import: FAIL: $*"; echo "test_blender_import: seed $seed"; exit 1; }
missing() {
  if [ "${TESSERA_REQUIRE_BLENDER:-0}" = 1 ]; then fail "$* (scripts/debian-packages.txt lists it)"; fi
  echo "test_blender_import: $*; skipped (scripts/test.sh requires it)"
  exit 77
}
command -v blender >/dev/null || missing "blender is not installed (Debian package blender)"
# numpy for the checker: the first python3 on PATH need not be Debian's, which Blender uses
py=""
for p in python3 /usr/bin/python3; do
  if command -v "$p" >/dev/null && "$p" -c 'import numpy' 2>/dev/null; then py="$p"; break; fi
done
[ -n "$py" ] || missing "numpy is not installed (Debian package python3-numpy)"
check="$py $TESSERA_SOURCE_DIR/tests/check_blender_import.py"
w="$PWD/blender_import_work"
rm -rf "$w" && mkdir -p "$w"

# case NAME INPUT.obj [checker options]: analyze, import scene.glb in Blender, check
case_() {
  local name="$1" obj="$2" t0 t1 t2
  shift 2
  t0=$(date +%s%N)
  "$TESSERA_BIN" analyze "$obj" -o "$w/$name" --quiet 2>"$w/$name.stderr" || fail "analyze $name: exit $?: $(cat "$w/$name.stderr")"
  t1=$(date +%s%N)
  blender -b --factory-startup --python-exit-code 1 --python "$TESSERA_SOURCE_DIR/tests/blender/import_glb.py" -- \
    "$w/$name/scene.glb" "$w/$name.blender.json" >"$w/$name.blender.log" 2>&1 \
    || fail "blender on $name/scene.glb: exit $?: $(tail -5 "$w/$name.blender.log")"
  t2=$(date +%s%N)
  $check "$obj" "$w/$name" "$w/$name.blender.json" "$@" || fail "$name (seed $seed)"
  echo "test_blender_import: $name: analyze $(((t1 - t0) / 1000000)) ms, blender $(((t2 - t1) / 1000000)) ms, check $((($(date +%s%N) - t2) / 1000000)) ms"
}

# ---- 1. the fixed case
"$py" - "$w/fixed.obj" <<'EOF'
import sys
# a chiral tetrahedron, faces outward, plus its face 0 again the other way round (a duplicate:
# Blender keeps one), a face on a corner written twice at one position (welded: two equal corners,
# Blender drops it) and a zero-area face on an edge (kept); the original, a translated copy and a
# mirrored one (x -> -x, faces turned to face outward)
P = [(0, 0, 0), (2, 0, 0), (0.3, 1.7, 0.2), (0.6, 0.4, 1.3)]
F = [(0, 2, 1), (0, 1, 3), (1, 2, 3), (0, 3, 2), (2, 0, 1), (0, 1, 4), (1, 5, 3)]
out, n = [], 0
for s, t in ((1, (0, 0, 0)), (1, (5, 1, 0)), (-1, (10, -1, 2))):
    Q = [(s * x + t[0], y + t[1], z + t[2]) for x, y, z in P]
    Q += [Q[1], tuple((a + b) / 2 for a, b in zip(Q[1], Q[3]))]
    out += ["v %.17g %.17g %.17g" % q for q in Q]
    out += ["f %d %d %d" % tuple(n + 1 + i for i in (f if s > 0 else (f[0], f[2], f[1]))) for f in F]
    n += len(Q)
open(sys.argv[1], "w").write("\n".join(out) + "\n")
EOF
case_ fixed "$w/fixed.obj" --mirrored --negative-controls

# ---- 2. generated scenes
"$TESSERA_GEN_BIN" scene "$w/hier.ply" --hierarchy --levels 3 --rows 2 --cols 2 --chairs 3 --triangles 8000 \
  --mirrored-last 1 --remeshed 0.2 --seed "$seed" --obj --quiet
case_ hier "$w/hier.obj" --mirrored --negative-controls
"$py" -c '
import json, sys
h = json.load(open(sys.argv[1]))["hierarchy"]
if h["depth"] < 2: sys.exit("no hierarchy: %r" % h)' "$w/hier/report.json" || fail "hier: scene.glb is not hierarchical"
# the chairs' symmetric parts (legs, boxes) are written as parts under their symmetries: Blender
# must then have made linked duplicates of each part's datablock (checked in a.)
"$py" -c '
import json, sys
f = json.load(open(sys.argv[1]))["figures"]
if f["symmetry_compressed_meshes"] < 1: sys.exit("no mesh written as a symmetry part: %r" % f)' "$w/hier/report.json" ||
  fail "hier: no symmetry part to import"
"$TESSERA_GEN_BIN" scene "$w/shapes.ply" --obj --triangles 12000 --shapes 5 --mirrored 0.6 --remeshed 0.15 \
  --seed "$((seed + 1))" --quiet
case_ shapes "$w/shapes.obj" --mirrored --negative-controls

# ---- 3. the shared Conference scene
src="${TESSERA_SHARED_DATA:-$TESSERA_SOURCE_DIR/../shared/data}/scenes/conference.obj.xz"
if [ -f "$src" ]; then
  xz -dc "$src" >"$w/conference.obj"
  case_ conference "$w/conference.obj" --mirrored
else
  echo "test_blender_import: $src absent; the Conference skipped"
  skipped="$skipped the Conference scene;"
fi
rm -rf "$w"
if [ -n "$skipped" ]; then
  echo "test_blender_import: the other checks passed, but skipped:$skipped (seed $seed)"
  exit 77
fi
echo "test_blender_import: all checks passed (seed $seed)"
