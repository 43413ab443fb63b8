// Internal: one builder per scene (sim/scenes/*.cpp), dispatched by BuildScene. Each fills
// parts, motion and description; BuildScene validates the options and sets the rest.
#pragma once

#include "sim/motion.hpp"
#include "sim/scene.hpp"

namespace sonarmap::sim::scenes {

// Each builder gets a route length already resolved (default applied) and checked against
// its range.
[[nodiscard]] Result<Scene> BuildCaveLoop(double length_m, const SceneOptions& options);
[[nodiscard]] Result<Scene> BuildCavern(double length_m, const SceneOptions& options);
[[nodiscard]] Result<Scene> BuildPier(double length_m, const SceneOptions& options);
[[nodiscard]] Result<Scene> BuildContainer(double length_m, const SceneOptions& options);

// Generates the motion of `legs` into `scene` (trajectory and route length).
[[nodiscard]] Status AddMotion(const std::vector<Leg>& legs, const MotionOptions& motion,
                               const SceneOptions& options, Scene* scene);

}  // namespace sonarmap::sim::scenes
