// The Sonar 3D-15 as a measurement process: each pixel is a beam whose footprint is sampled
// by sub-rays, echoes are scored by material, incidence, spreading and absorption, mirrored
// paths off smooth surfaces produce multipath ghosts, and the sensor reports the range of the
// strongest echo (0 when nothing clears the detection threshold).
//
// Echo level of one sub-ray (dB, relative to a unit reflector at 1 m):
//   EL = 10 log10(w * rho * B(theta)) - 20 log10(r) - 2 alpha r
// where w is the sub-ray's share of the beam pattern (Gaussian, FWHM = beam width, shares sum
// to 1), rho the material reflectance, and B the backscatter pattern
//   B(theta) = roughness cos(theta) + (1 - roughness) exp(-(theta / lobe)^2)
// (Lambert's mu cos^2 law times the 1/cos footprint growth for the rough part; a narrow
// specular lobe for the smooth part). -20 log10 r is the sonar equation's -40 log10 r
// two-way spreading plus +20 log10 r for the footprint area of an extended surface.
//
// Multipath: a sub-ray hitting a smooth surface A (specular share s_A = (1 - roughness) rho)
// is mirrored; when the mirrored ray reaches surface B, the echo can return over the same
// path, so it arrives along the beam after 2 (r_A + d_AB): the sensor reports a ghost at
// r_A + d_AB, behind A. Its level is that of B seen over the unfolded path, times s_A^2 (out
// and back off the mirror). Up to `max_bounces` mirrors are followed.
//
// Echoes of all sub-rays within `echo_merge_m` of each other add up (one range cell); the
// strongest cell, after Rayleigh-like fading, is the pixel's echo. Its range gets Gaussian
// noise sigma = a + b r, is quantised to the sensor's range scale, and a small share of
// pixels are speckle outliers at a random range.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "core/raycaster.hpp"
#include "core/scan.hpp"
#include "core/sensor_model.hpp"
#include "sim/materials.hpp"

namespace sonarmap::sim {

struct SonarSimConfig {
    int subrays_horizontal = 3;          // footprint samples across yaw
    int subrays_vertical = 5;            // footprint samples across pitch (the beam is 4x taller)
    double footprint_span = 0.75;        // sub-rays reach +-span x beam width from the axis
    double absorption_db_per_m = 0.3;    // one-way, seawater at 1.2 MHz (~0.3 dB/m)
    double threshold_db = -42.0;         // weakest echo the sensor reports (see header math)
    double fading_looks = 4.0;           // fading: mean of this many exponentials (1 = Rayleigh)
    double echo_merge_m = 0.05;          // echoes closer than this share one range cell
    double noise_sigma_m = 0.004;        // range noise at 0 m
    double noise_sigma_per_m = 0.0015;   // range noise growth per metre of range
    double speckle_probability = 0.002;  // share of pixels replaced by a random-range outlier
    int max_bounces = 2;                 // mirrored segments followed for multipath
    double min_specular_share = 0.1;     // surfaces below this specular share are not mirrors
    double strength_span_db = 60.0;      // strength image: threshold .. threshold + span -> 1..255
};

// Counts of pixel labels in one or many frames.
struct LabelCounts {
    std::uint64_t none = 0, direct = 0, multipath = 0, noise = 0;
    std::uint64_t total() const { return none + direct + multipath + noise; }
    LabelCounts& operator+=(const LabelCounts& o) {
        none += o.none, direct += o.direct, multipath += o.multipath, noise += o.noise;
        return *this;
    }
};

struct SonarFrame {
    RangeImage range;    // metres, quantised, 0 = no return
    ByteImage strength;  // log echo level, 0 = no return
    ByteImage labels;    // PixelLabel per pixel
    LabelCounts counts;
};

class SonarSimulator {
  public:
    // Borrows `raycaster` (committed, geometry ids index `materials`) for its lifetime.
    SonarSimulator(const SensorModel& sensor, const Raycaster& raycaster,
                   std::vector<Material> materials, const SonarSimConfig& config);

    // One ping from T_world_sonar. `key` seeds this frame's noise (use a per-scan key).
    // Thread-safe; parallel over rows.
    SonarFrame Render(const Eigen::Isometry3d& T_world_sonar, std::uint64_t key) const;

    const SensorModel& sensor() const { return sensor_; }

  private:
    struct SubRay {
        double d_yaw_rad, d_pitch_rad, weight;
    };
    struct Echo {
        float range_m;
        float power;  // linear, relative to a unit reflector at 1 m
        PixelLabel label;
    };

    void RenderRow(const Eigen::Isometry3d& T_world_sonar, int py, std::uint64_t key,
                   SonarFrame* frame) const;
    // Follows mirrored paths from a hit and appends the ghost echoes.
    void AddMultipath(const Eigen::Vector3f& hit_point, const Eigen::Vector3f& direction,
                      const RayHit& hit, float path_m, float gain, float weight, int bounces_left,
                      std::vector<Echo>* echoes) const;
    float EchoPower(const RayHit& hit, const Eigen::Vector3f& direction, float path_m) const;
    double SpecularShare(std::uint32_t geometry_id) const;

    SensorModel sensor_;
    const Raycaster& raycaster_;
    std::vector<Material> materials_;
    SonarSimConfig config_;
    std::vector<SubRay> subrays_;
    float threshold_power_;
};

}  // namespace sonarmap::sim
