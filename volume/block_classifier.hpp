// Internal to volume/: what one scan says about a whole ball of voxels (an 8^3 block or an
// octant of one), from the tile summaries of the pixels whose cones can reach it, so that free
// space far from surfaces is carved without visiting voxels (docs/volume.md, "Free-space
// carving").
//
// The ball (centre c in the sonar frame, radius rho, distance span [|c| - rho, |c| + rho])
// subtends alpha = asin(rho / |c|); the pixels that can see it are those within alpha plus the
// cone half window (plus half a pixel: voxels take the cone window of their nearest pixel) of
// c's direction. Over their tile summary (nearest / farthest echo, silent pixels, ghosts):
//   skip   outside the image, beyond every echo by the truncation (and beyond range_max for
//          silent pixels), or with carving off before every echo by the truncation
//   free   carving on and the whole ball before every echo by the noise band: one log-odds
//          change for all its voxels, the Eq. (2) mix of misses and no-returns
//   mixed  anything else (near or across an echo, or a rejected ghost's band): look closer
#pragma once

#include <Eigen/Core>

#include "core/sensor_model.hpp"
#include "volume/beam_cone.hpp"
#include "volume/image_projection.hpp"
#include "volume/prepared_scan.hpp"
#include "volume/volume_config.hpp"

namespace sonarmap::volume {

enum class Region { kSkip, kFree, kMixed };

class BlockClassifier {
  public:
    // Borrows all arguments for its lifetime. `range_far_m`: beyond it no pixel says anything.
    BlockClassifier(const PreparedScan& scan, const SensorModel& sensor, const VolumeConfig& config,
                    const BeamCone& cone, const ImageProjection& projection, float range_far_m);

    // `dl` receives the free-space change for Region::kFree.
    Region Classify(const Eigen::Vector3f& c_sonar, float radius_m, float* dl) const;

  private:
    const PreparedScan& scan_;
    const ImageProjection& projection_;
    float range_far_m_, range_max_m_;
    float cone_h_rad_, cone_v_rad_;  // cone half window + half a pixel, radians
    float band_m_, truncation_m_, l_miss_, l_noret_;
    bool carve_;
};

}  // namespace sonarmap::volume
