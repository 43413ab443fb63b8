#!/usr/bin/env bash
# `sonarmap simulate --subrays WxH` samples each beam's footprint with W x H sub-rays (1x1: one
# ray a beam): the scans change, everything else of the dataset (route, VIO, depth) does not,
# and simulation.json records the sampling. A malformed value exits with one error naming it.
# Usage: cli_simulate.sh SONARMAP_BINARY
set -euo pipefail
sonarmap="$1"
work="$(mktemp -d "${TMPDIR:-/tmp}/sonarmap_cli_simulate.XXXXXX")"
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

run() { timeout 120 "$sonarmap" simulate --scene cavern --seed 1 --duration-s 2 --quiet "$@" >/dev/null; }
run --out "$work/default"
run --out "$work/thin" --subrays 1x1
run --out "$work/explicit" --subrays 3x5

grep -q '"subrays_horizontal": 1' "$work/thin/simulation.json" || fail "1x1 not recorded"
grep -q '"subrays_vertical": 1' "$work/thin/simulation.json" || fail "1x1 not recorded"
grep -q '"subrays_vertical": 5' "$work/default/simulation.json" || fail "default not recorded"
for f in groundtruth.tum prior_odometry.tum depth.csv; do
    cmp -s "$work/default/$f" "$work/thin/$f" || fail "$f changed with the sub-rays"
done
cmp -s "$work/default/scans/000004.png" "$work/explicit/scans/000004.png" ||
    fail "3x5 is not the default"
cmp -s "$work/default/scans/000004.png" "$work/thin/scans/000004.png" &&
    fail "1x1 rendered the same scan as 3x5"

for bad in 0x5 3x10 3 3x5x abc; do
    code=0
    "$sonarmap" simulate --scene cavern --duration-s 1 --out "$work/bad" --subrays "$bad" \
        >/dev/null 2>"$work/err.txt" || code=$?
    [ "$code" -ne 0 ] || fail "--subrays $bad accepted"
    grep -q -- "--subrays: '$bad' must be WxH" "$work/err.txt" ||
        fail "--subrays $bad: $(cat "$work/err.txt")"
    [ ! -e "$work/bad" ] || fail "--subrays $bad wrote a dataset"
done
echo "cli_simulate: ok"
