// Georeferencing of a map: where on Earth the world frame's origin is, and, when known, which
// way its +x axis points. Vertices stay in local world metres (full float precision near the
// vehicle); a sidecar next to each mesh (mesh.ply -> mesh.georef.json) holds the origin.
//
// The world frame (DESIGN.md, docs/odometry.md) is gravity-aligned with z up, but `map` fixes
// its x axis at the sonar's first heading (or the VIO's yaw), not at east. With a heading H (the
// world +x axis, degrees clockwise from true north) a world point maps to local ENU metres by a
// rotation about z:
//   p_enu = R_enu_world p_world,   R_enu_world = [ sin H  -cos H  0 ]
//                                                [ cos H   sin H  0 ]                    (1)
//                                                [   0       0    1 ]
// (H = 90 deg: x east, y north, the identity; H = 0: x north, y west). Without H only the
// origin is known and the sidecar says so.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "core/status.hpp"

namespace sonarmap::engine {

struct GeoOrigin {
    double latitude_deg = 0.0;          // WGS84, north positive, [-90, 90]
    double longitude_deg = 0.0;         // WGS84, east positive, [-180, 180]
    double altitude_m = 0.0;            // height of world z = 0, metres, up positive, as given
    std::optional<double> heading_deg;  // of the world +x axis, clockwise from north, [0, 360)

    // False, with `why`, when a value is not finite or outside its range.
    [[nodiscard]] bool IsValid(std::string* why) const;
};

// Parses "LAT,LON,ALT" (decimal degrees, degrees, metres; spaces around the commas allowed)
// and, when not empty, `heading_deg` (a number), and validates them. Errors quote the text and
// say which value is wrong.
[[nodiscard]] Result<GeoOrigin> ParseGeoOrigin(const std::string& text,
                                               const std::string& heading_deg = "");

// The command-line form: no origin when both texts are empty; a heading without an origin is
// an error.
[[nodiscard]] Result<std::optional<GeoOrigin>> GeoOriginFromArgs(const std::string& origin,
                                                                 const std::string& heading_deg);

// Eq. (1); empty without a heading.
std::optional<Eigen::Matrix3d> EnuFromWorld(const GeoOrigin& origin);

// The "origin" object of report.json and of the sidecar.
nlohmann::json GeoOriginJson(const GeoOrigin& origin);

// "dir/mesh.ply" -> "dir/mesh.georef.json".
std::string GeorefSidecarPath(const std::string& mesh_path);

// Writes the sidecar of `mesh_path` atomically: the origin, the frame in words, R_enu_world
// when the heading is known, and the sonarmap version.
[[nodiscard]] Status WriteGeorefSidecar(const std::string& mesh_path, const GeoOrigin& origin);

// After writing `mesh_path`: the sidecar when `origin` is given (borrowed, may be null), else
// the removal of a stale one from an earlier run, which would misplace the new mesh.
[[nodiscard]] Status UpdateGeorefSidecar(const std::string& mesh_path, const GeoOrigin* origin);

}  // namespace sonarmap::engine
