// Point-to-plane registration against a surfel map, for loop verification.
//
// Point-to-point ICP (the odometry's) converges slowly along a tunnel, where sliding along the
// axis barely changes point distances; loop verification starts from a drifted estimate and
// must land in the true minimum. So each voxel of the submap gets a normal n (the smallest
// eigenvector of its points' covariance), and the source is aligned point-to-plane against
// the nearest submap point c (not the voxel centroid: a curved tunnel wall would bias the
// planes, and in a weakly constrained direction a small bias is a large slide), Gauss-Newton
// on SE(3) with a left perturbation T <- Exp(dx) T:
//   r_i = n_i . (T p_i - c_i),      J_i = n_i^T [ I_3 , -[T p_i]_x ]                    (1)
//   (sum w_i J_i^T J_i) dx = -sum w_i J_i^T r_i,   w_i Geman-McClure with scale kappa     (2)
// The Hessian H = sum w_i J_i^T J_i also tells how well the geometry constrains the pose: its
// smallest eigenvalue over the largest (translation block) near zero means a featureless tunnel
// section that could slide along its axis — such a match is not trusted.
// Speed (a loop candidate is a few hundred thousand nearest-point queries): the sums of Eq. (2)
// run in a TBB deterministic reduction over the source, the 27-voxel search skips neighbours
// farther than the best point so far, and each source point remembers its answer between
// iterations (SurfelMap::NearestMemo). The answers are those of visiting all 27 voxels.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <utility>
#include <vector>

namespace sonarmap::backend {

class SurfelMap {
  public:
    // Builds surfels on a voxel grid of `voxel_m` from `points` thinned to one a
    // `sample_m` cell; voxels with fewer than `min_points` points, or not planar, hold none.
    SurfelMap(const std::vector<Eigen::Vector3d>& points, double voxel_m, double sample_m = 0.05,
              int min_points = 6);
    // The same with the sensor position that saw each point: every normal is then oriented
    // towards the side its points were seen from (oriented()), and each surfel knows how
    // squarely it was seen (the mean cosine of its points' incidence). One viewpoint a point
    // is the caller's duty (asserted); a release build given another count builds the
    // unoriented map, and oriented() says so.
    SurfelMap(const std::vector<Eigen::Vector3d>& points,
              const std::vector<Eigen::Vector3d>& viewpoints, double voxel_m,
              double sample_m = 0.05, int min_points = 6);

    // A search's answer kept for the next query of the same source point, as
    // frontend::VoxelHashMap::NearestMemo: while the query stays in the same voxel (the same
    // 27 are searched) and within `margin` = (second nearest - nearest) / 2 of `from`, the
    // nearest point cannot have changed. The answer is a fresh search's.
    struct NearestMemo {
        int surfel = -1;  // -1: search
        int point = 0;
        std::uint64_t voxel = 0;
        Eigen::Vector3d from = Eigen::Vector3d::Zero();
        double margin = 0.0;
    };

    size_t size() const { return surfels_.size(); }
    bool oriented() const { return oriented_; }
    // The surfel of p's own voxel: its normal and (optional) the mean cosine of its points'
    // incidence (1 when not oriented); false when that voxel holds none.
    bool SurfaceAt(const Eigen::Vector3d& p, Eigen::Vector3d* normal,
                   double* view_cos = nullptr) const;
    // The most slots a lookup of a held voxel visits (1: at its hash's slot): the index's health.
    size_t LongestProbe() const;
    double voxel_m() const { return voxel_m_; }
    // The submap point nearest `p` among the 27 voxels around it, with its voxel's normal (and
    // incidence cosine, optional); `memo` (optional) is used and updated.
    bool Nearest(const Eigen::Vector3d& p, Eigen::Vector3d* point, Eigen::Vector3d* normal,
                 double* distance_m, NearestMemo* memo = nullptr, double* view_cos = nullptr) const;

  private:
    struct Surfel {
        Eigen::Vector3d normal;
        std::vector<Eigen::Vector3d> points;
        double view_cos = 1.0;  // mean cos(incidence) of the points from their sensors
    };
    struct Slot {
        std::uint64_t key = 0;
        int surfel = -1;  // -1: free
    };
    int Find(std::uint64_t key) const;  // the surfel of voxel `key`, or -1
    void Build(const std::vector<Eigen::Vector3d>& points,
               const std::vector<Eigen::Vector3d>* viewpoints, double sample_m, int min_points);

    double voxel_m_;
    bool oriented_ = false;
    std::vector<Surfel> surfels_;
    std::vector<Slot> table_;  // voxel key -> surfel, open addressing (linear probing)
};

struct SurfelIcpResult {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    int iterations = 0;
    int correspondences = 0;
    bool converged = false;
    double rms_m = 0.0;             // point-to-plane RMS of the inliers
    double constraint_ratio = 0.0;  // smallest / largest eigenvalue of H's translation block
    // H of Eq. (2) at the last iteration, in the left-perturbation coordinates dx = (rho, phi)
    // of the target frame (the weights are the Geman-McClure ones, unitless).
    Eigen::Matrix<double, 6, 6> hessian = Eigen::Matrix<double, 6, 6>::Zero();
};

// Where the world's up is in the map's (target) and the source's frame, when both are known
// from an inertial sensor: the match then keeps R^T up_target = up_source, as the odometry's
// gravity residual does (frontend/registration.hpp, Eq. 3b, with e_z -> up_target):
//   r_g = R^T u_t - u_s,    J_g = [ 0_3 , R^T [u_t]_x ]                                  (3)
// summed into Eq. (2) with `weight` (1 / rad^2). Roll about a tunnel's axis is what the
// geometry fixes worst; with this the loop's tilt is the inertial sensor's.
struct GravityConstraint {
    Eigen::Vector3d up_target = Eigen::Vector3d::UnitZ();
    Eigen::Vector3d up_source = Eigen::Vector3d::UnitZ();
    double weight = 0.0;
};

// Surface-consistent pairs (backend/loop_closure.hpp, refine_surfaces), for an oriented map and
// source points with their own surfels (normal oriented towards the sensor, incidence cosine;
// a zero normal: the point lies in no planar voxel). A pair is kept only when
//   n_map . R n_source >= min_normal_cos          (the same side of the same surface)
//   view_cos_map, view_cos_source >= min_view_cos  (both seen squarely enough)
// and a source point without a surfel is not matched (the map holds none in such voxels
// either). Two biases of nearest points that do not cancel between views from different sides,
// both measured on the simulated pier (docs/benchmarks.md, "Session 22"):
// - the far face of a thin object: passes in opposite directions see opposite halves of each
//   piling (radius 0.15-0.2 m), and nearest points pair a near half with a far one. With the
//   ranges replaced by the truth and the match started at the true pose, loop matches landed
//   0.12-0.22 m off along the lane; with this gate 0.04-0.10 m. The gate does not find the
//   lane position either, though: from 0.3 m off it ends 0.22 m off ("Session 26"). What it
//   removes is the false certainty, not the offset.
// - grazing echoes read short: the sensor reports the strongest return of a footprint that
//   spans up to metres of range on a surface met at a grazing angle, and the nearer part wins.
//   On the pier's sand (axis truth against the reported range): -0.03 m at 60-70 deg,
//   -0.09 m at 70-80 deg, -0.19 m beyond. Heading up and down its 9 deg slope the two passes'
//   seabeds then sit at different heights, and the match trades height for distance along the
//   slope.
struct SurfaceGate {
    const std::vector<Eigen::Vector3d>* source_normals = nullptr;  // one per source point
    const std::vector<double>* source_view_cos = nullptr;          // one per source point
    double min_normal_cos = 0.5;
    double min_view_cos = 0.0;
};

// AlignPointToPlane's default degeneracy threshold (see there).
constexpr double kDefaultDegenerateRatio = 0.003;

// Aligns `source` to `map` from `T_initial`; correspondences farther than max_distance_m from
// a surfel centroid are ignored. `gravity` (weight 0: none) adds Eq. (3); the Hessian reported
// stays that of the points alone. `surfaces` (both vectors given, the map oriented) keeps only
// surface-consistent pairs (SurfaceGate). Each step moves only along the directions whose
// eigenvalue of the lever-scaled H exceeds `degenerate_ratio` of the largest (Zhang, Kaess and
// Singh 2016); along the others the estimate stands.
SurfelIcpResult AlignPointToPlane(const std::vector<Eigen::Vector3d>& source, const SurfelMap& map,
                                  const Eigen::Isometry3d& T_initial, double max_distance_m,
                                  int max_iterations, const GravityConstraint& gravity = {},
                                  const SurfaceGate& surfaces = {},
                                  double degenerate_ratio = kDefaultDegenerateRatio);

}  // namespace sonarmap::backend
