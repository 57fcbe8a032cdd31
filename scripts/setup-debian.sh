#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Installs everything tessera needs on Debian 12 (packages from scripts/debian-packages.txt).
# Idempotent; uses sudo only when not already root.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
# shellcheck disable=SC2046
$SUDO apt-get install -y -qq --no-install-recommends $(grep -v '^#' "$here/debian-packages.txt") >/dev/null
# A missing package must fail here, not later: check that each is really installed.
missing=""
while read -r p; do
  [ -z "$p" ] && continue
  dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"
done < <(grep -v '^#' "$here/debian-packages.txt")
if [ -n "$missing" ]; then echo "setup-debian: not installed:$missing" >&2; exit 1; fi
# Node.js and npm (three.js for report.html, the glTF validator and the browser tests): many Debian 12 images carry them from
# NodeSource, whose nodejs conflicts with Debian's npm package; install Debian's only when absent.
if ! command -v npm >/dev/null 2>&1; then
  $SUDO apt-get install -y -qq --no-install-recommends nodejs npm >/dev/null
fi
command -v npm >/dev/null 2>&1 || { echo "setup-debian: npm is not available" >&2; exit 1; }
# The pinned npm packages: three.js, which every build embeds into report.html, and the tests'.
bash "$here/setup-node.sh"
# The OpenCL CPU device must be visible (PoCL).
if ! clinfo -l 2>/dev/null | grep -q "Device"; then echo "setup-debian: no OpenCL device visible (pocl-opencl-icd?)" >&2; exit 1; fi
