// Raycast validation of echoes against the current map (multipath suppression, part 2).
//
// An echo at range r is the strongest return from somewhere in its pixel's footprint, not
// necessarily from the axis (volume/surface_fit.hpp). It is a ghost candidate when the map (the
// gated mesh of the local map) is in the way of the whole footprint: every one of the rays
// o + t u_k, u_k the pixel's axis and the four extremes of its beam cone (+-span beam widths
// across yaw and across pitch; the axis alone for thin rays), hits a confidently occupied
// surface at t < r - band. The sonar cannot see through a known wall, so such an echo came back
// over a mirrored path (DESIGN.md, known acoustic effects). An echo whose footprint reaches its
// range past the edge of a surface (at a corner, at a silhouette, across a gap) is kept: with
// the axis alone those true echoes were rejected, and their counter-evidence then erased true
// walls. Rejected echoes are marked before integration and counted.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "core/raycaster.hpp"
#include "core/sensor_model.hpp"
#include "core/triangle_mesh.hpp"
#include "volume/beam_cone.hpp"

namespace sonarmap::volume {

class RaycastValidator {
  public:
    // Replaces the map the echoes are checked against (an empty mesh disables the check).
    void SetMap(const TriangleMesh& mesh);
    bool HasMap() const { return raycaster_ != nullptr; }
    void Clear() { raycaster_.reset(); }

    // Negates the echoes of `range_m` (W x H, metres, 0 = none) whose whole footprint (header)
    // lies more than `band_m` behind the map (-r marks a rejected echo at r); returns how many.
    // Parallel in the calling TBB arena.
    int Validate(const SensorModel& sensor, const BeamCone& cone,
                 const Eigen::Isometry3d& T_world_sonar, double band_m,
                 std::vector<float>* range_m) const;

  private:
    std::unique_ptr<Raycaster> raycaster_;
};

}  // namespace sonarmap::volume
