#include "engine/odometry_run.hpp"

#include <chrono>

#include "engine/dataset_run.hpp"
#include "engine/pipeline.hpp"

namespace sonarmap::engine {

Result<OdometryRunResult> RunOdometry(const io::Dataset& dataset,
                                      const frontend::OdometryConfig& config,
                                      const OdometryProgress& progress) {
    const auto start = std::chrono::steady_clock::now();
    std::string why;
    if (!config.IsValid(&why)) return InvalidArgument("odometry config: " + why);
    PipelineConfig pipeline_config;
    pipeline_config.odometry = config;
    pipeline_config.mode =
        config.prior.kind == frontend::PriorKind::kVio ? MapMode::kFusion : MapMode::kSonar;
    pipeline_config.depth = config.depth.enabled;
    pipeline_config.loops = false;
    pipeline_config.volume = false;
    Result<Pipeline> pipeline = Pipeline::Create(ConfigForDataset(dataset, pipeline_config));
    if (!pipeline.ok()) return pipeline.status();
    SONARMAP_RETURN_IF_ERROR(
        RunDataset(dataset, &*pipeline, [&](size_t done, size_t total, const PipelineStep&) {
            if (progress) progress(done, total);
        }));
    OdometryRunResult result;
    result.T_world_sonar = pipeline->OdometryTrajectory();
    result.keyframes = pipeline->keyframes();
    result.summary = pipeline->Summary().odometry;
    result.summary.wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
}

}  // namespace sonarmap::engine
