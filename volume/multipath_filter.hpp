// Raycast validation of echoes against the current map (multipath suppression, part 2).
//
// An echo at range r along pixel direction u from the sonar origin o is a ghost candidate when
// the ray o + t u hits a confidently occupied surface of the map (the gated mesh of the local
// map) at t < r - band: the sonar cannot see through a known wall, so an echo more than the
// noise band behind one came back over a mirrored path (DESIGN.md, known acoustic effects).
// Such echoes are rejected before integration and counted.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "core/raycaster.hpp"
#include "core/sensor_model.hpp"
#include "core/triangle_mesh.hpp"

namespace sonarmap::volume {

class RaycastValidator {
  public:
    // Replaces the map the echoes are checked against (an empty mesh disables the check).
    void SetMap(const TriangleMesh& mesh);
    bool HasMap() const { return raycaster_ != nullptr; }
    void Clear() { raycaster_.reset(); }

    // Negates the echoes of `range_m` (W x H, metres, 0 = none) that lie more than `band_m`
    // behind the map (-r marks a rejected echo at r); returns how many. Parallel in the calling
    // TBB arena.
    int Validate(const SensorModel& sensor, const Eigen::Isometry3d& T_world_sonar, double band_m,
                 std::vector<float>* range_m) const;

  private:
    std::unique_ptr<Raycaster> raycaster_;
};

}  // namespace sonarmap::volume
