#include "volume/multipath_filter.hpp"

namespace sonarmap::volume {

void RaycastValidator::SetMap(const TriangleMesh& mesh) {
    raycaster_.reset();
    if (mesh.empty()) return;
    auto raycaster = std::make_unique<Raycaster>();
    if (!raycaster->AddMesh(mesh).ok() || !raycaster->Commit().ok()) return;
    raycaster_ = std::move(raycaster);
}

int RaycastValidator::Validate(const SensorModel& sensor, const Eigen::Isometry3d& T_world_sonar,
                               double band_m, std::vector<float>* range_m) const {
    if (!raycaster_) return 0;
    std::vector<Ray> rays;
    std::vector<int> pixel;
    rays.reserve(range_m->size());
    pixel.reserve(range_m->size());
    const Eigen::Matrix3d R = T_world_sonar.linear();
    const Eigen::Vector3f origin = T_world_sonar.translation().cast<float>();
    for (int py = 0; py < sensor.height; ++py) {
        for (int px = 0; px < sensor.width; ++px) {
            const int i = py * sensor.width + px;
            const float r = (*range_m)[static_cast<size_t>(i)];
            if (!(r > band_m)) continue;
            Ray ray;
            ray.origin = origin;
            ray.direction = (R * sensor.Direction(px, py)).cast<float>();
            ray.t_near_m = 0.0f;
            ray.t_far_m = r - static_cast<float>(band_m);
            rays.push_back(ray);
            pixel.push_back(i);
        }
    }
    std::vector<RayHit> hits(rays.size());
    raycaster_->CastBatch(rays.data(), rays.size(), hits.data());
    int rejected = 0;
    for (size_t k = 0; k < hits.size(); ++k) {
        if (hits[k].hit()) {
            (*range_m)[static_cast<size_t>(pixel[k])] *= -1.0f;
            ++rejected;
        }
    }
    return rejected;
}

}  // namespace sonarmap::volume
