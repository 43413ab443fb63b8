// KISS-ICP's adaptive correspondence threshold (Vizzo et al. 2023, Sec. III-C).
//
// After each scan the model deviation Delta = T_pred^-1 T_icp (prediction vs. registration) is
// turned into a point displacement bound at the sensor's reach r_max:
//   delta_rot   = 2 r_max sin(theta / 2),  theta = angle of Delta's rotation              (5)
//   delta_trans = |translation of Delta|,  e = delta_rot + delta_trans                    (6)
// Deviations with e > min_motion_m are accumulated and the threshold is their RMS:
//   sigma = sqrt(sum e_j^2 / M)   (initial_threshold_m until M >= 1)                     (7)
// Association uses tau = 3 sigma and the robust kernel kappa = sigma / 3. As motion becomes
// predictable the deviations shrink, so sigma shrinks; a floor keeps it above range noise.
#pragma once

#include <Eigen/Geometry>

#include "frontend/config.hpp"

namespace sonarmap::frontend {

class AdaptiveThreshold {
  public:
    AdaptiveThreshold(const AdaptiveThresholdConfig& config, double max_range_m)
        : config_(config), max_range_m_(max_range_m) {}

    // Eqs. (5)-(6) for one scan.
    void UpdateModelDeviation(const Eigen::Isometry3d& model_deviation);

    // Eq. (7), sigma in metres.
    double ThresholdM() const;
    double MaxCorrespondenceM() const { return 3.0 * ThresholdM(); }
    double KernelM() const { return ThresholdM() / 3.0; }
    int Samples() const { return samples_; }

  private:
    AdaptiveThresholdConfig config_;
    double max_range_m_;
    double sse2_ = 0.0;
    int samples_ = 0;
};

}  // namespace sonarmap::frontend
