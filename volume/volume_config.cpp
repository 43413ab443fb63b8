#include "volume/volume_config.hpp"

#include <cmath>

namespace sonarmap::volume {
namespace {

bool Fail(std::string* why, const std::string& message) {
    if (why != nullptr) *why = message;
    return false;
}

}  // namespace

bool VolumeConfig::IsValid(std::string* why) const {
    if (!std::isfinite(voxel_size_m) || voxel_size_m < 0.02 || voxel_size_m > 0.5) {
        return Fail(why,
                    "voxel size " + std::to_string(voxel_size_m) + " m is outside 0.02 .. 0.5 m");
    }
    if (!std::isfinite(truncation_voxels) || truncation_voxels < 1.5) {
        return Fail(why, "truncation must be at least 1.5 voxels");
    }
    if (!std::isfinite(noise_band_m) || noise_band_m <= 0.0) {
        return Fail(why, "noise band must be positive");
    }
    if (!(log_odds_hit > 0.0) || !(log_odds_miss < 0.0) || !(log_odds_no_return <= 0.0)) {
        return Fail(why, "log-odds: hit must be > 0, miss < 0, no-return <= 0");
    }
    if (!(silent_full_deg >= 0.0 && silent_full_deg < silent_none_deg && silent_none_deg <= 90.0)) {
        return Fail(why, "silence incidence: need 0 <= silent_full_deg < silent_none_deg <= 90");
    }
    if (!(log_odds_ghost <= 0.0)) return Fail(why, "ghost log-odds must be <= 0");
    if (!(log_odds_min < 0.0) || !(log_odds_max > 0.0)) {
        return Fail(why, "log-odds clamp must straddle 0");
    }
    if (!(cone_span > 0.0) || cone_span > 3.0) return Fail(why, "cone span must be in (0, 3]");
    if (!(range_sigma_m > 0.0) || !(range_sigma_per_m >= 0.0)) {
        return Fail(why, "range noise must be positive");
    }
    if (!(max_weight > 0.0)) return Fail(why, "max weight must be positive");
    if (!(free_decay >= 0.0 && free_decay <= 1.0)) return Fail(why, "free decay must be in [0, 1]");
    if (validation_interval_scans < 1) return Fail(why, "validation interval must be >= 1 scan");
    if (!(validation_margin_m >= 0.0)) return Fail(why, "validation margin must be >= 0 m");
    if (!(cylinder_tolerance_m > 0.0 && cylinder_tolerance_m <= 1.0)) {
        return Fail(why, "cylinder tolerance must be in (0, 1] m");
    }
    if (!(cylinder_min_area_m2 > 0.0) || !std::isfinite(cylinder_min_area_m2)) {
        return Fail(why, "cylinder minimum area must be > 0 m^2");
    }
    if (!(cylinder_max_rms_m > 0.0 && cylinder_max_rms_m <= cylinder_tolerance_m)) {
        return Fail(why, "cylinder maximum rms must be in (0, tolerance] m");
    }
    if (!(cylinder_min_arc_deg >= 0.0 && cylinder_min_arc_deg <= 360.0)) {
        return Fail(why, "cylinder minimum arc must be in [0, 360] deg");
    }
    if (num_threads < 0) return Fail(why, "thread count must be >= 0");
    return true;
}

}  // namespace sonarmap::volume
