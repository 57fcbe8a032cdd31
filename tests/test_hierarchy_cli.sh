#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# `tessera hierarchy` (run by ctest; TESSERA_BIN, TESSERA_GEN_BIN from tests/CMakeLists.txt).
# 1. Generated hierarchical scenes (random seed, TESSERA_TEST_SEED replays) without near misses:
#    levels 3 with mirrored groups and re-meshed tiles, levels 1 (--keep-single), levels 2 as a
#    shuffled soup: the hierarchy equals the expectation computed from the ground truth
#    (tests/check_hierarchy.py: nodes, references per child, own tiles, levels, depth, mirrored
#    references, compression); a negative control (the checker told another C_ref) must fail.
# 2. The other selections run and give a valid hierarchy; --dot and --svg (Graphviz) written;
#    same JSON with 1 thread and all.
# 3. Bad input and bad options: one line, non-zero exit, no file.
set -u
seed="${TESSERA_TEST_SEED:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}"
echo "test_hierarchy_cli: seed $seed (TESSERA_TEST_SEED=$seed replays)"
w="$PWD/hierarchy_work"
rm -rf "$w" && mkdir -p "$w"
here="$(cd "$(dirname "$0")" && pwd)"
fail() { echo "test_hierarchy_cli: FAIL: $*"; echo "test_hierarchy_cli: seed $seed"; exit 1; }
T="$TESSERA_BIN"
G="$TESSERA_GEN_BIN"

gen() { "$G" scene "$w/$1.ply" --hierarchy --quiet --seed "$seed" "${@:2}" || fail "tessera-gen $1 failed"; }
gen groups --levels 3 --rows 1 --cols 2 --chairs 3 --near-miss 0 --triangles 3000 --mirrored-groups 0.5 --remeshed 0.2
gen chairs --levels 1 --near-miss 0 --triangles 1000 --mirrored-groups 0.5 --remeshed 0.3
gen soup --levels 2 --chairs 4 --near-miss 0 --triangles 2000 --mirrored-groups 0.5 --remeshed 0 --soup --shuffle
for s in groups chairs soup; do
  keep=()
  [ "$s" = chairs ] && keep=(--keep-single)
  "$T" hierarchy "$w/$s.ply" --json "$w/$s.h.json" --with-tiles --quiet "${keep[@]}" || fail "$s: tessera hierarchy failed"
  python3 "$here/check_hierarchy.py" "$w/$s.h.json" "$w/$s.hierarchy.json" "${keep[@]}" || fail "$s: hierarchy != truth"
done
# negative control: the same output checked against another reference cost must differ
python3 - "$w/groups.h.json" "$w/groups.bad.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); d["figures"]["ref_cost"] *= 50; json.dump(d, open(sys.argv[2], "w"))
PY
if python3 "$here/check_hierarchy.py" "$w/groups.bad.json" "$w/groups.hierarchy.json" > /dev/null; then
  fail "the checker accepted a hierarchy built with another C_ref"
fi

python3 - "$here/../docs/schema/hierarchy.schema.json" "$w/groups.h.json" "$w/chairs.h.json" <<'PY' || fail "hierarchy.json does not follow its schema"
import json, sys, jsonschema
schema = json.load(open(sys.argv[1]))
for p in sys.argv[2:]:
    jsonschema.validate(json.load(open(p)), schema)
PY

# --- 2. selections, drawings, threads ---------------------------------------------------------
for sel in mwis-greedy mwis-exact; do
  "$T" hierarchy "$w/groups.ply" --json "$w/groups.$sel.json" --selection "$sel" --quiet || fail "--selection $sel failed"
  python3 - "$w/groups.$sel.json" <<'PY' || fail "--selection $sel: bad hierarchy"
import json, sys
d = json.load(open(sys.argv[1])); f = d["figures"]
assert f["compression"] > 1 and f["depth"] >= 2 and f["drawn_tiles"] > 0, f
assert d["nodes"][0]["pattern"] is None
# C(P) <= N_poly as the selection keeps it; variants (mesh mode, re-meshed tiles) add to C(P) beyond it
if "variant_cost" in f:
    assert f["cost"] - f["variant_cost"] <= d["nodes"][0]["n_poly"] + 1e-9, f
else:
    assert all(n["cost"] <= n["n_poly"] + 1e-9 for n in d["nodes"])
PY
done
if command -v dot > /dev/null; then
  "$T" hierarchy "$w/groups.ply" --json "$w/g.json" --dot "$w/g.dot" --svg "$w/g.svg" --quiet || fail "--dot/--svg failed"
  grep -q "digraph hag" "$w/g.dot" || fail "no digraph in the dot file"
  grep -q "<svg" "$w/g.svg" || fail "no <svg> in the SVG"
  grep -q "scene" "$w/g.svg" || fail "the SVG does not show the scene node"
  "$T" hierarchy "$w/groups.ply" --json "$w/g2.json" --svg "$w/g2.svg" --quiet || fail "--svg alone failed"
  grep -q "<svg" "$w/g2.svg" || fail "no <svg> in the SVG (--svg alone)"
  ls "$w" | grep -q "g2.svg.*dot" && fail "the temporary dot file was left behind"
else
  fail "Graphviz dot missing (Debian package graphviz, scripts/debian-packages.txt)"
fi
"$T" hierarchy "$w/groups.ply" --json "$w/t1.json" --threads 1 --with-tiles --quiet || fail "--threads 1 failed"
python3 - "$w/t1.json" "$w/groups.h.json" <<'PY' || fail "1 thread and all threads differ"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for d in (a, b):
    del d["figures"]["time_s"]
assert a == b, "outputs differ"
PY

# --- 3. bad input --------------------------------------------------------------------------
printf 'ply\nformat ascii 1.0\nelement vertex 3\n' > "$w/bad.ply"
out="$("$T" hierarchy "$w/bad.ply" --json "$w/bad.json" 2>&1)"
rc=$?
[ $rc -ne 0 ] || fail "a truncated PLY must fail"
[ "$(printf '%s\n' "$out" | wc -l)" -eq 1 ] || fail "the error must be one line: $out"
printf '%s' "$out" | grep -q "bad.ply" || fail "the error must name the file: $out"
[ ! -e "$w/bad.json" ] || fail "a JSON was written for a bad input"
"$T" hierarchy "$w/groups.ply" --json "$w/x.json" --ref-cost -1 2> /dev/null
[ $? -eq 2 ] || fail "--ref-cost -1 must be a usage error"
"$T" hierarchy "$w/groups.ply" --json "$w/x.json" --selection best 2> /dev/null
[ $? -eq 2 ] || fail "--selection best must be a usage error"
"$T" hierarchy "$w/groups.ply" --json "$w/x.json" --dot "$w/x.dot" --svg "$w/no/such/dir/x.svg" --quiet 2> "$w/err.txt"
[ $? -eq 1 ] || fail "an unwritable SVG must fail"
[ ! -e "$w/x.json" ] && [ ! -e "$w/x.dot" ] || fail "files were left after a failed SVG (all or nothing)"
echo "test_hierarchy_cli: ok"
