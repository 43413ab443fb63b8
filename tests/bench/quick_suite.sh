#!/usr/bin/env bash
# The quick benchmark suite as a smoke test (issue 8): `sonarmap bench --suite quick` simulates
# its two short cave datasets, makes every run (5 modes, 4 ablations, 2 scaling points, the
# peers compiled in), and `sonarmap_bench check` asserts the outputs are complete and parse:
# results.json has every expected run with finite figures of its kind, report.md exists, every
# plot decodes as a PNG. Timings are not asserted.
# Usage: quick_suite.sh SONARMAP_BINARY WORK_DIR
set -euo pipefail
sonarmap=$1
work=$2
rm -rf "$work"
"$sonarmap" bench --suite quick --out "$work" --jobs 2 --quiet > "$work.log" 2>&1 || {
    cat "$work.log"
    exit 1
}
harness="$(dirname "$sonarmap")/sonarmap_bench"
"$harness" check "$work" --suite quick
# The report is generated from the numbers: the paper's table and the peer statements exist.
grep -q "The paper's table" "$work/report.md"
grep -q "field data" "$work/report.md"
grep -q "Peers on cave20s_s1" "$work/report.md"
grep -q "Runs by commit: [0-9a-f]\{7\}" "$work/report.md"
grep -q "load at start" "$work/report.md"

# start_suite OUT MODES: a one-job accuracy suite in the background (its pid in bench_pid),
# returning once its fusion_pgo run (the child whose spec is in `child`) has started.
start_suite() {
    "$sonarmap" bench --suite quick --out "$1" --data-dir "$work/data" --jobs 1 --quiet \
        --groups accuracy --modes "$2" > "$1.log" 2>&1 &
    bench_pid=$!
    child="$1/runs/cave20s_s1.fusion_pgo/spec.json"
    for _ in $(seq 1 600); do
        pgrep -f "$child" > /dev/null && return 0
        sleep 0.1
    done
    echo "the fusion_pgo run of the suite in $1 never started (or ended within 60 s)" >&2
    cat "$1.log" >&2
    exit 1
}

# A suite keeps each run as it ends: with one job, the VIO run is in results.json before the
# next run starts; that run, killed from outside, is recorded as killed by its signal.
partial="$work/partial"
start_suite "$partial" vio,fusion_pgo
if ! grep -q '"id": "cave20s_s1/vio"' "$partial/results.json"; then
    echo "results.json lacks the finished VIO run while the next run is going" >&2
    exit 1
fi
pkill -KILL -f "$child"
if wait "$bench_pid"; then
    echo "the suite with a killed run exited 0" >&2
    exit 1
fi
grep -q 'killed by signal 9 (SIGKILL)' "$partial/results.json"
grep -q 'cave20s_s1/fusion_pgo: killed by signal 9' "$partial/report.md"

# A suite stopped from outside, even by SIGKILL, takes its running child with it (the child
# asks the kernel for SIGTERM when its harness ends): the run ends at once and leaves no
# result. Without that the orphan maps on to its end (~5 s here) and writes its result.json.
stopped="$work/stopped"
start_suite "$stopped" fusion_pgo
kill -KILL "$bench_pid"
wait "$bench_pid" 2> /dev/null || true
for _ in $(seq 1 300); do
    pgrep -f "$child" > /dev/null || break
    sleep 0.1
done
if pgrep -f "$child" > /dev/null; then
    echo "a run outlived its harness (killed by SIGKILL) by more than 30 s" >&2
    pkill -KILL -f "$child" || true
    exit 1
fi
if [ -e "$stopped/runs/cave20s_s1.fusion_pgo/result.json" ]; then
    echo "a run went on to its end after its harness was killed" >&2
    exit 1
fi
