#!/usr/bin/env bash
# bench/loop_probe on a short simulated pier: --range-bias finds what docs/benchmarks.md
# ("Session 22") reports, sand met at a grazing angle reads short and met squarely does not;
# and bad arguments are one clear line and exit code 1. (A loop needs a revisit, minutes of
# simulated dive: the loop mode is not run here.)
# Usage: loop_probe.sh SONARMAP_BINARY LOOP_PROBE_BINARY WORK_DIR
set -euo pipefail
sonarmap=$1
probe=$2
work=$3
rm -rf "$work"
mkdir -p "$work"
"$sonarmap" simulate --scene pier --seed 1 --duration-s 20 --out "$work/pier" --quiet
"$probe" "$work/pier" --range-bias --from 0 --to 100 > "$work/bias.txt"
cat "$work/bias.txt"
# Rows: material incidence_deg pixels mean_m rms_m; sand is material 1.
# (An exit in END replaces an earlier one's code: the verdict is a variable.)
awk '$1 == 1 && $2 == "70-80" { found = 1; ok = ($4 < -0.02) } END { exit !(found && ok) }' \
    "$work/bias.txt" || { echo "sand at 70-80 deg should read short"; exit 1; }
awk '$1 == 1 && $2 == "40-50" { found = 1; ok = ($4 > -0.01 && $4 < 0.01) }
     END { exit !(found && ok) }' "$work/bias.txt" ||
    { echo "sand at 40-50 deg should not"; exit 1; }

source "$(dirname "$0")/expect_error.sh"
expect_error "does not exist" "$work/missing" --range-bias
expect_error "needs RUN_DIR" "$work/pier"
expect_error "keyframes.csv" "$work/pier" "$work/no_run" --query 1 --target 0
expect_error "not an id" "$work/pier" "$work/no_run" --query 1 --target 0 --keep-materials 1,x
expect_error "goes with --ranges direct" "$work/pier" "$work/no_run" --query 1 --target 0 \
    --truth-materials 1
expect_error "goes with --no-gravity" "$work/pier" "$work/no_run" --query 1 --target 0 \
    --start truth
expect_error "no_gravity_degenerate_ratio must be in" "$work/pier" "$work/no_run" --query 1 \
    --target 0 --no-gravity --degenerate-ratio 1.5
expect_error "submap-window" "$work/pier" "$work/no_run" --query 1 --target 0 --submap-window -2
expect_error "degenerate-ratio" "$work/pier" "$work/no_run" --query 1 --target 0 \
    --degenerate-ratio -0.5
rm -rf "$work"
echo "loop_probe: ok"
