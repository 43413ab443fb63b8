#include "sim/scene.hpp"

#include <cmath>
#include <sstream>

#include "sim/scenes/scenes.hpp"

namespace sonarmap::sim {
namespace {

struct SceneEntry {
    const char* name;
    double default_length_m, min_length_m, max_length_m;
    Result<Scene> (*build)(double length_m, const SceneOptions& options);
};

const SceneEntry kScenes[] = {
    {"cave_loop", 300.0, 60.0, 2000.0, &scenes::BuildCaveLoop},
    {"cavern", 250.0, 120.0, 2000.0, &scenes::BuildCavern},
    {"pier", 200.0, 20.0, 3000.0, &scenes::BuildPier},
    {"container", 120.0, 60.0, 2000.0, &scenes::BuildContainer},
};

}  // namespace

TriangleMesh Scene::MergedMesh() const {
    TriangleMesh merged;
    for (const ScenePart& part : parts) {
        TriangleMesh mesh = part.mesh;
        mesh.triangle_labels.clear();
        merged.Append(mesh, part.material_id);
    }
    return merged;
}

size_t Scene::TriangleCount() const {
    size_t count = 0;
    for (const ScenePart& part : parts) count += part.mesh.triangles.size();
    return count;
}

std::vector<std::string> SceneNames() {
    std::vector<std::string> names;
    for (const SceneEntry& entry : kScenes) names.emplace_back(entry.name);
    return names;
}

Result<Scene> BuildScene(const std::string& name, const SceneOptions& options) {
    for (const SceneEntry& entry : kScenes) {
        if (name != entry.name) continue;
        if (!std::isfinite(options.length_m) || options.length_m < 0.0) {
            return InvalidArgument("scene " + name + ": length_m must be >= 0 (0 = default)");
        }
        if (!std::isfinite(options.duration_s) || options.duration_s < 0.0) {
            return InvalidArgument("scene " + name + ": duration_s must be >= 0 (0 = whole route)");
        }
        const double length = options.length_m > 0.0 ? options.length_m : entry.default_length_m;
        if (length < entry.min_length_m || length > entry.max_length_m) {
            std::ostringstream text;
            text << "scene " << name << ": length_m " << length << " outside ["
                 << entry.min_length_m << ", " << entry.max_length_m << "] m";
            return InvalidArgument(text.str());
        }
        Result<Scene> scene = entry.build(length, options);
        if (scene.ok()) scene->name = name;
        return scene;
    }
    std::string valid;
    for (const std::string& n : SceneNames()) valid += (valid.empty() ? "" : ", ") + n;
    return InvalidArgument("unknown scene '" + name + "'; valid scenes: " + valid);
}

namespace scenes {

Status AddMotion(const std::vector<Leg>& legs, const MotionOptions& motion,
                 const SceneOptions& options, Scene* scene) {
    Result<Trajectory> trajectory = GenerateMotion(legs, motion, options.seed, options.duration_s);
    if (!trajectory.ok()) return trajectory.status();
    scene->T_world_sonar = std::move(trajectory).value();
    scene->route_length_m = scene->T_world_sonar.PathLengthM();
    return Status::Ok();
}

}  // namespace scenes
}  // namespace sonarmap::sim
