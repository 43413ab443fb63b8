#include "sim/sonar_simulator.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cassert>
#include <cmath>

#include "sim/random.hpp"

namespace sonarmap::sim {
namespace {

constexpr double kDegToRad = M_PI / 180.0;
constexpr float kSurfaceOffsetM = 1e-3f;  // mirrored rays start this far off the mirror

}  // namespace

SonarSimulator::SonarSimulator(const SensorModel& sensor, const Raycaster& raycaster,
                               std::vector<Material> materials, const SonarSimConfig& config)
    : sensor_(sensor),
      raycaster_(raycaster),
      materials_(std::move(materials)),
      config_(config),
      threshold_power_(static_cast<float>(std::pow(10.0, config.threshold_db / 10.0))) {
    assert(raycaster.committed());
    // Footprint samples on a grid over +-span beam widths, weighted by a Gaussian beam
    // pattern whose full width at half maximum is the beam width: w ~ 2^(-4 (d / bw)^2)
    // (two-way pattern, so half power at d = bw / 2). Shares sum to one, so a uniform wall
    // gives the same level whatever the sampling.
    const double bw_h = sensor.beam_width_horizontal_deg * kDegToRad;
    const double bw_v = sensor.beam_width_vertical_deg * kDegToRad;
    const int nh = std::max(1, config.subrays_horizontal);
    const int nv = std::max(1, config.subrays_vertical);
    double total = 0.0;
    for (int iv = 0; iv < nv; ++iv) {
        for (int ih = 0; ih < nh; ++ih) {
            const double uh = nh == 1 ? 0.0 : (2.0 * ih / (nh - 1) - 1.0) * config.footprint_span;
            const double uv = nv == 1 ? 0.0 : (2.0 * iv / (nv - 1) - 1.0) * config.footprint_span;
            const double weight = std::pow(2.0, -4.0 * (uh * uh + uv * uv));
            subrays_.push_back({uh * bw_h, uv * bw_v, weight});
            total += weight;
        }
    }
    for (SubRay& s : subrays_) s.weight /= total;
}

double SonarSimulator::SpecularShare(std::uint32_t geometry_id) const {
    const Material& m = materials_[geometry_id];
    return (1.0 - m.roughness) * m.reflectance;
}

float SonarSimulator::EchoPower(const RayHit& hit, const Eigen::Vector3f& direction,
                                float path_m) const {
    const Material& m = materials_[hit.geometry_id];
    const double cos_theta = std::clamp<double>(-hit.normal.dot(direction), 0.0, 1.0);
    const double theta_deg = std::acos(cos_theta) / kDegToRad;
    const double lobe = theta_deg / std::max(1e-3, m.specular_lobe_deg);
    const double pattern = m.roughness * cos_theta + (1.0 - m.roughness) * std::exp(-lobe * lobe);
    const double loss_db = 2.0 * config_.absorption_db_per_m * path_m;
    const double r = std::max<double>(path_m, 0.05);
    return static_cast<float>(m.reflectance * pattern * std::pow(10.0, -loss_db / 10.0) / (r * r));
}

void SonarSimulator::AddMultipath(const Eigen::Vector3f& hit_point,
                                  const Eigen::Vector3f& direction, const RayHit& hit, float path_m,
                                  float gain, float weight, int bounces_left,
                                  std::vector<Echo>* echoes) const {
    if (bounces_left <= 0) return;
    const double share = SpecularShare(hit.geometry_id);
    if (share < config_.min_specular_share) return;
    const float remaining = static_cast<float>(sensor_.range_max_m) - path_m;
    if (remaining <= 0.0f) return;
    Ray mirrored;
    mirrored.direction = direction - 2.0f * direction.dot(hit.normal) * hit.normal;
    mirrored.direction.normalize();
    mirrored.origin = hit_point + kSurfaceOffsetM * hit.normal;
    mirrored.t_far_m = remaining;
    const RayHit next = raycaster_.Cast(mirrored);
    if (!next.hit()) return;
    const float total_m = path_m + next.range_m;
    const float path_gain = gain * static_cast<float>(share * share);
    echoes->push_back({total_m, weight * path_gain * EchoPower(next, mirrored.direction, total_m),
                       PixelLabel::kMultipath});
    const Eigen::Vector3f next_point = mirrored.origin + next.range_m * mirrored.direction;
    AddMultipath(next_point, mirrored.direction, next, total_m, path_gain, weight, bounces_left - 1,
                 echoes);
}

void SonarSimulator::RenderRow(const Eigen::Isometry3d& T_world_sonar, int py, std::uint64_t key,
                               SonarFrame* frame) const {
    const int width = sensor_.width;
    const size_t nsub = subrays_.size();
    const Eigen::Matrix3f R_world_sonar = T_world_sonar.linear().cast<float>();
    const Eigen::Vector3f origin = T_world_sonar.translation().cast<float>();
    const double pitch = sensor_.PitchRad(py);

    // Rays laid out [sub-ray][pixel], so each 16-ray packet holds neighbouring pixels.
    std::vector<Ray> rays(nsub * width);
    for (size_t s = 0; s < nsub; ++s) {
        for (int px = 0; px < width; ++px) {
            Ray& ray = rays[s * width + px];
            ray.origin = origin;
            ray.direction = R_world_sonar * SensorModel::DirectionFromAngles(
                                                sensor_.YawRad(px) + subrays_[s].d_yaw_rad,
                                                pitch + subrays_[s].d_pitch_rad)
                                                .cast<float>();
            ray.t_near_m = 0.0f;
            ray.t_far_m = static_cast<float>(sensor_.range_max_m);
        }
    }
    std::vector<RayHit> hits(rays.size());
    raycaster_.CastBatchSerial(rays.data(), rays.size(), hits.data());

    const float range_min = static_cast<float>(sensor_.range_min_m);
    const float range_max = static_cast<float>(sensor_.range_max_m);
    const double scale = sensor_.range_scale_m;
    std::vector<Echo> echoes;
    for (int px = 0; px < width; ++px) {
        const int pixel = py * width + px;
        Rng rng(StreamKey(key, static_cast<std::uint64_t>(pixel)));
        echoes.clear();
        for (size_t s = 0; s < nsub; ++s) {
            const RayHit& hit = hits[s * width + px];
            if (!hit.hit()) continue;
            const Ray& ray = rays[s * width + px];
            const float weight = static_cast<float>(subrays_[s].weight);
            echoes.push_back({hit.range_m, weight * EchoPower(hit, ray.direction, hit.range_m),
                              PixelLabel::kDirect});
            AddMultipath(ray.origin + hit.range_m * ray.direction, ray.direction, hit, hit.range_m,
                         1.0f, weight, config_.max_bounces, &echoes);
        }
        // Range cells: sort, merge echoes closer than echo_merge_m, keep the strongest cell.
        echoes.erase(std::remove_if(echoes.begin(), echoes.end(),
                                    [&](const Echo& e) {
                                        return e.range_m < range_min || e.range_m > range_max;
                                    }),
                     echoes.end());
        std::sort(echoes.begin(), echoes.end(),
                  [](const Echo& a, const Echo& b) { return a.range_m < b.range_m; });
        float best_power = 0.0f, best_range = 0.0f;
        PixelLabel best_label = PixelLabel::kNone;
        for (size_t begin = 0; begin < echoes.size();) {
            size_t end = begin + 1;
            while (end < echoes.size() &&
                   echoes[end].range_m - echoes[end - 1].range_m < config_.echo_merge_m) {
                ++end;
            }
            double power = 0.0, range_sum = 0.0, direct = 0.0, ghost = 0.0;
            for (size_t i = begin; i < end; ++i) {
                power += echoes[i].power;
                range_sum += echoes[i].power * echoes[i].range_m;
                (echoes[i].label == PixelLabel::kDirect ? direct : ghost) += echoes[i].power;
            }
            // Fading: the cell's power scaled by a Gamma(looks) / looks draw.
            double fade = 0.0;
            const int looks = std::max(1, static_cast<int>(config_.fading_looks));
            for (int l = 0; l < looks; ++l) fade += rng.Exponential();
            const float faded = static_cast<float>(power * fade / looks);
            if (faded > best_power && power > 0.0) {
                best_power = faded;
                best_range = static_cast<float>(range_sum / power);
                best_label = direct >= ghost ? PixelLabel::kDirect : PixelLabel::kMultipath;
            }
            begin = end;
        }
        float range_m = 0.0f;
        PixelLabel label = PixelLabel::kNone;
        std::uint8_t strength = 0;
        if (best_power >= threshold_power_) {
            const double sigma = config_.noise_sigma_m + config_.noise_sigma_per_m * best_range;
            const double noisy = best_range + sigma * rng.Gaussian();
            const double quantised = std::round(noisy / scale) * scale;
            if (quantised >= range_min && quantised <= range_max) {
                range_m = static_cast<float>(quantised);
                label = best_label;
                const double level_db = 10.0 * std::log10(best_power) - config_.threshold_db;
                strength = static_cast<std::uint8_t>(
                    std::clamp(1.0 + level_db / config_.strength_span_db * 254.0, 1.0, 255.0));
            }
        }
        if (rng.Uniform() < config_.speckle_probability) {
            range_m = static_cast<float>(
                std::round(rng.Uniform(sensor_.range_min_m, sensor_.range_max_m) / scale) * scale);
            label = PixelLabel::kNoise;
            strength = static_cast<std::uint8_t>(1 + rng.Uniform() * 40.0);
        }
        frame->range.range_m[pixel] = range_m;
        frame->labels.data[pixel] = static_cast<std::uint8_t>(label);
        frame->strength.data[pixel] = strength;
    }
}

SonarFrame SonarSimulator::Render(const Eigen::Isometry3d& T_world_sonar, std::uint64_t key) const {
    SonarFrame frame;
    frame.range = RangeImage(sensor_.width, sensor_.height);
    frame.strength = ByteImage(sensor_.width, sensor_.height);
    frame.labels = ByteImage(sensor_.width, sensor_.height);
    tbb::parallel_for(tbb::blocked_range<int>(0, sensor_.height),
                      [&](const tbb::blocked_range<int>& rows) {
                          for (int py = rows.begin(); py != rows.end(); ++py) {
                              RenderRow(T_world_sonar, py, key, &frame);
                          }
                      });
    for (std::uint8_t l : frame.labels.data) {
        switch (static_cast<PixelLabel>(l)) {
            case PixelLabel::kNone:
                ++frame.counts.none;
                break;
            case PixelLabel::kDirect:
                ++frame.counts.direct;
                break;
            case PixelLabel::kMultipath:
                ++frame.counts.multipath;
                break;
            case PixelLabel::kNoise:
                ++frame.counts.noise;
                break;
        }
    }
    return frame;
}

}  // namespace sonarmap::sim
