#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# `tessera local-symmetries IN --json OUT --full` end to end (run by ctest; environment from
# tests/CMakeLists.txt). Fresh seed each run, printed; TESSERA_TEST_SEED replays.
#  1. hierarchical scenes (tessera-gen scene --hierarchy: chairs, tables, groups, mirrored groups,
#     re-meshed tiles, near misses) as indexed meshes and as shuffled soups, checked against their
#     ground truth by tests/check_local_symmetries.py: every copy map of a part, object or group
#     is a local symmetry whose pairs cover all its tiles, every local symmetry is explained by
#     the truth, every supporting pair is mapped exactly (near misses are not merged);
#  2. revolution and spherical tiles (64 segments at tolerance 1e-3): they join the discrete
#     clusters as continuous pairs, checked the same way;
#     All of this with --mapping all-pairs (the thesis's §8.3.5 mapping); the default reference
#     mapping is checked the same way but for completeness (its maps are those between reference
#     components and onto their copies), and tests/check_reference_mapping.py shows it equivalent
#     to all-pairs on every scene: each of its clusters is an all-pairs cluster, every all-pairs
#     cluster's pairs between two components are one of its clusters conjugated by the copy maps
#     (also on a mirrored, re-meshed soup with near misses; Conference: test_local_symmetries_conference);
#  3. determinism: --device cpu, --device opencl and --threads 1 give the same JSON (timings and
#     the device name aside); with --no-reduction the same local symmetries as all-pairs come out;
#  4. bad input: a missing file, bad option values: one line on stderr, non-zero exit, no output.
set -euo pipefail
: "${TESSERA_BIN:?}" "${TESSERA_GEN_BIN:?}" "${TESSERA_SOURCE_DIR:?}"
seed="${TESSERA_TEST_SEED:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}"
echo "test_local_symmetries: seed $seed (TESSERA_TEST_SEED=$seed replays)"
trap 'echo "test_local_symmetries: FAILED at line $LINENO (seed $seed)"' ERR
check="python3 $TESSERA_SOURCE_DIR/tests/check_local_symmetries.py"
equiv="python3 $TESSERA_SOURCE_DIR/tests/check_reference_mapping.py"
w="$PWD/local_symmetries_work"
rm -rf "$w" && mkdir -p "$w"
fail() { echo "test_local_symmetries: FAIL: $*"; echo "test_local_symmetries: seed $seed"; exit 1; }

# ---- 1. hierarchical scenes
"$TESSERA_GEN_BIN" scene "$w/a.ply" --hierarchy --levels 3 --rows 1 --cols 2 --chairs 2 --triangles 3000 \
  --mirrored-groups 0.5 --seed "$seed" --quiet
"$TESSERA_BIN" local-symmetries "$w/a.ply" --json "$w/a.json" --full --quiet
"$TESSERA_BIN" local-symmetries "$w/a.ply" --json "$w/a_all.json" --full --mapping all-pairs --quiet
$check "$w/a_all.json" "$w/a.hierarchy.json"
$check "$w/a.json" "$w/a.hierarchy.json" --reference-mapping
$equiv "$w/a_all.json" "$w/a.json"
# the checker must notice a lost cluster: drop the reference mapping's largest one
python3 - "$w/a.json" "$w/a_lost.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
ls = d["local_symmetries"]
del ls[max(range(len(ls)), key=lambda k: len(ls[k]["tile_pairs"]))]
json.dump(d, open(sys.argv[2], "w"))
PY
if $equiv "$w/a_all.json" "$w/a_lost.json" >/dev/null; then fail "check_reference_mapping.py accepts a lost cluster"; fi
"$TESSERA_GEN_BIN" scene "$w/b.ply" --hierarchy --levels 2 --chairs 3 --triangles 4000 --soup --shuffle \
  --seed "$((seed + 1))" --quiet
"$TESSERA_BIN" local-symmetries "$w/b.ply" --json "$w/b.json" --full --quiet
"$TESSERA_BIN" local-symmetries "$w/b.ply" --json "$w/b_all.json" --full --mapping all-pairs --quiet
$check "$w/b_all.json" "$w/b.hierarchy.json"
$check "$w/b.json" "$w/b.hierarchy.json" --reference-mapping
$equiv "$w/b_all.json" "$w/b.json"
# mirrored groups, re-meshed copies and near misses, as a shuffled soup (the copy maps
# of the reference mapping must carry the tiles' frames, re-meshed ones included)
"$TESSERA_GEN_BIN" scene "$w/d.ply" --hierarchy --levels 3 --rows 1 --cols 2 --chairs 2 --triangles 4000 \
  --mirrored-groups 0.5 --remeshed 0.3 --near-miss 1 --soup --shuffle --seed "$((seed + 3))" --quiet
"$TESSERA_BIN" local-symmetries "$w/d.ply" --json "$w/d.json" --full --quiet
"$TESSERA_BIN" local-symmetries "$w/d.ply" --json "$w/d_all.json" --full --mapping all-pairs --quiet
$check "$w/d_all.json" "$w/d.hierarchy.json"
$equiv "$w/d_all.json" "$w/d.json"

# ---- 2. revolution and spherical tiles; also with a seed CI met (4194526600: a 64-fold leg's
# principal axis 0.01 rad off lost chair pairs in the all-pairs mapping)
"$TESSERA_GEN_BIN" scene "$w/c0.ply" --hierarchy --levels 2 --chairs 2 --triangles 6000 --segments 64 --tolerance 1e-3 \
  --seed "$((4194526600 + 2))" --quiet
"$TESSERA_BIN" local-symmetries "$w/c0.ply" --json "$w/c0_all.json" --full --tolerance 1e-3 --mapping all-pairs --quiet
$check "$w/c0_all.json" "$w/c0.hierarchy.json"
"$TESSERA_GEN_BIN" scene "$w/c.ply" --hierarchy --levels 2 --chairs 2 --triangles 6000 --segments 64 --tolerance 1e-3 \
  --seed "$((seed + 2))" --quiet
"$TESSERA_BIN" local-symmetries "$w/c.ply" --json "$w/c.json" --full --tolerance 1e-3 --quiet
"$TESSERA_BIN" local-symmetries "$w/c.ply" --json "$w/c_all.json" --full --tolerance 1e-3 --mapping all-pairs --quiet
$check "$w/c_all.json" "$w/c.hierarchy.json"
$check "$w/c.json" "$w/c.hierarchy.json" --reference-mapping
$equiv "$w/c_all.json" "$w/c.json"
python3 - "$w/c.json" <<'PY' || fail "no continuous tile joined a local symmetry"
import json, sys
d = json.load(open(sys.argv[1]))
assert d["mappings"]["continuous_pairs"] > 0 and sum(s["joined"] for s in d["local_symmetries"]) > 0
PY

# ---- 3. determinism
# the devices compute the moments (and so the tiles' frames) in other orders: maps agree to
# 1e-7 (rotations) and 1e-7 D (translations), everything else exactly (docs/tolerances.md)
same() { python3 - "$1" "$2" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for d in (a, b):
    for k in ("timing_s", "device", "input"):
        d.pop(k)
    d["mappings"].pop("construction_s")
    d.get("reference_mapping", {}).pop("time_s", None)
ca, cb = (d.get("reference_mapping", {}).pop("component_maps", []) for d in (a, b))
assert len(ca) == len(cb) and all(x[0] == y[0] for x, y in zip(ca, cb)), "component classes differ"
assert all(abs(u - v) <= 1e-7 for x, y in zip(ca, cb) for u, v in zip(x[1:10], y[1:10])), "copy maps differ"
assert all(abs(u - v) <= 1e-7 * a["diagonal"] for x, y in zip(ca, cb) for u, v in zip(x[10:], y[10:])), "copy maps differ"
ta, tb = (d["graph"].pop("tile_centroids", []) for d in (a, b))
assert len(ta) == len(tb) and all(abs(u - v) <= 1e-7 * a["diagonal"] for x, y in zip(ta, tb) for u, v in zip(x, y)), \
    "tile centroids differ"
la, lb = a.pop("local_symmetries"), b.pop("local_symmetries")
assert a == b, "statistics differ"
assert len(la) == len(lb), "%d vs %d local symmetries" % (len(la), len(lb))
tol = 1e-7 * a["diagonal"]
for x, y in zip(la, lb):
    for k in ("proper", "pairs", "tile_pairs", "joined", "continuous_pairs"):
        assert x[k] == y[k], "local symmetries differ in " + k
    assert max(abs(u - v) for r, s in zip(x["rotation"], y["rotation"]) for u, v in zip(r, s)) <= 1e-7
    assert max(abs(u - v) for u, v in zip(x["translation"], y["translation"])) <= tol
PY
}
"$TESSERA_BIN" local-symmetries "$w/a.ply" --json "$w/a_cpu.json" --full --device cpu --quiet
"$TESSERA_BIN" local-symmetries "$w/a.ply" --json "$w/a_t1.json" --full --device cpu --threads 1 --quiet
if [ "${TESSERA_ALLOW_NO_OPENCL:-0}" = 1 ] && ! "$TESSERA_BIN" devices 2>/dev/null | grep -q "fp64"; then
  cp "$w/a_cpu.json" "$w/a_cl.json"
else
  "$TESSERA_BIN" local-symmetries "$w/a.ply" --json "$w/a_cl.json" --full --device opencl --quiet
fi
for v in cpu t1 cl; do same "$w/a.json" "$w/a_$v.json" || fail "a_$v.json differs from a.json"; done
cmp -s <(python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(json.dumps(d['local_symmetries']))" "$w/a_cpu.json") \
  <(python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(json.dumps(d['local_symmetries']))" "$w/a_t1.json") \
  || fail "the C path with 1 thread and with all threads differ"
"$TESSERA_BIN" local-symmetries "$w/a.ply" --json "$w/a_basic.json" --full --no-reduction --quiet
python3 - "$w/a_all.json" "$w/a_basic.json" <<'PY' || fail "--no-reduction gives other local symmetries"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
key = lambda s: (s["proper"], tuple(map(tuple, s["tile_pairs"])))
assert b["mappings"]["reduced"] == b["mappings"]["basic"]
assert sorted(map(key, a["local_symmetries"])) == sorted(map(key, b["local_symmetries"])), "clusters differ"
PY

# ---- 4. bad input
bad() { # expected-exit args...
  local want="$1"; shift
  set +e
  "$TESSERA_BIN" local-symmetries "$@" >"$w/bad.out" 2>"$w/bad.err"
  local rc=$?
  set -e
  [ "$rc" = "$want" ] || fail "local-symmetries $* exited $rc, expected $want: $(cat "$w/bad.err")"
  [ "$(grep -c . "$w/bad.err")" -ge 1 ] || fail "local-symmetries $*: no error message"
  [ "$(head -1 "$w/bad.err" | grep -c 'tessera')" = 1 ] || fail "local-symmetries $*: the error does not say tessera"
  [ ! -e "$w/bad.json" ] || fail "local-symmetries $*: output written"
}
bad 1 "$w/missing.ply" --json "$w/bad.json"
grep -q "missing.ply" "$w/bad.err" || fail "the missing file is not named"
bad 2 "$w/a.ply" --json "$w/bad.json" --sigma 1
bad 2 "$w/a.ply" --json "$w/bad.json" --sigma x
bad 2 "$w/a.ply" --json "$w/bad.json" --neighbour-distance -1
bad 2 "$w/a.ply" --json "$w/bad.json" --neighbour-distance 2
bad 2 "$w/a.ply" --json "$w/bad.json" --tolerance 0
bad 2 "$w/a.ply" --json "$w/bad.json" --frobnicate
bad 2 "$w/a.ply" --json "$w/bad.json" --mapping some
bad 2 "$w/a.ply"
printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1 2\n' >"$w/broken.ply"
bad 1 "$w/broken.ply" --json "$w/bad.json"
grep -q "broken.ply" "$w/bad.err" || fail "the broken file is not named"
echo "test_local_symmetries: all checks passed (seed $seed)"
