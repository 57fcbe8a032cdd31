#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# `tessera-gen scene OUT --hierarchy` from the command line (run by ctest; environment from
# tests/CMakeLists.txt): a run writes the PLY, truth.bin, truth.json and hierarchy.json, whose counts
# agree with each other and with the summary line; `tessera analyze` finds one congruence class per
# tile shape, with the shape's group, and a lossless result; the same seed gives byte-identical files; bad
# options and an unwritable output give one line on stderr, exit 2 (usage) or 1, and no file.
set -euo pipefail
: "${TESSERA_GEN_BIN:?}"
seed="${TESSERA_TEST_SEED:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}"
echo "test_gen_cli: seed $seed (TESSERA_TEST_SEED=$seed replays)"
w="$PWD/gen_cli_work"
rm -rf "$w" && mkdir -p "$w"
fail() { echo "test_gen_cli: FAIL: $*"; echo "test_gen_cli: seed $seed"; exit 1; }

"$TESSERA_GEN_BIN" scene "$w/h.ply" --hierarchy --triangles 3000 --rows 1 --cols 2 --chairs 3 --near-miss 2 \
  --mirrored-groups 0.5 --remeshed 0.2 --soup --shuffle --seed "$seed" >"$w/out.txt" || fail "a valid run failed"
for f in h.ply h.truth.bin h.truth.json h.hierarchy.json; do [ -s "$w/$f" ] || fail "$f missing"; done
python3 - "$w" <<'PY' || fail "the files disagree"
import json, struct, sys, re
w = sys.argv[1]
h = json.load(open(w + "/h.hierarchy.json"))
c = h["counts"]
ply = open(w + "/h.ply", "rb").read(400).decode("latin-1")
faces = int(re.search(r"element face (\d+)", ply).group(1))
truth = open(w + "/h.truth.bin", "rb").read()
ids = struct.unpack("<%dI" % (len(truth) // 4), truth)
assert faces == c["triangles"] == len(ids), (faces, c["triangles"], len(ids))
assert len(h["tiles"]) == c["tiles"] == max(ids) + 1
# tile ids are numbered by their lowest triangle: first appearances in increasing order
first = []
seen = set()
for t in ids:
    if t not in seen:
        seen.add(t); first.append(t)
assert first == list(range(c["tiles"])), "tiles not numbered by lowest triangle"
per_tile = [0] * c["tiles"]
for t in ids: per_tile[t] += 1
assert per_tile == [t["triangles"] for t in h["tiles"]]
assert len(h["near_misses"]) == 2 and len(h["units"]) == c["units"]
summary = open(w + "/out.txt").read()
assert ("%d triangles, %d tiles" % (c["triangles"], c["tiles"])) in summary, summary
PY
"$TESSERA_GEN_BIN" scene "$w/g.ply" --hierarchy --triangles 3000 --rows 1 --cols 2 --chairs 3 --near-miss 2 \
  --mirrored-groups 0.5 --remeshed 0.2 --soup --shuffle --seed "$seed" --quiet || fail "second run failed"
for f in ply truth.bin hierarchy.json; do cmp -s "$w/h.$f" "$w/g.$f" || fail "the same seed gave a different $f"; done

# tessera itself sees one congruence class per tile shape (no accidental congruence between the
# tiles of a part, re-meshed and mirrored tiles in their shape's class) with the shape's group
if [ -n "${TESSERA_BIN:-}" ]; then
  "$TESSERA_BIN" analyze "$w/h.ply" -o "$w/h_out" --device cpu --quiet || fail "tessera analyze failed on the scene"
  [ -s "$w/h_out/report.json" ] || fail "no report.json"
  python3 - "$w" <<'PY' || fail "tessera's classes are not the truth's shapes"
import json, sys
w = sys.argv[1]
r = json.load(open(w + "/h_out/report.json"))
h = json.load(open(w + "/h.hierarchy.json"))
shape_of_class = {}
for i, t in enumerate(r["tiles"]):
    shape_of_class.setdefault(t["class"], set()).add(h["tiles"][i]["shape"])
assert len(r["classes"]) == len(h["shapes"]), (len(r["classes"]), len(h["shapes"]))
assert all(len(v) == 1 for v in shape_of_class.values()), shape_of_class
assert sorted(next(iter(v)) for v in shape_of_class.values()) == list(range(len(h["shapes"])))
for c in r["classes"]:
    shape = h["shapes"][next(iter(shape_of_class[c["id"]]))]
    assert c["group"] == shape["group"], (c["group"], shape)
assert r["lossless"]["ok"]
PY
fi

# the furniture preset: its documented counts (88464 triangles, 348 tiles), and a reduced variant (2 rows
# of 1 table group, 12-gon legs) through the file checks and tessera itself
"$TESSERA_GEN_BIN" scene "$w/full.obj" --hierarchy --furniture --seed "$seed" --quiet || fail "--furniture failed"
"$TESSERA_GEN_BIN" scene "$w/f.obj" --hierarchy --furniture --top 2 --cols 1 --leg-sides 12 --seed "$seed" --quiet ||
  fail "the reduced furniture failed"
for f in f.obj f.ply f.truth.bin f.hierarchy.json; do [ -s "$w/$f" ] || fail "$f missing"; done
python3 - "$w" <<'PY' || fail "the furniture files disagree"
import json, struct, sys, re
w = sys.argv[1]
full = json.load(open(w + "/full.hierarchy.json"))["counts"]
assert full["triangles"] == 88464 and full["tiles"] == 348 and full["objects"] == 12, full
h = json.load(open(w + "/f.hierarchy.json"))
c = h["counts"]
# 2 rows x (a table: top + 4 legs of 96 triangles; 4 chairs: seat, back + 4 legs) = 2 x 2892
assert c["triangles"] == 5784 and c["tiles"] == 58 and c["closed_patterns"] is None and h["closed_patterns"] is None, c
shapes = [(s["name"], s["triangles"], s["group"], s["mesh_group"]) for s in h["shapes"]]
assert shapes == [("seat", 108, "D4h", "D2d"), ("back", 108, "D2h", "D2"), ("leg", 96, "D12h", "D12"),
                  ("table_top", 108, "D4h", "D2d")], shapes
g = h["geometry"]
assert g["digits"] == 6 and g["contacts_for"] == "neighbour_distance" and g["neighbour_distance"] == 0.1
assert g["max_contact_distance"] <= 0.1 < g["min_separation"], g
rows = [u for u in h["units"] if u["name"] == "group"][0]
assert [i["mirrored"] for i in rows["instances"]] == [False, True], rows["instances"]
# the OBJ: a soup, every coordinate with at most 6 significant digits
v = f = 0
for line in open(w + "/f.obj"):
    if line.startswith("v "):
        v += 1
        for x in line.split()[1:]:
            digits = re.sub(r"[eE].*$", "", x).lstrip("-").replace(".", "").lstrip("0")
            assert len(digits) <= 6, line
    elif line.startswith("f "):
        f += 1
assert v == 3 * c["triangles"] and f == c["triangles"], (v, f)
ids = struct.unpack("<%dI" % c["triangles"], open(w + "/f.truth.bin", "rb").read())
per_tile = [0] * c["tiles"]
for t in ids: per_tile[t] += 1
assert per_tile == [t["triangles"] for t in h["tiles"]]
PY
if [ -n "${TESSERA_BIN:-}" ]; then
  "$TESSERA_BIN" tiles "$w/full.obj" --json "$w/full_tiles.json" >/dev/null || fail "tessera tiles failed on the preset"
  "$TESSERA_BIN" tiles "$w/f.obj" --json "$w/f_tiles.json" >/dev/null || fail "tessera tiles failed"
  # 6 significant digits leave ~1e-5 of a leg's diagonal: the classes need a tolerance above that
  "$TESSERA_BIN" analyze "$w/f.obj" -o "$w/f_out" --device cpu --quiet --tolerance 1e-4 || fail "tessera analyze failed on the furniture"
  python3 - "$w" <<'PY' || fail "tessera does not find the furniture's tiles and classes"
import json, sys
w = sys.argv[1]
assert json.load(open(w + "/full_tiles.json"))["tile_count"] == 348
assert json.load(open(w + "/f_tiles.json"))["tile_count"] == 58
r = json.load(open(w + "/f_out/report.json"))
h = json.load(open(w + "/f.hierarchy.json"))
shape_of_class = {}
for i, t in enumerate(r["tiles"]):
    shape_of_class.setdefault(t["class"], set()).add(h["tiles"][i]["shape"])
assert len(r["classes"]) == 4 and all(len(v) == 1 for v in shape_of_class.values()), shape_of_class
for c in r["classes"]:
    assert c["group"] == h["shapes"][next(iter(shape_of_class[c["id"]]))]["group"], c["group"]
PY
fi

bad() { # expected status, then the arguments
  local want="$1"; shift
  rm -f "$w"/bad.*
  set +e
  "$TESSERA_GEN_BIN" scene "$w/bad.ply" --hierarchy "$@" >"$w/bad.stdout" 2>"$w/bad.stderr"
  local rc=$?
  set -e
  [ "$rc" = "$want" ] || fail "'$*': exit $rc, expected $want"
  [ "$(wc -l <"$w/bad.stderr")" = 1 ] || fail "'$*': stderr is not one line: $(cat "$w/bad.stderr")"
  ls "$w"/bad.* 2>/dev/null | grep -v 'bad.std' && fail "'$*' left a file" || true
}
bad 2 --levels 4
bad 2 --chairs 0
bad 2 --chairs 13
bad 2 --rows 65
bad 2 --segments 10
bad 2 --mirrored-groups 1.5
bad 2 --remeshed nan
bad 2 --tolerance 0.5
bad 2 --triangles 1.5
bad 2 --levels 1 --near-miss 1
bad 2 --seed -3
bad 2 --frobnicate
bad 2 --furniture --chairs 3
bad 2 --furniture --leg-sides 14
bad 2 --furniture --row-gap 0.05
bad 2 --furniture --digits 2
bad 2 --furniture --mirrored-last 3
bad 2 --furniture --neighbour-distance 0
bad 2 --layout spiral
bad 2 --leg-sides 12
bad 2 --box-divisions 17
set +e
"$TESSERA_GEN_BIN" scene "$w/missing/dir/x.ply" --hierarchy --triangles 100 --levels 1 --near-miss 0 2>"$w/io.stderr" >/dev/null
rc=$?
set -e
[ "$rc" = 1 ] || fail "unwritable output: exit $rc"
[ "$(wc -l <"$w/io.stderr")" = 1 ] && grep -q "missing/dir" "$w/io.stderr" || fail "unwritable output: $(cat "$w/io.stderr")"
rm -rf "$w"
echo "test_gen_cli: passed"
