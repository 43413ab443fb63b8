#!/usr/bin/env bash
# The main job on the embedded default: installs what is missing, builds Release, simulates the
# default cave dive (cave_loop, seed 1, ~300 m) into out/demo/, maps it (VIO prior + loop
# closure + pose graph + volume) into out/demo_map/, scores the map against the simulation's
# truth, and prints where the mesh, the pictures and the reports are. Arguments go to
# `sonarmap simulate` (e.g. --length-m 700).
set -euo pipefail
cd "$(dirname "$0")/.."

./scripts/install-deps.sh
cmake --preset release >/dev/null
cmake --build --preset release --target sonarmap
bin=./build/release/bin/sonarmap
"$bin" simulate --scene cave_loop --seed 1 --out out/demo "$@"
"$bin" map out/demo --out out/demo_map --mode fusion
"$bin" eval out/demo_map --truth out/demo
echo "dataset: out/demo (scans/, labels/, groundtruth.tum, prior_odometry.tum, depth.csv, gyro.csv," \
     "groundtruth_mesh.ply; summary in out/demo/simulation.json)"
echo "map:     out/demo_map/mesh.ply (open in CloudCompare or MeshLab), map.vdb," \
     "trajectory.tum, loops.csv"
echo "report:  out/demo_map/report.json (stages, loops, memory), out/demo_map/eval.json" \
     "(accuracy against the truth); pictures: out/demo_map/render_*.png"
