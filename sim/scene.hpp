// Simulated scenes: meshes with acoustic materials and the ground-truth motion through them.
//
// Scenes (world z up, water surface at water_surface_z_m; every route keeps >= 0.5 m from
// every surface):
//   cave_loop  limestone tunnel with a narrow neck and an end chamber; in and back out.
//   cavern     limestone chamber ~32 x 28 x 11 m, rock pillars, entrance tunnel; loops.
//   pier       sloping sand seabed, three rows of wooden pilings, concrete blocks; lawn-mower.
//   container  steel cylinder with a door on a sand seabed; circle, enter, back out, circle.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/status.hpp"
#include "core/trajectory.hpp"
#include "core/triangle_mesh.hpp"
#include "sim/materials.hpp"

namespace sonarmap::sim {

struct ScenePart {
    std::string name;
    TriangleMesh mesh;  // normals (winding) face the water the vehicle moves in
    int material_id = kLimestone;
};

struct Scene {
    std::string name;
    std::vector<ScenePart> parts;     // one Embree geometry each; geometry id = index in parts
    double water_surface_z_m = 0.0;   // world z of the water surface: depth = surface_z - z
    Trajectory T_world_sonar;         // ground-truth motion, sampled at 100 Hz, from t = 0
    double route_length_m = 0.0;      // path length of T_world_sonar
    std::string description;          // one line for the summary
    TriangleMesh MergedMesh() const;  // all parts, triangle_labels = material id
    size_t TriangleCount() const;
};

struct SceneOptions {
    std::uint64_t seed = 1;
    double length_m = 0.0;    // total route length; 0 = the scene's default
    double duration_s = 0.0;  // > 0 truncates the route to this many seconds
};

// {"cave_loop", "cavern", "pier", "container"}
std::vector<std::string> SceneNames();

// Builds scene `name`. Unknown name -> InvalidArgument listing the valid names; a negative or
// non-finite length or duration, or a length outside the scene's range -> InvalidArgument.
// Deterministic: the same name and options give identical vertices and poses.
[[nodiscard]] Result<Scene> BuildScene(const std::string& name, const SceneOptions& options);

}  // namespace sonarmap::sim
