#include "io/dataset_yaml.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "core/yaml_unique_keys.hpp"
#include "io/text.hpp"

namespace sonarmap::io {
namespace {

constexpr const char* kFormat = "sonarmap-dataset";
constexpr int kVersion = 1;

// Typed access to the nodes of one dataset.yaml; every error names the file, line and key.
class YamlReader {
  public:
    explicit YamlReader(const std::string& path) : path_(path) {}

    Status Error(const YAML::Node& node, const std::string& key, const std::string& what) const {
        return ParseError(Where(path_, node.Mark().line + 1) + key + ": " + what);
    }

    // The child `key` of map `parent` (named `full_key` in errors); undefined when absent.
    YAML::Node Child(const YAML::Node& parent, const std::string& key) const {
        return parent.IsMap() ? parent[key] : YAML::Node(YAML::NodeType::Undefined);
    }

    Status Missing(const YAML::Node& parent, const std::string& full_key) const {
        return ParseError(Where(path_, parent.Mark().line + 1) + "missing key '" + full_key + "'");
    }

    Status Double(const YAML::Node& parent, const std::string& key, const std::string& full_key,
                  bool required, double* value) const {
        const YAML::Node node = Child(parent, key);
        if (!node.IsDefined()) return required ? Missing(parent, full_key) : Status::Ok();
        double parsed = 0.0;
        if (!node.IsScalar() || !ParseDouble(node.Scalar(), &parsed) || !std::isfinite(parsed)) {
            return Error(node, full_key, "'" + Text(node) + "' is not a finite number");
        }
        *value = parsed;
        return Status::Ok();
    }

    Status Int(const YAML::Node& parent, const std::string& key, const std::string& full_key,
               bool required, int* value) const {
        const YAML::Node node = Child(parent, key);
        if (!node.IsDefined()) return required ? Missing(parent, full_key) : Status::Ok();
        std::int64_t parsed = 0;
        if (!node.IsScalar() || !ParseInt64(node.Scalar(), &parsed) || parsed < -(1LL << 31) ||
            parsed >= (1LL << 31)) {
            return Error(node, full_key, "'" + Text(node) + "' is not an integer");
        }
        *value = static_cast<int>(parsed);
        return Status::Ok();
    }

    Status String(const YAML::Node& node, const std::string& full_key, std::string* value) const {
        if (!node.IsScalar() || node.Scalar().empty()) {
            return Error(node, full_key, "expected a non-empty string");
        }
        *value = node.Scalar();
        return Status::Ok();
    }

    // A map whose keys are unique scalars (core/yaml_unique_keys.hpp, as the config readers
    // check theirs) and, when `known` is not empty, each one of them: a misspelt key in a
    // section would otherwise fall back to its default unsaid (an identity gyro mounting, say).
    // `full_key` "top level" is the file's root.
    Status Map(const YAML::Node& node, const std::string& full_key,
               const std::vector<std::string>& known = {}) const {
        if (!node.IsMap()) return Error(node, full_key, "expected a map of keys");
        SONARMAP_RETURN_IF_ERROR(
            CheckUniqueKeys(node, path_, full_key == "top level" ? "" : full_key + "."));
        for (const auto& entry : node) {
            if (!entry.first.IsScalar()) return Error(entry.first, full_key, "keys must be text");
            const std::string& key = entry.first.Scalar();
            if (!known.empty() && std::find(known.begin(), known.end(), key) == known.end()) {
                std::string names;
                for (const std::string& name : known) names += (names.empty() ? "" : ", ") + name;
                return Error(entry.first, full_key,
                             "unknown key '" + key.substr(0, 40) + "' (known: " + names + ")");
            }
        }
        return Status::Ok();
    }

  private:
    static std::string Text(const YAML::Node& node) {
        return node.IsScalar() ? node.Scalar().substr(0, 40)
                               : (node.IsSequence() ? "a list" : "a map");
    }

    std::string path_;
};

Status ParseSensor(const YamlReader& in, const YAML::Node& root, SensorModel* sensor) {
    const YAML::Node node = in.Child(root, "sensor");
    if (!node.IsDefined()) return in.Missing(root, "sensor");
    const struct {
        const char* key;
        double* value;
        bool required;
    } kKeys[] = {
        {"fov_horizontal_deg", &sensor->fov_horizontal_deg, true},
        {"fov_vertical_deg", &sensor->fov_vertical_deg, true},
        {"beam_width_horizontal_deg", &sensor->beam_width_horizontal_deg, true},
        {"beam_width_vertical_deg", &sensor->beam_width_vertical_deg, true},
        {"range_min_m", &sensor->range_min_m, false},
        {"range_max_m", &sensor->range_max_m, true},
        {"range_scale_m", &sensor->range_scale_m, true},
        {"rate_hz", &sensor->rate_hz, true},
        {"frequency_hz", &sensor->frequency_hz, false},
    };
    std::vector<std::string> known = {"width", "height"};
    for (const auto& key : kKeys) known.emplace_back(key.key);
    SONARMAP_RETURN_IF_ERROR(in.Map(node, "sensor", known));
    SONARMAP_RETURN_IF_ERROR(in.Int(node, "width", "sensor.width", true, &sensor->width));
    SONARMAP_RETURN_IF_ERROR(in.Int(node, "height", "sensor.height", true, &sensor->height));
    for (const auto& key : kKeys) {
        SONARMAP_RETURN_IF_ERROR(
            in.Double(node, key.key, std::string("sensor.") + key.key, key.required, key.value));
    }
    std::string why;
    if (!sensor->IsValid(&why)) return in.Error(node, "sensor", "invalid sensor model: " + why);
    return Status::Ok();
}

Status ParsePose(const YamlReader& in, const YAML::Node& node, const std::string& key,
                 Eigen::Isometry3d* pose) {
    if (!node.IsSequence() || node.size() != 16) {
        return in.Error(node, key, "expected a list of 16 numbers (4x4 row-major)");
    }
    Eigen::Matrix4d m;
    for (int i = 0; i < 16; ++i) {
        const YAML::Node value = node[i];
        double parsed = 0.0;
        if (!value.IsScalar() || !ParseDouble(value.Scalar(), &parsed) || !std::isfinite(parsed)) {
            return in.Error(value, key, "entry " + std::to_string(i) + " is not a finite number");
        }
        m(i / 4, i % 4) = parsed;
    }
    if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9) {
        return in.Error(node, key, "last row must be 0 0 0 1");
    }
    pose->matrix() = m;
    if (!IsValidPose(*pose)) return in.Error(node, key, "rotation is not orthonormal");
    return Status::Ok();
}

Status ParseOptional(const YamlReader& in, const YAML::Node& root, DatasetInfo* info) {
    if (const YAML::Node node = in.Child(root, "scans"); node.IsDefined()) {
        SONARMAP_RETURN_IF_ERROR(in.String(node, "scans", &info->scans_index));
    }
    if (const YAML::Node node = in.Child(root, "prior_odometry"); node.IsDefined()) {
        SONARMAP_RETURN_IF_ERROR(in.Map(node, "prior_odometry", {"file", "T_sonar_camera"}));
        PriorOdometryInfo prior;
        if (const YAML::Node file = node["file"]; file.IsDefined()) {
            SONARMAP_RETURN_IF_ERROR(in.String(file, "prior_odometry.file", &prior.file));
        }
        const YAML::Node pose = node["T_sonar_camera"];
        if (!pose.IsDefined()) return in.Missing(node, "prior_odometry.T_sonar_camera");
        SONARMAP_RETURN_IF_ERROR(
            ParsePose(in, pose, "prior_odometry.T_sonar_camera", &prior.T_sonar_camera));
        info->prior_odometry = prior;
    }
    if (const YAML::Node node = in.Child(root, "depth"); node.IsDefined()) {
        SONARMAP_RETURN_IF_ERROR(in.Map(node, "depth", {"file", "z_surface_m"}));
        DepthInfo depth;
        if (const YAML::Node file = node["file"]; file.IsDefined()) {
            SONARMAP_RETURN_IF_ERROR(in.String(file, "depth.file", &depth.file));
        }
        SONARMAP_RETURN_IF_ERROR(
            in.Double(node, "z_surface_m", "depth.z_surface_m", false, &depth.z_surface_m));
        info->depth = depth;
    }
    if (const YAML::Node node = in.Child(root, "gyro"); node.IsDefined()) {
        SONARMAP_RETURN_IF_ERROR(in.Map(node, "gyro", {"file", "T_sonar_gyro"}));
        GyroInfo gyro;
        if (const YAML::Node file = node["file"]; file.IsDefined()) {
            SONARMAP_RETURN_IF_ERROR(in.String(file, "gyro.file", &gyro.file));
        }
        if (const YAML::Node pose = node["T_sonar_gyro"]; pose.IsDefined()) {
            SONARMAP_RETURN_IF_ERROR(ParsePose(in, pose, "gyro.T_sonar_gyro", &gyro.T_sonar_gyro));
        }
        info->gyro = gyro;
    }
    const struct {
        const char* key;
        std::optional<std::string>* value;
    } kFiles[] = {{"groundtruth", &info->groundtruth},
                  {"groundtruth_mesh", &info->groundtruth_mesh},
                  {"labels", &info->labels}};
    for (const auto& file : kFiles) {
        if (const YAML::Node node = in.Child(root, file.key); node.IsDefined()) {
            std::string value;
            SONARMAP_RETURN_IF_ERROR(in.String(node, file.key, &value));
            *file.value = value;
        }
    }
    if (const YAML::Node node = in.Child(root, "metadata"); node.IsDefined()) {
        SONARMAP_RETURN_IF_ERROR(in.Map(node, "metadata"));
        for (const auto& entry : node) {
            if (!entry.first.IsScalar() || !entry.second.IsScalar()) {
                return in.Error(entry.first, "metadata", "expected string keys and values");
            }
            info->metadata[entry.first.Scalar()] = entry.second.Scalar();
        }
    }
    return Status::Ok();
}

// A YAML double-quoted scalar: every string is quoted, so none is read back as a number.
std::string Quote(const std::string& text) {
    std::string out = "\"";
    for (const char c : text) {
        const auto u = static_cast<unsigned char>(c);
        if (c == '"' || c == '\\') {
            out += '\\';
            out += c;
        } else if (u < 0x20 || u == 0x7f) {
            char escape[8];
            std::snprintf(escape, sizeof(escape), "\\x%02x", u);
            out += escape;
        } else {
            out += c;
        }
    }
    return out + "\"";
}

}  // namespace

Result<DatasetInfo> ParseDatasetYaml(const std::string& path, const std::string& text) {
    YamlReader in(path);
    DatasetInfo info;
    try {
        const YAML::Node root = YAML::Load(text);
        if (!root.IsMap()) return ParseError(path + ": expected a map of keys at the top level");
        SONARMAP_RETURN_IF_ERROR(in.Map(root, "top level"));
        const YAML::Node format = root["format"];
        if (!format.IsDefined()) return in.Missing(root, "format");
        if (!format.IsScalar() || format.Scalar() != kFormat) {
            return in.Error(format, "format", std::string("expected '") + kFormat + "'");
        }
        SONARMAP_RETURN_IF_ERROR(in.Int(root, "version", "version", true, &info.version));
        if (info.version != kVersion) {
            return in.Error(root["version"], "version",
                            "unsupported version " + std::to_string(info.version) + ", expected " +
                                std::to_string(kVersion));
        }
        SONARMAP_RETURN_IF_ERROR(ParseSensor(in, root, &info.sensor));
        SONARMAP_RETURN_IF_ERROR(ParseOptional(in, root, &info));
    } catch (const YAML::Exception& error) {
        return ParseError(Where(path, error.mark.line + 1) + "invalid YAML: " + error.msg);
    } catch (const std::exception& error) {
        return ParseError(path + ": invalid YAML: " + error.what());
    }
    return info;
}

std::string FormatDatasetYaml(const DatasetInfo& info) {
    const SensorModel& s = info.sensor;
    std::string y = std::string("format: ") + kFormat +
                    "\nversion: " + std::to_string(info.version) + "\nsensor:\n";
    y += "  width: " + std::to_string(s.width) + "\n";
    y += "  height: " + std::to_string(s.height) + "\n";
    const std::pair<const char*, double> kNumbers[] = {
        {"fov_horizontal_deg", s.fov_horizontal_deg},
        {"fov_vertical_deg", s.fov_vertical_deg},
        {"beam_width_horizontal_deg", s.beam_width_horizontal_deg},
        {"beam_width_vertical_deg", s.beam_width_vertical_deg},
        {"range_min_m", s.range_min_m},
        {"range_max_m", s.range_max_m},
        {"range_scale_m", s.range_scale_m},
        {"rate_hz", s.rate_hz},
        {"frequency_hz", s.frequency_hz}};
    for (const auto& [key, value] : kNumbers) {
        y += std::string("  ") + key + ": " + FormatDouble(value) + "\n";
    }
    y += "scans: " + Quote(info.scans_index) + "\n";
    const auto pose_list = [](const Eigen::Isometry3d& T) {
        std::string list = "[";
        const Eigen::Matrix4d m = T.matrix();
        for (int i = 0; i < 16; ++i) list += (i ? ", " : "") + FormatDouble(m(i / 4, i % 4));
        return list + "]";
    };
    if (info.prior_odometry) {
        y += "prior_odometry:\n  file: " + Quote(info.prior_odometry->file) +
             "\n  T_sonar_camera: " + pose_list(info.prior_odometry->T_sonar_camera) + "\n";
    }
    if (info.depth) {
        y += "depth:\n  file: " + Quote(info.depth->file) +
             "\n  z_surface_m: " + FormatDouble(info.depth->z_surface_m) + "\n";
    }
    if (info.gyro) {
        y += "gyro:\n  file: " + Quote(info.gyro->file) +
             "\n  T_sonar_gyro: " + pose_list(info.gyro->T_sonar_gyro) + "\n";
    }
    if (info.groundtruth) y += "groundtruth: " + Quote(*info.groundtruth) + "\n";
    if (info.groundtruth_mesh) y += "groundtruth_mesh: " + Quote(*info.groundtruth_mesh) + "\n";
    if (info.labels) y += "labels: " + Quote(*info.labels) + "\n";
    if (!info.metadata.empty()) {
        y += "metadata:\n";
        for (const auto& [key, value] : info.metadata) {
            y += "  " + Quote(key) + ": " + Quote(value) + "\n";
        }
    }
    return y;
}

}  // namespace sonarmap::io
