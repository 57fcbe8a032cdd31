#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# `tessera crosscheck IN --json OUT` end to end (run by ctest; environment from
# tests/CMakeLists.txt). Fresh seed each run, printed; TESSERA_TEST_SEED replays.
#  1. a generated hierarchical scene (congruent tiles: the mean shift runs on its transformation
#     space) and a single random blob (no congruent tiles: the fallback cloud): exit 0, the JSON
#     valid against docs/schema/crosscheck.schema.json, every stage compared many values and
#     passed, the printed table and the JSON agree;
#  2. the failure path: --margin-scale 0 (and TESSERA_CROSSCHECK_MARGIN_SCALE=0) fails every
#     stage with exit 1 and one line on stderr naming the stages; with 1e-30 the exit code is 1
#     exactly when some stage's largest difference is not 0 (values equal bit for bit pass any
#     positive margin);
#  3. no OpenCL device (an ICD path that holds none): a clear message and exit 2;
#  4. bad input: a missing file, a malformed OBJ, bad option values: one line, non-zero exit, no
#     output file.
# Without an OpenCL device the test fails unless TESSERA_ALLOW_NO_OPENCL=1 (then only 3 and 4 run
# and it reports itself skipped).
set -euo pipefail
: "${TESSERA_BIN:?}" "${TESSERA_GEN_BIN:?}" "${TESSERA_SOURCE_DIR:?}"
seed="${TESSERA_TEST_SEED:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}"
echo "test_crosscheck: seed $seed (TESSERA_TEST_SEED=$seed replays)"
trap 'echo "test_crosscheck: FAILED at line $LINENO (seed $seed)"' ERR
w="$PWD/crosscheck_work"
rm -rf "$w" && mkdir -p "$w"
fail() { echo "test_crosscheck: FAIL: $*"; echo "test_crosscheck: seed $seed"; exit 1; }
schema="$TESSERA_SOURCE_DIR/docs/schema/crosscheck.schema.json"

"$TESSERA_GEN_BIN" scene "$w/a.ply" --hierarchy --levels 2 --chairs 2 --triangles 3000 --seed "$seed" --quiet
"$TESSERA_GEN_BIN" shape blob "$w/b.ply" --seed "$seed" --level 5 >/dev/null

# ---- 4. bad input (first: needs no device)
bad() { # expected-exit args...
  local want="$1"
  shift
  rm -f "$w/bad.json"
  set +e
  "$TESSERA_BIN" crosscheck "$@" >"$w/bad.out" 2>"$w/bad.err"
  local rc=$?
  set -e
  [ "$rc" = "$want" ] || fail "crosscheck $* exited $rc, expected $want: $(cat "$w/bad.err")"
  [ "$(grep -c . "$w/bad.err")" = 1 ] || fail "crosscheck $*: not one line on stderr: $(cat "$w/bad.err")"
  grep -q '^tessera: ' "$w/bad.err" || fail "crosscheck $*: the error does not say tessera"
  [ ! -e "$w/bad.json" ] || fail "crosscheck $*: output written"
}
bad 1 "$w/missing.ply" --json "$w/bad.json"
grep -q "missing.ply" "$w/bad.err" || fail "the missing file is not named"
printf 'v 0 0 0\nv 1 0\nf 1 2 3\n' >"$w/broken.obj"
bad 1 "$w/broken.obj" --json "$w/bad.json"
grep -q "broken.obj" "$w/bad.err" || fail "the malformed file is not named"
bad 2 "$w/a.ply" --json "$w/bad.json" --margin-scale -1
bad 2 "$w/a.ply" --json "$w/bad.json" --margin-scale abc
TESSERA_CROSSCHECK_MARGIN_SCALE=nan bad 2 "$w/a.ply" --json "$w/bad.json"
bad 2 "$w/a.ply" --json "$w/bad.json" --device cpu
set +e
"$TESSERA_BIN" crosscheck --json "$w/bad.json" 2>"$w/bad.err"
rc=$?
set -e
[ "$rc" = 2 ] && head -1 "$w/bad.err" | grep -q "^tessera: crosscheck: no input file" && [ ! -e "$w/bad.json" ] ||
  fail "no input: exit $rc, $(head -1 "$w/bad.err")"

# ---- 3. no OpenCL device
mkdir -p "$w/no_icd"
OCL_ICD_VENDORS="$w/no_icd" OCL_ICD_FILENAMES="" bad 2 "$w/a.ply" --json "$w/bad.json"
grep -qi "no OpenCL device" "$w/bad.err" || fail "no device: the message does not say so: $(cat "$w/bad.err")"

if ! "$TESSERA_BIN" devices | grep -q 'fp64'; then
  if [ "${TESSERA_ALLOW_NO_OPENCL:-0}" = 1 ]; then
    echo "test_crosscheck: no OpenCL device: skipped the comparisons (TESSERA_ALLOW_NO_OPENCL=1)"
    exit 77
  fi
  fail "an OpenCL device is required (install pocl-opencl-icd, or set TESSERA_ALLOW_NO_OPENCL=1 to skip)"
fi

# ---- 1. passing runs, checked against the schema and the printed table
check_json() { # json expected-source expected-pass
  python3 - "$1" "$schema" "$2" "$3" <<'PY'
import json, sys
out, schema, source, want_pass = json.load(open(sys.argv[1])), json.load(open(sys.argv[2])), sys.argv[3], sys.argv[4] == "1"
types = {"object": dict, "array": list, "string": str, "boolean": bool, "integer": int, "number": (int, float), "null": type(None)}
def validate(v, s, where):
    t = s.get("type")
    if t:
        ts = t if isinstance(t, list) else [t]
        ok = any(isinstance(v, types[x]) and not (x in ("integer", "number") and isinstance(v, bool)) for x in ts)
        assert ok, "%s: expected %s, got %r" % (where, t, v)
    if "const" in s: assert v == s["const"], "%s: expected %r" % (where, s["const"])
    if "enum" in s: assert v in s["enum"], "%s: %r not in %r" % (where, v, s["enum"])
    if isinstance(v, dict):
        for k in s.get("required", []): assert k in v, "%s: %s missing" % (where, k)
        for k, sub in s.get("properties", {}).items():
            if k in v: validate(v[k], sub, where + "." + k)
    if isinstance(v, list) and "items" in s:
        for i, x in enumerate(v): validate(x, s["items"], "%s[%d]" % (where, i))
validate(out, schema, "crosscheck.json")
names = [s["name"] for s in out["stages"]]
assert names == ["tile sums", "moments", "distances", "mean shift"], names
assert out["meanshift_points"] == source, out["meanshift_points"]
for s in out["stages"]:
    assert s["values"] >= 100, "%s: only %d values compared" % (s["name"], s["values"])
    assert 0 <= s["identical"] <= s["values"]
    assert s["device_s"] >= 0 and s["reference_s"] > 0, s
    if want_pass:
        assert s["pass"] and s["outside"] == 0 and s["discrete_mismatches"] == 0, s
        assert s["worst_fraction_of_margin"] is not None and s["worst_fraction_of_margin"] < 1, s
        # bit-identical values differ by 0; a stage where none differ reports 0 throughout
        if s["identical"] == s["values"]:
            assert s["max_abs_difference"] == 0 and s["worst_fraction_of_margin"] == 0, s
        else:
            assert s["max_abs_difference"] > 0, s
assert out["pass"] == all(s["pass"] for s in out["stages"]) == want_pass, out["pass"]
PY
}
"$TESSERA_BIN" crosscheck "$w/a.ply" --json "$w/a.json" >"$w/a.out" || fail "a.ply: crosscheck failed: $(cat "$w/a.out")"
cat "$w/a.out"
check_json "$w/a.json" "transformation space" 1 || fail "a.json"
for s in "tile sums" "moments" "distances" "mean shift"; do
  grep -q "^$s .* ok\$" "$w/a.out" || fail "a.ply: the table has no passing line for $s"
done
"$TESSERA_BIN" crosscheck "$w/b.ply" --json "$w/b.json" --quiet || fail "b.ply: crosscheck failed"
check_json "$w/b.json" "random cloud" 1 || fail "b.json"
[ ! -s "$(ls "$w"/*.tmp* 2>/dev/null | head -1)" ] || fail "temporary files left"

# ---- 2. the failure path
set +e
"$TESSERA_BIN" crosscheck "$w/a.ply" --json "$w/zero.json" --margin-scale 0 --quiet 2>"$w/zero.err"
rc=$?
set -e
[ "$rc" = 1 ] || fail "--margin-scale 0 exited $rc, expected 1"
[ "$(grep -c . "$w/zero.err")" = 1 ] || fail "--margin-scale 0: not one line: $(cat "$w/zero.err")"
for s in "tile sums" "moments" "distances" "mean shift"; do
  grep -q "'$s'" "$w/zero.err" || fail "--margin-scale 0: stage $s not named: $(cat "$w/zero.err")"
done
check_json "$w/zero.json" "transformation space" 0 || fail "zero.json"
python3 - "$w/zero.json" <<'PY' || fail "--margin-scale 0: a stage passed"
import json, sys
d = json.load(open(sys.argv[1]))
assert d["margin_scale"] == 0 and not any(s["pass"] for s in d["stages"])
assert all(s["outside"] == s["values"] for s in d["stages"])
PY
set +e
TESSERA_CROSSCHECK_MARGIN_SCALE=0 "$TESSERA_BIN" crosscheck "$w/b.ply" --quiet 2>"$w/env.err"
rc=$?
TESSERA_CROSSCHECK_MARGIN_SCALE=1e-30 "$TESSERA_BIN" crosscheck "$w/a.ply" --quiet 2>"$w/tiny.err"
rc_tiny=$?
set -e
[ "$rc" = 1 ] && grep -q "outside the margins" "$w/env.err" || fail "TESSERA_CROSSCHECK_MARGIN_SCALE=0 exited $rc: $(cat "$w/env.err")"
want=$(python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(1 if any(s['max_abs_difference'] != 0 for s in d['stages']) else 0)" "$w/a.json")
[ "$rc_tiny" = "$want" ] || fail "margin scale 1e-30 exited $rc_tiny, expected $want: $(cat "$w/tiny.err")"
if [ "$want" = 1 ]; then
  [ "$(grep -c . "$w/tiny.err")" = 1 ] || fail "margin scale 1e-30: not one line"
  python3 - "$w/a.json" "$w/tiny.err" <<'PY' || fail "margin scale 1e-30: the failing stages are not the ones that differ"
import json, sys
d, err = json.load(open(sys.argv[1])), open(sys.argv[2]).read()
for s in d["stages"]:
    assert (("'%s'" % s["name"]) in err) == (s["max_abs_difference"] != 0), (s["name"], err)
PY
fi
echo "test_crosscheck: ok"
