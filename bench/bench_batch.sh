#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# `tessera batch` throughput side by side in one run: inputs per minute
# on the same generated scenes with --jobs 1, --jobs 2, and (when tessera was built with MPI)
# mpirun -n 1 and -n 2 (one job per rank, --bind-to none so that the child threads follow the
# batch's own share of the cores). Every configuration writes a fresh output folder, and each
# one's records and output files are checked equal to the first's (tests/check_batch.py same).
#   bash bench/bench_batch.sh BUILD_DIR WORK_DIR      (prints a markdown table)
# TESSERA_BENCH_BATCH_SIZES: the scenes' triangle counts (default 8 scenes, 15k to 50k);
# TESSERA_BENCH_BATCH_ROUNDS: rounds over the configurations (default 3, interleaved);
# TESSERA_BENCH_BATCH_DEVICE: analyze's --device (default cpu).
set -euo pipefail
build="${1:?usage: bench_batch.sh BUILD_DIR WORK_DIR}" work="${2:?usage: bench_batch.sh BUILD_DIR WORK_DIR}"
here="$(cd "$(dirname "$0")/.." && pwd)"
tessera="$build/tessera" gen="$build/bench/gen/tessera-gen"
sizes=(${TESSERA_BENCH_BATCH_SIZES:-15000 20000 25000 30000 35000 40000 45000 50000})
rounds="${TESSERA_BENCH_BATCH_ROUNDS:-3}" device="${TESSERA_BENCH_BATCH_DEVICE:-cpu}"
rm -rf "$work" && mkdir -p "$work/in"
k=0
for n in "${sizes[@]}"; do
  k=$((k + 1))
  "$gen" scene "$work/in/scene_$k.ply" --triangles "$n" --shapes 6 --mirrored 0.3 --seed "$k" --quiet
done
rm -f "$work"/in/*.truth.*
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
configs=("jobs1|" "jobs2|--jobs 2")
if ldd "$tessera" | grep -q libmpi && command -v mpirun >/dev/null; then
  configs+=("mpi1|mpirun -n 1 --bind-to none --allow-run-as-root" "mpi2|mpirun -n 2 --bind-to none --allow-run-as-root")
else
  echo "(tessera built without MPI: the mpirun rows are missing)" >&2
fi
declare -A best total
for r in $(seq 1 "$rounds"); do
  for c in "${configs[@]}"; do
    name="${c%%|*}" how="${c#*|}" out="$work/out_${name}_$r"
    case "$name" in
      mpi*) launch=($how "$tessera" batch) extra=() ;;
      *) launch=("$tessera" batch) extra=($how) ;;
    esac
    t0=$(date +%s.%N)
    "${launch[@]}" "$work/in" -o "$out" --device "$device" --quiet "${extra[@]}"
    t1=$(date +%s.%N)
    s=$(python3 -c "print(float('$t1') - float('$t0'))")
    total[$name]="${total[$name]:-} $s"
    TESSERA_SOURCE_DIR="$here" python3 "$here/tests/check_batch.py" same "$work/out_jobs1_1" "$out" >/dev/null \
      || { echo "bench_batch: $name round $r differs from jobs1 round 1" >&2; exit 1; }
  done
done
ninputs=${#sizes[@]}
triangles=$(python3 -c "import json; print(sum(r['triangles'] for r in json.load(open('$work/out_jobs1_1/batch.json'))['records']))")
echo "$ninputs inputs, $triangles triangles in all, --device $device, $rounds rounds (configurations interleaved)"
echo
echo "| configuration | wall s (each round) | inputs per minute (median round) | (best round) | median vs --jobs 1 |"
echo "|---|---|---:|---:|---:|"
base=""
for c in "${configs[@]}"; do
  name="${c%%|*}" how="${c#*|}"
  read -r -a ts <<<"${total[$name]}"
  bestt=$(printf '%s\n' "${ts[@]}" | sort -g | head -1)
  medt=$(printf '%s\n' "${ts[@]}" | sort -g | python3 -c "import sys; v=[float(x) for x in sys.stdin]; print(v[len(v)//2] if len(v)%2 else (v[len(v)//2-1]+v[len(v)//2])/2)")
  ipm=$(python3 -c "print('%.1f' % ($ninputs * 60 / $medt))")
  ipm_best=$(python3 -c "print('%.1f' % ($ninputs * 60 / $bestt))")
  [ -n "$base" ] || base="$ipm"
  label="tessera batch${how:+ $how}"
  case "$name" in mpi*) label="$how tessera batch" ;; esac
  printf '| `%s` | %s | %s | %s | %s |\n' "$label" "$(printf '%.2f ' "${ts[@]}")" "$ipm" "$ipm_best" "$(python3 -c "print('%.2fx' % ($ipm / $base))")"
done
