#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Installs the pinned npm packages of scripts/node-packages.txt into build-node/node_modules:
# three.js, which the build embeds into report.html, and the tests' clients. Idempotent: a package
# whose installed version is the pinned one is left alone. Needs npm (scripts/setup-debian.sh
# installs it); nothing downloads a browser (PUPPETEER_SKIP_DOWNLOAD).
# Used by scripts/setup-debian.sh, scripts/test.sh, scripts/run-example.sh and the CMake
# configure step (when three.min.js is missing).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
prefix="${TESSERA_NODE_PREFIX:-$root/build-node}"
wanted=()
while read -r spec; do
  spec="${spec%%#*}"
  spec="${spec//[[:space:]]/}"
  [ -z "$spec" ] && continue
  name="${spec%@*}" version="${spec##*@}"
  manifest="$prefix/node_modules/$name/package.json"
  have=""
  if [ -f "$manifest" ]; then
    have="$(sed -n 's/^[[:space:]]*"version"[[:space:]]*:[[:space:]]*"\([^"]*\)".*/\1/p' "$manifest" | head -n 1)"
  fi
  [ "$have" = "$version" ] || wanted+=("$spec")
done <"$root/scripts/node-packages.txt"
if [ "${#wanted[@]}" = 0 ]; then exit 0; fi
if ! command -v npm >/dev/null 2>&1; then
  echo "setup-node: npm is not installed (run: bash scripts/setup-debian.sh)" >&2
  exit 1
fi
echo "setup-node: npm install ${wanted[*]} into $prefix"
mkdir -p "$prefix"
PUPPETEER_SKIP_DOWNLOAD=1 npm install --prefix "$prefix" --no-audit --no-fund --silent "${wanted[@]}"
