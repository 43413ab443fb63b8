// The residuals of the pose graph (backend/pose_graph.hpp derives each), as Ceres functors.
// Internal to pose_graph.cpp.
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "backend/pose_graph.hpp"

namespace sonarmap::backend::internal {

// e_q = 2 vec(q_measured^-1 (q_a^-1 q_b)): the small-angle rotation by which the estimated
// relative rotation misses the measured one (radians), shared by every rotation residual.
template <typename T>
Eigen::Matrix<T, 3, 1> RotationMiss(const Eigen::Quaternion<T>& q_measured,
                                    const Eigen::Quaternion<T>& q_a,
                                    const Eigen::Quaternion<T>& q_b) {
    return T(2.0) * (q_measured.conjugate() * (q_a.conjugate() * q_b)).vec();
}

// The relative-pose residual of the header: r = U [e_p; e_q].
class RelativePoseError {
  public:
    RelativePoseError(const Eigen::Isometry3d& T_a_b, const Matrix6d& sqrt_information)
        : p_ab_(T_a_b.translation()),
          q_ab_(Eigen::Quaterniond(T_a_b.linear()).normalized()),
          sqrt_information_(sqrt_information) {}

    template <typename T>
    bool operator()(const T* p_a_ptr, const T* q_a_ptr, const T* p_b_ptr, const T* q_b_ptr,
                    T* residual_ptr) const {
        const Eigen::Map<const Eigen::Matrix<T, 3, 1>> p_a(p_a_ptr), p_b(p_b_ptr);
        const Eigen::Map<const Eigen::Quaternion<T>> q_a(q_a_ptr), q_b(q_b_ptr);
        const Eigen::Matrix<T, 3, 1> p_ab_estimated = q_a.conjugate() * (p_b - p_a);
        Eigen::Map<Eigen::Matrix<T, 6, 1>> residual(residual_ptr);
        residual.template head<3>() = p_ab_estimated - p_ab_.template cast<T>();
        residual.template tail<3>() = RotationMiss<T>(q_ab_.template cast<T>(), q_a, q_b);
        residual.applyOnTheLeft(sqrt_information_.template cast<T>());
        return true;
    }

    static ceres::CostFunction* Create(const Eigen::Isometry3d& T_a_b, const Matrix6d& sqrt_info) {
        return new ceres::AutoDiffCostFunction<RelativePoseError, 6, 3, 4, 3, 4>(
            new RelativePoseError(T_a_b, sqrt_info));
    }

  private:
    Eigen::Vector3d p_ab_;
    Eigen::Quaterniond q_ab_;
    Matrix6d sqrt_information_;
};

// r = (z - z_measured) / sigma on a node's position.
class DepthError {
  public:
    DepthError(double z_m, double sigma_m) : z_m_(z_m), sigma_m_(sigma_m) {}
    template <typename T>
    bool operator()(const T* p, T* residual) const {
        residual[0] = (p[2] - T(z_m_)) / T(sigma_m_);
        return true;
    }

  private:
    double z_m_, sigma_m_;
};

// r = (R^T e_z - u) / sigma on a node's rotation.
class TiltError {
  public:
    TiltError(const Eigen::Vector3d& up, double sigma_rad) : up_(up), sigma_rad_(sigma_rad) {}
    template <typename T>
    bool operator()(const T* q_ptr, T* residual_ptr) const {
        const Eigen::Map<const Eigen::Quaternion<T>> q(q_ptr);
        const Eigen::Matrix<T, 3, 1> up_estimated =
            q.conjugate() * Eigen::Matrix<T, 3, 1>(T(0), T(0), T(1));
        Eigen::Map<Eigen::Matrix<T, 3, 1>> residual(residual_ptr);
        residual = (up_estimated - up_.template cast<T>()) / T(sigma_rad_);
        return true;
    }

  private:
    Eigen::Vector3d up_;
    double sigma_rad_;
};

// The rotation factor of the header: r = 2 vec(q_ab^-1 q_a^-1 q_b) / sigma.
class RotationError {
  public:
    RotationError(const Eigen::Quaterniond& q_ab, double sigma_rad)
        : q_ab_(q_ab), sigma_rad_(sigma_rad) {}

    template <typename T>
    bool operator()(const T* q_a_ptr, const T* q_b_ptr, T* residual_ptr) const {
        const Eigen::Map<const Eigen::Quaternion<T>> q_a(q_a_ptr), q_b(q_b_ptr);
        Eigen::Map<Eigen::Matrix<T, 3, 1>> residual(residual_ptr);
        residual = RotationMiss<T>(q_ab_.template cast<T>(), q_a, q_b) / T(sigma_rad_);
        return true;
    }

  private:
    Eigen::Quaterniond q_ab_;
    double sigma_rad_;
};

// The VIO rotation factor of the header: r = 2 vec((R_ab Exp(-beta dt u_b))^-1 q_a^-1 q_b) / sigma.
class VioRotationError {
  public:
    VioRotationError(const Eigen::Quaterniond& q_ab, double dt_s, double sigma_rad)
        : q_ab_(q_ab), dt_s_(dt_s), sigma_rad_(sigma_rad) {}

    template <typename T>
    bool operator()(const T* q_a_ptr, const T* q_b_ptr, const T* beta, T* residual_ptr) const {
        const Eigen::Map<const Eigen::Quaternion<T>> q_a(q_a_ptr), q_b(q_b_ptr);
        const Eigen::Matrix<T, 3, 1> up_b =
            q_b.conjugate() * Eigen::Matrix<T, 3, 1>(T(0), T(0), T(1));
        const T angle = -beta[0] * T(dt_s_);
        const Eigen::Quaternion<T> drift(Eigen::AngleAxis<T>(angle, up_b));
        const Eigen::Quaternion<T> measured = q_ab_.template cast<T>() * drift;
        Eigen::Map<Eigen::Matrix<T, 3, 1>> residual(residual_ptr);
        residual = RotationMiss<T>(measured, q_a, q_b) / T(sigma_rad_);
        return true;
    }

  private:
    Eigen::Quaterniond q_ab_;
    double dt_s_, sigma_rad_;
};

// r = beta / sigma: the prior on the VIO's heading drift rate.
class YawRateBiasPrior {
  public:
    explicit YawRateBiasPrior(double sigma) : sigma_(sigma) {}
    template <typename T>
    bool operator()(const T* beta, T* residual) const {
        residual[0] = beta[0] / T(sigma_);
        return true;
    }

  private:
    double sigma_;
};

}  // namespace sonarmap::backend::internal
