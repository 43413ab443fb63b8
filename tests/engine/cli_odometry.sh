#!/usr/bin/env bash
# `sonarmap odometry` keeps the settings it ran with: odometry_config.yaml in the output folder
# holds every key at the run's value (a --config file's changes included), and a second run
# given that file writes the same trajectory byte for byte. report.json's "config" holds the
# same values. A damaged --config exits 1 with one line naming the file and the key.
# Usage: cli_odometry.sh SONARMAP_BINARY
set -euo pipefail
sonarmap="$1"
work="$(mktemp -d "${TMPDIR:-/tmp}/sonarmap_cli_odometry.XXXXXX")"
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

timeout 120 "$sonarmap" simulate --scene cave_loop --seed 1 --duration-s 12 --out "$work/ds" --quiet
printf 'map:\n  voxel_size_m: 0.2\nprior:\n  cv_rotation_weight: 12.5\n' >"$work/custom.yaml"
timeout 120 "$sonarmap" odometry "$work/ds" --out "$work/a" --config "$work/custom.yaml" \
    --depth on --quiet >/dev/null
written="$work/a/odometry_config.yaml"
[ -f "$written" ] || fail "no odometry_config.yaml"
grep -q '^map:$' "$written" || fail "no map section: $(cat "$written")"
grep -q '^  voxel_size_m: 0.2$' "$written" || fail "the --config value is not kept"
grep -q '^  cv_rotation_weight: 12.5$' "$written" || fail "the --config value is not kept"
grep -q '^  enabled: true$' "$written" || fail "--depth on is not kept"
grep -q '^  max_iterations: 30$' "$written" || fail "a default is not written"
[ "$(grep -c '^  [a-z_]*: ' "$written")" -ge 40 ] || fail "not every key is written"
grep -q '"voxel_size_m": 0.2' "$work/a/report.json" || fail "report.json has no config"

timeout 120 "$sonarmap" odometry "$work/ds" --out "$work/b" --config "$written" \
    --depth on --quiet >/dev/null
cmp -s "$work/a/odometry.tum" "$work/b/odometry.tum" || fail "the re-run is not the same run"
cmp -s "$written" "$work/b/odometry_config.yaml" || fail "the re-run's settings differ"

sed 's/^  voxel_size_m: 0.2$/  voxel_size_m: -1/' "$written" >"$work/bad.yaml"
code=0
"$sonarmap" odometry "$work/ds" --out "$work/c" --config "$work/bad.yaml" --quiet \
    >/dev/null 2>"$work/err.txt" || code=$?
[ "$code" -eq 1 ] || fail "bad config: exit $code"
[ "$(wc -l <"$work/err.txt")" -eq 1 ] || fail "bad config: not one line: $(cat "$work/err.txt")"
grep -q 'bad.yaml' "$work/err.txt" || fail "the error does not name the file"
grep -q 'map.voxel_size_m' "$work/err.txt" || fail "the error does not name the key"
echo "cli_odometry: ok"
