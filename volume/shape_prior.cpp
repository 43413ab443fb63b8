#include "volume/shape_prior.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <random>

namespace sonarmap::volume {
namespace {

constexpr double kMinNormalAngleRad = 10.0 * M_PI / 180.0;
const double kMinOutwardCos = std::cos(30.0 * M_PI / 180.0);

struct Sample {
    Eigen::Vector3d p;
    Eigen::Vector3d n;
    double area_m2;
};

constexpr double kMaxViewAngleCos = 0.2588;  // cos 75 deg

bool FacesAViewpoint(const Eigen::Vector3d& p, const Eigen::Vector3d& n,
                     const std::vector<Eigen::Vector3d>& viewpoints, double range_m) {
    for (const Eigen::Vector3d& o : viewpoints) {
        const Eigen::Vector3d to = o - p;
        const double distance = to.norm();
        if (distance <= range_m && n.dot(to) >= kMaxViewAngleCos * distance) return true;
    }
    return false;
}

// Every k-th triangle's centroid and unit normal, its area times k; only faces that face one of
// the viewpoints.
std::vector<Sample> SampleMesh(const TriangleMesh& mesh, int max_samples,
                               const std::vector<Eigen::Vector3d>& viewpoints, double range_m) {
    const size_t count = mesh.triangles.size();
    const size_t stride = std::max<size_t>(1, (count + max_samples - 1) / std::max(1, max_samples));
    std::vector<Sample> samples;
    samples.reserve(count / stride + 1);
    for (size_t i = 0; i < count; i += stride) {
        const Eigen::Vector3i& t = mesh.triangles[i];
        const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
        const Eigen::Vector3d b = mesh.vertices[t[1]].cast<double>();
        const Eigen::Vector3d c = mesh.vertices[t[2]].cast<double>();
        const Eigen::Vector3d cross = (b - a).cross(c - a);
        const double norm = cross.norm();
        if (!(norm > 0.0) || !std::isfinite(norm)) continue;
        const Eigen::Vector3d p = (a + b + c) / 3.0, n = cross / norm;
        if (!FacesAViewpoint(p, n, viewpoints, range_m)) continue;
        samples.push_back({p, n, 0.5 * norm * stride});
    }
    return samples;
}

// Signed distance of sample s from the cylinder's surface, when its normal faces away from the
// axis; otherwise none (returns false).
bool Residual(const Cylinder& c, const Sample& s, double* residual_m) {
    const Eigen::Vector3d v = s.p - c.point;
    const Eigen::Vector3d radial = v - v.dot(c.axis) * c.axis;
    const double d = radial.norm();
    if (!(d > 0.0)) return false;
    if (s.n.dot(radial) < kMinOutwardCos * d) return false;
    *residual_m = d - c.radius_m;
    return true;
}

bool IsInlier(const Cylinder& c, const Sample& s, double tolerance_m) {
    double r = 0.0;
    return Residual(c, s, &r) && std::abs(r) <= tolerance_m;
}

// The cylinder through two oriented samples, if they define one (see the header).
bool FromPair(const Sample& s1, const Sample& s2, double tolerance_m, Cylinder* out) {
    const Eigen::Vector3d cross = s1.n.cross(s2.n);
    const double sin_angle = cross.norm();
    if (sin_angle < std::sin(kMinNormalAngleRad)) return false;
    const Eigen::Vector3d a = cross / sin_angle;
    // In the plane normal to a: p1 - t n1 = p2 - u n2 (n1, n2 lie in it already).
    Eigen::Matrix<double, 3, 2> A;
    A.col(0) = -s1.n;
    A.col(1) = s2.n;
    const Eigen::Vector3d dp = s2.p - s1.p;
    const Eigen::Vector3d b = dp - dp.dot(a) * a;
    const Eigen::Vector2d tu = A.colPivHouseholderQr().solve(b);
    const double t = tu[0], u = tu[1];
    if (!(t > 0.0) || !(u > 0.0) || std::abs(t - u) > tolerance_m) return false;
    out->axis = a;
    out->point = s1.p - t * s1.n;
    out->radius_m = 0.5 * (t + u);
    return true;
}

// Refines `c` on its inliers (axis from the normals, circle by Kasa's fit); false when too few.
bool Refine(const std::vector<Sample>& samples, const std::vector<int>& inliers, Cylinder* c) {
    if (inliers.size() < 6) return false;
    Eigen::Matrix3d normals = Eigen::Matrix3d::Zero();
    for (int i : inliers) normals += samples[i].n * samples[i].n.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(normals);
    Eigen::Vector3d a = eig.eigenvectors().col(0);
    if (a.dot(c->axis) < 0.0) a = -a;
    const Eigen::Vector3d u = a.unitOrthogonal(), w = a.cross(u);
    // Kasa: x^2 + y^2 + D x + E y + F = 0 in least squares.
    Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    const Eigen::Vector3d origin = c->point;
    for (int i : inliers) {
        const Eigen::Vector3d q = samples[i].p - origin;
        const Eigen::Vector3d row(q.dot(u), q.dot(w), 1.0);
        const double target = -(row[0] * row[0] + row[1] * row[1]);
        M += row * row.transpose();
        rhs += row * target;
    }
    const Eigen::Vector3d def = M.ldlt().solve(rhs);
    const double cx = -0.5 * def[0], cy = -0.5 * def[1];
    const double r2 = cx * cx + cy * cy - def[2];
    if (!(r2 > 0.0) || !def.allFinite()) return false;
    c->axis = a;
    c->point = origin + cx * u + cy * w;
    c->radius_m = std::sqrt(r2);
    return true;
}

std::vector<int> Inliers(const std::vector<Sample>& samples, const std::vector<char>& used,
                         const Cylinder& c, double tolerance_m) {
    std::vector<int> inliers;
    for (size_t i = 0; i < samples.size(); ++i) {
        if (!used[i] && IsInlier(c, samples[i], tolerance_m))
            inliers.push_back(static_cast<int>(i));
    }
    return inliers;
}

// Extent, area, rms and arc of `c` over its inliers.
void Describe(const std::vector<Sample>& samples, const std::vector<int>& inliers, Cylinder* c) {
    const Eigen::Vector3d u = c->axis.unitOrthogonal(), w = c->axis.cross(u);
    std::array<double, 36> bins{};
    double s_min = INFINITY, s_max = -INFINITY, area = 0.0, sq = 0.0;
    for (int i : inliers) {
        const Sample& s = samples[i];
        const Eigen::Vector3d v = s.p - c->point;
        const double along = v.dot(c->axis);
        s_min = std::min(s_min, along);
        s_max = std::max(s_max, along);
        double r = 0.0;
        Residual(*c, s, &r);
        sq += s.area_m2 * r * r;
        area += s.area_m2;
        const double angle = std::atan2(v.dot(w), v.dot(u)) + M_PI;  // 0 .. 2 pi
        bins[std::min<size_t>(35, static_cast<size_t>(angle / (2.0 * M_PI) * 36.0))] += s.area_m2;
    }
    c->s_min_m = s_min, c->s_max_m = s_max, c->area_m2 = area;
    c->rms_m = area > 0.0 ? std::sqrt(sq / area) : 0.0;
    // A bin counts when it holds at least 1 % of the area (a stray triangle does not).
    int covered = 0;
    for (double b : bins) covered += b >= 0.01 * area ? 1 : 0;
    c->arc_deg = 10.0 * covered;
}

// Whether p lies inside `c` (more than band + 3 rms within its surface, band within its ends)
// and the ray from o (outside) reaches it through the cylinder's side: its first crossing of
// the surface r = radius lies within the extent. A ray that enters through an end (a door, a
// pipe's mouth: the fit has no caps) does not count.
bool InsideThroughTheSide(const Cylinder& c, const Eigen::Vector3d& o, const Eigen::Vector3d& p,
                          double band_m) {
    const Eigen::Vector3d v = p - c.point;
    const double along = v.dot(c.axis);
    if (!(along > c.s_min_m + band_m && along < c.s_max_m - band_m) ||
        !((v - along * c.axis).norm() < c.radius_m - band_m - 3.0 * c.rms_m)) {
        return false;
    }
    // |w0 + t w1| = radius, w the components normal to the axis, for t in [0, 1] along o -> p.
    const Eigen::Vector3d q = o - c.point, d = p - o;
    const Eigen::Vector3d w0 = q - q.dot(c.axis) * c.axis, w1 = d - d.dot(c.axis) * c.axis;
    const double a = w1.squaredNorm(), b = 2.0 * w0.dot(w1);
    const double k = w0.squaredNorm() - c.radius_m * c.radius_m;
    if (k <= 0.0 || !(a > 0.0)) return false;  // o within the radius: it came in by an end
    const double disc = b * b - 4.0 * a * k;
    if (disc < 0.0) return false;
    const double t = (-b - std::sqrt(disc)) / (2.0 * a);
    const double s_entry = (q + t * d).dot(c.axis);
    return t >= 0.0 && t <= 1.0 && s_entry >= c.s_min_m && s_entry <= c.s_max_m;
}

}  // namespace

bool Cylinder::Contains(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d v = p - point;
    const double along = v.dot(axis);
    return along >= s_min_m && along <= s_max_m && (v - along * axis).norm() <= radius_m;
}

std::vector<Cylinder> FitCylinders(const TriangleMesh& mesh,
                                   const std::vector<Eigen::Vector3d>& viewpoints, double range_m,
                                   const CylinderFitConfig& config) {
    std::vector<Cylinder> found;
    const std::vector<Sample> samples = SampleMesh(mesh, config.max_samples, viewpoints, range_m);
    if (samples.size() < 2) return found;
    std::vector<char> used(samples.size(), 0);
    std::mt19937 rng(20261225u);
    std::uniform_int_distribution<size_t> pick(0, samples.size() - 1);
    const double tol = config.tolerance_m;
    for (int k = 0; k < config.max_cylinders; ++k) {
        Cylinder best;
        double best_area = 0.0;
        for (int it = 0; it < config.iterations; ++it) {
            const size_t i = pick(rng), j = pick(rng);
            if (i == j || used[i] || used[j]) continue;
            if ((samples[i].p - samples[j].p).norm() > 2.0 * config.radius_max_m) continue;
            Cylinder c;
            if (!FromPair(samples[i], samples[j], tol, &c)) continue;
            if (c.radius_m < config.radius_min_m || c.radius_m > config.radius_max_m) continue;
            double area = 0.0;
            for (size_t s = 0; s < samples.size(); s += 4) {  // score on a quarter
                if (!used[s] && IsInlier(c, samples[s], tol)) area += samples[s].area_m2;
            }
            if (area > best_area) best_area = area, best = c;
        }
        if (!(4.0 * best_area >= config.min_area_m2)) break;
        std::vector<int> inliers = Inliers(samples, used, best, tol);
        for (int pass = 0; pass < 2; ++pass) {
            if (!Refine(samples, inliers, &best)) break;
            inliers = Inliers(samples, used, best, tol);
        }
        Describe(samples, inliers, &best);
        for (int i : inliers) used[i] = 1;
        if (best.area_m2 >= config.min_area_m2 && best.arc_deg >= config.min_arc_deg &&
            best.s_max_m - best.s_min_m >= config.min_length_m &&
            best.radius_m >= config.radius_min_m && best.radius_m <= config.radius_max_m &&
            best.rms_m <= config.max_rms_m) {
            found.push_back(best);
        }
    }
    return found;
}

TriangleMesh CylinderTube(const Cylinder& c, int segments) {
    TriangleMesh tube;
    const Eigen::Vector3d u = c.axis.unitOrthogonal(), w = c.axis.cross(u);
    segments = std::max(3, segments);
    for (double s : {c.s_min_m, c.s_max_m}) {
        for (int k = 0; k < segments; ++k) {
            const double angle = 2.0 * M_PI * k / segments;
            const Eigen::Vector3d radial = std::cos(angle) * u + std::sin(angle) * w;
            tube.vertices.push_back((c.point + s * c.axis + c.radius_m * radial).cast<float>());
            tube.vertex_normals.push_back(radial.cast<float>());
        }
    }
    for (int k = 0; k < segments; ++k) {
        const int a = k, b = (k + 1) % segments, a2 = a + segments, b2 = b + segments;
        tube.triangles.emplace_back(a, b, b2);
        tube.triangles.emplace_back(a, b2, a2);
    }
    return tube;
}

std::vector<Cylinder> MergeCylinders(std::vector<Cylinder> known,
                                     const std::vector<Cylinder>& fitted, double tolerance_m) {
    const double min_cos = std::cos(5.0 * M_PI / 180.0);
    for (const Cylinder& f : fitted) {
        bool merged = false;
        for (Cylinder& k : known) {
            const double cos_axes = std::abs(k.axis.dot(f.axis));
            const Eigen::Vector3d v = f.point - k.point;
            const double apart = (v - v.dot(k.axis) * k.axis).norm();
            if (cos_axes < min_cos || apart > 2.0 * tolerance_m ||
                std::abs(k.radius_m - f.radius_m) > tolerance_m) {
                continue;
            }
            // Both extents, on the axis of the better supported of the two.
            const Cylinder& better = f.area_m2 > k.area_m2 ? f : k;
            double lo = INFINITY, hi = -INFINITY;
            for (const Cylinder* c : std::array<const Cylinder*, 2>{&k, &f}) {
                for (double s : {c->s_min_m, c->s_max_m}) {
                    const double along = (c->point + s * c->axis - better.point).dot(better.axis);
                    lo = std::min(lo, along), hi = std::max(hi, along);
                }
            }
            k = better;
            k.s_min_m = lo, k.s_max_m = hi;
            merged = true;
            break;
        }
        if (!merged) known.push_back(f);
    }
    // A cylinder inside another is dropped: seen from outside, the outer one hides it (on the
    // container these were the curved ghost sheet inside the steel, 0.3-0.7 m).
    std::vector<Cylinder> kept;
    for (const Cylinder& c : known) {
        const Eigen::Vector3d middle = c.point + 0.5 * (c.s_min_m + c.s_max_m) * c.axis;
        bool nested = false;
        for (const Cylinder& outer : known) {
            nested =
                nested || (&outer != &c && outer.radius_m > c.radius_m && outer.Contains(middle));
        }
        if (!nested) kept.push_back(c);
    }
    return kept;
}

int RejectEchoesInside(const SensorModel& sensor, const Eigen::Isometry3d& T_world_sonar,
                       const std::vector<Cylinder>& cylinders, double band_m,
                       std::vector<float>* range_m) {
    const Eigen::Vector3d o = T_world_sonar.translation();
    std::vector<const Cylinder*> seen_from_outside;
    for (const Cylinder& c : cylinders) {
        // Only those within reach: the nearest point of the axis segment, less the radius.
        const double along = std::clamp((o - c.point).dot(c.axis), c.s_min_m, c.s_max_m);
        const double reach = (o - c.point - along * c.axis).norm() - c.radius_m;
        if (reach <= sensor.range_max_m && !c.Contains(o)) seen_from_outside.push_back(&c);
    }
    if (seen_from_outside.empty()) return 0;
    int rejected = 0;
    for (int py = 0; py < sensor.height; ++py) {
        for (int px = 0; px < sensor.width; ++px) {
            float& r = (*range_m)[static_cast<size_t>(py * sensor.width + px)];
            if (!(r > 0.0f)) continue;
            const Eigen::Vector3d p = o + T_world_sonar.linear() * (r * sensor.Direction(px, py));
            for (const Cylinder* c : seen_from_outside) {
                if (InsideThroughTheSide(*c, o, p, band_m)) {
                    r = -r;
                    ++rejected;
                    break;
                }
            }
        }
    }
    return rejected;
}

}  // namespace sonarmap::volume
