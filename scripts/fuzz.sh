#!/usr/bin/env bash
# Builds lcec's libFuzzer harnesses (tests/fuzz) with clang and runs each for a while, two at a
# time, on a copy of its seed corpus tests/fuzz/corpus/<harness> (the committed corpus stays
# as it is). Prints per harness: executions, executions per second, corpus size at the end,
# and the result; exits 1 when a harness crashed, naming the input that did it.
#
# Usage: scripts/fuzz.sh [SECONDS]   fuzz each harness SECONDS (default 20)
#        scripts/fuzz.sh --check     run every corpus file, regressions included, through its
#                                    harness once, without fuzzing
# Environment: BUILD_DIR (default build/fuzz), JOBS (build jobs, default all cores),
# FUZZ_SEED (libFuzzer's -seed; default: a new one each run; CI fixes it).
set -euo pipefail
cd "$(dirname "$0")/.."

# Debian 12's clang recommends libFuzzer's runtime (libclang_rt.fuzzer) but does not depend on it.
scripts/deps.sh clang libclang-rt-14-dev

mode=fuzz
seconds=20
if [[ ${1:-} == --check ]]; then
  mode=check
elif [[ $# -gt 0 ]]; then
  seconds=$1
  if ! [[ $seconds =~ ^[1-9][0-9]*$ ]]; then
    echo "usage: scripts/fuzz.sh [SECONDS | --check]" >&2
    exit 2
  fi
fi

build_dir=${BUILD_DIR:-build/fuzz}
CXX=clang++ cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Debug -DLCEC_BUILD_FUZZERS=ON -DLCEC_BUILD_TESTS=OFF \
  -DLCEC_BUILD_EXAMPLES=OFF -DLCEC_BUILD_BENCHMARKS=OFF >/dev/null
# The harnesses only: the default target would also build lcec::compiled, which they do not use.
build_start=$SECONDS
cmake --build "$build_dir" --target lcec_fuzzers -j "${JOBS:-$(nproc)}"
echo "fuzz: built in $((SECONDS - build_start)) s"

# One harness per corpus folder: tests/fuzz/corpus/pcd is fuzz_pcd's.
harnesses=()
for corpus in tests/fuzz/corpus/*/; do
  harnesses+=("$(basename "$corpus")")
done
# Longest input to try: room for the largest seed of each format.
declare -A max_len=([image]=16384 [pcd]=8192)
options=(-timeout=10 -rss_limit_mb=2048)
if [[ -n ${FUZZ_SEED:-} ]]; then
  options+=(-seed="$FUZZ_SEED")
fi

if [[ $mode == check ]]; then
  work="$build_dir/fuzz-check"
  rm -rf "$work"
  mkdir -p "$work"
  log="$work/log"
  failed=0
  for name in "${harnesses[@]}"; do
    for input in tests/fuzz/corpus/"$name"/*; do
      if TMPDIR="$work" "$build_dir/tests/fuzz/fuzz_$name" "${options[@]}" "$input" >"$log" 2>&1; then
        echo "ok     $input"
      else
        echo "CRASH  $input: $(grep -m1 -E 'SUMMARY|ERROR: libFuzzer' "$log" || tail -n1 "$log")"
        failed=1
      fi
    done
  done
  exit $failed
fi

# fuzz_one NAME: fuzzes NAME in its own folder under the build dir; leaves libFuzzer's log,
# exit code and crash inputs there. Always succeeds, so that `wait -n` does not stop the script.
fuzz_one() {
  local name=$1
  local work="$build_dir/fuzz-run/$name"
  rm -rf "$work"
  mkdir -p "$work/corpus" "$work/crashes" "$work/tmp"
  cp tests/fuzz/corpus/"$name"/* "$work/corpus/"
  local rc=0
  TMPDIR="$work/tmp" "$build_dir/tests/fuzz/fuzz_$name" "${options[@]}" -max_len="${max_len[$name]:-4096}" -max_total_time="$seconds" \
    -print_final_stats=1 -artifact_prefix="$work/crashes/" "$work/corpus" >"$work/log" 2>&1 || rc=$?
  echo "$rc" >"$work/rc"
}

run_start=$SECONDS
running=0
for name in "${harnesses[@]}"; do
  fuzz_one "$name" &
  if ((++running >= 2)); then
    wait -n
    ((running--))
  fi
done
wait
echo "fuzz: ran ${#harnesses[@]} harnesses for $seconds s each in $((SECONDS - run_start)) s"

# final_stat WORK KEY: libFuzzer's closing "stat::KEY: value" in WORK/log.
final_stat() { sed -n "s/^stat::$2: *//p" "$1/log" | tail -n1; }

failed=0
printf '%-12s %12s %8s %7s  %s\n' harness execs exec/s corpus result
for name in "${harnesses[@]}"; do
  work="$build_dir/fuzz-run/$name"
  result=ok
  if [[ $(cat "$work/rc") != 0 ]]; then
    failed=1
    crash=$(find "$work/crashes" -type f | head -n1)
    result="CRASH ${crash:-(no input saved)}: $(grep -m1 -E 'SUMMARY|ERROR: libFuzzer' "$work/log" || echo "see $work/log")"
  fi
  printf '%-12s %12s %8s %7s  %s\n' "$name" "$(final_stat "$work" number_of_executed_units)" "$(final_stat "$work" average_exec_per_sec)" \
    "$(find "$work/corpus" -type f | wc -l)" "$result"
done
exit $failed
