#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# `tessera analyze IN -o OUTDIR` end to end (run by ctest; environment from tests/CMakeLists.txt).
#  1. generated scenes (fresh seed each run, printed; TESSERA_TEST_SEED replays): the output files
#     re-read and expanded by tests/check_analyze.py match the input one to one within the
#     tolerance, the stored meshes and triangles equal the ground-truth optimum;
#  2. the Khronos glTF validator finds no error in scene.glb / flat.glb;
#  3. the same structure on the C reference path, on OpenCL and with one thread (determinism);
#  4. progress lines only with --verbose (stderr is not a terminal here), nothing with --quiet;
#  5. bad input: one line on stderr naming the file, non-zero exit, no output file;
#  6. the scenes of ../shared/data/scenes when present: lossless, checked the same way;
# The hierarchy of instances on generated hierarchical scenes: tests/test_analyze_hierarchy.sh.
# --match surface is tested by tests/test_analyze_surface.sh.
set -euo pipefail
: "${TESSERA_BIN:?}" "${TESSERA_GEN_BIN:?}" "${TESSERA_SOURCE_DIR:?}"
seed="${TESSERA_TEST_SEED:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}"
skipped="" # whole parts left out (the validator, the shared scenes): the test then exits 77
echo "test_analyze: seed $seed (TESSERA_TEST_SEED=$seed replays)"
trap 'echo "test_analyze: FAILED at line $LINENO (seed $seed)"' ERR
check="python3 $TESSERA_SOURCE_DIR/tests/check_analyze.py"
w="$PWD/analyze_work"
rm -rf "$w" && mkdir -p "$w"
fail() { echo "test_analyze: FAIL: $*"; echo "test_analyze: seed $seed"; exit 1; }

# ---- 1. generated scenes against their ground truth
"$TESSERA_GEN_BIN" scene "$w/a.ply" --obj --triangles 30000 --shapes 7 --mirrored 0.4 --remeshed 0.15 --seed "$seed" --quiet
"$TESSERA_BIN" analyze "$w/a.ply" -o "$w/a" --quiet >"$w/a.stdout" 2>"$w/a.stderr" || fail "analyze a.ply: exit $? (over 128: killed by signal minus 128): $(cat "$w/a.stderr")"
[ ! -s "$w/a.stdout" ] && [ ! -s "$w/a.stderr" ] || fail "--quiet printed something"
for f in report.json scene.x3d flat.x3d scene.glb flat.glb hierarchy.json hierarchy.dot hierarchy.svg; do [ -s "$w/a/$f" ] || fail "a/$f missing"; done
[ -z "$(find "$w/a" -name '.tessera-tmp*')" ] || fail "temporary directory left behind"
$check "$w/a" "$w/a.obj" "$w/a.truth.json"
# an unindexed soup (every triangle its own three vertices) must be welded back first
"$TESSERA_GEN_BIN" scene "$w/b.ply" --obj --soup --triangles 12000 --shapes 5 --near-miss 3 --seed "$((seed + 1))" --quiet
"$TESSERA_BIN" analyze "$w/b.obj" -o "$w/b" --quiet
$check "$w/b" "$w/b.obj" "$w/b.truth.json"

# ---- 2. the Khronos glTF validator
if [ -f "${TESSERA_NODE_MODULES:-}/gltf-validator/package.json" ] && command -v node >/dev/null; then
  NODE_PATH="$TESSERA_NODE_MODULES" node "$TESSERA_SOURCE_DIR/tests/gltf_validate.js" "$w/a/scene.glb" "$w/a/flat.glb" "$w/b/scene.glb" \
    || fail "the glTF validator reports errors"
elif [ "${TESSERA_REQUIRE_GLTF_VALIDATOR:-0}" = 1 ]; then
  fail "gltf-validator is not installed in ${TESSERA_NODE_MODULES:-?} (scripts/test.sh installs it with npm)"
else
  echo "test_analyze: gltf-validator not installed; validator step skipped (scripts/test.sh requires it)"
  skipped="$skipped the glTF validator;"
fi

# ---- 3. determinism: same classes, meshes and per-tile decisions on every path
structure() { python3 -c '
import json, sys
r = json.load(open(sys.argv[1]))
print(json.dumps([r["figures"]["stored_meshes"], r["figures"]["mirrored_instances"],
                  [(t["class"], t["mesh"], t["mirrored"]) for t in r["tiles"]], [m["tile"] for m in r["meshes"]]]))' "$1/report.json"; }
"$TESSERA_BIN" analyze "$w/a.ply" -o "$w/a_cpu" --quiet --device cpu
OMP_NUM_THREADS=1 "$TESSERA_BIN" analyze "$w/a.ply" -o "$w/a_1t" --quiet --device cpu
[ "$(structure "$w/a")" = "$(structure "$w/a_cpu")" ] || fail "default device and --device cpu disagree"
[ "$(structure "$w/a_cpu")" = "$(structure "$w/a_1t")" ] || fail "1 thread and all threads disagree"
cmp -s "$w/a_cpu/scene.x3d" "$w/a_1t/scene.x3d" || fail "scene.x3d differs with the thread count"
cmp -s "$w/a_cpu/scene.glb" "$w/a_1t/scene.glb" || fail "scene.glb differs with the thread count"

# ---- 4. progress on stderr
"$TESSERA_BIN" analyze "$w/b.obj" -o "$w/b2" --verbose >/dev/null 2>"$w/verbose.stderr"
grep -q 'lossless check' "$w/verbose.stderr" || fail "--verbose shows no progress"
"$TESSERA_BIN" analyze "$w/b.obj" -o "$w/b3" >"$w/plain.stdout" 2>"$w/plain.stderr"
[ ! -s "$w/plain.stderr" ] || fail "progress printed although stderr is not a terminal: $(head -2 "$w/plain.stderr")"
grep -q 'stored meshes' "$w/plain.stdout" || fail "no summary line on stdout"

# ---- 5. bad input
bad() { # bad NAME FILE: analyze must fail with one line naming FILE and write nothing
  local name="$1" file="$2" out="$w/bad_$1"
  if "$TESSERA_BIN" analyze "$file" -o "$out" >"$w/bad.stdout" 2>"$w/bad.stderr"; then fail "$name: exit 0"; fi
  [ "$(wc -l <"$w/bad.stderr")" = 1 ] || fail "$name: $(wc -l <"$w/bad.stderr") lines on stderr: $(cat "$w/bad.stderr")"
  grep -qF "$file" "$w/bad.stderr" || fail "$name: the message does not name the file: $(cat "$w/bad.stderr")"
  [ -z "$(ls -A "$out" 2>/dev/null)" ] || fail "$name: output left behind: $(ls -A "$out")"
  echo "test_analyze: bad input $name: $(cat "$w/bad.stderr")"
}
bad missing "$w/does-not-exist.obj"
: >"$w/empty.obj" && bad empty "$w/empty.obj"
head -c 4096 /dev/urandom >"$w/garbage.ply" && bad garbage "$w/garbage.ply"
head -c 3000 "$w/a.ply" >"$w/truncated.ply" && bad truncated "$w/truncated.ply"
printf 'v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n' >"$w/nan.obj" && bad nan "$w/nan.obj"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n' >"$w/range.obj" && bad index_range "$w/range.obj"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\n' >"$w/notris.obj" && bad no_triangles "$w/notris.obj"
# a PLY header line without a keyword (Blender 2.47's "Created by ..."): read as a comment, exit 0,
# one warning on stderr naming the file and the line; with --quiet no warning
{ printf 'ply\nformat ascii 1.0\nCreated by Blender3D 247 - www.blender.org\nelement vertex 4\nproperty float x\n'
  printf 'property float y\nproperty float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n'
  printf '0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n'; } >"$w/blender247.ply"
"$TESSERA_BIN" analyze "$w/blender247.ply" -o "$w/blender247" >/dev/null 2>"$w/warn.stderr" || fail "keyword-less PLY header line: exit $?"
grep -qF "warning: $w/blender247.ply:3: unknown PLY header keyword 'Created'" "$w/warn.stderr" \
  || fail "keyword-less PLY header line: no warning naming file and line: $(cat "$w/warn.stderr")"
"$TESSERA_BIN" analyze "$w/blender247.ply" -o "$w/blender247q" --quiet 2>"$w/warn.stderr" && [ ! -s "$w/warn.stderr" ] \
  || fail "--quiet: $(cat "$w/warn.stderr")"
# an output path that is a regular file
: >"$w/plainfile"
if "$TESSERA_BIN" analyze "$w/b.obj" -o "$w/plainfile" --quiet 2>"$w/bad.stderr"; then fail "-o onto a file: exit 0"; fi
grep -qF "$w/plainfile" "$w/bad.stderr" || fail "-o onto a file: message does not name it"
[ ! -s "$w/plainfile" ] || fail "-o onto a file: the file was written"

# ---- the constructive symmetry CLI on the assemblies (tessera symmetry --constructive)
for spec in pliers:C2:2 three_spheres:D3h:12 icosahedral:Ih:120; do
  IFS=: read -r name group order <<<"$spec"
  "$TESSERA_GEN_BIN" assembly "$name" "$w/$name.ply" >/dev/null
  for method in --constructive ""; do
    "$TESSERA_BIN" symmetry "$w/$name.ply" --json "$w/$name.json" --per-tile $method --quiet
    python3 -c '
import json, sys
r = json.load(open(sys.argv[1]))
g = r["whole"]
want = "constructive" if sys.argv[4] else "single-shape"
ok = g["group"] == sys.argv[2] and g["order"] == int(sys.argv[3]) and len(g["elements"]) == int(sys.argv[3]) and r["method"] == want
ok = ok and len(r["tiles"]) >= 3
if not ok: sys.exit("symmetry %s: %s (%d) by %s, expected %s (%s)" % (sys.argv[1], g["group"], g["order"], r["method"], sys.argv[2], sys.argv[3]))'       "$w/$name.json" "$group" "$order" "$method" || fail "symmetry $method on $name"
  done
done

# ---- 6. the shared scenes
if [ -d "${TESSERA_SHARED_DATA:-/nonexistent}/scenes" ]; then
  cache="${TESSERA_SHARED_CACHE:-$w}"
  mkdir -p "$cache"
  for name in scrub_pine mori_knob conference; do
    src="$TESSERA_SHARED_DATA/scenes/$name.obj.xz"
    [ -f "$src" ] || { echo "test_analyze: $src absent, skipped"; continue; }  # one file of a present folder: said, not a skip
    obj="$cache/$name.obj"
    [ -s "$obj" ] || { xz -dc "$src" >"$obj.tmp" && mv "$obj.tmp" "$obj"; }
    "$TESSERA_BIN" analyze "$obj" -o "$w/$name" --quiet
    $check "$w/$name" "$obj"
  done
else
  echo "test_analyze: ../shared/data/scenes absent; shared scenes skipped"
  skipped="$skipped the shared scenes;"
fi
rm -rf "$w"
# a part left out makes the whole test a skip (exit 77, SKIP_RETURN_CODE), never a silent pass
if [ -n "$skipped" ]; then
  echo "test_analyze: the other checks passed, but skipped:$skipped (seed $seed)"
  exit 77
fi
echo "test_analyze: all checks passed (seed $seed)"
