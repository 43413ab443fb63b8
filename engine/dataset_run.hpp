// The offline path of engine::Pipeline: a dataset folder pushed sample by sample, in the order
// a vehicle would deliver it. For each scan, the VIO poses and depth samples up to and
// including the first one at or after the scan's stamp are pushed, then the scan
// (engine/sensor_aiding.hpp says why). `sonarmap map` is this loop, then Finish() and Save().
#pragma once

#include <functional>

#include "engine/pipeline.hpp"
#include "io/dataset.hpp"

namespace sonarmap::engine {

// `base` with the dataset's sensor model, VIO extrinsic and z_surface.
PipelineConfig ConfigForDataset(const io::Dataset& dataset, PipelineConfig base);

using DatasetProgress = std::function<void(size_t done, size_t total, const PipelineStep& step)>;

// Pushes the dataset's scans 0 .. n-1 (n = max_scans, or all when 0) with its priors and depth
// into `pipeline` (borrowed); does not Finish(). Fusion mode on a dataset without a prior and
// depth on one without depth are InvalidArgument; errors of a scan name it.
[[nodiscard]] Status RunDataset(const io::Dataset& dataset, Pipeline* pipeline,
                                const DatasetProgress& progress = {}, size_t max_scans = 0);

}  // namespace sonarmap::engine
