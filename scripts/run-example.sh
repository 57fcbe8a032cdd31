#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The main job of the README on the bundled example (data/example/scene.obj, a generated scene
# of 29 copies of 6 shapes under random rigid motions and mirrors, triangles shuffled):
# installs the packages, builds, and runs tessera on it, writing into out/example/.
# TESSERA_SKIP_SETUP=1 skips the apt-get step.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
if [ "${TESSERA_SKIP_SETUP:-0}" != 1 ]; then bash scripts/setup-debian.sh; fi
# three.js for report.html's 3D view (setup-debian.sh ran it already; idempotent)
bash scripts/setup-node.sh
bash scripts/build.sh -DTESSERA_TESTS=OFF -DTESSERA_BENCH=OFF
mkdir -p out/example
./build/tessera devices
./build/tessera analyze data/example/scene.obj -o out/example
./build/tessera tiles data/example/scene.obj --json out/example/tiles.json --export-tiles out/example/tiles.ply
./build/tessera moments data/example/scene.obj --json out/example/moments.json --per-tile --order 8
./build/tessera symmetry data/example/scene.obj --json out/example/symmetry.json --per-tile
echo "results in out/example/"
