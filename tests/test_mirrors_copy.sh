#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# analyze --mirrors copy, run by ctest on generated scenes (fresh seed each run, printed;
# TESSERA_TEST_SEED replays): every output is matched triangle for triangle against the input by
# tests/check_analyze.py (lossless, or the surface check), and tests/check_mirrors_copy.py compares
# it with the --mirrors instance run of the same input: no transform with a negative determinant
# in scene.x3d or scene.glb, the counts in report.json, one twin per stored mesh with mirrored
# instances, shared by all of them. Scenes: mirrored copies of chiral shapes (default hierarchy,
# --hierarchy none, --match surface), and mirrored groups (the instance run has improper arcs).
set -euo pipefail
: "${TESSERA_BIN:?}" "${TESSERA_GEN_BIN:?}" "${TESSERA_SOURCE_DIR:?}"
seed="${TESSERA_TEST_SEED:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}"
echo "test_mirrors_copy: seed $seed (TESSERA_TEST_SEED=$seed replays)"
fail() { echo "test_mirrors_copy: FAIL: $*"; echo "test_mirrors_copy: seed $seed"; exit 1; }
trap 'echo "test_mirrors_copy: FAILED at line $LINENO (seed $seed)"' ERR
w="$PWD/mirrors_copy_work"
rm -rf "$w" && mkdir -p "$w"
check="python3 $TESSERA_SOURCE_DIR/tests/check_analyze.py"
compare="python3 $TESSERA_SOURCE_DIR/tests/check_mirrors_copy.py"
figure() { python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["figures"][sys.argv[2]])' "$1/report.json" "$2"; }
negative_nodes() { python3 -c '
import json, struct, sys
d = open(sys.argv[1], "rb").read(); n, = struct.unpack_from("<I", d, 12); doc = json.loads(d[20:20 + n])
def det(m): return m[0]*(m[5]*m[10]-m[9]*m[6]) - m[4]*(m[1]*m[10]-m[9]*m[2]) + m[8]*(m[1]*m[6]-m[5]*m[2])
print(sum(1 for x in doc.get("nodes", []) if ("matrix" in x and det(x["matrix"]) < 0) or
          ("scale" in x and x["scale"][0]*x["scale"][1]*x["scale"][2] < 0)))' "$1/scene.glb"; }

# 1. mirrored copies of chiral shapes: a seed whose scene has mirrored instances (most have)
s="$seed" found=0
for try in 0 1 2 3 4 5; do
  s=$((seed + try))
  "$TESSERA_GEN_BIN" scene "$w/a.ply" --obj --triangles 16000 --shapes 7 --mirrored 0.6 --remeshed 0.15 --seed "$s" --quiet
  "$TESSERA_BIN" analyze "$w/a.obj" -o "$w/a_instance" --quiet
  if [ "$(figure "$w/a_instance" mirrored_instances)" -gt 0 ]; then found=1; break; fi
done
[ "$found" = 1 ] || fail "six generated scenes without a mirrored instance"
$check "$w/a_instance" "$w/a.obj"
for variant in "" "--hierarchy none" "--match surface"; do
  tag="$(echo "x$variant" | tr -cd 'a-z')"
  # shellcheck disable=SC2086
  "$TESSERA_BIN" analyze "$w/a.obj" -o "$w/a_i_$tag" --quiet $variant
  # shellcheck disable=SC2086
  "$TESSERA_BIN" analyze "$w/a.obj" -o "$w/a_c_$tag" --quiet --mirrors copy $variant 2>"$w/stderr" ||
    fail "analyze --mirrors copy $variant (scene seed $s): $(cat "$w/stderr")"
  $check "$w/a_c_$tag" "$w/a.obj" || fail "--mirrors copy $variant: the output is not the input (scene seed $s)"
  $compare "$w/a_i_$tag" "$w/a_c_$tag" || fail "--mirrors copy $variant against --mirrors instance (scene seed $s)"
  [ "$(negative_nodes "$w/a_i_$tag")" -gt 0 ] || fail "--mirrors instance $variant: no mirrored node to remove"
done

# 2. mirrored groups: improper pattern instances become no arc of the hierarchy
"$TESSERA_GEN_BIN" scene "$w/g.ply" --obj --hierarchy --levels 2 --rows 2 --cols 3 --chairs 3 --triangles 6000 \
  --mirrored-groups 0.5 --seed "$seed" --quiet
"$TESSERA_BIN" analyze "$w/g.obj" -o "$w/g_instance" --quiet
"$TESSERA_BIN" analyze "$w/g.obj" -o "$w/g_copy" --quiet --mirrors copy
$check "$w/g_copy" "$w/g.obj" || fail "mirrored groups, --mirrors copy: the output is not the input"
$compare "$w/g_instance" "$w/g_copy" || fail "mirrored groups: --mirrors copy against --mirrors instance"
echo "test_mirrors_copy: mirrored groups: $(negative_nodes "$w/g_instance") improper nodes with --mirrors instance, 0 with copy"
rm -rf "$w"
echo "test_mirrors_copy: ok"
