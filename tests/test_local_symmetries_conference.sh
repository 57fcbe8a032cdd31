#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# On the shared Conference scene (331 k triangles, 2449 tiles) the default reference
# mapping gives the clusters of the thesis's all-pairs mapping (§8.3.5), checked by
# tests/check_reference_mapping.py (group by group, both ways, nothing tolerated). Skips (77) when
# ../shared/data/scenes/conference.obj.xz is absent.
set -euo pipefail
: "${TESSERA_BIN:?}" "${TESSERA_SOURCE_DIR:?}"
src="${TESSERA_SHARED_DATA:-/nonexistent}/scenes/conference.obj.xz"
if [ ! -f "$src" ]; then
  echo "test_local_symmetries_conference: $src absent; skipped"
  exit 77
fi
fail() { echo "test_local_symmetries_conference: FAIL: $*"; exit 1; }
w="$PWD/local_symmetries_conference_work"
rm -rf "$w" && mkdir -p "$w"
cache="${TESSERA_SHARED_CACHE:-$w}"
mkdir -p "$cache"
obj="$cache/conference.obj"
[ -s "$obj" ] || { xz -dc "$src" >"$obj.tmp" && mv "$obj.tmp" "$obj"; }
"$TESSERA_BIN" local-symmetries "$obj" --json "$w/ref.json" --full --quiet || fail "reference mapping failed"
"$TESSERA_BIN" local-symmetries "$obj" --json "$w/all.json" --full --mapping all-pairs --quiet || fail "all-pairs failed"
python3 "$TESSERA_SOURCE_DIR/tests/check_reference_mapping.py" "$w/all.json" "$w/ref.json" ||
  fail "the reference and all-pairs mappings give other clusters"
rm -rf "$w"
echo "test_local_symmetries_conference: all checks passed"
