#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Instanced glTF at the default tolerance, run by ctest:
#  1. generated files (tessera-gen gltf-instanced, fresh seed each run, printed;
#     TESSERA_TEST_SEED replays): asymmetric float32 meshes far from their origin used from many
#     nodes whose float32 matrices are composed over 5 levels, written exactly (9 digits) and as
#     exporters that print 6 digits do; loaded flattened through Assimp, `tessera analyze` at
#     default settings must give back the file's own instancing: one class and one stored mesh
#     per glTF mesh, no more stored triangles than the file, lossless
#     (tests/check_gltf_instancing.py reads the glTF itself);
#  2. every instanced glTF under ../shared/data when present (skipped otherwise): stored
#     triangles <= the file's own, lossless.
set -euo pipefail
: "${TESSERA_BIN:?}" "${TESSERA_GEN_BIN:?}" "${TESSERA_SOURCE_DIR:?}"
seed="${TESSERA_TEST_SEED:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}"
echo "test_gltf_instancing: seed $seed (TESSERA_TEST_SEED=$seed replays)"
trap 'echo "test_gltf_instancing: FAILED at line $LINENO (seed $seed)"' ERR
check="python3 $TESSERA_SOURCE_DIR/tests/check_gltf_instancing.py"
w="$PWD/gltf_instancing_work"
rm -rf "$w" && mkdir -p "$w"
fail() { echo "test_gltf_instancing: FAIL: $*"; echo "test_gltf_instancing: seed $seed"; exit 1; }

i=0
for spec in "glb 9 --meshes 3" "gltf 9 --meshes 4 --branching 3 --levels 4" "glb 6 --meshes 4" "gltf 6 --meshes 2 --blob-level 3"; do
  set -- $spec
  ext=$1 digits=$2
  shift 2
  f="$w/g$i.$ext"
  "$TESSERA_GEN_BIN" gltf-instanced "$f" --matrix-digits "$digits" --seed "$((seed + i))" "$@" --quiet
  "$TESSERA_BIN" analyze "$f" -o "$w/g$i" --quiet 2>"$w/g$i.stderr" || fail "analyze $f: $(cat "$w/g$i.stderr")"
  $check "$f" "$w/g$i" --exact --truth "$w/g$i.truth.json" || fail "$f ($spec)"
  i=$((i + 1))
done

shared="$TESSERA_SOURCE_DIR/../shared/data"
found=0
if [ -d "$shared" ]; then
  while IFS= read -r -d '' src; do
    name="$(basename "$src")"
    case "$name" in
      *.xz) xz -dc "$src" >"$w/$(basename "$name" .xz)"; in="$w/$(basename "$name" .xz)" ;;
      *) in="$src" ;;
    esac
    found=$((found + 1))
    "$TESSERA_BIN" analyze "$in" -o "$w/shared_$found" --quiet 2>"$w/shared.stderr" || fail "analyze $in: $(cat "$w/shared.stderr")"
    $check "$in" "$w/shared_$found" || fail "$in"
  done < <(find "$shared" \( -name '*.gltf' -o -name '*.glb' -o -name '*.gltf.xz' -o -name '*.glb.xz' \) -print0 | sort -z)
fi
[ "$found" -gt 0 ] || echo "test_gltf_instancing: no instanced glTF under ../shared/data; that part skipped"
echo "test_gltf_instancing: ok"
