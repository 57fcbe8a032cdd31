#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# `tessera analyze`'s check holds every tile to its own tolerance (tsr_tile_tolerance: what
# instancing accepted it at plus the rounding of the numbers each file stores; docs/tolerances.md)
# and falls back to writing failing tiles flat. Fresh seed each run, printed; TESSERA_TEST_SEED
# replays. Each output is re-read by tests/check_analyze.py (every triangle matched one to one).
#  1. a generated scene of congruent copies under random rigid motions written with 4 decimals:
#     its copies differ by up to the 4-quanta floor (4e-4), far above ε x the scene's diagonal;
#  2. copies of a quad with the two triangles covering it (the same surface twice) under random
#     rigid motions, 0.5 from the origin in a scene of diagonal ~0.01: glTF's float32 numbers
#     round there by ~3e-8, above ε x the diagonal (~1e-8);
#     and the same quad with the two triangles on their own vertices, a corner given three times
#     0.9 h apart (h the weld tolerance): the chain welds them, the files store one position,
#     1.8 h from the farthest copy (the real file's "2.31e-08 > tolerance 9.49e-09");
#     (both aborted with "lossless check failed ... no output written" when the check used
#     ε x the scene's diagonal; the test asserts the deviations that made them abort)
#  3. an injected fault (TESSERA_TEST_FAULT_TILE, test only: one instance's translation moved
#     after the hierarchy is built): the check catches it, the tile is written flat, every file
#     is written, one line on stderr names the input, report.json records it, exit 0, lossless;
#     with and without the hierarchy;
#  4. scenes beyond float32's range (glTF stores float32) refused with their reason; scenes just inside analyzed.
set -euo pipefail
: "${TESSERA_BIN:?}" "${TESSERA_GEN_BIN:?}" "${TESSERA_SOURCE_DIR:?}"
seed="${TESSERA_TEST_SEED:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}"
echo "test_analyze_check: seed $seed (TESSERA_TEST_SEED=$seed replays)"
trap 'echo "test_analyze_check: FAILED at line $LINENO (seed $seed)"' ERR
check="python3 $TESSERA_SOURCE_DIR/tests/check_analyze.py"
w="$PWD/analyze_check_work"
rm -rf "$w" && mkdir -p "$w"
fail() { echo "test_analyze_check: FAIL: $*"; echo "test_analyze_check: seed $seed"; exit 1; }
field() { python3 -c 'import json, sys
r = json.load(open(sys.argv[1])); v = r
for k in sys.argv[2].split("."): v = v[int(k)] if isinstance(v, list) else v[k]
print(v)' "$1/report.json" "$2"; }
# above A B: A > B (floats)
above() { python3 -c 'import sys; sys.exit(0 if float(sys.argv[1]) > float(sys.argv[2]) else 1)' "$1" "$2"; }

# ---- 1. 4 decimals: copies accepted under the floor must pass the check
"$TESSERA_GEN_BIN" scene "$w/g.ply" --obj --triangles 20000 --shapes 5 --mirrored 0.3 --seed "$seed" --quiet
python3 - "$w/g.obj" "$w/g4.obj" <<'EOF'
import sys
out = []
for line in open(sys.argv[1]):
    if line.startswith("v "):
        line = "v " + " ".join("%.4f" % float(x) for x in line.split()[1:4]) + "\n"
    out.append(line)
open(sys.argv[2], "w").writelines(out)
EOF
for hier in ray-tracing none; do
  "$TESSERA_BIN" analyze "$w/g4.obj" -o "$w/g4_$hier" --hierarchy "$hier" --quiet 2>"$w/g4.stderr" ||
    fail "4 decimals, --hierarchy $hier: exit $?: $(cat "$w/g4.stderr")"
  [ ! -s "$w/g4.stderr" ] || fail "4 decimals: stderr: $(cat "$w/g4.stderr")"
  $check "$w/g4_$hier" "$w/g4.obj"
  floor=$(field "$w/g4_$hier" options.tolerance_floor)
  eps_d=$(python3 -c "import json; r = json.load(open('$w/g4_$hier/report.json')); print(r['options']['tolerance'] * r['input']['diagonal'])")
  dev=$(field "$w/g4_$hier" lossless.max_deviation_exact)
  above "$floor" 3.9e-4 || fail "4 decimals: floor $floor, expected 4 quanta of 1e-4"
  above "$dev" "$eps_d" || fail "4 decimals: max deviation $dev within ε x diagonal $eps_d: the scene does not test the floor"
  [ "$(field "$w/g4_$hier" lossless.flat_tiles)" = 0 ] || fail "4 decimals: tiles written flat although the copies are within the floor"
  above 1.0000001 "$(field "$w/g4_$hier" lossless.worst_tolerance_ratio)" || fail "4 decimals: a tile above its tolerance"
done
echo "test_analyze_check: 4 decimals ok (max deviation $dev, floor $floor, ε x diagonal $eps_d)"

# ---- 2. a quad and the two triangles covering it, copies far from the origin next to their size
python3 - "$w/quad.obj" "$seed" <<'EOF'
import math, random, sys
rng = random.Random(int(sys.argv[2]))
def rotation():
    w, x, y, z = (rng.gauss(0, 1) for _ in range(4))
    s = math.sqrt(w * w + x * x + y * y + z * z); w, x, y, z = w / s, x / s, y / s, z / s
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]
corners = [(0, 0, 0), (1, 0, 0), (1, 0.7, 0), (0, 0.7, 0)]
lines, nv = [], 0
for copy in range(6):
    R, t = rotation(), [rng.uniform(-3, 3) for _ in range(3)]
    for p in corners:
        lines.append("v %.17g %.17g %.17g" % tuple(0.5 + 1e-3 * (sum(R[i][j] * p[j] for j in range(3)) + t[i]) for i in range(3)))
    lines += ["f %d %d %d %d" % (nv + 1, nv + 2, nv + 3, nv + 4), "f %d %d %d" % (nv + 1, nv + 2, nv + 3),
              "f %d %d %d" % (nv + 1, nv + 3, nv + 4)]
    nv += 4
open(sys.argv[1], "w").write("\n".join(lines) + "\n")
EOF
for hier in ray-tracing none; do
  "$TESSERA_BIN" analyze "$w/quad.obj" -o "$w/quad_$hier" --hierarchy "$hier" --quiet 2>"$w/quad.stderr" ||
    fail "quad, --hierarchy $hier: exit $?: $(cat "$w/quad.stderr")"
  $check "$w/quad_$hier" "$w/quad.obj"
  eps_d=$(python3 -c "import json; r = json.load(open('$w/quad_$hier/report.json')); print(r['options']['tolerance'] * r['input']['diagonal'])")
  glb=$(field "$w/quad_$hier" lossless.max_deviation_glb)
  above "$glb" "$eps_d" || fail "quad: GLB deviation $glb within ε x diagonal $eps_d: the scene does not test the rounding"
  [ "$(field "$w/quad_$hier" lossless.flat_tiles)" = 0 ] || fail "quad: tiles written flat"
  [ "$(field "$w/quad_$hier" figures.stored_meshes)" = 1 ] || fail "quad: $(field "$w/quad_$hier" figures.stored_meshes) stored meshes for 6 copies"
done
echo "test_analyze_check: duplicated surface ok (GLB deviation $glb, ε x diagonal $eps_d)"
# the same surface twice with its own vertices: at the corner both triangles share, three copies
# in a row 0.9 h apart (h the weld tolerance, 1e-6 x the diagonal) are welded by the chain, and
# the files store one position for them, 1.8 h from the farthest: the check must allow that
python3 - "$w/chain.obj" "$seed" <<'EOF'
import random, sys
rng = random.Random(int(sys.argv[2]))
a, b = rng.uniform(0.004, 0.008), rng.uniform(0.004, 0.008)
h = 1e-6 * (a * a + b * b) ** 0.5
P = [(0, 0, 0), (a, 0, 0), (a, b, 0), (0, b, 0)]
up = lambda p, dz: (p[0], p[1], p[2] + dz)
V = [P[0], P[1], up(P[2], -0.9 * h), P[3], P[0], P[1], P[2], P[0], up(P[2], 0.9 * h), P[3]]
open(sys.argv[1], "w").write("\n".join(["v %.17g %.17g %.17g" % v for v in V] + ["f 1 2 3 4", "f 5 6 7", "f 8 9 10"]) + "\n")
EOF
"$TESSERA_BIN" analyze "$w/chain.obj" -o "$w/chain" --quiet 2>"$w/chain.stderr" || fail "weld chain: exit $?: $(cat "$w/chain.stderr")"
$check "$w/chain" "$w/chain.obj"
moved=$(field "$w/chain" lossless.max_weld_displacement)
weld=$(field "$w/chain" options.weld_tolerance)
above "$moved" "$(python3 -c "print(1.5 * $weld)")" || fail "weld chain: corners moved by $moved, weld tolerance $weld: no chain"
[ "$(field "$w/chain" lossless.flat_tiles)" = 0 ] || fail "weld chain: tiles written flat"
echo "test_analyze_check: weld chain ok (corners moved by $moved, weld tolerance $weld)"

# ---- 3. the fallback, on an injected fault
"$TESSERA_GEN_BIN" scene "$w/f.ply" --obj --triangles 12000 --shapes 4 --mirrored 0.3 --seed "$((seed + 1))" --quiet
for hier in ray-tracing none; do
  out="$w/fault_$hier"
  TESSERA_TEST_FAULT_TILE=0 "$TESSERA_BIN" analyze "$w/f.obj" -o "$out" --hierarchy "$hier" --quiet 2>"$w/fault.stderr" ||
    fail "fault, --hierarchy $hier: exit $?: $(cat "$w/fault.stderr")"
  [ "$(wc -l <"$w/fault.stderr")" = 1 ] || fail "fault: $(wc -l <"$w/fault.stderr") lines on stderr: $(cat "$w/fault.stderr")"
  grep -qF "$w/f.obj" "$w/fault.stderr" && grep -q "tiles written flat" "$w/fault.stderr" ||
    fail "fault: the stderr line does not name the input and the flat tiles: $(cat "$w/fault.stderr")"
  files="report.json report.html scene.x3d flat.x3d scene.glb flat.glb"
  [ "$hier" = none ] || files="$files hierarchy.json hierarchy.dot hierarchy.svg"
  for x in $files; do [ -s "$out/$x" ] || fail "fault: $x missing"; done
  n_flat=$(field "$out" lossless.flat_tiles)
  [ "$n_flat" -ge 1 ] || fail "fault: no tile written flat"
  [ "$(field "$out" lossless.ok)" = True ] || fail "fault: report says the check failed"
  python3 - "$out/report.json" <<'EOF' || fail "fault: report.json's flat tiles disagree"
import json, sys
r = json.load(open(sys.argv[1])); ll = r["lossless"]
ids = ll["flat_tile_ids"]
assert len(ids) == ll["flat_tiles"], (ids, ll["flat_tiles"])
assert ll["fallback_reason"], ll
for k in ids:  # written flat: a stored mesh of its own, in place, the identity
    t = r["tiles"][k]; m = r["meshes"][t["mesh"]]
    assert m["tile"] == k and m["instances"] == 1 and t["mesh_transform"] == [[1, 0, 0], [0, 1, 0], [0, 0, 1]], (k, t, m)
EOF
  grep -q "written flat" "$out/report.html" || fail "fault: report.html does not say so"
  $check "$out" "$w/f.obj"
  echo "test_analyze_check: fault, --hierarchy $hier: $n_flat tiles written flat, lossless"
done
"$TESSERA_BIN" analyze "$w/f.obj" -o "$w/nofault" --quiet
[ "$(field "$w/nofault" lossless.flat_tiles)" = 0 ] || fail "no fault: tiles written flat"
# a regression seed: its first transformed tile was a lone mesh written as a symmetry part, whose
# fault vanished once the check wrote the part whole (no tile flat); the fault now goes to a
# tile that stays under a transform
"$TESSERA_GEN_BIN" scene "$w/f2.ply" --obj --triangles 12000 --shapes 4 --mirrored 0.3 --seed 3339634997 --quiet
TESSERA_TEST_FAULT_TILE=0 "$TESSERA_BIN" analyze "$w/f2.obj" -o "$w/fault_regression" --quiet 2>"$w/fault.stderr" ||
  fail "fault (regression seed): exit $?: $(cat "$w/fault.stderr")"
[ "$(field "$w/fault_regression" lossless.flat_tiles)" -ge 1 ] && [ "$(field "$w/fault_regression" lossless.ok)" = True ] ||
  fail "fault (regression seed 3339634997): no tile written flat, or the check failed"

# ---- 4. scenes beyond float32's range (glTF): refused after the load with the reason, one line naming
# the input, no output (found by fuzz_pipeline: a cube scaled by 1e60 or 1e-60 failed the final check,
# "lossless check failed ... no output written", the message of a bug; by 1e80 or 1e-80 it was "all
# triangles are degenerate"; an object at 1e300 beside a unit scene stopped at the local symmetries
# with "neighbour distance must be a finite number >= 0, got inf", no file named); scenes just
# inside the range are analyzed
python3 - "$w" <<'EOF'
import sys
def cubes(scale, extra=""):
    out = []
    for k in range(3):
        out += ["v %.17g %.17g %.17g" % ((x + 3 * k) * scale, y * scale, z * scale) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
        out += ["f %d %d %d %d" % tuple(8 * k + i for i in q) for q in ((1, 3, 4, 2), (5, 6, 8, 7), (1, 2, 6, 5), (3, 7, 8, 4), (1, 5, 7, 3), (2, 4, 8, 6))]
    return "\n".join(out) + "\n" + extra
for name, scale in (("e60", 1e60), ("e80", 1e80), ("m60", 1e-60), ("m80", 1e-80), ("e37", 1e37), ("m38", 1e-38)):
    open("%s/range_%s.obj" % (sys.argv[1], name), "w").write(cubes(scale))
open("%s/range_far.obj" % sys.argv[1], "w").write(cubes(1, "v 1e300 0 0\nv 1e300 1 0\nv 1e300 0 1\nf 25 26 27\n"))
EOF
for name in e60 e80 m60 m80 far; do
  in="$w/range_$name.obj" out="$w/range_$name"
  if "$TESSERA_BIN" analyze "$in" -o "$out" --quiet 2>"$w/range.stderr"; then fail "range $name: exit 0"; fi
  [ "$(wc -l <"$w/range.stderr")" = 1 ] || fail "range $name: $(wc -l <"$w/range.stderr") lines on stderr: $(cat "$w/range.stderr")"
  grep -qF "tessera: $in: " "$w/range.stderr" && grep -q float32 "$w/range.stderr" ||
    fail "range $name: the error does not name the input and float32: $(cat "$w/range.stderr")"
  [ -z "$(ls -A "$out" 2>/dev/null)" ] || fail "range $name: files left: $(ls -A "$out")"
done
for name in e37 m38; do
  "$TESSERA_BIN" analyze "$w/range_$name.obj" -o "$w/range_$name" --quiet 2>"$w/range.stderr" ||
    fail "range $name: exit $?: $(cat "$w/range.stderr")"
  [ "$(field "$w/range_$name" lossless.ok)" = True ] || fail "range $name: the check failed"
done
echo "test_analyze_check: float32 range ok (1e60, 1e80, 1e-60, 1e-80 and an object at 1e300 refused; 1e37 and 1e-38 analyzed)"
echo "test_analyze_check: ok"
