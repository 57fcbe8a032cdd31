#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Runs the libFuzzer harnesses one after the other, each for a given number of seconds, on a
# corpus kept under build-fuzz/ (seeded from the committed tests/fuzz/corpus/<format>/, grown by
# every run), and prints one Markdown table row per harness — runs, libFuzzer's final cov: and
# ft:, the corpus, the findings — ready for bench/RESULTS.md. docs/fuzzing.md describes the
# harnesses.
#   scripts/fuzz-long.sh [-s SECONDS] [-c CORPUS_DIR] [--fresh] [HARNESS[=SECONDS]...]
#     -s SECONDS     seconds per harness (default 600)
#     -c CORPUS_DIR  the corpora, one folder per harness, and the findings in CORPUS_DIR/artifacts/
#                    (default build-fuzz/corpus-long)
#     --fresh        start every corpus again from the committed seeds (default: keep and grow it)
#     HARNESS        fuzz_load_obj fuzz_load_ply fuzz_load_stl fuzz_load_off fuzz_load_gltf
#                    fuzz_pipeline (the default: all six) or fuzz_load (every native format in
#                    one); HARNESS=SECONDS sets its own time
# Builds the harnesses first (CC=clang, build-fuzz/, Debug; TESSERA_FUZZ_JOBS parallel jobs,
# default nproc; TESSERA_FUZZ_NO_BUILD=1 skips that, for several instances on one build). Every
# harness runs with -rss_limit_mb=4096 -timeout=T, T = TESSERA_FUZZ_TIMEOUT seconds (default 30;
# libFuzzer's clock is the wall's, so a run starved of CPU beside other work needs more). A crash, leak, timeout
# or out-of-memory stops that harness (libFuzzer keeps the input in CORPUS_DIR/artifacts/HARNESS/)
# and the next one runs; the exit status is 1 when any harness stopped so. Each harness's full
# output is in CORPUS_DIR/logs/HARNESS.log; the table goes to stdout and CORPUS_DIR/summary.md.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
seconds=600 corpus=build-fuzz/corpus-long fresh=0
harnesses=()
while [ $# -gt 0 ]; do
  case "$1" in
    -s) seconds="${2:?-s needs a number of seconds}"; shift 2 ;;
    -c) corpus="${2:?-c needs a folder}"; shift 2 ;;
    --fresh) fresh=1; shift ;;
    -h|--help) sed -n '3,20p' "$0"; exit 0 ;;
    -*) echo "fuzz-long: unknown option $1" >&2; exit 2 ;;
    *) harnesses+=("$1"); shift ;;
  esac
done
[[ "$seconds" =~ ^[0-9]+$ ]] || { echo "fuzz-long: -s expects whole seconds, got '$seconds'" >&2; exit 2; }
[ ${#harnesses[@]} -gt 0 ] || harnesses=(fuzz_load_obj fuzz_load_ply fuzz_load_stl fuzz_load_off fuzz_load_gltf fuzz_pipeline)
# the committed seeds of each harness
seeds() {
  case "$1" in
    fuzz_load) echo tests/fuzz/corpus/obj tests/fuzz/corpus/ply tests/fuzz/corpus/stl tests/fuzz/corpus/off ;;
    fuzz_load_obj|fuzz_load_ply|fuzz_load_stl|fuzz_load_off|fuzz_load_gltf) echo "tests/fuzz/corpus/${1#fuzz_load_}" ;;
    fuzz_pipeline) echo tests/fuzz/corpus/pipeline ;;
    *) return 1 ;;
  esac
}
for spec in "${harnesses[@]}"; do
  name="${spec%%=*}"
  seeds "$name" >/dev/null || { echo "fuzz-long: no harness '$name'" >&2; exit 2; }
  if [ "$spec" != "$name" ] && ! [[ "${spec#*=}" =~ ^[0-9]+$ ]]; then echo "fuzz-long: bad time in '$spec'" >&2; exit 2; fi
done

jobs="${TESSERA_FUZZ_JOBS:-$(nproc)}" timeout_s="${TESSERA_FUZZ_TIMEOUT:-30}"
[[ "$timeout_s" =~ ^[0-9]+$ ]] || { echo "fuzz-long: TESSERA_FUZZ_TIMEOUT expects whole seconds, got '$timeout_s'" >&2; exit 2; }
if [ "${TESSERA_FUZZ_NO_BUILD:-0}" != 1 ]; then
  CC=clang cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=Debug -DTESSERA_FUZZ=ON -DTESSERA_TESTS=OFF -DTESSERA_BENCH=OFF >/dev/null
  cmake --build build-fuzz -j"$jobs" --target fuzz_all >/dev/null
fi
mkdir -p "$corpus/logs" "$corpus/artifacts"
rev="$(git rev-parse --short HEAD 2>/dev/null || echo unknown)$(git diff --quiet HEAD 2>/dev/null || echo +changes)"
{
  echo "fuzz-long: $(date -u '+%Y-%m-%d %H:%M UTC'), commit $rev, $(nproc) cores, $(uname -m), clang $(clang -dumpversion)"
  echo
  echo "| harness | seconds | runs | cov | ft | corpus | findings |"
  echo "|---|---|---|---|---|---|---|"
} | tee "$corpus/summary.md"
# Where a finding of fuzz_load_gltf happened: "assimp" when the report's first frame past the
# sanitizers', libFuzzer's and libc's own (malloc, operator new, interceptors, abort, the alarm
# handler) lies in Assimp or the C++ runtime it allocates with, "tessera" otherwise (tessera is C:
# no frame of its own is in libstdc++), "unreproduced" when the replay reports nothing (counted
# as tessera's). Reads the replay's output on stdin.
where() {
  python3 -c '
import re, sys
skip = re.compile(r" in (malloc|calloc|realloc|free|operator new|operator delete|__interceptor_|__asan_|__sanitizer_|__ubsan_|__lsan_|fuzzer::)|/libc\.so")
third = re.compile(r"\((/usr)?/lib/[^)]*(libassimp|libstdc\+\+|libgcc_s|libz\.so|libminizip|libpoly2tri|libdraco|libpugixml)")
frames, started = [], False
for line in sys.stdin:
    if re.search(r"ERROR: (AddressSanitizer|LeakSanitizer|UndefinedBehaviorSanitizer|libFuzzer)|runtime error", line): started = True
    m = re.match(r"\s+#(\d+) ", line)
    if started and m:
        if frames and m.group(1) == "0": break   # the first stack only
        frames.append(line)
alarm = [i for i, f in enumerate(frames) if "AlarmCallback" in f]
if alarm: frames = frames[alarm[-1] + 2:]     # a timeout: the frames the alarm interrupted
rest = [f for f in frames if not skip.search(f)]
if not started: print("unreproduced")
else: print("assimp" if (rest and third.search(rest[0])) or (not rest and any(third.search(f) for f in frames)) else "tessera")
'
}

status=0
for spec in "${harnesses[@]}"; do
  name="${spec%%=*}" secs="$seconds"
  [ "$spec" = "$name" ] || secs="${spec#*=}"
  dir="$corpus/$name" art="$corpus/artifacts/$name/" log="$corpus/logs/$name.log"
  [ "$fresh" = 0 ] || rm -rf "$dir"
  mkdir -p "$dir" "$art"
  for s in $(seeds "$name"); do cp -n "$s"/* "$dir"/; done
  find "$art" -type f | sort >"$corpus/logs/$name.before"
  # fuzz_load_gltf runs in fork mode and goes on after a crash, a leak, a timeout or an
  # out-of-memory: mutated glTF crash Assimp 5.2 (a system library tessera cannot fix) within
  # seconds; each finding is replayed and put down to Assimp or to tessera below
  mode=()
  [ "$name" != fuzz_load_gltf ] || mode=(-fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1)
  t0=$(date +%s)
  rc=0
  "build-fuzz/tests/fuzz/$name" "${mode[@]}" -max_total_time="$secs" -rss_limit_mb=4096 -timeout="$timeout_s" \
    -print_final_stats=1 -artifact_prefix="$art" "$dir" >"$log" 2>&1 || rc=$?
  wall=$(( $(date +%s) - t0 ))
  # the last status line (#N DONE / pulse / NEW ... cov: C ft: F corp: K/...; in fork mode #N: cov: ...)
  last="$(grep -aE '^#[0-9]+' "$log" | tail -n 1 || true)"
  cov="$(sed -nE 's/.* cov: ([0-9]+).*/\1/p' <<<"$last")"
  ft="$(sed -nE 's/.* ft: ([0-9]+).*/\1/p' <<<"$last")"
  runs="$(sed -nE 's/^stat::number_of_executed_units: ([0-9]+)/\1/p' "$log" | tail -n 1)"
  [ -n "$runs" ] || runs="$(sed -nE 's/^#([0-9]+).*/\1/p' <<<"$last")"
  files="$(find "$dir" -type f | wc -l)"
  # libFuzzer's slow-unit-* files are inputs that ran long (10 s; a loaded machine's wall clock),
  # not findings: a hang is a timeout-* file
  new="$(find "$art" -type f ! -name 'slow-unit-*' | sort | comm -13 "$corpus/logs/$name.before" - || true)"
  # A finding put down to Assimp is replayed once more through the child process that users get
  # (TESSERA_FUZZ_ISOLATED=1, host/loaders/load_assimp_isolated.c): there it must end in a clean error,
  # or it counts as tessera's
  ours=0 theirs=0 kinds=""
  for a in $new; do
    if [ "$name" = fuzz_load_gltf ] &&
       [ "$(timeout 120 "build-fuzz/tests/fuzz/$name" -runs=1 -timeout="$timeout_s" -rss_limit_mb=4096 "$a" 2>&1 | where)" = assimp ]; then
      if TESSERA_FUZZ_ISOLATED=1 timeout 120 "build-fuzz/tests/fuzz/$name" -runs=1 -timeout="$timeout_s" -rss_limit_mb=4096 \
           "$a" >>"$corpus/logs/$name.isolated.log" 2>&1; then
        theirs=$((theirs + 1)) kinds="$kinds $(basename "$a" | cut -d- -f1)"
      else
        ours=$((ours + 1))
        echo "fuzz-long: $name: $a crashes Assimp and is no clean error through the child process either" >&2
      fi
    else
      ours=$((ours + 1))
    fi
  done
  # In fork mode the driver exits with the status of the last job it reaped, even when that job's
  # crash or out-of-memory was ignored (LLVM 14's FuzzWithFork): such findings are judged by their
  # replays above. The exit status still counts when the driver did not end its run normally
  # ("INFO: exiting:"), or when no artifact was left to replay.
  if [ "${#mode[@]}" != 0 ] && [ "$rc" != 0 ] && [ $((ours + theirs)) -gt 0 ] &&
     grep -aqE '^INFO: exiting: [0-9]+ time:' "$log"; then
    rc=0
  fi
  note=0
  if [ "$rc" != 0 ] || [ "$ours" != 0 ]; then
    status=1
    what="$(grep -aoE 'ERROR: (libFuzzer|AddressSanitizer|LeakSanitizer|UndefinedBehaviorSanitizer): [a-z-]+|runtime error|fuzz_[a-z_]+: [^:]+' "$log" | grep -v 'stderr goes to' | head -n 1 || true)"
    note="exit $rc, $ours in $art: ${what:-see $log}"
    { echo "fuzz-long: $name: a finding (exit $rc); the end of $log:"; tail -n 60 "$log"; } >&2
  fi
  [ "$theirs" = 0 ] || note="$note; $theirs in Assimp ($(tr ' ' '\n' <<<"$kinds" | sort | uniq -c | awk 'NF == 2 {printf "%s%s %s", sep, $1, $2; sep=", "}'), $art), each a clean error through the child process"
  echo "| $name | $wall | ${runs:-?} | ${cov:-?} | ${ft:-?} | $files files | $note |" | tee -a "$corpus/summary.md"
  if [ "$name" = fuzz_pipeline ]; then # its own account of how its runs ended, the distinct errors
    grep -aE '^fuzz_pipeline: [0-9]+ runs:|^fuzz_pipeline:   error:' "$log" | tee -a "$corpus/summary.md" || true
  fi
done
exit "$status"
