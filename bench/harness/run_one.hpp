// One benchmark run, as the child process `sonarmap_bench run-one` makes it (so that each run
// has its own peak RSS, measured by the parent with wait4). Pipeline runs push the dataset
// through engine::Pipeline as `sonarmap map` does (offline: deferred volume), save the outputs
// into the run folder and score them with engine::EvaluateRun (engine/eval_run.hpp); peer runs
// feed the dataset's first scans to a peer (bench/peers/peers.hpp) or to the same part of
// sonarmap, and score the result with the same engine metrics.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "bench/harness/suite.hpp"
#include "core/status.hpp"

namespace sonarmap::bench {

// The run's figures (the keys of results.json's "result", docs/benchmarks.md); `run_dir` receives
// the pipeline's outputs (trajectory.tum, mesh.ply, report.json, eval.json).
[[nodiscard]] Result<nlohmann::json> RunOne(const RunSpec& spec, const std::string& dataset_dir,
                                            const std::string& run_dir);

// The "loop_truth" figures of a finished PGO run (eval.json's "loops": `run_dir`/loops.csv
// against the dataset's ground truth). For runs made before the harness scored loops.
[[nodiscard]] Result<nlohmann::json> ScoreLoops(const std::string& run_dir,
                                                const std::string& dataset_dir);

}  // namespace sonarmap::bench
