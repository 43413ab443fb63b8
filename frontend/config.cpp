#include "frontend/config.hpp"

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <functional>
#include <map>
#include <sstream>
#include <type_traits>

#include "core/yaml_unique_keys.hpp"

namespace sonarmap::frontend {
namespace {

bool Fail(std::string* why, const std::string& message) {
    if (why != nullptr) *why = message;
    return false;
}

bool Positive(double v) { return std::isfinite(v) && v > 0.0; }

// One key: parses a YAML scalar into the config member (false on a bad type), and reads the
// member back for OdometryConfigEntries.
struct Key {
    std::function<bool(const YAML::Node&, OdometryConfig*)> set;
    std::function<ConfigValue(const OdometryConfig&)> get;
    const char* expected;  // what set() reads, for the error: "a number", "an integer", ...
};

template <typename T, typename Member, typename Read>
Key MakeKey(Member member, Read read) {
    return {[member](const YAML::Node& node, OdometryConfig* config) {
                T value{};
                if (!node.IsScalar() || !YAML::convert<T>::decode(node, value)) return false;
                member(*config) = value;
                return true;
            },
            [read](const OdometryConfig& config) {
                return ConfigValue(std::in_place_type<T>, read(config));
            },
            std::is_same_v<T, bool> ? "true or false"
            : std::is_integral_v<T> ? "an integer"
                                    : "a number"};
}

#define SONARMAP_KEY(section, field, type)                                              \
    {                                                                                   \
#section "." #field,                                                            \
            MakeKey < type>([](OdometryConfig& c) -> type& { return c.section.field; }, \
                            [](const OdometryConfig& c) { return c.section.field; })    \
    }

// depth.level_<field>: DepthConfig::leveling.<field>.
#define SONARMAP_LEVEL_KEY(field, type)                                                      \
    {                                                                                        \
        "depth.level_" #field,                                                               \
            MakeKey<type>([](OdometryConfig& c) -> type& { return c.depth.leveling.field; }, \
                          [](const OdometryConfig& c) { return c.depth.leveling.field; })    \
    }

const std::map<std::string, Key>& Keys() {
    static const std::map<std::string, Key> keys = {
        SONARMAP_KEY(preprocess, range_min_m, double),
        SONARMAP_KEY(preprocess, range_max_m, double),
        SONARMAP_KEY(preprocess, min_neighbours, int),
        SONARMAP_KEY(preprocess, neighbour_tolerance_m, double),
        SONARMAP_KEY(preprocess, neighbour_tolerance_ratio, double),
        SONARMAP_KEY(preprocess, column_fit_rows, int),
        SONARMAP_KEY(preprocess, cv_column_fit_rows, int),
        SONARMAP_KEY(preprocess, column_fit_tolerance_rows, double),
        SONARMAP_KEY(preprocess, column_fit_noise_m, double),
        SONARMAP_KEY(preprocess, column_fit_tolerance_ratio, double),
        SONARMAP_KEY(preprocess, column_fit_reangle_rows, double),
        SONARMAP_KEY(preprocess, column_fit_reangle_max_m_per_row, double),
        SONARMAP_KEY(map, voxel_size_m, double),
        SONARMAP_KEY(map, max_points_per_voxel, int),
        SONARMAP_KEY(map, max_distance_m, double),
        SONARMAP_KEY(registration, max_iterations, int),
        SONARMAP_KEY(registration, convergence_step, double),
        SONARMAP_KEY(registration, converge_on_remaining, bool),
        SONARMAP_KEY(registration, coarse_stride, int),
        SONARMAP_KEY(registration, point_to_plane, bool),
        SONARMAP_KEY(registration, coarse_step, double),
        SONARMAP_KEY(registration, max_extrapolation, double),
        SONARMAP_KEY(registration, cv_converge_on_remaining, bool),
        SONARMAP_KEY(registration, cv_convergence_step, double),
        SONARMAP_KEY(registration, cv_max_extrapolation, double),
        SONARMAP_KEY(registration, cv_max_iterations, int),
        SONARMAP_KEY(registration, cv_keys_in_vio_gaps, bool),
        SONARMAP_KEY(registration, min_points, int),
        SONARMAP_KEY(registration, min_correspondences, int),
        SONARMAP_KEY(threshold, initial_threshold_m, double),
        SONARMAP_KEY(threshold, min_motion_m, double),
        SONARMAP_KEY(threshold, min_threshold_m, double),
        SONARMAP_KEY(prior, nearest_sample, bool),
        SONARMAP_KEY(prior, max_gap_s, double),
        SONARMAP_KEY(prior, max_speed_m_s, double),
        SONARMAP_KEY(prior, max_rate_deg_s, double),
        SONARMAP_KEY(prior, gravity_weight, double),
        SONARMAP_KEY(prior, vio_translation_weight, double),
        SONARMAP_KEY(prior, vio_rotation_weight, double),
        SONARMAP_KEY(prior, cv_translation_weight, double),
        SONARMAP_KEY(prior, cv_rotation_weight, double),
        SONARMAP_KEY(prior, cv_tilt_rate_damping, double),
        SONARMAP_KEY(prior, cv_roll_rate_damping, double),
        SONARMAP_KEY(prior, vio_startup_scans, int),
        SONARMAP_KEY(prior, vio_startup_rotation_scans, int),
        SONARMAP_KEY(prior, vio_startup_rotation_weight, double),
        SONARMAP_KEY(prior, gyro_in_vio_gaps, bool),
        SONARMAP_KEY(prior, gyro_without_vio, bool),
        SONARMAP_KEY(prior, gyro_rotation_weight, double),
        SONARMAP_KEY(prior, vio_scale_window_m, double),
        SONARMAP_KEY(prior, vio_scale_min_step_m, double),
        SONARMAP_KEY(prior, vio_scale_max_error, double),
        SONARMAP_KEY(depth, enabled, bool),
        SONARMAP_KEY(depth, weight, double),
        SONARMAP_KEY(depth, prior_only_gain, double),
        SONARMAP_LEVEL_KEY(gain, double),
        SONARMAP_LEVEL_KEY(window_m, double),
        SONARMAP_LEVEL_KEY(every_scans, int),
        SONARMAP_LEVEL_KEY(sigma_m, double),
        SONARMAP_LEVEL_KEY(prior_deg, double),
        SONARMAP_LEVEL_KEY(max_step_deg, double),
        SONARMAP_LEVEL_KEY(min_span_m, double),
        SONARMAP_LEVEL_KEY(min_lever_m, double),
        SONARMAP_KEY(keyframes, distance_m, double),
        SONARMAP_KEY(keyframes, rotation_deg, double),
        SONARMAP_KEY(keyframes, interval_s, double),
    };
    return keys;
}

#undef SONARMAP_KEY
#undef SONARMAP_LEVEL_KEY

}  // namespace

bool OdometryConfig::IsValid(std::string* why) const {
    const PreprocessConfig& p = preprocess;
    if (!(std::isfinite(p.range_min_m) && p.range_min_m >= 0.0)) {
        return Fail(why, "preprocess.range_min_m must be >= 0");
    }
    if (!(std::isfinite(p.range_max_m) && p.range_max_m > p.range_min_m)) {
        return Fail(why, "preprocess.range_max_m must be > preprocess.range_min_m");
    }
    if (p.min_neighbours < 0 || p.min_neighbours > 8) {
        return Fail(why, "preprocess.min_neighbours must be in [0, 8]");
    }
    if (!(std::isfinite(p.neighbour_tolerance_m) && p.neighbour_tolerance_m >= 0.0) ||
        !(std::isfinite(p.neighbour_tolerance_ratio) && p.neighbour_tolerance_ratio >= 0.0)) {
        return Fail(why, "preprocess.neighbour_tolerance_* must be >= 0");
    }
    // More than 8 rows a side is wider than any beam (1 keeps every return: a fit needs 3
    // neighbours).
    for (const int rows : {p.column_fit_rows, p.cv_column_fit_rows}) {
        if (rows < 0 || rows > 8) {
            return Fail(why, "preprocess.column_fit_rows and cv_column_fit_rows must be in [0, 8]");
        }
    }
    if (!(std::isfinite(p.column_fit_tolerance_rows) && p.column_fit_tolerance_rows > 0.0) ||
        !(std::isfinite(p.column_fit_noise_m) && p.column_fit_noise_m >= 0.0) ||
        !(std::isfinite(p.column_fit_tolerance_ratio) && p.column_fit_tolerance_ratio >= 0.0)) {
        return Fail(why,
                    "preprocess.column_fit_tolerance_rows must be > 0, column_fit_noise_m "
                    "and column_fit_tolerance_ratio >= 0");
    }
    if (!(std::isfinite(p.column_fit_reangle_rows) && p.column_fit_reangle_rows >= 0.0 &&
          p.column_fit_reangle_rows <= 8.0)) {
        return Fail(why, "preprocess.column_fit_reangle_rows must be in [0, 8]");
    }
    if (!(std::isfinite(p.column_fit_reangle_max_m_per_row) &&
          p.column_fit_reangle_max_m_per_row >= 0.0)) {
        return Fail(why, "preprocess.column_fit_reangle_max_m_per_row must be >= 0");
    }
    if (!Positive(map.voxel_size_m)) return Fail(why, "map.voxel_size_m must be > 0");
    if (map.max_points_per_voxel < 1) return Fail(why, "map.max_points_per_voxel must be >= 1");
    if (!(Positive(map.max_distance_m) && map.max_distance_m > map.voxel_size_m)) {
        return Fail(why, "map.max_distance_m must be > map.voxel_size_m");
    }
    if (registration.max_iterations < 1) {
        return Fail(why, "registration.max_iterations must be >= 1");
    }
    if (registration.cv_max_iterations < 1) {
        return Fail(why, "registration.cv_max_iterations must be >= 1");
    }
    if (!Positive(registration.convergence_step)) {
        return Fail(why, "registration.convergence_step must be > 0");
    }
    if (!Positive(registration.cv_convergence_step)) {
        return Fail(why, "registration.cv_convergence_step must be > 0");
    }
    if (registration.coarse_stride < 1) return Fail(why, "registration.coarse_stride must be >= 1");
    if (!(registration.coarse_step >= registration.convergence_step)) {
        return Fail(why, "registration.coarse_step must be >= registration.convergence_step");
    }
    if (!(registration.coarse_step >= registration.cv_convergence_step)) {
        return Fail(why, "registration.coarse_step must be >= registration.cv_convergence_step");
    }
    if (!(registration.max_extrapolation >= 1.0 && registration.max_extrapolation <= 100.0)) {
        return Fail(why, "registration.max_extrapolation must be in [1, 100]");
    }
    if (!(registration.cv_max_extrapolation >= 1.0 && registration.cv_max_extrapolation <= 100.0)) {
        return Fail(why, "registration.cv_max_extrapolation must be in [1, 100]");
    }
    if (registration.min_points < 6 || registration.min_correspondences < 6) {
        return Fail(why, "registration.min_points and min_correspondences must be >= 6");
    }
    if (!Positive(threshold.initial_threshold_m)) {
        return Fail(why, "threshold.initial_threshold_m must be > 0");
    }
    if (!(std::isfinite(threshold.min_motion_m) && threshold.min_motion_m >= 0.0)) {
        return Fail(why, "threshold.min_motion_m must be >= 0");
    }
    if (!Positive(threshold.min_threshold_m)) {
        return Fail(why, "threshold.min_threshold_m must be > 0");
    }
    if (!Positive(prior.max_gap_s) || !Positive(prior.max_speed_m_s) ||
        !Positive(prior.max_rate_deg_s)) {
        return Fail(why, "prior.max_gap_s, max_speed_m_s and max_rate_deg_s must be > 0");
    }
    if (!(prior.cv_tilt_rate_damping >= 0.0 && prior.cv_tilt_rate_damping <= 1.0)) {
        return Fail(why, "prior.cv_tilt_rate_damping must be from 0 to 1");
    }
    if (!(prior.cv_roll_rate_damping >= 0.0 && prior.cv_roll_rate_damping <= 1.0)) {
        return Fail(why, "prior.cv_roll_rate_damping must be from 0 to 1");
    }
    if (prior.vio_startup_scans < 0) return Fail(why, "prior.vio_startup_scans must be >= 0");
    if (prior.vio_startup_rotation_scans < 0) {
        return Fail(why, "prior.vio_startup_rotation_scans must be >= 0 (0: off)");
    }
    if (!(std::isfinite(prior.vio_scale_window_m) && prior.vio_scale_window_m >= 0.0)) {
        return Fail(why, "prior.vio_scale_window_m must be >= 0 (0: off)");
    }
    if (!Positive(prior.vio_scale_min_step_m)) {
        return Fail(why, "prior.vio_scale_min_step_m must be > 0");
    }
    if (!(prior.vio_scale_max_error > 0.0 && prior.vio_scale_max_error < 0.5)) {
        return Fail(why, "prior.vio_scale_max_error must be in (0, 0.5)");
    }
    const std::pair<const char*, double> weights[] = {
        {"gravity_weight", prior.gravity_weight},
        {"vio_translation_weight", prior.vio_translation_weight},
        {"vio_rotation_weight", prior.vio_rotation_weight},
        {"vio_startup_rotation_weight", prior.vio_startup_rotation_weight},
        {"cv_translation_weight", prior.cv_translation_weight},
        {"cv_rotation_weight", prior.cv_rotation_weight},
        {"gyro_rotation_weight", prior.gyro_rotation_weight}};
    for (const auto& [name, weight] : weights) {
        if (!(std::isfinite(weight) && weight >= 0.0)) {
            return Fail(why, std::string("prior.") + name + " must be >= 0 (a finite weight)");
        }
    }
    if (!(std::isfinite(depth.weight) && depth.weight >= 0.0)) {
        return Fail(why, "depth.weight must be >= 0");
    }
    if (!(depth.prior_only_gain >= 0.0 && depth.prior_only_gain <= 1.0)) {
        return Fail(why, "depth.prior_only_gain must be in [0, 1]");
    }
    if (!depth.leveling.IsValid(why)) return false;
    if (!Positive(keyframes.distance_m) || !Positive(keyframes.rotation_deg) ||
        !Positive(keyframes.interval_s)) {
        return Fail(why, "keyframes.distance_m, rotation_deg and interval_s must be > 0");
    }
    return true;
}

namespace {

// A key that is itself a list or a map (yaml-cpp would throw on reading it as text).
Status ComplexKey(const std::string& path, const YAML::Node& key) {
    return ParseError(path + ": line " + std::to_string(key.Mark().line + 1) +
                      ": a key must be a plain name, not a list or a map");
}

}  // namespace

Result<OdometryConfig> LoadOdometryConfig(const std::string& path) {
    YAML::Node root;
    try {
        root = YAML::LoadFile(path);
    } catch (const YAML::BadFile&) {
        return NotFound(path + ": cannot read the odometry config");
    } catch (const YAML::Exception& e) {
        return ParseError(path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
    }
    OdometryConfig config;
    if (root.IsNull()) return config;
    if (!root.IsMap()) return ParseError(path + ": the odometry config must be a YAML map");
    SONARMAP_RETURN_IF_ERROR(CheckUniqueKeys(root, path, ""));
    for (const auto& section : root) {
        if (!section.first.IsScalar()) return ComplexKey(path, section.first);
        const std::string section_name = section.first.Scalar();
        if (section_name == "use_sonar") {
            bool value = true;
            if (!section.second.IsScalar() || !YAML::convert<bool>::decode(section.second, value)) {
                return ParseError(path + ": key 'use_sonar': expected true or false");
            }
            config.use_sonar = value;
            continue;
        }
        if (!section.second.IsMap()) {
            return ParseError(path + ": key '" + section_name + "': unknown key or not a map");
        }
        SONARMAP_RETURN_IF_ERROR(CheckUniqueKeys(section.second, path, section_name + "."));
        for (const auto& entry : section.second) {
            if (!entry.first.IsScalar()) return ComplexKey(path, entry.first);
            const std::string key = section_name + "." + entry.first.Scalar();
            const auto it = Keys().find(key);
            if (it == Keys().end()) return ParseError(path + ": unknown key '" + key + "'");
            if (!it->second.set(entry.second, &config)) {
                const std::string text = entry.second.IsScalar() ? "'" + entry.second.Scalar() + "'"
                                                                 : std::string("(a list or a map)");
                return ParseError(path + ": line " + std::to_string(entry.second.Mark().line + 1) +
                                  ": key '" + key + "': bad value " + text + ", expected " +
                                  it->second.expected);
            }
        }
    }
    std::string why;
    if (!config.IsValid(&why)) return InvalidArgument(path + ": " + why);
    return config;
}

std::vector<std::pair<std::string, ConfigValue>> OdometryConfigEntries(
    const OdometryConfig& config) {
    std::vector<std::pair<std::string, ConfigValue>> entries;
    for (const auto& [name, key] : Keys()) entries.emplace_back(name, key.get(config));
    entries.emplace_back("use_sonar", config.use_sonar);
    return entries;
}

std::string ConfigValueText(const ConfigValue& value) {
    if (const bool* b = std::get_if<bool>(&value)) return *b ? "true" : "false";
    if (const int* i = std::get_if<int>(&value)) return std::to_string(*i);
    // The shortest decimal that reads back to the same double.
    char text[32];
    const auto [end, error] = std::to_chars(text, text + sizeof(text), std::get<double>(value));
    return error == std::errc() ? std::string(text, end) : std::string("nan");
}

std::string OdometryConfigYaml(const OdometryConfig& config) {
    std::ostringstream yaml;
    yaml << "# sonarmap odometry config: every key, as this run used it (sonarmap odometry\n"
            "# --config reads it back; docs/odometry.md explains each default).\n";
    std::string section;
    for (const auto& [name, value] : OdometryConfigEntries(config)) {
        const size_t dot = name.find('.');
        if (dot == std::string::npos) {
            yaml << name << ": " << ConfigValueText(value) << "\n";
            section.clear();
            continue;
        }
        if (name.compare(0, dot, section) != 0 || section.size() != dot) {
            section = name.substr(0, dot);
            yaml << section << ":\n";
        }
        yaml << "  " << name.substr(dot + 1) << ": " << ConfigValueText(value) << "\n";
    }
    return yaml.str();
}

}  // namespace sonarmap::frontend
