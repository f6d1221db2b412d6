#!/usr/bin/env bash
# The labelled run set of the quality verdict (issue 13): every set of prior-protocol.sh, from
# no guess and from N seeded random starts at 5 deg / 0.5 m and at 10 deg / 1 m, plus
# deliberately broken inputs (images of other scenes: --pair-shift 1; a focal length 5 % off:
# --focal-scale 1.05). One line per run: set, start, status, verdict, e_r, e_t, and per axis the
# error and the reported 1-sigma. Then the confusion table (right = e_r <= 0.5 deg and e_t <=
# 0.1 m, wrong = e_r > 1 deg or e_t > 0.2 m; reported success or not) and the sigma
# calibration (share of axes whose error is within 3 sigma, over the runs that said success
# and over all runs with a sigma).
#   scripts/quality-protocol.sh [-n N] [-b lcec-calibrate] [-o RUNS.txt] [SET ...]
# SET as in prior-protocol.sh, plus sim32 and sim16 (the 32- and 16-beam synthetic streets).
# RUNS.txt keeps the run lines (and RUNS.json/ each run's result.json); `scripts/quality-protocol.sh -s RUNS.txt` re-prints the tables.
set -uo pipefail
cd "$(dirname "$0")/.."
n=5
bin=""
runs=""
summary_only=""
while [ $# -gt 0 ]; do
  case $1 in
    -n) n=$2; shift 2 ;;
    -b) bin=$2; shift 2 ;;
    -o) runs=$2; shift 2 ;;
    -s) summary_only=$2; shift 2 ;;
    -h|--help) sed -n 2,12p "$0"; exit 0 ;;
    *) break ;;
  esac
done

summarise() {
  awk '
    $1 != "run" { next }
    {
      # run SET START STATUS VERDICT e_r E e_t E err (6) sigma (6)
      status = $4; er = $7 + 0; et = $9 + 0
      if ($7 == "-") next
      right = (er <= 0.5 && et <= 0.1); wrong = (er > 1 || et > 0.2)
      label = right ? "right" : (wrong ? "wrong" : "between")
      said = (status == "success") ? "success" : "not"
      count[label " " said]++
      if (said == "success" && label == "wrong") bad = bad "\n  " $0
      # fields 11..16: error per axis, 18..23: sigma per axis
      if ($18 ~ /^[0-9]/) {
        for (k = 0; k < 6; k++) {
          e = $(11 + k) + 0; s = $(18 + k) + 0; if (e < 0) e = -e
          axes++; if (e <= 3 * s) within++
          if (said == "success") { saxes++; if (e <= 3 * s) swithin++ }
        }
      }
    }
    END {
      printf "confusion (runs): %-8s %8s %8s\n", "", "success", "other"
      split("right between wrong", L, " ")
      for (i = 1; i <= 3; i++) printf "                   %-8s %8d %8d\n", L[i], count[L[i] " success"], count[L[i] " not"]
      r = count["right success"] + count["right not"]
      printf "right runs reported success: %d of %d; wrong runs reported success: %d of %d\n", count["right success"], r, count["wrong success"], count["wrong success"] + count["wrong not"]
      if (bad != "") printf "wrong but success:%s\n", bad
      printf "sigma: error within 3 sigma on %d of %d axes (%.1f %%) of the runs that said success; %d of %d (%.1f %%) of all runs with a sigma\n", swithin, saxes, saxes ? 100 * swithin / saxes : 0, within, axes, axes ? 100 * within / axes : 0
    }' "$1"
}

if [ -n "$summary_only" ]; then summarise "$summary_only"; exit 0; fi

data=${LCEC_DATA_DIR:-../shared/data}
if [ -z "$bin" ]; then
  BUILD_DIR=build/demo scripts/demo.sh --help >/dev/null || exit 1
  bin=build/demo/examples/lcec-calibrate
fi
sets=("$@")
[ ${#sets[@]} -gt 0 ] || sets=(raw-tune raw-report 360-tune 360-report object pjlab-auto pjlab-manual nuscenes sim sim32 sim16 sim-vehicle sim-side sim-rear)

# shellcheck source=scripts/protocol-sets.sh
. scripts/protocol-sets.sh
multi_frame() { case $1 in object|pjlab-*|nuscenes) return 1 ;; *) return 0 ;; esac; }

out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
keep=""
if [ -n "$runs" ]; then keep=${runs%.txt}.json; mkdir -p "$keep"; else runs=$out/runs.txt; fi
: >"$runs"
number='-?(nan|[0-9]+(\.[0-9]+)?(e[-+]?[0-9]+)?)'
one() {  # one run: SET START ARGS...
  local set=$1 start=$2; shift 2
  rm -rf "$out/o"
  "$bin" --quiet --output "$out/o" "$@" >"$out/log" 2>&1
  [ -z "$keep" ] || cp "$out/o/result.json" "$keep/$set.${start//\//_}.json" 2>/dev/null
  local st vd er et e s
  st=$(grep -oE "^status: [a-z_]+" "$out/log" | cut -d' ' -f2)
  vd=$(grep -oE "^quality: [a-z_]+" "$out/log" | cut -d' ' -f2)
  er=$(grep -oE "^e_r [0-9.]+" "$out/log" | cut -d' ' -f2)
  et=$(grep -oE "e_t [0-9.]+ m" "$out/log" | cut -d' ' -f2)
  e=$(grep -E "^error per axis" "$out/log" | grep -oE -e "$number" | head -n 6 | xargs)
  s=$(grep -E "^1-sigma: " "$out/log" | sed -E 's/^[^:]*://' | grep -oE -e "$number" | head -n 6 | xargs)
  printf 'run %-12s %-10s %-16s %-20s e_r %s e_t %s err %s sigma %s\n' "$set" "$start" "${st:-none}" "${vd:-none}" "${er:--}" "${et:--}" \
    "${e:-- - - - - -}" "${s:-- - - - - -}" | tee -a "$runs"
}
for set in "${sets[@]}"; do
  args=$(args_of "$set") || exit 2
  # shellcheck disable=SC2086
  one "$set" none $args
  for level in "5 0.5" "10 1"; do
    for seed in $(seq 1 "$n"); do
      # shellcheck disable=SC2086
      one "$set" "${level// //}:$seed" $args --initial-error "$level" --seed "$seed"
    done
  done
  if multi_frame "$set"; then
    # shellcheck disable=SC2086
    one "$set" pair-shift $args --pair-shift 1
  fi
  # shellcheck disable=SC2086
  one "$set" focal-1.05 $args --focal-scale 1.05
done
summarise "$runs"
