#!/usr/bin/env bash
# The main job on the embedded default: installs what is missing, builds Release, and simulates
# the default cave dive (cave_loop, seed 1, ~300 m) into out/demo/, printing its summary.
set -euo pipefail
cd "$(dirname "$0")/.."

./scripts/install-deps.sh
cmake --preset release >/dev/null
cmake --build --preset release --target sonarmap
./build/release/bin/sonarmap simulate --scene cave_loop --seed 1 --out out/demo "$@"
echo "dataset: out/demo (dataset.yaml, scans/, labels/, groundtruth.tum, prior_odometry.tum," \
     "depth.csv, groundtruth_mesh.ply; summary in out/demo/simulation.json)"
