#!/usr/bin/env bash
# The `sonarmap` command line for eval and --origin: exit codes, one-line errors, the files.
# Usage: cli_eval_georef.sh SONARMAP_BINARY
# A 2 s simulated cave (10 scans) is integrated from its ground truth with --origin; the sidecar
# and report must hold the origin, eval must score the mesh, and bad input must exit 1 with one
# line on stderr that says what was wrong.
set -euo pipefail
sonarmap="$1"
work="$(mktemp -d "${TMPDIR:-/tmp}/sonarmap_cli_eval.XXXXXX")"
trap 'rm -rf "$work"' EXIT
# fail, expect_bad_input
source "$(dirname "$0")/cli_lib.sh"
json() {  # json FILE EXPRESSION: prints the Python expression over the parsed file `j`
    python3 -c "import json, sys; j = json.load(open(sys.argv[1])); print($2)" "$1"
}

ds="$work/ds"
"$sonarmap" simulate --scene cave_loop --seed 1 --duration-s 2 --out "$ds" --quiet >/dev/null

out="$work/integrated"
"$sonarmap" integrate "$ds" --poses "$ds/groundtruth.tum" --out "$out" --quiet \
    --origin=-33.85,151.21,-2.5 --heading-deg 30 >/dev/null
[ -f "$out/mesh.georef.json" ] || fail "no mesh.georef.json next to mesh.ply"
[ "$(json "$out/mesh.georef.json" "j['origin']['latitude_deg']")" = "-33.85" ] || fail "sidecar"
[ "$(json "$out/mesh.georef.json" "j['heading_deg']")" = "30.0" ] || fail "sidecar heading"
[ "$(json "$out/report.json" "j['origin']['altitude_m']")" = "-2.5" ] || fail "report origin"
[ "$(json "$out/report.json" "j['silence_incidence']")" = "True" ] || fail "Eq. 2c is the default"
"$sonarmap" integrate "$ds" --poses "$ds/groundtruth.tum" --out "$work/no_eq2c" --quiet \
    --no-silence-incidence >/dev/null
[ "$(json "$work/no_eq2c/report.json" "j['silence_incidence']")" = "False" ] ||
    fail "--no-silence-incidence is not in report.json"

# integrate writes no trajectory: eval says how to name one, then scores the mesh.
expect_bad_input "--trajectory" eval "$out" --truth "$ds"
"$sonarmap" eval "$out" --truth "$ds" --trajectory "$ds/groundtruth.tum" --mesh-align none \
    --quiet >"$work/table.txt"
grep -q "completeness" "$work/table.txt" || fail "no mesh line in the table"
[ "$(json "$out/eval.json" "j['trajectory']['ate_rmse_m'] < 1e-9")" = "True" ] || fail "ATE"
[ "$(json "$out/eval.json" "j['mesh']['accuracy']['mean_m'] < 0.05")" = "True" ] || fail "acc"
[ "$(json "$out/eval.json" "j['mesh']['completeness']['ratio'] > 0.8")" = "True" ] ||
    fail "completeness $(json "$out/eval.json" "j['mesh']['completeness']")"

# Bad --origin and --heading-deg values, before any work is done.
for origin in "91,0,0" "nan,0,0" "1,2"; do  # the rest: GeorefTest.RejectsBadOrigins...
    expect_bad_input "origin '$origin'" integrate "$ds" --poses "$ds/groundtruth.tum" \
        --out "$work/bad" --origin "$origin"
done
expect_bad_input "latitude 91 is outside" map "$ds" --out "$work/bad" --origin 91,0,0
expect_bad_input "needs an origin" map "$ds" --out "$work/bad" --heading-deg 10
# --graph-config: a bad pose-graph file is named with its key, before any work is done; a good
# one maps.
printf 'odometry_sigma_deg: -1\n' >"$work/graph_bad.yaml"
expect_bad_input "graph_bad.yaml: pose graph: odometry sigmas" map "$ds" --out "$work/bad" \
    --graph-config "$work/graph_bad.yaml"
printf 'odometry_sigma_m_per_unaided: 0.03\nloop_sigma_deg: 2\n' >"$work/graph.yaml"
"$sonarmap" map "$ds" --out "$work/graph_map" --mode fusion --no-volume --no-render --quiet \
    --graph-config "$work/graph.yaml" >/dev/null
[ -s "$work/graph_map/trajectory.tum" ] || fail "--graph-config: no trajectory.tum"
# Finite but corrupt samples, found by fuzzing the dataset's files: a pose no grid reaches, a
# depth no sea has, a prior that spans none of the scans. Each is named, and nothing is mapped.
awk 'NR == 4 { $2 = "1e9" } { print }' "$ds/groundtruth.tum" >"$work/far.tum"
expect_bad_input "beyond the volume's reach.*far.tum" integrate "$ds" --poses "$work/far.tum" \
    --out "$work/bad" --quiet
cp -r "$ds" "$work/corrupt"
awk -F, 'NR == 3 { $2 = "1e308" } { print }' OFS=, "$ds/depth.csv" >"$work/corrupt/depth.csv"
expect_bad_input "depth.csv:3: column 'depth_m': 1e+308 m is no depth" map "$work/corrupt" \
    --out "$work/bad" --depth on --no-volume --quiet
cp "$ds/depth.csv" "$work/corrupt/depth.csv"
awk 'NR > 1 { $1 = sprintf("%.9f", $1 + 1000) } { print }' "$ds/prior_odometry.tum" \
    >"$work/corrupt/prior_odometry.tum"
expect_bad_input "prior_odometry.tum spans 10.*no scan" map "$work/corrupt" --out "$work/bad" \
    --mode fusion --no-volume --quiet
# An output folder that cannot be made fails before the dive is mapped: here the dataset's
# second scan is cut short too, and the folder is what the error names.
head -c 100 "$ds/scans/000001.png" >"$work/corrupt/scans/000001.png"
expect_bad_input "no_such_root/out: cannot create the folder" map "$work/corrupt" \
    --out /proc/no_such_root/out --no-volume --quiet
expect_bad_input "scan 1" map "$work/corrupt" --out "$work/bad" --no-volume --quiet
# A damaged ground truth is read before the dive, so it is named before the cut scan is met.
awk 'NR == 5 { print } { print }' "$ds/groundtruth.tum" >"$work/corrupt/groundtruth.tum"
for command in map odometry; do
    expect_bad_input "groundtruth.tum:6: timestamp" "$command" "$work/corrupt" --out "$work/bad" \
        --quiet
done
# A command line that does not parse is bad input too: one line naming the command, exit 1
# (CLI11's own codes were 105-109, on two lines); --help still prints and exits 0.
expect_bad_input "^sonarmap map: The following argument was not expected: --bogus" map "$ds" \
    --out "$work/bad" --bogus
expect_bad_input "^sonarmap integrate: .*required" integrate "$ds" --out "$work/bad"
expect_bad_input "^sonarmap bench check: .*required" bench check
"$sonarmap" map --help >"$work/help.txt" || fail "map --help: exit $?"
grep -q "^Usage: .* map \[OPTIONS\] dataset" "$work/help.txt" || fail "map --help: no usage line"
[ ! -e "$work/bad" ] || fail "a rejected command wrote $work/bad"
# Nor the missing parents it made for its output folder; a folder that was there stays.
mkdir -p "$work/there"
for command in map odometry; do
    expect_bad_input "groundtruth.tum:6: timestamp" "$command" "$work/corrupt" \
        --out "$work/there/deep/er/bad/" --quiet
    [ ! -e "$work/there/deep" ] || fail "$command left $work/there/deep behind"
    [ -d "$work/there" ] || fail "$command removed $work/there, which it did not make"
done

# Hostile eval inputs: a cut TUM line, stamps that miss the truth, a missing dataset.
bad="$work/badrun"
mkdir -p "$bad"
head -n 3 "$ds/groundtruth.tum" >"$bad/trajectory.tum"
printf '9.9 1 2' >>"$bad/trajectory.tum"
expect_bad_input "trajectory.tum:4: expected 8 columns" eval "$bad" --truth "$ds"
printf '500 0 0 0 0 0 0 1\n501 1 0 0 0 0 0 1\n' >"$bad/trajectory.tum"
expect_bad_input "only 0 poses" eval "$bad" --truth "$ds"
expect_bad_input "nowhere" eval "$bad" --truth "$work/nowhere"
echo "cli_eval_georef: ok"
