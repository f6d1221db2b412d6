#!/usr/bin/env bash
# The random-start protocol of the mounting prior (issue 12): for every shared real set and
# the simulator, N seeded starts at 5 deg / 0.5 m and N at 10 deg / 1 m from the truth
# (lcec-calibrate --initial-error, seeds 1..N), with the default prior (15 deg / 1.5 m around
# the start). Per set and level: the success count (e_r <= 0.5 deg and e_t <= 0.1 m), the
# median e_r / e_t of the successes, and how many runs said `success` while more than 1 deg or
# 0.2 m off ("wrong+success"), then the no-guess run beside it. The KITTI sequences are split:
# frames 0:5 are the ones the defaults were tuned on, 5:10 the ones reported.
#   scripts/prior-protocol.sh [-n N] [-b lcec-calibrate] [SET ...]
# SET: raw-tune raw-report 360-tune 360-report object pjlab-auto pjlab-manual nuscenes sim sim-vehicle
# sim-side sim-rear (default: all). The simulator sets use --seed for the starts and the scenes alike.
# Data from $LCEC_DATA_DIR, else ../shared/data beside the checkout.
set -uo pipefail
cd "$(dirname "$0")/.."
n=10
bin=""
while [ $# -gt 0 ]; do
  case $1 in
    -n) n=$2; shift 2 ;;
    -b) bin=$2; shift 2 ;;
    -h|--help) sed -n 2,12p "$0"; exit 0 ;;
    *) break ;;
  esac
done
data=${LCEC_DATA_DIR:-../shared/data}
if [ -z "$bin" ]; then
  BUILD_DIR=build/demo scripts/demo.sh --help >/dev/null || exit 1
  bin=build/demo/examples/lcec-calibrate
fi
sets=("$@")
[ ${#sets[@]} -gt 0 ] || sets=(raw-tune raw-report 360-tune 360-report object pjlab-auto pjlab-manual nuscenes sim sim-vehicle sim-side sim-rear)

# shellcheck source=scripts/protocol-sets.sh
. scripts/protocol-sets.sh

out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for set in "${sets[@]}"; do
  args=$(args_of "$set") || exit 2
  echo "== $set: lcec-calibrate $args"
  # shellcheck disable=SC2086
  "$bin" --quiet --output "$out/o" $args >"$out/log" 2>&1
  echo "no guess: $(grep -E '^status:' "$out/log" | cut -c1-90) | $(grep -E '^e_r' "$out/log" | cut -d'(' -f1) $(grep -oE 'e_t [0-9.]+ m' "$out/log") | $(grep -oE 'calibration total [0-9.]+' "$out/log") s"
  for level in "5 0.5" "10 1"; do
    # shellcheck disable=SC2086
    ../shared/tools/random-starts -n "$n" -e "$level" -b "$bin" -- $args | tail -n 1
  done
done
