#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Fails when a tracked (or new, unignored) source file lacks the SPDX line of the project's
# licence within its first three lines, or when LICENSE is not the GPL version 3 text.
set -euo pipefail
cd "${TESSERA_SOURCE_DIR:?}"
tag='SPDX-License-Identifier: GPL-3.0-or-later'
grep -q 'GNU GENERAL PUBLIC LICENSE' LICENSE && grep -q 'Version 3, 29 June 2007' LICENSE \
  || { echo "test_licence: LICENSE is not the GPL-3.0 text"; exit 1; }
if ! git rev-parse --is-inside-work-tree >/dev/null 2>&1; then echo "test_licence: not a git checkout, skipped"; exit 77; fi
missing=0; checked=0
while IFS= read -r -d '' f; do
  [ -f "$f" ] || continue
  case "$f" in
    *.c|*.h|*.cl|*.js|*.py|*.sh|*.cmake|*/CMakeLists.txt|CMakeLists.txt|.ci/run|*.supp) ;;
    *) continue ;;
  esac
  checked=$((checked + 1))
  if ! head -n 3 "$f" | grep -qF "$tag"; then echo "test_licence: $f has no '$tag' line"; missing=$((missing + 1)); fi
done < <(git ls-files -z --cached --others --exclude-standard)
echo "test_licence: $checked source files checked, $missing without the SPDX line"
[ "$checked" -gt 100 ] || { echo "test_licence: too few files found ($checked)"; exit 1; }
[ "$missing" -eq 0 ]
