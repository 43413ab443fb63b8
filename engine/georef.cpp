#include "engine/georef.hpp"

#include <cmath>
#include <filesystem>
#include <string_view>
#include <vector>

#include "io/atomic_file.hpp"
#include "io/text.hpp"

#ifndef SONARMAP_VERSION
#define SONARMAP_VERSION "unknown"
#endif

namespace sonarmap::engine {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Deepest ocean to above the highest mountain lake: a typo guard, not a physical limit.
constexpr double kMinAltitudeM = -11000.0, kMaxAltitudeM = 9000.0;

std::string Number(double value) { return io::FormatDouble(value); }

// Whether `value` is finite and in [lo, hi] (`hi_open`: [lo, hi)); else `why` says so.
bool InRange(const char* name, double value, double lo, double hi, bool hi_open, std::string* why) {
    const bool ok = std::isfinite(value) && value >= lo && (hi_open ? value < hi : value <= hi);
    if (!ok && why != nullptr) {
        *why = std::string(name) + " " + Number(value) + " is " +
               (std::isfinite(value)
                    ? "outside [" + Number(lo) + ", " + Number(hi) + (hi_open ? ")" : "]")
                    : std::string("not a finite number"));
    }
    return ok;
}

}  // namespace

bool GeoOrigin::IsValid(std::string* why) const {
    return InRange("latitude", latitude_deg, -90.0, 90.0, false, why) &&
           InRange("longitude", longitude_deg, -180.0, 180.0, false, why) &&
           InRange("altitude", altitude_m, kMinAltitudeM, kMaxAltitudeM, false, why) &&
           (!heading_deg || InRange("heading", *heading_deg, 0.0, 360.0, true, why));
}

Result<GeoOrigin> ParseGeoOrigin(const std::string& text, const std::string& heading_deg) {
    const std::string quoted = "origin '" + text.substr(0, 80) + "': ";
    std::vector<std::string_view> parts;
    std::string_view rest = text;
    for (size_t comma; (comma = rest.find(',')) != std::string_view::npos;) {
        parts.push_back(io::Trim(rest.substr(0, comma)));
        rest.remove_prefix(comma + 1);
    }
    parts.push_back(io::Trim(rest));
    if (parts.size() != 3) {
        return InvalidArgument(quoted + "expected LAT,LON,ALT (3 numbers), found " +
                               std::to_string(parts.size()) + " field" +
                               (parts.size() == 1 ? "" : "s"));
    }
    static const char* kNames[3] = {"latitude", "longitude", "altitude"};
    double v[3];
    for (int k = 0; k < 3; ++k) {
        if (!io::ParseDouble(parts[k], &v[k]) || !std::isfinite(v[k])) {
            return InvalidArgument(quoted + kNames[k] + " '" + std::string(parts[k].substr(0, 40)) +
                                   "' is not a finite number");
        }
    }
    GeoOrigin origin;
    origin.latitude_deg = v[0];
    origin.longitude_deg = v[1];
    origin.altitude_m = v[2];
    if (!heading_deg.empty()) {
        double heading = 0.0;
        if (!io::ParseDouble(io::Trim(heading_deg), &heading) || !std::isfinite(heading)) {
            return InvalidArgument("heading '" + heading_deg.substr(0, 40) +
                                   "' is not a finite number (degrees clockwise from north)");
        }
        origin.heading_deg = heading;
    }
    std::string why;
    if (!origin.IsValid(&why)) return InvalidArgument(quoted + why);
    return origin;
}

Result<std::optional<GeoOrigin>> GeoOriginFromArgs(const std::string& origin,
                                                   const std::string& heading_deg) {
    if (origin.empty()) {
        if (heading_deg.empty()) return std::optional<GeoOrigin>();
        return InvalidArgument("a heading (" + heading_deg.substr(0, 40) +
                               " deg) needs an origin (--origin LAT,LON,ALT)");
    }
    Result<GeoOrigin> parsed = ParseGeoOrigin(origin, heading_deg);
    if (!parsed.ok()) return parsed.status();
    return std::optional<GeoOrigin>(*parsed);
}

std::optional<Eigen::Matrix3d> EnuFromWorld(const GeoOrigin& origin) {
    if (!origin.heading_deg) return std::nullopt;
    const double h = *origin.heading_deg * kPi / 180.0;
    Eigen::Matrix3d R;
    R << std::sin(h), -std::cos(h), 0.0,  // Eq. (1)
        std::cos(h), std::sin(h), 0.0,    //
        0.0, 0.0, 1.0;
    return R;
}

nlohmann::json GeoOriginJson(const GeoOrigin& origin) {
    nlohmann::json j;
    j["latitude_deg"] = origin.latitude_deg;
    j["longitude_deg"] = origin.longitude_deg;
    j["altitude_m"] = origin.altitude_m;
    j["datum"] = "WGS84";
    j["heading_deg"] = origin.heading_deg ? nlohmann::json(*origin.heading_deg) : nullptr;
    return j;
}

std::string GeorefSidecarPath(const std::string& mesh_path) {
    std::filesystem::path path(mesh_path);
    path.replace_extension(".georef.json");
    return path.string();
}

Status WriteGeorefSidecar(const std::string& mesh_path, const GeoOrigin& origin) {
    std::string why;
    if (!origin.IsValid(&why)) return InvalidArgument(mesh_path + ": georeference: " + why);
    nlohmann::ordered_json j;  // keys in the order written, for people reading it
    j["format"] = "sonarmap-georef";
    j["version"] = 1;
    j["sonarmap_version"] = SONARMAP_VERSION;
    j["mesh"] = std::filesystem::path(mesh_path).filename().string();
    j["origin"] = {{"latitude_deg", origin.latitude_deg},
                   {"longitude_deg", origin.longitude_deg},
                   {"altitude_m", origin.altitude_m},
                   {"datum", "WGS84"}};
    j["heading_deg"] = origin.heading_deg ? nlohmann::ordered_json(*origin.heading_deg) : nullptr;
    j["units"] = "m";
    j["frame"] =
        "sonarmap world frame: vertices in metres relative to the origin, z up "
        "(gravity-aligned); the origin is the geodetic position of world (0, 0, 0)";
    const std::optional<Eigen::Matrix3d> R = EnuFromWorld(origin);
    if (R) {
        j["R_enu_world"] = {{(*R)(0, 0), (*R)(0, 1), (*R)(0, 2)},
                            {(*R)(1, 0), (*R)(1, 1), (*R)(1, 2)},
                            {(*R)(2, 0), (*R)(2, 1), (*R)(2, 2)}};
        j["heading"] =
            "known: p_enu = R_enu_world p_world (row-major), local east-north-up metres "
            "from the origin; world +x points heading_deg clockwise from true north";
    } else {
        j["R_enu_world"] = nullptr;
        j["heading"] =
            "unknown: world x and y are horizontal but not tied to north (sonarmap map "
            "starts x at the sonar's first heading); pass --heading-deg to record it";
    }
    return io::WriteFileAtomically(GeorefSidecarPath(mesh_path), j.dump(2) + "\n");
}

Status UpdateGeorefSidecar(const std::string& mesh_path, const GeoOrigin* origin) {
    if (origin != nullptr) return WriteGeorefSidecar(mesh_path, *origin);
    const std::string path = GeorefSidecarPath(mesh_path);
    std::error_code ec;
    std::filesystem::remove(path, ec);
    if (ec) return IoError(path + ": cannot remove the stale georeference: " + ec.message());
    return Status::Ok();
}

}  // namespace sonarmap::engine
