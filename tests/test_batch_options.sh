#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Every option of `tessera analyze` works through `tessera batch` and under MPI. The
# options come from the one list analyze parses by (`tessera analyze --list-options`, from
# host/cli/analyze_options.c), each with an example value:
#   test_batch_options.sh        the list names exactly the options of `analyze --help`; for each
#                                entry, batch exits 0 and writes the files analyze writes with that
#                                option (tests/check_batch.py direct), records it among the options
#                                that change results (all but --threads, --no-cl-cache and batch's
#                                own --quiet/--verbose), and an option not on the list is refused;
#                                the two reported cases (--hierarchy none, --ref-cost 10) by name
#   test_batch_options.sh mpi    every option of the list at once under `mpirun -n 2` gives the
#                                records and files of the plain batch.
# Generated scenes (fresh seed each run, printed; TESSERA_TEST_SEED replays).
set -euo pipefail
: "${TESSERA_BIN:?}" "${TESSERA_GEN_BIN:?}" "${TESSERA_SOURCE_DIR:?}"
mode="${1:-plain}"
seed="${TESSERA_TEST_SEED:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}"
echo "test_batch_options ($mode): seed $seed (TESSERA_TEST_SEED=$seed replays)"
trap 'echo "test_batch_options: FAILED at line $LINENO (seed $seed)"' ERR
check="python3 $TESSERA_SOURCE_DIR/tests/check_batch.py"
w="$PWD/batch_options_$mode"
rm -rf "$w" && mkdir -p "$w/in" && cd "$w"
fail() { echo "test_batch_options: FAIL: $*"; echo "test_batch_options: seed $seed"; exit 1; }
"$TESSERA_GEN_BIN" scene in/a.ply --triangles 2500 --shapes 3 --mirrored 0.3 --seed "$seed" --quiet
"$TESSERA_GEN_BIN" scene in/b.ply --hierarchy --levels 2 --chairs 2 --triangles 2000 --seed "$((seed + 1))" --quiet
rm -f in/*.truth.bin in/*.truth.json in/*.hierarchy.json
list="$("$TESSERA_BIN" analyze --list-options)"
[ -n "$list" ] || fail "analyze --list-options printed nothing"
# --cl-device needs an OpenCL device; without one (the CPU path) it is left out
has_opencl=0
"$TESSERA_BIN" devices 2>/dev/null | grep -qi "fp64" && has_opencl=1

if [ "$mode" = mpi ]; then
  : "${TESSERA_MPIEXEC:?}"
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
  all=()
  while IFS=$'\t' read -r name example; do
    case "$name" in --cl-device|--quiet|--verbose|--weld-exact|--weld-absolute) continue ;; esac  # one weld rule
    all+=("$name"); [ -z "$example" ] || all+=("$example")
  done <<<"$list"
  "$TESSERA_BIN" batch in/a.ply in/b.ply -o plain "${all[@]}" --quiet || fail "plain batch with ${all[*]}"
  # In the sanitizer build LeakSanitizer reports Open MPI's own allocations at exit, from MCA
  # components already unloaded (frames of an unknown module, which no suppression can name):
  # leaks are not checked in the MPI ranks (the plain batch above and every other test check them);
  # ASan's other checks stay on.
  rc=0; ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0" \
    "$TESSERA_MPIEXEC" -n 2 --oversubscribe --allow-run-as-root "$TESSERA_BIN" batch in/a.ply in/b.ply -o mpi2 "${all[@]}" \
    --quiet >mpi2.log 2>&1 || rc=$?
  [ "$rc" = 0 ] || fail "mpirun -n 2 batch ${all[*]}: exit $rc: $(tail -5 mpi2.log)"
  $check summary mpi2 in/a.ply=ok in/b.ply=ok
  $check same plain mpi2
  echo "test_batch_options: mpi passed (${#all[@]} words of options)"
  exit 0
fi

# ---- 1. the list and analyze --help name the same options
help_names=$("$TESSERA_BIN" analyze --help | grep -o -- '--[a-z][a-z0-9-]*' | grep -v -x -e --help -e --output -e --list-options | sort -u)
list_names=$(cut -f1 <<<"$list" | sort -u)
[ "$help_names" = "$list_names" ] || fail "analyze --help and --list-options differ: $(diff <(echo "$help_names") <(echo "$list_names") | tr '\n' ' ')"

# ---- 2. each option through batch: exit 0, analyze's own files, recorded when it changes results
k=0
while IFS=$'\t' read -r name example; do
  [ "$name" = --cl-device ] && [ "$has_opencl" = 0 ] && { echo "test_batch_options: --cl-device left out (no OpenCL device)"; continue; }
  args=("$name"); [ -z "$example" ] || args+=("$example")
  k=$((k + 1))
  rc=0; "$TESSERA_BIN" batch in/b.ply -o "b$k" "${args[@]}" --quiet >"b$k.log" 2>&1 || rc=$?
  [ "$rc" = 0 ] || fail "batch in/b.ply ${args[*]}: exit $rc: $(tail -3 "b$k.log")"
  "$TESSERA_BIN" analyze "$w/in/b.ply" -o "a$k" "${args[@]}" >"a$k.log" 2>&1 || fail "analyze ${args[*]}: $(tail -3 "a$k.log")"
  $check direct "b$k" "a$k" >/dev/null || fail "batch ${args[*]} did not write what analyze writes"
  recorded=$(python3 -c 'import json,sys; print(" ".join(json.load(open(sys.argv[1]))["options"]))' "b$k/batch.json")
  case "$name" in
    --threads|--no-cl-cache|--quiet|--verbose) [[ " $recorded " != *" $name "* ]] || fail "$name recorded as changing results: $recorded" ;;
    *) [[ " $recorded " == *" ${args[*]} "* ]] || fail "batch ${args[*]}: options recorded as '$recorded'" ;;
  esac
done <<<"$list"
echo "test_batch_options: $k options through batch, each as analyze writes it"

# ---- 3. the reported cases by name, and refusals
rc=0; "$TESSERA_BIN" batch in/b.ply -o hn --hierarchy none --quiet || rc=$?
[ "$rc" = 0 ] || fail "batch --hierarchy none: exit $rc"
[ -z "$(find hn -name hierarchy.json)" ] || fail "batch --hierarchy none wrote a hierarchy"
"$TESSERA_BIN" batch in/b.ply -o rc10 --ref-cost 10 --quiet || fail "batch --ref-cost 10"
python3 -c 'import json,glob,sys; r=json.load(open(glob.glob("rc10/+*/hierarchy.json")[0])); c=r["figures"]["ref_cost"]; sys.exit(0 if c == 10 else "ref_cost %r" % c)' \
  || fail "--ref-cost 10 did not reach the hierarchy"
for bad in --method --time-limit --no-such-option; do
  rc=0; "$TESSERA_BIN" batch in/b.ply -o bad "$bad" 1 >bad.log 2>&1 || rc=$?
  [ "$rc" = 2 ] && grep -q -- "$bad" bad.log || fail "batch $bad: exit $rc, $(cat bad.log)"
  [ ! -e bad ] || fail "batch $bad wrote output"
done
echo "test_batch_options: all checks passed (seed $seed)"
