#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The hierarchy stage (tsr_hierarchy_build) on generated hierarchical scenes of
# 10^5, 10^6 (and 10^7 with --big) triangles — patterns from the generator's truth, since the
# local-symmetry stage does not reach these sizes (bench/bench_hierarchy.c) — and on the
# Conference scene through the whole pipeline when ../shared/data has it; alpha-greedy, MWIS
# greedy and MWIS exact side by side in one run. Prints a Markdown table for bench/RESULTS.md.
#   bash bench/bench_hierarchy.sh [BUILD_DIR] [--big]
set -eu
build="${1:-build}"
big=0
[ "${2:-}" = --big ] && big=1
here="$(cd "$(dirname "$0")" && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
sizes=1e5,1e6
[ $big = 1 ] && sizes=1e5,1e6,1e7
echo "date: $(date -u '+%Y-%m-%d %H:%M UTC'); machine: $(uname -sr), $(nproc) cores (shared)"
echo
"$build/bench/bench_hierarchy" --sizes "$sizes" --dir "$work"
conf="$here/../../shared/data/scenes/conference.obj.xz"
if [ -s "$conf" ]; then
  xz -dc "$conf" > "$work/conference.obj"
  "$build/bench/bench_hierarchy" --input "$work/conference.obj" | tail -n 1
else
  echo "(Conference scene absent: skipped)"
fi
