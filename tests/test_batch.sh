#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# `tessera batch` end to end (run by ctest; environment from tests/CMakeLists.txt). Generated
# scenes of a few thousand triangles (fresh seed each run, printed; TESSERA_TEST_SEED replays);
# every summary is checked against the files by tests/check_batch.py (its own checksum and folder
# name code).
#   test_batch.sh        files + a directory + an @list, a corrupt and a missing input (exit 1, the
#                        others done), outputs identical to `tessera analyze`, resume (unchanged
#                        inputs skipped, a changed one and one with a missing output rerun, changed
#                        options rerun), --jobs 2 identical to --jobs 1, a killed child recorded
#                        while the others finish, --timeout and --max-memory (the input stopped,
#                        recorded with the reason, no partial output, the others done), progress
#                        lines / bar / --quiet, usage errors.
#   test_batch.sh mpi    `mpirun -n 3 --oversubscribe` (and -n 1) gives the records and output
#                        files of the single-process batch, inputs spread over several ranks.
set -euo pipefail
: "${TESSERA_BIN:?}" "${TESSERA_GEN_BIN:?}" "${TESSERA_SOURCE_DIR:?}"
mode="${1:-plain}"
seed="${TESSERA_TEST_SEED:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}"
echo "test_batch ($mode): seed $seed (TESSERA_TEST_SEED=$seed replays)"
trap 'echo "test_batch: FAILED at line $LINENO (seed $seed)"' ERR
check="python3 $TESSERA_SOURCE_DIR/tests/check_batch.py"
w="$PWD/batch_work_$mode"
rm -rf "$w" && mkdir -p "$w" && cd "$w"
fail() { echo "test_batch: FAIL: $*"; echo "test_batch: seed $seed"; exit 1; }
gen() { "$TESSERA_GEN_BIN" scene "$@" --quiet; }
B() { "$TESSERA_BIN" batch "$@"; }

# ---- the inputs: a file, a tree, a list
mkdir -p in/files in/tree/sub in/tree/.hidden in/tree/old in/listed
gen in/files/a.ply --triangles 3000 --shapes 3 --mirrored 0.3 --seed "$seed"
gen in/tree/b.ply --obj --triangles 2500 --shapes 4 --seed "$((seed + 1))"
{ echo "# version 1"; cat in/tree/b.obj; } >in/tree/b.tmp && mv in/tree/b.tmp in/tree/b.obj
gen in/tree/sub/c.ply --stl --triangles 2000 --shapes 2 --remeshed 0.3 --seed "$((seed + 2))"
gen in/listed/d.ply --triangles 3500 --shapes 3 --seed "$((seed + 3))"
rm -f in/*/*.truth.bin in/*/*/*.truth.bin
cp in/files/a.ply in/tree/.hidden/x.ply                      # hidden: not an input
echo "not a model" >in/tree/notes.txt                        # no loader extension: not an input
cp in/files/a.ply in/tree/old/e.ply && : >in/tree/old/report.json && : >in/tree/old/scene.x3d  # an analyze output folder
head -c 3000 /dev/urandom >in/tree/bad.ply                   # corrupt
printf '# the listed inputs\n\n  listed/d.ply\nlisted/../tree/b.obj\n' >in/list.txt  # d, and b.obj again (kept once)
args=(in/files/a.ply in/tree @in/list.txt)

if [ "$mode" = mpi ]; then
  : "${TESSERA_MPIEXEC:?}"
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
  expect=(in/files/a.ply=ok in/tree/b.obj=ok in/tree/b.ply=ok in/tree/bad.ply=failed in/tree/sub/c.ply=ok
          in/tree/sub/c.stl=ok in/listed/d.ply=ok)
  rc=0; B "${args[@]}" -o plain --device cpu --quiet || rc=$?
  [ "$rc" = 1 ] || fail "plain batch: exit $rc, expected 1"
  $check summary plain "${expect[@]}"
  for n in 3 1; do
    rc=0; "$TESSERA_MPIEXEC" -n "$n" --oversubscribe --allow-run-as-root "$TESSERA_BIN" batch "${args[@]}" -o "mpi$n" \
      --device cpu --quiet >"mpi$n.log" 2>&1 || rc=$?
    [ "$rc" != 0 ] || fail "mpirun -n $n: exit 0 although an input failed"
    [ -s "mpi$n/batch.json" ] || fail "mpirun -n $n wrote no batch.json: $(tail -5 "mpi$n.log")"
    $check summary "mpi$n" "${expect[@]}"
    $check same plain "mpi$n"
    ranks=$(python3 -c 'import json,sys; b=json.load(open(sys.argv[1])); print(b["ranks"], len({r["rank"] for r in b["records"]}))' "mpi$n/batch.json")
    [ "$ranks" = "$n $n" ] || { [ "$n" = 3 ] && [ "${ranks#3 }" -ge 2 ]; } || fail "mpirun -n $n: ranks and ranks that ran inputs: $ranks"
    echo "test_batch: mpirun -n $n: ranks, ranks that ran inputs: $ranks"
  done
  # resume under MPI: everything that succeeded is skipped
  rc=0; "$TESSERA_MPIEXEC" -n 3 --oversubscribe --allow-run-as-root "$TESSERA_BIN" batch "${args[@]}" -o mpi3 --device cpu --quiet \
    >mpi3b.log 2>&1 || rc=$?
  [ "$rc" != 0 ] || fail "mpirun resume: exit 0"
  $check summary mpi3 "${expect[@]//=ok/=skipped}"
  echo "test_batch: mpi passed"
  exit 0
fi

# a file that spans several read chunks of the checksum (4 MiB) and ends in a partial word: fails to load
head -c $((5 * 1048576 + 13)) /dev/urandom >in/tree/big_bad.stl
expect=(in/files/a.ply=ok in/tree/b.obj=ok in/tree/b.ply=ok in/tree/bad.ply=failed in/tree/big_bad.stl=failed
        in/tree/sub/c.ply=ok in/tree/sub/c.stl=ok in/listed/d.ply=ok in/missing.obj=failed)

# ---- 1. the first run: exit 1 (three bad inputs), the others done, progress lines on stderr
rc=0; B "${args[@]}" in/missing.obj -o out1 --device cpu >run1.stdout 2>run1.stderr || rc=$?
[ "$rc" = 1 ] || fail "exit $rc with failed inputs, expected 1: $(cat run1.stderr)"
$check summary out1 "${expect[@]}"
[ "$(grep -c '^tessera: batch \[' run1.stderr)" = 9 ] || fail "expected 9 progress lines: $(cat run1.stderr)"
grep -q "failed in/tree/bad.ply.*bad.ply" run1.stderr || fail "the corrupt input's error is not shown"
grep -q '9 inputs: 6 ok, 0 skipped, 3 failed' run1.stdout || fail "summary line: $(cat run1.stdout)"
# each folder holds what `tessera analyze` writes for the same input and options
for f in in/tree/b.ply in/tree/sub/c.stl; do
  p=$(realpath "$f"); name=$(python3 -c 'import json,sys; print([r["name"] for r in json.load(open("out1/batch.json"))["records"] if r["path"]==sys.argv[1]][0])' "$p")
  "$TESSERA_BIN" analyze "$p" -o "direct_${f##*/}" --device cpu --quiet
  for o in scene.x3d flat.x3d scene.glb flat.glb; do cmp -s "out1/$name/$o" "direct_${f##*/}/$o" || fail "$f: $o differs from tessera analyze's"; done
done

# ---- 2. resume: unchanged inputs skipped, their files untouched
$check snapshot out1 >snap1
rc=0; B "${args[@]}" in/missing.obj -o out1 --device cpu --quiet || rc=$?
[ "$rc" = 1 ] || fail "resume: exit $rc, expected 1"
$check summary out1 in/files/a.ply=skipped in/tree/b.obj=skipped in/tree/b.ply=skipped in/tree/bad.ply=failed \
  in/tree/big_bad.stl=failed in/tree/sub/c.ply=skipped in/tree/sub/c.stl=skipped in/listed/d.ply=skipped in/missing.obj=failed
$check snapshot out1 >snap2
[ -z "$($check changed snap1 snap2)" ] || fail "a skipped input's outputs were rewritten: $($check changed snap1 snap2)"
# b.obj: same size, same mtime, one byte different (only the checksum can tell); c.stl: an output missing
touch -r in/tree/b.obj mtime.ref
sed -i '1s/# version 1/# version 2/' in/tree/b.obj
touch -r mtime.ref in/tree/b.obj
cname=$(python3 -c 'import json; print([r["name"] for r in json.load(open("out1/batch.json"))["records"] if r["input"]=="in/tree/sub/c.stl"][0])')
rm "out1/$cname/scene.glb"
rc=0; B "${args[@]}" in/missing.obj -o out1 --device cpu --quiet || rc=$?
[ "$rc" = 1 ] || fail "rerun: exit $rc, expected 1"
$check summary out1 in/files/a.ply=skipped in/tree/b.obj=ok in/tree/b.ply=skipped in/tree/bad.ply=failed \
  in/tree/big_bad.stl=failed in/tree/sub/c.ply=skipped in/tree/sub/c.stl=ok in/listed/d.ply=skipped in/missing.obj=failed
$check snapshot out1 >snap3
changed=$($check changed snap2 snap3 | tr '\n' ' ')
bname=$(python3 -c 'import json; print([r["name"] for r in json.load(open("out1/batch.json"))["records"] if r["input"]=="in/tree/b.obj"][0])')
[ "$changed" = "$(printf '%s\n' "$bname" "$cname" | sort | tr '\n' ' ')" ] || fail "rerun rewrote: $changed"

# ---- 3. --jobs 2 (into a folder inside the walked tree: the walk must skip it) equals --jobs 1
rc=0; B "${args[@]}" in/missing.obj -o in/tree/out_j2 --device cpu --jobs 2 --quiet >j2.stdout 2>j2.stderr || rc=$?
[ "$rc" = 1 ] || fail "--jobs 2: exit $rc"
[ ! -s j2.stdout ] && [ ! -s j2.stderr ] || fail "--quiet printed something: $(cat j2.stdout j2.stderr)"
$check summary in/tree/out_j2 "${expect[@]}"
$check same out1 in/tree/out_j2
rc=0; B "${args[@]}" in/missing.obj -o in/tree/out_j2 --device cpu --jobs 2 --quiet || rc=$?   # its own outputs are no inputs
$check summary in/tree/out_j2 "${expect[@]//=ok/=skipped}"

# ---- 4. changed options rerun; options reach analyze; a progress bar on a terminal
B in/files/a.ply -o opt --device cpu --quiet
B in/files/a.ply -o opt --device cpu --digits 7 --quiet
$check summary opt in/files/a.ply=ok
python3 -c 'import json,glob; r=json.load(open(glob.glob("opt/+*/report.json")[0])); assert r["options"]["x3d_digits"]==7, r["options"]' \
  || fail "--digits 7 did not reach analyze"
B in/files/a.ply -o opt --device cpu --digits 7 --threads 1 --quiet     # --threads changes no result
$check summary opt in/files/a.ply=skipped
script -qec "$TESSERA_BIN batch in/files/a.ply -o opt --device cpu --digits 7" /dev/null >tty.out </dev/null || true
grep -q $'\r' tty.out && grep -q '1/1 inputs' tty.out || fail "no progress bar on a terminal: $(od -c tty.out | head -5)"

# ---- 5. a child killed mid-run is recorded; the other inputs finish
mkdir -p in/kill && gen in/kill/big.ply --triangles 400000 --shapes 40 --seed "$((seed + 4))"
cp in/listed/d.ply in/kill/small.ply
"$TESSERA_BIN" batch in/kill -o killed --device cpu --threads 1 --quiet & bpid=$!
child=""
trap 'kill "$bpid" 2>/dev/null || true' EXIT   # never leave the batch running when a check fails
# (awk reads all of ps's output: an early exit would end ps by SIGPIPE, a failure under pipefail)
for _ in $(seq 1 600); do child=$(ps -o pid=,args= --ppid "$bpid" | awk '/analyze .*big\.ply/ {print $1}' || true); child="${child%%$'\n'*}"; [ -n "$child" ] && break; sleep 0.05; done
[ -n "$child" ] || fail "no analyze child appeared"
sleep 0.3; kill -KILL "$child"
rc=0; wait "$bpid" || rc=$?
trap - EXIT
[ "$rc" = 1 ] || fail "a killed child: exit $rc, expected 1"
$check summary killed in/kill/big.ply=failed in/kill/small.ply=ok
grep -q 'killed by signal 9' killed/batch.json || fail "the record does not say the child was killed: $(grep error killed/batch.json)"

# ---- 5b. --timeout and --max-memory stop an input, record why, leave no partial output, and the
# batch goes on. The limits are set from the small input's own run (4 x its time, 1.4 x its peak
# memory): the big one (100 x the triangles) takes 10-30 x the time and 2-6 x the memory, in the
# Release and the sanitizer build alike
B in/kill/small.ply -o kill_ref --device cpu --threads 1 --quiet
read -r small_wall small_peak < <(python3 -c 'import json,sys; r=json.load(open(sys.argv[1]))["records"][0]; print(r["wall_s"], r["peak_memory_bytes"])' kill_ref/batch.json)
limit_s=$(python3 -c "print('%.2f' % (4 * $small_wall + 0.3))"); limit_b=$(python3 -c "print(int(1.4 * $small_peak))")
for limit in "--timeout $limit_s" "--max-memory $limit_b"; do
  out="limited_${limit%% *}"; out="${out//-/}"
  rc=0; B in/kill -o "$out" --device cpu --threads 1 $limit --quiet || rc=$?
  [ "$rc" = 1 ] || fail "batch $limit: exit $rc, expected 1"
  $check summary "$out" in/kill/big.ply=failed in/kill/small.ply=ok
  reason=$([ "${limit%% *}" = --timeout ] && echo timeout || echo memory)
  python3 -c 'import json,sys; r=[r for r in json.load(open(sys.argv[1]))["records"] if r["input"].endswith("big.ply")][0]; sys.exit(0 if ": %s: stopped" % sys.argv[2] in r["error"] else r["error"])' \
    "$out/batch.json" "$reason" || fail "batch $limit: the record does not give the reason $reason"
  [ -z "$(find "$out" -name '.tessera-tmp-*')" ] || fail "batch $limit: a stopped child's partial output is left: $(find "$out" -name '.tessera-tmp-*')"
  echo "test_batch: $limit stopped big.ply ($reason), small.ply done"
done

# ---- 6. usage errors: exit 2 before any work, nothing written
usage_err() { local rc=0; B "$@" >u.out 2>u.err || rc=$?; [ "$rc" = 2 ] || fail "batch $*: exit $rc, expected 2"; [ -s u.err ] || fail "batch $*: no message"; }
usage_err in/files/a.ply
usage_err -o nothing_here
usage_err in/files/a.ply -o bad_opt --digits 99
usage_err in/files/a.ply -o bad_opt --frobnicate
usage_err in/files/a.ply -o bad_opt --jobs 0
usage_err in/files/a.ply -o bad_opt --tolerance
usage_err in/files/a.ply -o bad_opt --timeout 0
usage_err in/files/a.ply -o bad_opt --max-memory 12X
usage_err in/files/a.ply -o bad_opt --max-memory "12 "
[ ! -e bad_opt ] && [ ! -e nothing_here ] || fail "a usage error created the output folder"
mkdir -p empty && rc=0 && { B empty -o empty_out 2>u.err || rc=$?; }
[ "$rc" = 1 ] && grep -q 'no input files' u.err || fail "an empty folder: exit $rc: $(cat u.err)"
echo "test_batch: passed"
