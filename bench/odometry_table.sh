#!/usr/bin/env bash
# Runs the odometry RTE table of docs/benchmarks.md ("Odometry (issue 3)"): every scene under
# OUT (default out/) x {VIO alone, sonar only, sonar + VIO} x {depth off, on}, JOBS runs at a
# time (default 1), depth-off runs first. Each run writes RESULTS/<scene>_<config>/report.json;
# the end prints one TSV row a run.
set -euo pipefail
BIN=${BIN:-build/release/bin/sonarmap}
OUT=${OUT:-out}
RESULTS=${RESULTS:-/tmp/odometry_table}
SCENES=${SCENES:-"cave700 cavern pier container"}
DEPTHS=${DEPTHS:-"off on"}
JOBS=${JOBS:-1}
mkdir -p "$RESULTS"
jobs_file=$(mktemp)
trap 'rm -f "$jobs_file"' EXIT
for depth in $DEPTHS; do
    for scene in $SCENES; do
        [ -f "$OUT/$scene/dataset.yaml" ] || { echo "skip $scene: no dataset" >&2; continue; }
        echo "$OUT/$scene ${scene}_vio_depth$depth --prior vio --sonar off --depth $depth"
        echo "$OUT/$scene ${scene}_sonarvio_depth$depth --prior vio --depth $depth"
        echo "$OUT/$scene ${scene}_sonar_depth$depth --prior none --depth $depth"
    done
done > "$jobs_file"
# One job: DATASET NAME ARGS...; skipped when its report exists (re-running resumes).
run_one() {
    local dataset=$1 name=$2
    shift 2
    [ -f "$RESULTS/$name/report.json" ] && return 0
    "$BIN" odometry "$dataset" --out "$RESULTS/$name" --quiet "$@" > /dev/null
}
export -f run_one
export BIN RESULTS
xargs -P "$JOBS" -L 1 bash -c 'run_one "$@"' _ < "$jobs_file"
for f in "$RESULTS"/*/report.json; do
    python3 -c "import json,sys; j=json.load(open('$f')); g=j.get('groundtruth',{}); \
print('\t'.join(map(str,['$(basename "$(dirname "$f")")', round(g.get('rte_percent',-1),3), \
round(g.get('z_rmse_m',-1),3), round(g.get('ate_rmse_m',-1),3), j['scans_per_s'], \
j['fallbacks'], j['skipped'], round(j['mean_icp_iterations'],2), round(j['final_threshold_m'],3)])))"
done
