#include "sim/motion.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "sim/random.hpp"

namespace sonarmap::sim {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

double WrapPi(double a) { return std::remainder(a, 2.0 * M_PI); }
double Smoothstep(double u) { return u * u * (3.0 - 2.0 * u); }

// Barry-Goldman evaluation of the centripetal Catmull-Rom segment p1 -> p2 at u in [0, 1]:
// knots t_{i+1} = t_i + |p_{i+1} - p_i|^(1/2), then three levels of linear blends.
Eigen::Vector3d CatmullRom(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                           const Eigen::Vector3d& p2, const Eigen::Vector3d& p3, double u) {
    const double t0 = 0.0;
    const double t1 = t0 + std::sqrt(std::max((p1 - p0).norm(), 1e-9));
    const double t2 = t1 + std::sqrt(std::max((p2 - p1).norm(), 1e-9));
    const double t3 = t2 + std::sqrt(std::max((p3 - p2).norm(), 1e-9));
    const double t = t1 + u * (t2 - t1);
    const Eigen::Vector3d a1 = ((t1 - t) * p0 + (t - t0) * p1) / (t1 - t0);
    const Eigen::Vector3d a2 = ((t2 - t) * p1 + (t - t1) * p2) / (t2 - t1);
    const Eigen::Vector3d a3 = ((t3 - t) * p2 + (t - t2) * p3) / (t3 - t2);
    const Eigen::Vector3d b1 = ((t2 - t) * a1 + (t - t0) * a2) / (t2 - t0);
    const Eigen::Vector3d b2 = ((t3 - t) * a2 + (t - t1) * a3) / (t3 - t1);
    return ((t2 - t) * b1 + (t - t1) * b2) / (t2 - t1);
}

// A dense path with cumulative arc length, evaluated by arc length.
class Track {
  public:
    explicit Track(std::vector<Eigen::Vector3d> points) : points_(std::move(points)) {
        cumulative_.assign(points_.size(), 0.0);
        for (size_t i = 1; i < points_.size(); ++i) {
            cumulative_[i] = cumulative_[i - 1] + (points_[i] - points_[i - 1]).norm();
        }
    }
    double length() const { return cumulative_.back(); }
    Eigen::Vector3d At(double s) const {
        s = std::clamp(s, 0.0, length());
        const size_t i = std::min<size_t>(
            std::upper_bound(cumulative_.begin(), cumulative_.end(), s) - cumulative_.begin(),
            points_.size() - 1);
        if (i == 0) return points_.front();
        const double span = cumulative_[i] - cumulative_[i - 1];
        const double f = span > 0.0 ? (s - cumulative_[i - 1]) / span : 0.0;
        return points_[i - 1] + f * (points_[i] - points_[i - 1]);
    }
    // Central difference over +-0.25 m: smooth enough to steer by.
    Eigen::Vector3d Tangent(double s) const {
        const double h = std::min(0.25, 0.5 * length());
        const double a = std::max(0.0, s - h), b = std::min(length(), s + h);
        const Eigen::Vector3d d = At(b) - At(a);
        return d.norm() > 1e-9 ? Eigen::Vector3d(d.normalized()) : Eigen::Vector3d::UnitX();
    }

  private:
    std::vector<Eigen::Vector3d> points_;
    std::vector<double> cumulative_;
};

// Yaw and pitch (nose down > 0) of the direction the vehicle faces at s of a leg.
struct Heading {
    double yaw = 0.0, pitch = 0.0;
};
Heading FacingAt(const Track& track, const Leg& leg, double s, double previous_yaw,
                 double max_pitch) {
    Eigen::Vector3d f = track.Tangent(s);
    if (leg.reverse) f = -f;
    const double horizontal = std::hypot(f.x(), f.y());
    Heading h;
    // Near-vertical travel keeps the previous yaw; unwrap against it so yaw never jumps 2 pi.
    const double raw = horizontal > 1e-3
                           ? std::atan2(f.y(), f.x()) + leg.heading_offset_deg * kDegToRad
                           : previous_yaw;
    h.yaw = previous_yaw + WrapPi(raw - previous_yaw);
    h.pitch = std::clamp(-std::atan2(f.z(), horizontal), -max_pitch, max_pitch);
    return h;
}

// Sum of three sinusoids with weights 0.5, 0.3, 0.2 (peak <= amplitude).
struct Wobble {
    double frequency_hz[3], phase[3];
    double amplitude;
    Wobble(Rng* rng, double amplitude_rad) : amplitude(amplitude_rad) {
        for (int k = 0; k < 3; ++k) {
            frequency_hz[k] = rng->Uniform(0.05, 0.3);
            phase[k] = rng->Uniform(0.0, 2.0 * M_PI);
        }
    }
    double operator()(double t) const {
        const double w[3] = {0.5, 0.3, 0.2};
        double sum = 0.0;
        for (int k = 0; k < 3; ++k)
            sum += w[k] * std::sin(2.0 * M_PI * frequency_hz[k] * t + phase[k]);
        return amplitude * sum;
    }
};

}  // namespace

bool MotionOptions::IsValid(std::string* why) const {
    const auto fail = [why](const char* text) {
        if (why != nullptr) *why = text;
        return false;
    };
    if (!(speed_min_mps > 0.0 && speed_max_mps >= speed_min_mps)) {
        return fail("speeds must satisfy 0 < speed_min_mps <= speed_max_mps");
    }
    if (!(accel_mps2 > 0.0)) return fail("accel_mps2 must be > 0");
    if (!(sample_hz > 0.0)) return fail("sample_hz must be > 0");
    if (!(max_turn_rate_deg_s > 0.0)) return fail("max_turn_rate_deg_s must be > 0");
    if (!(max_pitch_deg >= 0.0 && max_pitch_deg < 90.0))
        return fail("max_pitch_deg not in [0, 90)");
    if (!(yaw_time_constant_s >= 0.0 && pitch_time_constant_s >= 0.0)) {
        return fail("time constants must be >= 0");
    }
    return true;
}

Eigen::Matrix3d RotationWorldSonar(double yaw, double pitch, double roll, double tilt) {
    const Eigen::Matrix3d flu_to_sonar = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
    return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
            Eigen::AngleAxisd(pitch + tilt, Eigen::Vector3d::UnitY()) *
            Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
               .toRotationMatrix() *
           flu_to_sonar;
}

std::vector<Eigen::Vector3d> SmoothPath(const std::vector<Eigen::Vector3d>& waypoints,
                                        double step_m) {
    std::vector<Eigen::Vector3d> p;
    for (const Eigen::Vector3d& w : waypoints) {
        if (p.empty() || (w - p.back()).norm() > 1e-6) p.push_back(w);
    }
    if (p.size() < 2) return p;
    // Phantom end points continue the first and last segments straight.
    p.insert(p.begin(), 2.0 * p[0] - p[1]);
    p.push_back(2.0 * p[p.size() - 1] - p[p.size() - 2]);
    std::vector<Eigen::Vector3d> out{p[1]};
    for (size_t i = 1; i + 2 < p.size(); ++i) {
        const int n = std::max(1, static_cast<int>(std::ceil((p[i + 1] - p[i]).norm() / step_m)));
        for (int k = 1; k <= n; ++k)
            out.push_back(CatmullRom(p[i - 1], p[i], p[i + 1], p[i + 2], double(k) / n));
    }
    return out;
}

double PolylineLengthM(const std::vector<Eigen::Vector3d>& points) {
    double length = 0.0;
    for (size_t i = 1; i < points.size(); ++i) length += (points[i] - points[i - 1]).norm();
    return length;
}

double LegsLengthM(const std::vector<Leg>& legs) {
    double length = 0.0;
    for (const Leg& leg : legs) length += PolylineLengthM(SmoothPath(leg.waypoints));
    return length;
}

std::vector<Eigen::Vector3d> TruncatePolyline(const std::vector<Eigen::Vector3d>& points,
                                              double length_m) {
    std::vector<Eigen::Vector3d> out;
    double length = 0.0;
    for (size_t i = 0; i < points.size(); ++i) {
        if (i > 0) {
            const double step = (points[i] - points[i - 1]).norm();
            if (length + step >= length_m) {
                const double f = step > 0.0 ? (length_m - length) / step : 0.0;
                out.push_back(points[i - 1] + f * (points[i] - points[i - 1]));
                return out;
            }
            length += step;
        }
        out.push_back(points[i]);
    }
    return out;
}

Result<Trajectory> GenerateMotion(const std::vector<Leg>& legs, const MotionOptions& options,
                                  std::uint64_t seed, double duration_s_limit) {
    std::string why;
    if (!options.IsValid(&why)) return InvalidArgument("motion options: " + why);
    if (legs.empty()) return InvalidArgument("motion: no legs");
    std::vector<Track> tracks;
    for (size_t i = 0; i < legs.size(); ++i) {
        std::vector<Eigen::Vector3d> path = SmoothPath(legs[i].waypoints);
        if (path.size() < 2) {
            return InvalidArgument("motion: leg " + std::to_string(i) +
                                   " needs at least 2 distinct waypoints");
        }
        if (i > 0 && (legs[i].waypoints.front() - legs[i - 1].waypoints.back()).norm() > 1e-3) {
            std::ostringstream text;
            text << "motion: leg " << i << " starts "
                 << (legs[i].waypoints.front() - legs[i - 1].waypoints.back()).norm()
                 << " m from where leg " << i - 1 << " ends";
            return InvalidArgument(text.str());
        }
        tracks.emplace_back(std::move(path));
    }

    Rng rng(StreamKey(seed, 0x6d6f74696f6eull));  // "motion"
    const double speed_phase[2] = {rng.Uniform(0.0, 2.0 * M_PI), rng.Uniform(0.0, 2.0 * M_PI)};
    const Wobble wobble_yaw(&rng, options.wobble_yaw_deg * kDegToRad);
    const Wobble wobble_pitch(&rng, options.wobble_pitch_deg * kDegToRad);
    const Wobble wobble_roll(&rng, options.wobble_roll_deg * kDegToRad);
    const double mid = 0.5 * (options.speed_min_mps + options.speed_max_mps);
    const double half = 0.5 * (options.speed_max_mps - options.speed_min_mps);
    const auto cruise = [&](double s_route) {
        return mid + half * (0.6 * std::sin(2.0 * M_PI * s_route / 37.0 + speed_phase[0]) +
                             0.4 * std::sin(2.0 * M_PI * s_route / 83.0 + speed_phase[1]));
    };
    const double dt = 1.0 / options.sample_hz;
    const double max_pitch = options.max_pitch_deg * kDegToRad;
    const double a = options.accel_mps2;

    // Raw samples: position and path heading (unwrapped), before low-pass and wobble.
    std::vector<Eigen::Vector3d> positions;
    std::vector<Heading> headings;
    const auto emit = [&](const Eigen::Vector3d& p, const Heading& h) {
        positions.push_back(p);
        headings.push_back(h);
    };
    emit(tracks[0].At(0.0), FacingAt(tracks[0], legs[0], 0.0, 0.0, max_pitch));
    double s_route = 0.0;
    for (size_t i = 0; i < legs.size(); ++i) {
        const Track& track = tracks[i];
        const double length = track.length();
        double s = 0.0, v = 0.0;
        while (s < length) {
            const double brake = std::sqrt(2.0 * a * (length - s));
            v = std::min({v + a * dt, cruise(s_route + s), brake});
            s += v * dt;
            if (length - s < 1e-4) s = length;
            emit(track.At(s), FacingAt(track, legs[i], s, headings.back().yaw, max_pitch));
        }
        s_route += length;
        // Stop: turn on the spot from the arriving to the departing heading.
        const Heading arrive = headings.back();
        const Heading depart =
            i + 1 < legs.size() ? FacingAt(tracks[i + 1], legs[i + 1], 0.0, arrive.yaw, max_pitch)
                                : arrive;
        const double turn_s =
            1.5 * std::abs(depart.yaw - arrive.yaw) / (options.max_turn_rate_deg_s * kDegToRad);
        const int steps = static_cast<int>(std::ceil(std::max(legs[i].stop_s_after, turn_s) / dt));
        for (int k = 1; k <= steps; ++k) {
            const double u = Smoothstep(double(k) / steps);
            emit(positions.back(), {arrive.yaw + u * (depart.yaw - arrive.yaw),
                                    arrive.pitch + u * (depart.pitch - arrive.pitch)});
        }
    }

    // First-order low-pass y_f += alpha (y - y_f), alpha = dt / (tau + dt), then wobble.
    const double alpha_yaw = dt / (options.yaw_time_constant_s + dt);
    const double alpha_pitch = dt / (options.pitch_time_constant_s + dt);
    const double tilt = options.tilt_deg * kDegToRad;
    Heading filtered = headings.front();
    Trajectory trajectory;
    for (size_t n = 0; n < positions.size(); ++n) {
        const double t = n * dt;
        if (duration_s_limit > 0.0 && t > duration_s_limit + 1e-9) break;
        filtered.yaw += alpha_yaw * (headings[n].yaw - filtered.yaw);
        filtered.pitch += alpha_pitch * (headings[n].pitch - filtered.pitch);
        Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
        pose.linear() = RotationWorldSonar(filtered.yaw + wobble_yaw(t),
                                           filtered.pitch + wobble_pitch(t), wobble_roll(t), tilt);
        pose.translation() = positions[n];
        SONARMAP_RETURN_IF_ERROR(trajectory.Append(t, pose));
    }
    return trajectory;
}

}  // namespace sonarmap::sim
