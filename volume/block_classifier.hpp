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
//   behind carving on, the whole ball behind every echo and ghost by the noise band and beyond
//          the reach of every fitted surface by the truncation, and some pixel the ball's voxels
//          can take as nearest (alpha plus half a pixel) hears a silent pixel in its cone
//          window: only those silent pixels speak (Eq. 2), the TSDF is untouched. Without such
//          a pixel the ball is skipped (every voxel's update would be empty).
//   mixed  anything else (near or across an echo, or a rejected ghost's band): look closer
// For a mixed ball `free_below_m` bounds the distance below which every voxel is before every
// echo and ghost of its cone window by the band and out of every TSDF band: such voxels can only
// take misses and no-returns.
#pragma once

#include <Eigen/Core>

#include "core/sensor_model.hpp"
#include "volume/beam_cone.hpp"
#include "volume/image_projection.hpp"
#include "volume/prepared_scan.hpp"
#include "volume/volume_config.hpp"

namespace sonarmap::volume {

enum class Region { kSkip, kFree, kBehind, kMixed };

struct BallClass {
    Region region = Region::kSkip;
    float free_dl = 0.0f;         // kFree: the log-odds change of every voxel
    float free_silent_dl = 0.0f;  // kFree: the silent pixels' part of free_dl
    float free_below_m = 0.0f;    // kMixed: voxels nearer than this only take free space (header)
    bool tsdf_reach = false;      // some fitted surface's TSDF band meets the ball (Eq. 3)
};

// Shortcuts that skip voxels whose update is known to be empty or simple; the grids are the same
// with and without them (tests/volume/integrator_test.cpp compares both).
struct Shortcuts {
    // Classify balls behind every echo (header) instead of visiting them as mixed.
    bool behind_balls = true;
    // Skip voxels at the free clamp (L = L_min) without TSDF data that the scan can only tell
    // "free" (before every echo of their cone window, or behind every echo with silent pixels
    // speaking): Eq. (2) leaves them at the clamp and Eq. (4) has no weight to decay. OctoMap's
    // early-out at the clamp, taken before the voxel is projected.
    bool skip_clamped_free = true;
};

class BlockClassifier {
  public:
    // Borrows all arguments for its lifetime. `range_far_m`: beyond it no pixel says anything.
    BlockClassifier(const PreparedScan& scan, const SensorModel& sensor, const VolumeConfig& config,
                    const BeamCone& cone, const ImageProjection& projection, float range_far_m,
                    const Shortcuts& shortcuts = {});

    // The ball of radius `radius_m` around `c_sonar` (sonar frame). `parent`: the region of a
    // ball that holds this one (an octant's block), kMixed when none; inside a kBehind ball only
    // kSkip, kFree (a window without echoes) and kBehind remain, found from the counts alone.
    BallClass Classify(const Eigen::Vector3f& c_sonar, float radius_m,
                       Region parent = Region::kMixed) const;

  private:
    const PreparedScan& scan_;
    const ImageProjection& projection_;
    float range_far_m_, range_max_m_;
    float cone_h_rad_, cone_v_rad_;        // cone half window + half a pixel, radians
    float half_px_h_rad_, half_px_v_rad_;  // half a pixel, radians
    float band_m_, truncation_m_, l_miss_, l_noret_;
    bool carve_, behind_balls_, spare_surface_band_;
};

}  // namespace sonarmap::volume
