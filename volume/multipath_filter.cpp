#include "volume/multipath_filter.hpp"

namespace sonarmap::volume {
namespace {

// Appends the ray from the sonar along fractional pixel (px, py), up to t_far_m.
void AppendRay(const SensorModel& sensor, const Eigen::Isometry3d& T_world_sonar, double px,
               double py, float t_far_m, std::vector<Ray>* rays) {
    Ray ray;
    ray.origin = T_world_sonar.translation().cast<float>();
    ray.direction = (T_world_sonar.linear() * sensor.Direction(px, py)).cast<float>();
    ray.t_near_m = 0.0f;
    ray.t_far_m = t_far_m;
    rays->push_back(ray);
}

}  // namespace

void RaycastValidator::SetMap(const TriangleMesh& mesh) {
    raycaster_.reset();
    if (mesh.empty()) return;
    auto raycaster = std::make_unique<Raycaster>();
    if (!raycaster->AddMesh(mesh).ok() || !raycaster->Commit().ok()) return;
    raycaster_ = std::move(raycaster);
}

int RaycastValidator::Validate(const SensorModel& sensor, const BeamCone& cone,
                               const Eigen::Isometry3d& T_world_sonar, double band_m,
                               std::vector<float>* range_m) const {
    if (!raycaster_) return 0;
    // Pass 1: the axis of every echo.
    std::vector<Ray> rays;
    std::vector<int> pixel;
    rays.reserve(range_m->size());
    pixel.reserve(range_m->size());
    for (int py = 0; py < sensor.height; ++py) {
        for (int px = 0; px < sensor.width; ++px) {
            const int i = py * sensor.width + px;
            const float r = (*range_m)[static_cast<size_t>(i)];
            if (!(r > band_m)) continue;
            AppendRay(sensor, T_world_sonar, px, py, r - static_cast<float>(band_m), &rays);
            pixel.push_back(i);
        }
    }
    std::vector<RayHit> hits(rays.size());
    raycaster_->CastBatch(rays.data(), rays.size(), hits.data());
    std::vector<int> blocked;
    for (size_t k = 0; k < hits.size(); ++k) {
        if (hits[k].hit()) blocked.push_back(pixel[k]);
    }
    // Pass 2 (cones): the four extremes of the footprint of each blocked echo; the echo is kept
    // when any of them reaches r - band.
    if (cone.cones() && !blocked.empty()) {
        const double hx = cone.HalfWindowPxX(), hy = cone.HalfWindowPxY();
        const double offsets[4][2] = {{-hx, 0.0}, {hx, 0.0}, {0.0, -hy}, {0.0, hy}};
        rays.clear();
        for (int i : blocked) {
            const double px = i % sensor.width, py = i / sensor.width;
            const float t_far = (*range_m)[static_cast<size_t>(i)] - static_cast<float>(band_m);
            for (const auto& o : offsets) {
                AppendRay(sensor, T_world_sonar, px + o[0], py + o[1], t_far, &rays);
            }
        }
        hits.assign(rays.size(), RayHit{});
        raycaster_->CastBatch(rays.data(), rays.size(), hits.data());
        size_t kept = 0;
        for (size_t b = 0; b < blocked.size(); ++b) {
            bool all_blocked = true;
            for (size_t k = 4 * b; k < 4 * b + 4; ++k) all_blocked = all_blocked && hits[k].hit();
            if (all_blocked) blocked[kept++] = blocked[b];
        }
        blocked.resize(kept);
    }
    for (int i : blocked) (*range_m)[static_cast<size_t>(i)] *= -1.0f;
    return static_cast<int>(blocked.size());
}

}  // namespace sonarmap::volume
