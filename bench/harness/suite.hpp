// The benchmark suites of `sonarmap bench` (issue 8): which datasets to simulate and which runs
// to make on them. A run is (dataset, mode, variant) for the pipeline, or a peer on a dataset's
// first scans. Runs are named by a stable id ("cave300_s1/fusion_pgo", "cave300_s1/peer/octomap")
// so that a suite run in pieces (--scenes, --seeds, --modes, --groups, --runs) fills one
// results.json.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace sonarmap::bench {

// One simulated dataset (sim::SimulateOptions).
struct DatasetSpec {
    std::string key;    // folder name under the data dir, e.g. "cave300_s1"
    std::string scene;  // sim scene
    std::uint64_t seed = 1;
    double length_m = 0.0;    // route length (0: the scene's default)
    double duration_s = 0.0;  // stop after this much simulated time (0: whole route)
};

// Pipeline modes (the paper's rows) and the VIO prior alone.
enum class Mode { kVio, kSonarOdom, kSonarPgo, kFusionOdom, kFusionPgo };
const char* ModeId(Mode mode);     // "vio", "sonar_odom", ...
const char* ModeLabel(Mode mode);  // "VIO prior alone", "Sonar Odom", ...
bool ModeFromId(const std::string& id, Mode* mode);
bool ModeMaps(Mode mode);  // whether the run builds a volume (the PGO modes)

// What a run is for; selects the report's table.
enum class Group { kAccuracy, kAblation, kScaling, kPeers };
const char* GroupId(Group group);  // "accuracy", "ablation", "scaling", "peers"

// Volume and registration peers (bench/peers/), and ours on the same scans.
//   sonarmap_volume   our volume, default (cones, carving, gating, raycast validation)
//   thin_ray          our volume with thin rays, TSDF band only, no filters (VDBFusion-style)
//   octomap           octomap::OcTree::insertPointCloud
//   open3d_tsdf       open3d ScalableTSDFVolume, pinhole depth images
//   sonarmap_odometry our sonar odometry (constant-velocity prior)
//   open3d_icp        open3d RegistrationICP point-to-point, scan to previous scan
//   pcl_icp           pcl::IterativeClosestPoint, scan to previous scan
bool IsVolumePeer(const std::string& peer);

struct RunSpec {
    std::string id;
    Group group = Group::kAccuracy;
    std::string dataset_key;
    std::string scene;
    std::uint64_t seed = 1;
    double length_m = 0.0;  // the dataset's route (0: scene default), for the scaling fit
    // Pipeline runs.
    Mode mode = Mode::kFusionPgo;
    std::string variant = "default";  // default | no_cones | no_multipath_filter |
                                      // no_raycast_validation | no_shape_prior | depth_on |
                                      // vio_scale | voxel_<m>
    double voxel_m = 0.10;
    bool use_cones = true;
    bool occupancy_gating = true;
    bool raycast_validation = true;
    bool shape_prior = true;  // VolumeConfig::validation_cylinders
    bool depth = false;
    double vio_scale_window_m = 0.0;  // prior.vio_scale_window_m (0: off, the default)
    // Peer runs (group kPeers): the peer's name; empty for pipeline runs.
    std::string peer;
    size_t max_scans = 0;  // peers: the first n scans (0: all)
};

struct Suite {
    std::string name;
    std::vector<DatasetSpec> datasets;
    std::vector<RunSpec> runs;
};

// "quick" or "full"; false for another name.
bool MakeSuite(const std::string& name, Suite* suite);

// Selection of a suite's runs; empty lists select everything.
struct RunFilter {
    std::vector<std::string> scenes;  // scene names or dataset keys ("cave_loop", "cave300_s1")
    std::vector<std::uint64_t> seeds;
    std::vector<std::string> modes;   // mode ids (pipeline runs only)
    std::vector<std::string> groups;  // group ids
    std::vector<std::string> runs;    // substrings of run ids
};

// The runs of `suite` that pass `filter`, and the datasets they need.
Suite Select(const Suite& suite, const RunFilter& filter);

nlohmann::json RunSpecJson(const RunSpec& spec);
bool RunSpecFromJson(const nlohmann::json& j, RunSpec* spec);

}  // namespace sonarmap::bench
