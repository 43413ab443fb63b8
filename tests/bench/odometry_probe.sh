#!/usr/bin/env bash
# bench/odometry_probe on a short simulated cavern: a registration started at the truth stays
# within a fraction of a degree of it (pull), the sonar-only odometry restarted from the truth
# keeps its tilt within 1.5 deg over 40 scans (replay; 0.76 deg when written), and bad arguments are one clear line and exit code 1.
# Usage: odometry_probe.sh SONARMAP_BINARY ODOMETRY_PROBE_BINARY WORK_DIR
set -euo pipefail
sonarmap=$1
probe=$2
work=$3
rm -rf "$work"
mkdir -p "$work"
"$sonarmap" simulate --scene cavern --seed 1 --duration-s 20 --out "$work/cavern" --quiet
"$probe" "$work/cavern" --from 10 --every 5 > "$work/pull.txt"
cat "$work/pull.txt"
# The summary row: "all n N mean t x y z mm r x y z deg rms t x y z mm r x y z deg"; the rms
# rotations are fields 22-24.
awk '$1 == "all" { found = 1; ok = ($3 >= 15 && $22 < 0.3 && $23 < 0.3 && $24 < 0.3) }
     END { exit !(found && ok) }' "$work/pull.txt" ||
    { echo "pull: rms rotation should stay under 0.3 deg"; exit 1; }
"$probe" "$work/cavern" --from 20 --every 20 --replay 40 > "$work/replay.txt"
cat "$work/replay.txt"
# "replays N  tilt at the end: median X deg, mean Y deg, ...": the mean is field 11.
awk '$1 == "replays" { found = 1; ok = ($2 >= 2 && $11 + 0 < 1.5) } END { exit !(found && ok) }' \
    "$work/replay.txt" || { echo "replay: the mean end tilt should stay under 1.5 deg"; exit 1; }

source "$(dirname "$0")/expect_error.sh"
expect_error "does not exist" "$work/missing"
expect_error "needs 5020 scans" "$work/cavern" --from 20 --replay 5000
printf 'preprocess:\n  cv_column_fit_rows: 9\n' > "$work/bad.yaml"
expect_error "cv_column_fit_rows" "$work/cavern" --config "$work/bad.yaml"
rm -rf "$work"
echo "odometry_probe: ok"
