#include "sim/navigation_sim.hpp"

#include <cmath>

#include "sim/random.hpp"

namespace sonarmap::sim {
namespace {

constexpr double kDegToRad = M_PI / 180.0;
enum StreamPurpose : std::uint64_t { kVioStream = 101, kDepthStream = 102, kGyroStream = 103 };

Eigen::Matrix3d Rz(double angle) {
    return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

double Heading(const Eigen::Matrix3d& R_world_camera) {
    // The camera's optical axis (z) projected on the horizontal plane.
    const Eigen::Vector3d forward = R_world_camera.col(2);
    return std::atan2(forward.y(), forward.x());
}

}  // namespace

Eigen::Isometry3d DefaultSonarCamera() {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    // Columns: camera x, y, z axes expressed in the sonar frame.
    T.linear() << 0, 0, 1,  //
        1, 0, 0,            //
        0, 1, 0;
    T.translation() = Eigen::Vector3d(-0.05, 0.0, -0.10);
    return T;
}

Result<VioSimResult> SimulateVio(const Trajectory& T_world_sonar,
                                 const Eigen::Isometry3d& T_sonar_camera,
                                 const VioSimConfig& config, std::uint64_t seed) {
    if (T_world_sonar.size() < 2) return InvalidArgument("VIO simulation needs a trajectory");
    if (!(config.rate_hz > 0.0)) return InvalidArgument("VIO rate must be positive");
    Rng rng(StreamKey(seed, kVioStream));
    const double scale = 1.0 + config.scale_error_sigma * rng.Gaussian();
    const double yaw_bias = (rng.Uniform() < 0.5 ? -1.0 : 1.0) * config.yaw_bias_deg_per_min *
                            kDegToRad / 60.0 * rng.Uniform(0.5, 1.0);
    const double dt = 1.0 / config.rate_hz;

    VioSimResult result;
    double next_failure_s =
        T_world_sonar.StartS() + rng.Exponential() * 60.0 / std::max(1e-9, config.failures_per_min);
    double failure_end_s = -1.0;
    bool in_failure = false;

    Eigen::Isometry3d T_world_odom = Eigen::Isometry3d::Identity();  // set at the first sample
    Eigen::Vector3d p_est = Eigen::Vector3d::Zero();
    double yaw_error = 0.0;
    Eigen::Vector3d p_prev_true = Eigen::Vector3d::Zero();
    bool started = false;
    for (double t = T_world_sonar.StartS() + config.start_offset_s; t <= T_world_sonar.EndS();
         t += dt) {
        const auto T_ws = T_world_sonar.Interpolate(t);
        if (!T_ws) continue;
        const Eigen::Isometry3d T_world_camera = *T_ws * T_sonar_camera;
        const Eigen::Vector3d p_true = T_world_camera.translation();
        if (!started) {
            // The VIO frame: gravity aligned, origin and heading at the first camera pose.
            T_world_odom.linear() = Rz(Heading(T_world_camera.linear()));
            T_world_odom.translation() = p_true;
            p_est = p_true;
            p_prev_true = p_true;
            started = true;
        }
        // Dead reckoning of the increment, even during failures (the estimator's state is
        // lost then; what it resumes with is the jump below).
        const Eigen::Vector3d dp = p_true - p_prev_true;
        p_prev_true = p_true;
        yaw_error += yaw_bias * dt +
                     config.yaw_walk_deg_per_sqrt_s * kDegToRad * std::sqrt(dt) * rng.Gaussian();
        const double sigma = config.translation_noise_m_per_sqrt_m * std::sqrt(dp.norm());
        const Eigen::Vector3d noise(rng.Gaussian(), rng.Gaussian(), rng.Gaussian());
        // Rotate about the odometry origin's vertical: the yaw error turns the whole increment.
        p_est += Rz(yaw_error) * (scale * dp) + sigma * noise;

        if (!in_failure && t >= next_failure_s) {
            in_failure = true;
            failure_end_s = t + rng.Uniform(config.failure_min_s, config.failure_max_s);
        }
        if (in_failure) {
            if (t < failure_end_s) continue;
            // Tracking resumes after re-initialisation: a lasting jump in position and yaw.
            in_failure = false;
            ++result.failures;
            const double heading = rng.Uniform(-M_PI, M_PI);
            p_est += rng.Uniform(0.2, 1.0) * config.jump_max_m *
                     Eigen::Vector3d(std::cos(heading), std::sin(heading), 0.0);
            yaw_error += rng.Uniform(-1.0, 1.0) * config.jump_max_yaw_deg * kDegToRad;
            next_failure_s = t + rng.Exponential() * 60.0 / std::max(1e-9, config.failures_per_min);
        }
        // Estimated camera pose in the world, then in the odometry frame.
        Eigen::Isometry3d T_world_camera_est = Eigen::Isometry3d::Identity();
        T_world_camera_est.linear() = Rz(yaw_error) * T_world_camera.linear();
        T_world_camera_est.translation() = p_est;
        const Eigen::Isometry3d T_odom_camera = T_world_odom.inverse() * T_world_camera_est;
        SONARMAP_RETURN_IF_ERROR(result.T_odom_camera.Append(t, T_odom_camera));
    }
    return result;
}

std::vector<io::DepthSample> SimulateDepth(const Trajectory& T_world_sonar, double z_surface_m,
                                           const DepthSimConfig& config, std::uint64_t seed) {
    std::vector<io::DepthSample> samples;
    if (T_world_sonar.empty() || !(config.rate_hz > 0.0)) return samples;
    Rng rng(StreamKey(seed, kDepthStream));
    const double dt = 1.0 / config.rate_hz;
    const auto count = static_cast<long>((T_world_sonar.EndS() - T_world_sonar.StartS()) / dt);
    for (long k = 0; k <= count; ++k) {
        const double t = T_world_sonar.StartS() + k * dt;
        const auto T_ws = T_world_sonar.Interpolate(t);
        if (!T_ws) continue;
        const double depth = z_surface_m - T_ws->translation().z();
        samples.push_back({t, depth + config.noise_sigma_m * rng.Gaussian()});
    }
    return samples;
}

std::vector<io::GyroSample> SimulateGyro(const Trajectory& T_world_sonar,
                                         const GyroSimConfig& config, std::uint64_t seed) {
    std::vector<io::GyroSample> samples;
    if (T_world_sonar.size() < 2 || !(config.rate_hz > 0.0)) return samples;
    Rng rng(StreamKey(seed, kGyroStream));
    const double dt = 1.0 / config.rate_hz;
    const Eigen::Vector3d bias = config.bias_sigma_deg_s * kDegToRad *
                                 Eigen::Vector3d(rng.Gaussian(), rng.Gaussian(), rng.Gaussian());
    const double walk_sigma = config.bias_walk_deg_s_sqrt_s * kDegToRad * std::sqrt(dt);
    const double noise_sigma =
        config.noise_density_deg_s_sqrt_hz * kDegToRad * std::sqrt(config.rate_hz);
    Eigen::Vector3d walk = Eigen::Vector3d::Zero();
    const auto count = static_cast<long>((T_world_sonar.EndS() - T_world_sonar.StartS()) / dt);
    for (long k = 0; k < count; ++k) {
        const double t = T_world_sonar.StartS() + k * dt;
        const auto a = T_world_sonar.Interpolate(t);
        const auto b = T_world_sonar.Interpolate(t + dt);
        if (!a || !b) continue;
        const Eigen::AngleAxisd turn(a->linear().transpose() * b->linear());
        const Eigen::Vector3d rate = turn.angle() / dt * turn.axis();
        walk += walk_sigma * Eigen::Vector3d(rng.Gaussian(), rng.Gaussian(), rng.Gaussian());
        const Eigen::Vector3d noise =
            noise_sigma * Eigen::Vector3d(rng.Gaussian(), rng.Gaussian(), rng.Gaussian());
        samples.push_back({t + 0.5 * dt, rate + bias + walk + noise});
    }
    return samples;
}

}  // namespace sonarmap::sim
