#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# `tessera patterns` (run by ctest; TESSERA_BIN, TESSERA_GEN_BIN from tests/CMakeLists.txt).
# 1. Hierarchical scenes (random seed, TESSERA_TEST_SEED replays) with mirrored groups, re-meshed
#    tiles, near misses and round (revolution, spherical) tiles: the closed patterns of the
#    symmetry method equal the generator's ground truth (tests/check_patterns.py: every truth
#    pattern found with its frequency, tile and instance counts, nothing extra); the reference
#    and all-pairs mappings give the same patterns; on the small ones the agglomerative method
#    too, and both list the same closed patterns; at σ = 4 and 8 on a scene where σ prunes the
#    lattice, the same closed patterns and every symmetry pattern in the agglomerative lattice.
# 2. The plane seat of Fig. 8.3 (two seats of 16 tiles, each with two mirrored 7-tile armrests,
#    built here): exactly 2 closed patterns, the armrest (frequency 4) and the seat (2).
# 3. Same output on --device cpu and opencl, 1 thread and all; bad input and the time limit:
#    one line, non-zero exit, no file.
set -u
seed="${TESSERA_TEST_SEED:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}"
echo "test_patterns: seed $seed (TESSERA_TEST_SEED=$seed replays)"
w="$PWD/patterns_work"
rm -rf "$w" && mkdir -p "$w"
here="$(cd "$(dirname "$0")" && pwd)"
fail() { echo "test_patterns: FAIL: $*"; echo "test_patterns: seed $seed"; exit 1; }
T="$TESSERA_BIN"
G="$TESSERA_GEN_BIN"

# --- 1. ground truth -----------------------------------------------------------------------
gen() { "$G" scene "$w/$1.ply" --hierarchy --quiet --seed "$seed" "${@:2}" || fail "tessera-gen $1 failed"; }
gen big --levels 3 --rows 1 --cols 2 --chairs 3 --near-miss 2 --triangles 3000 --mirrored-groups 0.5 --remeshed 0.2 --soup --shuffle
gen obj --levels 2 --chairs 2 --near-miss 1 --triangles 1000 --mirrored-groups 0.5 --remeshed 0.3
gen chairs --levels 1 --near-miss 0 --triangles 1000 --mirrored-groups 0.5 --remeshed 0.3
gen tables --levels 2 --chairs 1 --near-miss 0 --triangles 600 --mirrored-groups 0.5 --remeshed 0.2
for s in big obj chairs tables; do
  "$T" patterns "$w/$s.ply" --json "$w/$s.sym.json" --quiet || fail "$s: symmetry method failed"
  python3 "$here/check_patterns.py" "$w/$s.sym.json" "$w/$s.hierarchy.json" || fail "$s: symmetry method != truth"
done
# the default reference mapping and the thesis's all-pairs mapping (§8.3.5) give the same closed
# patterns (same instances, frequency, maximal flag), and every pattern the reference mapping lists
# is one of all-pairs' with the same figures; all-pairs may list a few more non-closed ones that
# only clusters pooling pairs of unrelated components support (host/local/local_symmetries.c)
for s in big obj chairs tables; do
  "$T" patterns "$w/$s.ply" --json "$w/$s.all.json" --mapping all-pairs --quiet || fail "$s: --mapping all-pairs failed"
  python3 - "$w/$s.all.json" "$w/$s.sym.json" <<'PY' || fail "$s: all-pairs and reference mappings give other patterns"
import json, sys
def pats(path):
    d = json.load(open(path))
    return {frozenset(frozenset(i) for i in p["instances"]): (p["tiles"], p["frequency"], p["closed"], p["maximal"])
            for p in d["patterns"]}
a, b = pats(sys.argv[1]), pats(sys.argv[2])
ca = {k: v for k, v in a.items() if v[2]}
cb = {k: v for k, v in b.items() if v[2]}
assert ca == cb, "closed: all-pairs %s vs reference %s" % (sorted(ca.values()), sorted(cb.values()))
extra = [k for k in b if a.get(k) != b[k]]
assert not extra, "reference lists patterns all-pairs does not: %s" % sorted(b[k] for k in extra)
print("mappings agree: %d closed patterns; %d of all-pairs' %d frequent ones listed by the reference mapping"
      % (len(ca), len(b), len(a)))
PY
done
for s in chairs tables; do
  "$T" patterns "$w/$s.ply" --json "$w/$s.agg.json" --method agglomerative --time-limit 300 --quiet ||
    fail "$s: agglomerative method failed"
  python3 "$here/check_patterns.py" "$w/$s.agg.json" "$w/$s.hierarchy.json" || fail "$s: agglomerative != truth"
  "$T" patterns "$w/$s.ply" --json "$w/$s.aggc.json" --method agglomerative --closed-only --quiet ||
    fail "$s: agglomerative --closed-only failed"
  python3 - "$w/$s.sym.json" "$w/$s.agg.json" "$w/$s.aggc.json" <<'PY' || fail "$s: the methods disagree"
import json, sys
def closed(path):
    d = json.load(open(path))
    return {frozenset(frozenset(i) for i in p["instances"]): (p["tiles"], p["frequency"]) for p in d["patterns"] if p["closed"]}, d
a, da = closed(sys.argv[1]); b, db = closed(sys.argv[2]); c, dc = closed(sys.argv[3])
assert a == b, f"symmetry {sorted(a.values())} vs agglomerative {sorted(b.values())}"
assert b == c, f"agglomerative {sorted(b.values())} vs closed-only {sorted(c.values())}"
assert all(p["closed"] for p in dc["patterns"]) and dc["counts"]["frequent"] == db["counts"]["frequent"]
# the lattice holds every frequent pattern: each closed one's sub-patterns are listed, and every
# listed pattern has frequency >= sigma with frequencies never growing along "includes"
for p in db["patterns"]:
    assert p["frequency"] >= db["sigma"]
    for q in p["includes"]:
        assert db["patterns"][q]["frequency"] >= p["frequency"] and db["patterns"][q]["tiles"] < p["tiles"]
print(f"methods agree: {len(a)} closed patterns, {db['counts']['frequent']} frequent (agglomerative)")
PY
done

# σ = 4 and 8 where σ prunes the lattice: two objects (a table with two chairs) and two near-miss
# objects (one chair moved each): the table with its legs and one chair (12 tiles) occurs 4 times,
# with both chairs only twice, so at σ = 4 the lattice is the ~10^3 sub-sets of a table with one
# chair, at σ = 8 those of a chair. Both methods give the same closed patterns and frequencies, and
# every pattern the symmetry method lists is in the agglomerative lattice with the same instances
# and frequency.
gen prune --levels 2 --chairs 2 --top 2 --near-miss 2 --triangles 1000 --mirrored-groups 0.5 --remeshed 0.2
for sg in 4 8; do
  "$T" patterns "$w/prune.ply" --json "$w/prune.$sg.sym.json" --sigma $sg --quiet || fail "prune sigma $sg: symmetry failed"
  "$T" patterns "$w/prune.ply" --json "$w/prune.$sg.agg.json" --sigma $sg --method agglomerative --time-limit 300 --quiet ||
    fail "prune sigma $sg: agglomerative failed"
  python3 - "$w/prune.$sg.sym.json" "$w/prune.$sg.agg.json" $sg <<'PY' || fail "prune sigma $sg: the methods disagree"
import json, sys
sg = int(sys.argv[3])
def pats(path):
    d = json.load(open(path))
    return {frozenset(frozenset(i) for i in p["instances"]): (p["tiles"], p["frequency"], p["closed"]) for p in d["patterns"]}, d
a, da = pats(sys.argv[1]); b, db = pats(sys.argv[2])
ca = {k: v for k, v in a.items() if v[2]}
cb = {k: v for k, v in b.items() if v[2]}
assert ca == cb, f"closed: symmetry {sorted(ca.values())} vs agglomerative {sorted(cb.values())}"
missing = [v for k, v in a.items() if b.get(k, (0, 0, 0))[:2] != v[:2]]
assert not missing, f"symmetry patterns not in the lattice: {sorted(missing)}"
assert all(p["frequency"] >= sg and p["exact_frequency"] for p in db["patterns"])
big = max(v[0] for v in cb.values())
# σ = 4: the table, its legs and one chair (12 tiles, frequency 4) is the largest closed pattern;
# σ = 8: the chair (7 tiles, 8 instances)
assert (big, sg) in ((12, 4), (7, 8)), (big, sg, sorted(cb.values()))
assert (db["counts"]["frequent"] > 500) == (sg == 4), db["counts"]
print(f"sigma {sg}: {len(ca)} closed patterns agree; lattice {db['counts']['frequent']} frequent, symmetry {len(a)}")
PY
done

# σ above a pattern's tile count: 12 separate chairs (7 tiles each) at σ = 10. The map between two
# chairs is supported by 7 tile pairs only, so clusters must not need σ pairs (tessera/scene.h,
# min_pairs): the chair is a closed pattern of frequency 12 for both methods.
gen field --levels 1 --top 12 --near-miss 0 --triangles 1000 --remeshed 0.2
for m in symmetry agglomerative; do
  "$T" patterns "$w/field.ply" --json "$w/field.$m.json" --sigma 10 --method $m --time-limit 300 --quiet ||
    fail "field sigma 10: $m failed"
done
python3 - "$w/field.symmetry.json" "$w/field.agglomerative.json" <<'PY' || fail "field sigma 10: the chair is missed or the methods disagree"
import json, sys
def closed(path):
    d = json.load(open(path))
    return {frozenset(frozenset(i) for i in p["instances"]): (p["tiles"], p["frequency"]) for p in d["patterns"] if p["closed"]}
a, b = closed(sys.argv[1]), closed(sys.argv[2])
assert a == b, f"symmetry {sorted(a.values())} vs agglomerative {sorted(b.values())}"
assert (7, 12) in a.values(), sorted(a.values())
print(f"sigma 10 above the chair's 7 tiles: {sorted(a.values())} for both methods")
PY

# --- 2. the plane seat (Fig. 8.3) ------------------------------------------------------------
python3 - "$w/seat.obj" <<'PY'
import sys
boxes = []
g = 2e-4  # gap between touching parts: above the weld tolerance, below the neighbour distance
def box(x0, y0, z0, x1, y1, z1):
    boxes.append((x0, y0, z0, x1, y1, z1))
arm = [(0.30, 2.0, 0.20), (0.28, 1.9, 0.25), (0.26, 1.8, 0.30), (0.24, 1.7, 0.35), (0.22, 1.6, 0.40), (0.20, 1.5, 0.45), (0.18, 1.4, 0.50)]
for sx in (0.0, 10.0):
    box(sx - 2, -2, 0, sx + 2, 2, 0.5)                     # seat
    box(sx - 2, 1.5, 0.5 + g, sx + 2, 2, 3.5)              # back
    for side in (-1, 1):                                   # two armrests, mirror images
        z = 0.5
        for (wx, wy, h) in arm:
            cx, cy = sx + side * 1.6 + side * 0.05 * (wx - 0.2), -0.2 + 0.3 * (wy - 1.7)
            box(cx - wx / 2, cy - wy / 2, z + g, cx + wx / 2, cy + wy / 2, z + g + h)
            z += g + h
with open(sys.argv[1], "w") as f:
    n = 0
    for (x0, y0, z0, x1, y1, z1) in boxes:
        for i in range(8):
            f.write(f"v {x1 if i & 1 else x0} {y1 if i & 2 else y0} {z1 if i & 4 else z0}\n")
        for q in ((0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)):
            f.write("f " + " ".join(str(n + 1 + v) for v in q) + "\n")
        n += 8
PY
for m in symmetry agglomerative; do
  "$T" patterns "$w/seat.obj" --json "$w/seat.$m.json" --method "$m" --export-patterns "$w/seat.$m.ply" --quiet ||
    fail "seat: $m failed"
  python3 - "$w/seat.$m.json" <<'PY' || fail "seat: $m does not give the armrest and the seat"
import json, sys
d = json.load(open(sys.argv[1]))
assert d["tiles"] == 32, d["tiles"]
closed = sorted((p["tiles"], p["frequency"], len(p["instances"])) for p in d["patterns"] if p["closed"])
assert closed == [(7, 4, 4), (16, 2, 2)], closed
arm = next(p for p in d["patterns"] if p["closed"] and p["tiles"] == 7)
dets = sorted(t["proper"] for t in arm["transforms"])
assert dets == [False, False, True, True], dets  # two armrests are mirror images of the reference
assert all(p["exact_frequency"] for p in d["patterns"])
maximal = [p["tiles"] for p in d["patterns"] if p["maximal"]]
assert maximal == [16], maximal
PY
  [ -s "$w/seat.$m.ply" ] || fail "seat: no --export-patterns file"
done

# every transform carries the reference's tile centroids onto its instance's (tessera tiles gives
# the centroids), and the output has the keys docs/schema/patterns.schema.json requires
for s in seat.symmetry seat.agglomerative big.sym tables.agg; do
  src="$w/${s%%.*}"; [ -e "$src.obj" ] && src="$src.obj" || src="$src.ply"
  "$T" tiles "$src" --json "$w/$s.tiles.json" --quiet || fail "tiles of $src failed"
  python3 - "$w/$s.json" "$w/$s.tiles.json" "$here/../docs/schema/patterns.schema.json" <<'PY' || fail "$s: transforms or keys wrong"
import json, sys
d, t, schema = (json.load(open(p)) for p in sys.argv[1:4])
for k in schema["required"]:
    assert k in d, k
c = [x["centroid"] for x in t["tiles"]]
diag = max(max(x["bbox_max"][i] for x in t["tiles"]) - min(x["bbox_min"][i] for x in t["tiles"]) for i in range(3))
for p in d["patterns"]:
    for k in schema["$defs"]["pattern"]["required"]:
        assert k in p, k
    ref = p["instances"][0]
    assert ref == sorted(ref)
    for inst, tr in zip(p["instances"], p["transforms"]):
        R, tt = tr["rotation"], tr["translation"]
        det = (R[0][0] * (R[1][1] * R[2][2] - R[1][2] * R[2][1]) - R[0][1] * (R[1][0] * R[2][2] - R[1][2] * R[2][0])
               + R[0][2] * (R[1][0] * R[2][1] - R[1][1] * R[2][0]))
        assert abs(abs(det) - 1) < 1e-9 and (det > 0) == tr["proper"]
        for a, b in zip(ref, inst):
            m = [sum(R[i][j] * c[a][j] for j in range(3)) + tt[i] for i in range(3)]
            assert max(abs(m[i] - c[b][i]) for i in range(3)) < 1e-5 * diag, (p["id"], a, b, m, c[b])
print(f"{sys.argv[1]}: {len(d['patterns'])} patterns, transforms verified on the centroids")
PY
done

# --- 3. determinism, bad input ---------------------------------------------------------------
# the same patterns, instances, flags and graph exactly; transforms within 1e-9 of the scene
# (they come from the per-tile class maps, which agree across devices within the tolerances)
same() {
  python3 - "$1" "$2" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for d in (a, b):
    for k in ("timing_s", "device", "input"):
        d.pop(k)
ta = [p.pop("transforms") for p in a["patterns"]]
tb = [p.pop("transforms") for p in b["patterns"]]
assert a == b, "patterns differ"
for x, y in zip(ta, tb):
    assert len(x) == len(y)
    for u, v in zip(x, y):
        assert u["proper"] == v["proper"]
        fu = sum(u["rotation"], []) + u["translation"]
        fv = sum(v["rotation"], []) + v["translation"]
        assert max(abs(p - q) for p, q in zip(fu, fv)) < 1e-9, (fu, fv)
PY
}
"$T" patterns "$w/obj.ply" --json "$w/cpu1.json" --device cpu --threads 1 --quiet || fail "cpu run failed"
"$T" patterns "$w/obj.ply" --json "$w/cpu.json" --device cpu --quiet || fail "cpu run failed"
same "$w/cpu1.json" "$w/cpu.json" || fail "--device cpu --threads 1 differs from all threads"
if "$T" patterns "$w/obj.ply" --json "$w/cl.json" --device opencl --threads 1 --quiet 2>"$w/cl.err"; then
  same "$w/cpu1.json" "$w/cl.json" || fail "--device opencl differs from --device cpu"
elif [ "${TESSERA_ALLOW_NO_OPENCL:-0}" != 1 ]; then
  fail "no OpenCL device ($(cat "$w/cl.err")); set TESSERA_ALLOW_NO_OPENCL=1 to allow"
fi
out="$w/none.json"
"$T" patterns "$w/missing.ply" --json "$out" 2>"$w/e1" && fail "a missing input succeeded"
[ "$(wc -l <"$w/e1")" = 1 ] && grep -q missing.ply "$w/e1" || fail "missing input: not one line naming the file"
[ -e "$out" ] && fail "a failed run left $out"
printf 'ply\nformat ascii 1.0\nelement vertex 3\n' >"$w/bad.ply"
"$T" patterns "$w/bad.ply" --json "$out" 2>"$w/e2" && fail "a malformed input succeeded"
grep -q bad.ply "$w/e2" || fail "malformed input: the message does not name the file"
[ -e "$out" ] && fail "a failed run left $out"
"$T" patterns "$w/obj.ply" --json "$out" --method nope 2>/dev/null; [ $? = 2 ] || fail "--method nope: not a usage error"
"$T" patterns "$w/obj.ply" --json "$out" --sigma 1 2>/dev/null; [ $? = 2 ] || fail "--sigma 1: not a usage error"
"$T" patterns "$w/big.ply" --json "$out" --export-patterns "$w/none.ply" --method agglomerative --time-limit 0.2 2>"$w/e3"
[ $? = 1 ] || fail "the time limit did not stop the agglomerative method with exit 1"
grep -q "time limit" "$w/e3" && [ "$(wc -l <"$w/e3")" = 1 ] || fail "time limit: not one clear line: $(cat "$w/e3")"
[ -e "$out" ] || [ -e "$w/none.ply" ] && fail "a stopped run left a file"
echo "test_patterns: ok"
