#!/usr/bin/env bash
# Builds lcec's examples and runs the main one, lcec-calibrate (the README's first command).
# Arguments are passed to it; with none it calibrates the built-in synthetic street sequence
# (10 scenes, 64 beams) and prints the result and its error against the known truth.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh
build_dir=${BUILD_DIR:-build/demo}
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DLCEC_BUILD_TESTS=OFF >/dev/null
cmake --build "$build_dir" -j "$(nproc)" --target lcec_calibrate
# The result JSON and the overlays go into the build folder unless --output is given.
output_args=(--output "$build_dir/calibrate")
for arg in "$@"; do
  if [[ $arg == --output ]]; then output_args=(); fi
done
"$build_dir/examples/lcec-calibrate" "${output_args[@]}" "$@"
