#include "engine/pipeline_config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "core/trajectory.hpp"
#include "core/yaml_unique_keys.hpp"
#include "engine/config_json.hpp"

namespace sonarmap::engine {

frontend::OdometryConfig PipelineConfig::EffectiveOdometry() const {
    frontend::OdometryConfig c = odometry;
    c.prior.kind = mode == MapMode::kFusion ? frontend::PriorKind::kVio
                                            : frontend::PriorKind::kConstantVelocity;
    c.depth.enabled = depth;
    return c;
}

LoopGraphConfig PipelineConfig::EffectiveGraph() const {
    LoopGraphConfig c = graph;
    c.loops_enabled = loops;
    c.depth_factors = depth;
    // Fusion: the odometry's roll and pitch follow the VIO's gravity, so loops keep them.
    c.loops.gravity_aligned_keyframes =
        mode == MapMode::kFusion && odometry.prior.gravity_weight > 0.0;
    return c;
}

volume::VolumeConfig PipelineConfig::EffectiveVolume() const {
    volume::VolumeConfig c = volume_config;
    c.keep_scans_for_submaps = true;  // the map follows the graph by re-fusing submaps
    return c;
}

bool PipelineConfig::IsValid(std::string* why) const {
    std::string problem;
    if (!sensor.IsValid(&problem)) {
        problem = "sensor: " + problem;
    } else if (!IsValidPose(T_sonar_camera)) {
        problem = "T_sonar_camera is not a finite rigid motion";
    } else if (!std::isfinite(z_surface_m)) {
        problem = "z_surface_m is not finite";
    } else if (!EffectiveOdometry().IsValid(&problem)) {
        problem = "odometry: " + problem;
    } else if (!EffectiveGraph().IsValid(&problem)) {
        // The message names the part already.
    } else if (background_graph && update_volume_on_loop) {
        problem = "background_graph cannot update the volume on every loop (update_volume_on_loop)";
    } else if (background_graph_queue < 1) {
        problem =
            "background_graph_queue must be >= 1, got " + std::to_string(background_graph_queue);
    } else if (volume_scan_stride < 1) {
        problem = "volume_scan_stride must be >= 1, got " + std::to_string(volume_scan_stride);
    } else if (volume && !EffectiveVolume().IsValid(&problem)) {
        problem = "volume: " + problem;
    }
    if (why != nullptr) *why = problem;
    return problem.empty();
}

const char* MapModeName(MapMode mode) { return mode == MapMode::kFusion ? "fusion" : "sonar"; }

namespace {

// A map key as text; a key that is itself a list or a map is a ParseError naming the file
// (yaml-cpp would throw on it).
Result<std::string> KeyOf(const YAML::Node& key, const std::string& where) {
    if (!key.IsScalar()) {
        return ParseError(where + ": line " + std::to_string(key.Mark().line + 1) +
                          ": a key must be a plain name, not a list or a map");
    }
    return key.Scalar();
}

// A value that did not read: the file, its line, the full key and the text that was there.
Status BadValue(const std::string& where, const YAML::Node& value, const std::string& key,
                const std::string& expected = "") {
    const std::string text =
        value.IsScalar() ? "'" + value.Scalar() + "'" : std::string("(a list or a map)");
    return ParseError(where + ": line " + std::to_string(value.Mark().line + 1) + ": key '" + key +
                      "': bad value " + text + (expected.empty() ? "" : ", expected " + expected));
}

// Decodes a scalar of type T at `node`; false on a bad type.
template <typename T>
bool Scalar(const YAML::Node& node, T* value) {
    return node.IsScalar() && YAML::convert<T>::decode(node, *value);
}

Status ParseSensor(const YAML::Node& node, const std::string& where, SensorModel* sensor) {
    if (!node.IsMap()) return ParseError(where + ": key 'sensor': expected a map");
    SONARMAP_RETURN_IF_ERROR(CheckUniqueKeys(node, where, "sensor."));
    for (const auto& entry : node) {
        const Result<std::string> key_name = KeyOf(entry.first, where);
        if (!key_name.ok()) return key_name.status();
        const std::string& key = *key_name;
        bool ok = false;
        if (key == "width") {
            ok = Scalar(entry.second, &sensor->width);
        } else if (key == "height") {
            ok = Scalar(entry.second, &sensor->height);
        } else if (key == "fov_horizontal_deg") {
            ok = Scalar(entry.second, &sensor->fov_horizontal_deg);
        } else if (key == "fov_vertical_deg") {
            ok = Scalar(entry.second, &sensor->fov_vertical_deg);
        } else if (key == "range_min_m") {
            ok = Scalar(entry.second, &sensor->range_min_m);
        } else if (key == "range_max_m") {
            ok = Scalar(entry.second, &sensor->range_max_m);
        } else if (key == "rate_hz") {
            ok = Scalar(entry.second, &sensor->rate_hz);
        } else {
            return ParseError(where + ": unknown key 'sensor." + key + "'");
        }
        if (!ok) return BadValue(where, entry.second, "sensor." + key);
    }
    return Status::Ok();
}

// [tx, ty, tz, qx, qy, qz, qw] -> T (quaternion normalised).
Status ParsePose(const YAML::Node& node, const std::string& where, Eigen::Isometry3d* T) {
    double v[7];
    if (!node.IsSequence() || node.size() != 7) {
        return ParseError(where + ": key 'T_sonar_camera': expected [tx, ty, tz, qx, qy, qz, qw]");
    }
    for (size_t i = 0; i < 7; ++i) {
        if (!Scalar(node[i], &v[i]) || !std::isfinite(v[i])) {
            return ParseError(where + ": key 'T_sonar_camera': entry " + std::to_string(i) +
                              " is not a finite number");
        }
    }
    const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
    if (!(q.norm() > 0.9 && q.norm() < 1.1)) {
        return ParseError(where + ": key 'T_sonar_camera': the quaternion is not a unit one");
    }
    T->setIdentity();
    T->linear() = q.normalized().toRotationMatrix();
    T->translation() = Eigen::Vector3d(v[0], v[1], v[2]);
    return Status::Ok();
}

// The YAML document at `path`: NotFound when it cannot be read, ParseError with the line.
Result<YAML::Node> LoadYaml(const std::string& path, const std::string& what) {
    try {
        return YAML::LoadFile(path);
    } catch (const YAML::BadFile&) {
        return NotFound(path + ": cannot read " + what);
    } catch (const YAML::Exception& e) {
        return ParseError(path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
    }
}

// The keys of a graph config (ParseGraph, GraphConfigJson): the numbers, by field.
using LoopConfig = backend::LoopClosureConfig;
const std::pair<const char*, double LoopGraphConfig::*> kGraphReals[] = {
    {"odometry_sigma_m", &LoopGraphConfig::odometry_sigma_m},
    {"odometry_sigma_per_m", &LoopGraphConfig::odometry_sigma_per_m},
    {"odometry_sigma_deg", &LoopGraphConfig::odometry_sigma_deg},
    {"odometry_sigma_deg_per_m", &LoopGraphConfig::odometry_sigma_deg_per_m},
    {"odometry_sigma_m_per_unaided", &LoopGraphConfig::odometry_sigma_m_per_unaided},
    {"odometry_sigma_deg_per_unaided", &LoopGraphConfig::odometry_sigma_deg_per_unaided},
    {"loop_sigma_m", &LoopGraphConfig::loop_sigma_m},
    {"loop_sigma_deg", &LoopGraphConfig::loop_sigma_deg},
    {"depth_sigma_m", &LoopGraphConfig::depth_sigma_m},
    {"vio_rotation_sigma_deg", &LoopGraphConfig::vio_rotation_sigma_deg},
    {"vio_rotation_sigma_deg_per_sqrt_s", &LoopGraphConfig::vio_rotation_sigma_deg_per_sqrt_s},
    {"vio_yaw_rate_bias_sigma_deg_per_min", &LoopGraphConfig::vio_yaw_rate_bias_sigma_deg_per_min},
    {"tilt_sigma_deg", &LoopGraphConfig::tilt_sigma_deg},
    {"prune_residual_deg", &LoopGraphConfig::prune_residual_deg},
    {"prune_residual_deg_no_gravity", &LoopGraphConfig::prune_residual_deg_no_gravity},
    {"prune_residual_m", &LoopGraphConfig::prune_residual_m},
    {"odometry_span_sigma_min_deg", &LoopGraphConfig::odometry_span_sigma_min_deg},
};
const std::pair<const char*, int LoopGraphConfig::*> kGraphIntegers[] = {
    {"odometry_span_keyframes", &LoopGraphConfig::odometry_span_keyframes},
};
const std::pair<const char*, double LoopConfig::*> kLoopReals[] = {
    {"search_radius_m", &LoopConfig::search_radius_m},
    {"min_time_gap_s", &LoopConfig::min_time_gap_s},
    {"min_constraint_ratio", &LoopConfig::min_constraint_ratio},
    {"inlier_distance_m", &LoopConfig::inlier_distance_m},
    {"min_inlier_ratio", &LoopConfig::min_inlier_ratio},
    {"overlap_distance_m", &LoopConfig::overlap_distance_m},
    {"min_overlap", &LoopConfig::min_overlap},
    {"max_correction_m", &LoopConfig::max_correction_m},
    {"max_correction_ratio", &LoopConfig::max_correction_ratio},
    {"max_correction_deg", &LoopConfig::max_correction_deg},
    {"gravity_weight", &LoopConfig::gravity_weight},
    {"max_inconsistency_m", &LoopConfig::max_inconsistency_m},
    {"max_inconsistency_deg", &LoopConfig::max_inconsistency_deg},
    {"dense_max_inconsistency_m", &LoopConfig::dense_max_inconsistency_m},
    {"dense_max_inconsistency_deg", &LoopConfig::dense_max_inconsistency_deg},
    {"effective_points", &LoopConfig::effective_points},
    {"no_gravity_final_voxel_m", &LoopConfig::no_gravity_final_voxel_m},
    {"query_voxel_m", &LoopConfig::query_voxel_m},
    {"surface_min_normal_cos", &LoopConfig::surface_min_normal_cos},
    {"surface_max_incidence_deg", &LoopConfig::surface_max_incidence_deg},
    {"refine_max_deg", &LoopConfig::refine_max_deg},
    {"refine_max_m", &LoopConfig::refine_max_m},
    {"degenerate_ratio", &LoopConfig::degenerate_ratio},
    {"no_gravity_degenerate_ratio", &LoopConfig::no_gravity_degenerate_ratio},
    {"cross_check_max_m", &LoopConfig::cross_check_max_m},
    {"cross_check_max_deg", &LoopConfig::cross_check_max_deg},
};
const std::pair<const char*, int LoopConfig::*> kLoopIntegers[] = {
    {"min_keyframe_gap", &LoopConfig::min_keyframe_gap},
    {"max_candidates", &LoopConfig::max_candidates},
    {"region_keyframes", &LoopConfig::region_keyframes},
    {"dense_region_keyframes", &LoopConfig::dense_region_keyframes},
    {"submap_window", &LoopConfig::submap_window},
    {"query_window_keyframes", &LoopConfig::query_window_keyframes},
    {"max_iterations", &LoopConfig::max_iterations},
    {"consistency_keyframes", &LoopConfig::consistency_keyframes},
    {"min_points", &LoopConfig::min_points},
};

// Loop search and verification (backend/loop_closure.hpp):
// `graph: {loop_closure: {search_radius_m: 8, ...}}`. gravity_aligned_keyframes is not a key:
// the mode sets it (PipelineConfig::EffectiveGraph).
Status ParseLoopClosure(const YAML::Node& node, const std::string& where,
                        backend::LoopClosureConfig* loops) {
    if (!node.IsMap()) return ParseError(where + ": key 'graph.loop_closure': expected a map");
    SONARMAP_RETURN_IF_ERROR(CheckUniqueKeys(node, where, "graph.loop_closure."));
    for (const auto& entry : node) {
        const Result<std::string> key_name = KeyOf(entry.first, where);
        if (!key_name.ok()) return key_name.status();
        const std::string& key = *key_name;
        bool known = false, ok = false;
        if (key == "hold_lone_loops_without_gravity") {
            known = true;
            ok = Scalar(entry.second, &loops->hold_lone_loops_without_gravity);
        } else if (key == "no_gravity_cross_check") {
            known = true;
            ok = Scalar(entry.second, &loops->no_gravity_cross_check);
        } else if (key == "refine_surfaces") {
            known = true;
            ok = Scalar(entry.second, &loops->refine_surfaces);
        } else if (key == "voxel_sizes_m") {
            known = true;
            ok = entry.second.IsSequence();
            std::vector<double> sizes;
            for (size_t i = 0; ok && i < entry.second.size(); ++i) {
                double v = 0.0;
                ok = Scalar(entry.second[i], &v) && std::isfinite(v);
                sizes.push_back(v);
            }
            if (ok) loops->voxel_sizes_m = sizes;
        }
        for (const auto& [name, field] : kLoopReals) {
            if (key != name) continue;
            known = true;
            ok = Scalar(entry.second, &(loops->*field)) && std::isfinite(loops->*field);
        }
        for (const auto& [name, field] : kLoopIntegers) {
            if (key != name) continue;
            known = true;
            ok = Scalar(entry.second, &(loops->*field));
        }
        if (!known) return ParseError(where + ": unknown key 'graph.loop_closure." + key + "'");
        if (!ok) {
            return BadValue(
                where, entry.second, "graph.loop_closure." + key,
                key == "voxel_sizes_m" ? "a list of finite sizes, e.g. [0.5, 0.25]" : "");
        }
    }
    return Status::Ok();
}

// The pose graph's weights (engine/loop_graph.hpp): `graph: {odometry_sigma_m: 0.02, ...}`.
Status ParseGraph(const YAML::Node& node, const std::string& where, LoopGraphConfig* graph) {
    if (!node.IsMap()) return ParseError(where + ": key 'graph': expected a map");
    SONARMAP_RETURN_IF_ERROR(CheckUniqueKeys(node, where, "graph."));
    for (const auto& entry : node) {
        const Result<std::string> key_name = KeyOf(entry.first, where);
        if (!key_name.ok()) return key_name.status();
        const std::string& key = *key_name;
        bool ok = false;
        bool known = false;
        if (key == "loop_information_from_icp") {
            known = true;
            ok = Scalar(entry.second, &graph->loop_information_from_icp);
        } else if (key == "prune_online") {
            known = true;
            ok = Scalar(entry.second, &graph->prune_online);
        } else if (key == "loop_closure") {
            SONARMAP_RETURN_IF_ERROR(ParseLoopClosure(entry.second, where, &graph->loops));
            continue;
        }
        for (const auto& [name, field] : kGraphReals) {
            if (key != name) continue;
            known = true;
            ok = Scalar(entry.second, &(graph->*field)) && std::isfinite(graph->*field);
        }
        for (const auto& [name, field] : kGraphIntegers) {
            if (key != name) continue;
            known = true;
            ok = Scalar(entry.second, &(graph->*field));
        }
        if (!known) return ParseError(where + ": unknown key 'graph." + key + "'");
        if (!ok) return BadValue(where, entry.second, "graph." + key);
    }
    return Status::Ok();
}

}  // namespace

nlohmann::json GraphConfigJson(const LoopGraphConfig& graph) {
    nlohmann::json j;
    for (const auto& [name, field] : kGraphReals) j[name] = graph.*field;
    for (const auto& [name, field] : kGraphIntegers) j[name] = graph.*field;
    j["loop_information_from_icp"] = graph.loop_information_from_icp;
    j["prune_online"] = graph.prune_online;
    nlohmann::json& loops = j["loop_closure"];
    for (const auto& [name, field] : kLoopReals) loops[name] = graph.loops.*field;
    for (const auto& [name, field] : kLoopIntegers) loops[name] = graph.loops.*field;
    loops["voxel_sizes_m"] = graph.loops.voxel_sizes_m;
    loops["hold_lone_loops_without_gravity"] = graph.loops.hold_lone_loops_without_gravity;
    loops["no_gravity_cross_check"] = graph.loops.no_gravity_cross_check;
    loops["refine_surfaces"] = graph.loops.refine_surfaces;
    return j;
}

nlohmann::json OdometryConfigJson(const frontend::OdometryConfig& odometry) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& [name, value] : frontend::OdometryConfigEntries(odometry)) {
        const size_t dot = name.find('.');
        nlohmann::json& slot =
            dot == std::string::npos ? j[name] : j[name.substr(0, dot)][name.substr(dot + 1)];
        std::visit([&slot](auto v) { slot = v; }, value);
    }
    return j;
}

Result<PipelineConfig> LoadPipelineConfig(const std::string& path) {
    const Result<YAML::Node> loaded = LoadYaml(path, "the pipeline config");
    if (!loaded.ok()) return loaded.status();
    const YAML::Node& root = *loaded;
    PipelineConfig config;
    if (root.IsNull()) return config;
    if (!root.IsMap()) return ParseError(path + ": the pipeline config must be a YAML map");
    SONARMAP_RETURN_IF_ERROR(CheckUniqueKeys(root, path, ""));
    for (const auto& entry : root) {
        const Result<std::string> key_name = KeyOf(entry.first, path);
        if (!key_name.ok()) return key_name.status();
        const std::string& key = *key_name;
        const YAML::Node& value = entry.second;
        bool ok = true;
        if (key == "mode") {
            std::string mode;
            ok = Scalar(value, &mode) && (mode == "sonar" || mode == "fusion");
            config.mode = mode == "fusion" ? MapMode::kFusion : MapMode::kSonar;
        } else if (key == "depth") {
            ok = Scalar(value, &config.depth);
        } else if (key == "loops") {
            ok = Scalar(value, &config.loops);
        } else if (key == "volume") {
            ok = Scalar(value, &config.volume);
        } else if (key == "voxel_size_m") {
            ok = Scalar(value, &config.volume_config.voxel_size_m);
        } else if (key == "volume_scan_stride") {
            ok = Scalar(value, &config.volume_scan_stride);
        } else if (key == "z_surface_m") {
            ok = Scalar(value, &config.z_surface_m);
        } else if (key == "T_sonar_camera") {
            SONARMAP_RETURN_IF_ERROR(ParsePose(value, path, &config.T_sonar_camera));
        } else if (key == "sensor") {
            SONARMAP_RETURN_IF_ERROR(ParseSensor(value, path, &config.sensor));
        } else if (key == "graph") {
            SONARMAP_RETURN_IF_ERROR(ParseGraph(value, path, &config.graph));
        } else if (key == "odometry_config") {
            std::string file;
            ok = Scalar(value, &file);
            if (ok) {
                std::filesystem::path resolved(file);
                if (resolved.is_relative()) {
                    resolved = std::filesystem::path(path).parent_path() / resolved;
                }
                Result<frontend::OdometryConfig> odometry =
                    frontend::LoadOdometryConfig(resolved.string());
                if (!odometry.ok()) return odometry.status();
                config.odometry = *odometry;
            }
        } else {
            return ParseError(path + ": unknown key '" + key + "'");
        }
        if (!ok) return BadValue(path, value, key);
    }
    std::string why;
    if (!config.IsValid(&why)) return InvalidArgument(path + ": " + why);
    return config;
}

Result<LoopGraphConfig> LoadGraphConfig(const std::string& path) {
    const Result<YAML::Node> loaded = LoadYaml(path, "the pose graph config");
    if (!loaded.ok()) return loaded.status();
    const YAML::Node& root = *loaded;
    LoopGraphConfig graph;
    if (root.IsNull()) return graph;
    if (!root.IsMap()) return ParseError(path + ": the pose graph config must be a YAML map");
    SONARMAP_RETURN_IF_ERROR(ParseGraph(root, path, &graph));
    std::string why;
    if (!graph.IsValid(&why)) return InvalidArgument(path + ": " + why);
    return graph;
}

}  // namespace sonarmap::engine
