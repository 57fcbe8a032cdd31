#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# `tessera-gen catalogue OUTDIR [--digits D] [--seed S] [--near] [--ply]` (run by ctest): one file per
# catalogue solid, coordinates with at most D significant digits, indices in range, the same
# files for the same seed and different ones for another, PLY on request, readable by
# `tessera symmetry`; bad usage and an unusable OUTDIR give one line on stderr and a non-zero exit.
set -euo pipefail
: "${TESSERA_BIN:?}" "${TESSERA_GEN_BIN:?}"
seed="${TESSERA_TEST_SEED:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}"
echo "test_gen_catalogue: seed $seed (TESSERA_TEST_SEED=$seed replays)"
trap 'echo "test_gen_catalogue: FAILED at line $LINENO (seed $seed)"' ERR
w="$PWD/gen_catalogue_work"
rm -rf "$w" && mkdir -p "$w"
fail() { echo "test_gen_catalogue: FAIL: $*"; echo "test_gen_catalogue: seed $seed"; exit 1; }

for d in 4 7; do
  "$TESSERA_GEN_BIN" catalogue "$w/d$d" --digits "$d" --seed "$seed" >/dev/null
  n=$(ls "$w/d$d"/*.obj | wc -l)
  [ "$n" -ge 122 ] || fail "$n files for $d digits"
  awk -v d="$d" '
    function finish() { if (FILENAME_prev != "" && (nv < 4 || nf < 4)) { print FILENAME_prev ": " nv " vertices, " nf " faces"; bad = 1 } }
    FNR == 1 { finish(); nv = 0; nf = 0; FILENAME_prev = FILENAME }
    /^v / { nv++; for (i = 2; i <= 4; ++i) { m = $i; sub(/^-/, "", m); sub(/[eE].*/, "", m); sub(/\./, "", m);
            sub(/^0+/, "", m); if (length(m) > d) { print FILENAME ": " $i " has more than " d " digits"; bad = 1 } } }
    /^f / { for (i = 2; i <= 4; ++i) if ($i < 1 || $i > nv) { print FILENAME ": index " $i " out of range"; bad = 1 } nf++ }
    END { finish(); exit bad }' "$w/d$d"/*.obj || fail "bad OBJ"
done
head -1 "$w/d7/snub_dodecahedron.obj" | grep -q "7 significant digits, seed $seed" || fail "header line"
"$TESSERA_GEN_BIN" catalogue "$w/again" --digits 7 --seed "$seed" >/dev/null
for f in "$w/d7"/*.obj; do cmp -s "$f" "$w/again/$(basename "$f")" || fail "$(basename "$f") differs for the same seed"; done
"$TESSERA_GEN_BIN" catalogue "$w/other" --digits 7 --seed "$((seed + 1))" >/dev/null
! cmp -s "$w/d7/cube.obj" "$w/other/cube.obj" || fail "another seed gives the same motion"
# --near: written about the shape's centre, every coordinate in [-1, 1] (far: some beyond 1)
"$TESSERA_GEN_BIN" catalogue "$w/near" --digits 4 --seed "$seed" --near >/dev/null
[ "$(ls "$w/near"/*.obj | wc -l)" -ge 122 ] || fail "--near: files missing"
head -1 "$w/near/prism5.obj" | grep -q "seed $seed near," || fail "--near: header line"
awk '/^v / { for (i = 2; i <= 4; ++i) if ($i + 0 > 1 || $i + 0 < -1) { print FILENAME ": " $i; bad = 1 } } END { exit bad }' \
  "$w/near"/*.obj || fail "--near: a coordinate outside [-1, 1]"
awk '/^v / { for (i = 2; i <= 4; ++i) if ($i + 0 > 1 || $i + 0 < -1) far = 1 } END { exit !far }' "$w/d4"/*.obj ||
  fail "the far motion keeps every coordinate in [-1, 1]"
"$TESSERA_GEN_BIN" catalogue "$w/ply" --digits 6 --seed "$seed" --ply >/dev/null
[ "$(ls "$w/ply"/*.ply | wc -l)" -ge 122 ] || fail "PLY files missing"
"$TESSERA_BIN" symmetry "$w/d7/tube40.obj" --json "$w/tube40.json" --device cpu --quiet || fail "tessera symmetry on tube40.obj"
"$TESSERA_BIN" symmetry "$w/ply/icosahedron.ply" --json "$w/ico.json" --device cpu --quiet || fail "tessera symmetry on icosahedron.ply"

# bad usage: exit 2, one line; an OUTDIR that is a regular file: exit 1, one line naming it
for args in "--digits 0" "--digits 18" "--seed -1" "--bogus"; do
  set +e
  "$TESSERA_GEN_BIN" catalogue "$w/bad" $args >"$w/out" 2>"$w/err"
  rc=$?
  set -e
  [ "$rc" -eq 2 ] && [ "$(wc -l <"$w/err")" -eq 1 ] || fail "'$args': exit $rc, stderr: $(cat "$w/err")"
done
touch "$w/afile"
set +e
"$TESSERA_GEN_BIN" catalogue "$w/afile" >"$w/out" 2>"$w/err"
rc=$?
set -e
[ "$rc" -eq 1 ] && [ "$(wc -l <"$w/err")" -eq 1 ] && grep -q "afile" "$w/err" || fail "OUTDIR a file: exit $rc, stderr: $(cat "$w/err")"
rm -rf "$w"
echo "test_gen_catalogue: all checks passed"
