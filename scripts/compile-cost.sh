#!/usr/bin/env bash
# What lcec costs a consumer to compile: CPU seconds (user + sys) and peak compiler memory of
# single translation units at -O2, beside issue 17's goals. Run it on an idle machine; each
# row is one compiler run (the header-only Calibrator rows take a minute or more each).
# Usage: scripts/compile-cost.sh [compiler]      (default: c++)
set -euo pipefail
cd "$(dirname "$0")/.."
cxx=${1:-c++}
if [[ ! -x /usr/bin/time ]]; then
  echo "compile-cost: needs GNU time (apt-get install -y time)" >&2
  exit 1
fi
eigen_flags=$(pkg-config --cflags eigen3 2>/dev/null || echo "-isystem /usr/include/eigen3")
# shellcheck disable=SC2206
flags=(-O2 -std=c++17 -Iinclude ${eigen_flags} -c -o /dev/null)
log=$(mktemp)
trap 'rm -f "$log"' EXIT

# probe <label> <goal: seconds> <goal: MB> <source> [extra flags...]
probe() {
  local label=$1 goal_s=$2 goal_mb=$3 source=$4
  shift 4
  /usr/bin/time -o "$log" -f "%U %S %M" "$cxx" "${flags[@]}" "$@" "$source"
  read -r user sys kb <"$log"
  awk -v l="$label" -v u="$user" -v s="$sys" -v kb="$kb" -v gs="$goal_s" -v gm="$goal_mb" 'BEGIN {
    cpu = u + s; mb = kb / 1024
    verdict = (cpu <= gs && mb <= gm) ? "within" : "OVER"
    printf "%-52s %8.1f %8.0f   <= %3d s, %4d MB: %s\n", l, cpu, mb, gs, gm, verdict }'
}

echo "compiler: $("$cxx" --version | head -1)"
printf "%-52s %8s %8s   %s\n" "translation unit (-O2)" "CPU s" "peak MB" "goal"
probe "includes <lcec/lcec.hpp> only" 4 1024 benchmarks/compile_cost/umbrella.cpp
probe "Calibrator<double>::solve, linked to lcec::compiled" 40 1024 benchmarks/compile_cost/calibrator_solve.cpp -DLCEC_COMPILED
probe "Calibrator<float>::solve, linked to lcec::compiled" 40 1024 benchmarks/compile_cost/calibrator_solve.cpp -DLCEC_COMPILED -DLCEC_PROBE_SCALAR=float
probe "Calibrator<double>::solve, header-only" 40 1024 benchmarks/compile_cost/calibrator_solve.cpp
probe "Calibrator<float>::solve, header-only" 40 1024 benchmarks/compile_cost/calibrator_solve.cpp -DLCEC_PROBE_SCALAR=float
