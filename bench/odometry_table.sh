#!/usr/bin/env bash
# Runs the odometry RTE table of docs/benchmarks.md ("Odometry (issue 3)"): every scene under
# OUT (default out/) x {VIO alone, sonar only, sonar + VIO} x {depth off, on}. Each run writes
# RESULTS/<scene>_<config>/report.json; the last line prints one TSV row a run.
set -euo pipefail
BIN=${BIN:-build/release/bin/sonarmap}
OUT=${OUT:-out}
RESULTS=${RESULTS:-/tmp/odometry_table}
SCENES=${SCENES:-"cavern pier container cave700"}
mkdir -p "$RESULTS"
for scene in $SCENES; do
    [ -f "$OUT/$scene/dataset.yaml" ] || { echo "skip $scene: no dataset" >&2; continue; }
    for depth in off on; do
        "$BIN" odometry "$OUT/$scene" --out "$RESULTS/${scene}_vio_depth${depth}" --prior vio \
            --sonar off --depth $depth --quiet > /dev/null
        "$BIN" odometry "$OUT/$scene" --out "$RESULTS/${scene}_sonar_depth${depth}" --prior none \
            --depth $depth --quiet > /dev/null
        "$BIN" odometry "$OUT/$scene" --out "$RESULTS/${scene}_sonarvio_depth${depth}" \
            --prior vio --depth $depth --quiet > /dev/null
    done
done
for f in "$RESULTS"/*/report.json; do
    python3 -c "import json,sys; j=json.load(open('$f')); g=j.get('groundtruth',{}); \
print('\t'.join(map(str,['$(basename $(dirname $f))', round(g.get('rte_percent',-1),3), \
round(g.get('z_rmse_m',-1),3), round(g.get('ate_rmse_m',-1),3), j['scans_per_s'], \
j['fallbacks'], j['skipped'], round(j['mean_icp_iterations'],2), round(j['final_threshold_m'],3)])))"
done
