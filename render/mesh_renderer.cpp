#include "render/mesh_renderer.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace sonarmap::render {
namespace {

// How many back-facing layers a culling ray passes through before it gives up.
constexpr int kMaxCulledLayers = 6;
// Step past a culled hit, metres.
constexpr float kCullStepM = 1e-4f;

std::array<Rgb, 256> TurboTable() {
    std::array<Rgb, 256> table{};
    cv::Mat grey(1, 256, CV_8UC1);
    for (int i = 0; i < 256; ++i) grey.at<std::uint8_t>(0, i) = static_cast<std::uint8_t>(i);
    cv::Mat bgr;
    cv::applyColorMap(grey, bgr, cv::COLORMAP_TURBO);
    for (int i = 0; i < 256; ++i) {
        const cv::Vec3b c = bgr.at<cv::Vec3b>(0, i);
        table[i] = {c[2], c[1], c[0]};
    }
    return table;
}

Rgb Mix(Rgb a, Rgb b, double t) {
    auto channel = [t](std::uint8_t x, std::uint8_t y) {
        return static_cast<std::uint8_t>(std::lround(x + (y - x) * t));
    };
    return {channel(a.r, b.r), channel(a.g, b.g), channel(a.b, b.b)};
}

// Barycentric coordinates (of a, b, c) of p, projected onto the triangle's plane.
Eigen::Vector3f Barycentric(const Eigen::Vector3f& p, const Eigen::Vector3f& a,
                            const Eigen::Vector3f& b, const Eigen::Vector3f& c) {
    const Eigen::Vector3f v0 = b - a, v1 = c - a, v2 = p - a;
    const float d00 = v0.dot(v0), d01 = v0.dot(v1), d11 = v1.dot(v1);
    const float d20 = v2.dot(v0), d21 = v2.dot(v1);
    const float denom = d00 * d11 - d01 * d01;
    if (!(std::abs(denom) > 0.0f)) return {1.0f / 3, 1.0f / 3, 1.0f / 3};
    const float v = (d11 * d20 - d01 * d21) / denom;
    const float w = (d00 * d21 - d01 * d20) / denom;
    return {1.0f - v - w, v, w};
}

}  // namespace

const char* ColorByName(ColorBy color_by) {
    return color_by == ColorBy::kHeight ? "height" : "confidence";
}

bool ShadeOptions::IsValid(std::string* why) const {
    auto fail = [why](const std::string& message) {
        if (why != nullptr) *why = message;
        return false;
    };
    if (std::isnan(value_min) != std::isnan(value_max)) {
        return fail("colour scale: give both ends or neither");
    }
    if (!std::isnan(value_min) &&
        !(std::isfinite(value_min) && std::isfinite(value_max) && value_min < value_max)) {
        return fail("colour scale: need finite value_min < value_max");
    }
    if (!light_direction_world.allFinite() || light_direction_world.norm() < 1e-9) {
        return fail("light direction must be a finite non-zero vector");
    }
    if (!(ambient >= 0.0 && ambient <= 1.0)) return fail("ambient must be in [0, 1]");
    if (!(light_weight >= 0.0 && light_weight <= 1.0))
        return fail("light_weight must be in [0, 1]");
    return true;
}

Rgb ColorMap(ColorBy color_by, double t) {
    t = std::isfinite(t) ? std::clamp(t, 0.0, 1.0) : 0.0;
    if (color_by == ColorBy::kHeight) {
        static const std::array<Rgb, 256> kTurbo = TurboTable();
        // The ends of turbo are very dark; keep to its bright middle part.
        const double s = 0.08 + 0.84 * t;
        return kTurbo[static_cast<size_t>(std::lround(s * 255.0))];
    }
    const Rgb kLow{200, 40, 40}, kMid{240, 215, 60}, kHigh{30, 150, 70};
    return t < 0.5 ? Mix(kLow, kMid, 2.0 * t) : Mix(kMid, kHigh, 2.0 * t - 1.0);
}

Result<MeshRenderer> MeshRenderer::Create(TriangleMesh mesh) {
    std::string why;
    if (!mesh.IsValid(&why)) return InvalidArgument("mesh to render: " + why);
    if (mesh.triangles.empty()) return InvalidArgument("mesh to render has no triangles");
    Raycaster raycaster;
    Result<std::uint32_t> added = raycaster.AddMesh(mesh);
    if (!added.ok()) return added.status();
    SONARMAP_RETURN_IF_ERROR(raycaster.Commit());
    return MeshRenderer(std::move(mesh), std::move(raycaster));
}

Result<std::pair<double, double>> MeshRenderer::ValueRange(const ShadeOptions& options) const {
    if (!std::isnan(options.value_min)) return std::make_pair(options.value_min, options.value_max);
    if (options.color_by == ColorBy::kConfidence) {
        if (mesh_.vertex_attributes.count(options.attribute) == 0) {
            return InvalidArgument("the mesh has no per-vertex '" + options.attribute +
                                   "' property to colour by");
        }
        return std::make_pair(0.0, 1.0);
    }
    std::vector<float> z;
    z.reserve(mesh_.vertices.size());
    for (const Eigen::Vector3f& v : mesh_.vertices) z.push_back(v.z());
    auto percentile = [&z](double q) {
        const size_t k = static_cast<size_t>(q * static_cast<double>(z.size() - 1));
        std::nth_element(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(k), z.end());
        return static_cast<double>(z[k]);
    };
    double lo = percentile(0.01), hi = percentile(0.99);
    if (!(hi > lo)) {
        lo -= 0.5;
        hi += 0.5;
    }
    return std::make_pair(lo, hi);
}

Result<MeshRender> MeshRenderer::Render(const Camera& camera, const ShadeOptions& options) const {
    std::string why;
    if (!camera.IsValid(&why)) return InvalidArgument(why);
    if (!options.IsValid(&why)) return InvalidArgument(why);
    const Result<std::pair<double, double>> range = ValueRange(options);
    if (!range.ok()) return range.status();
    const std::vector<float>* attribute = nullptr;
    if (options.color_by == ColorBy::kConfidence) {
        attribute = &mesh_.vertex_attributes.at(options.attribute);
    }

    const size_t width = static_cast<size_t>(camera.width);
    const size_t pixels = width * static_cast<size_t>(camera.height);
    std::vector<Ray> rays(pixels);
    for (size_t i = 0; i < pixels; ++i) {
        rays[i] = camera.PixelRay(static_cast<double>(i % width) + 0.5,
                                  static_cast<double>(i / width) + 0.5);
    }
    std::vector<RayHit> hits(pixels);
    raycaster_.CastBatch(rays.data(), pixels, hits.data());
    if (options.cull_back_faces) {
        // Rays that hit a back face go on from just behind it.
        std::vector<size_t> again;
        for (int layer = 0; layer < kMaxCulledLayers; ++layer) {
            again.clear();
            for (size_t i = 0; i < pixels; ++i) {
                if (hits[i].hit() && hits[i].back_face) again.push_back(i);
            }
            if (again.empty()) break;
            std::vector<Ray> next(again.size());
            std::vector<RayHit> next_hits(again.size());
            for (size_t k = 0; k < again.size(); ++k) {
                next[k] = rays[again[k]];
                next[k].t_near_m = hits[again[k]].range_m + kCullStepM;
                rays[again[k]].t_near_m = next[k].t_near_m;
            }
            raycaster_.CastBatch(next.data(), next.size(), next_hits.data());
            for (size_t k = 0; k < again.size(); ++k) hits[again[k]] = next_hits[k];
        }
    }

    MeshRender out;
    out.image = Image(camera.width, camera.height, options.background);
    out.depth_m.assign(pixels, std::numeric_limits<float>::infinity());
    out.value_min = range->first;
    out.value_max = range->second;
    const Eigen::Vector3f light = options.light_direction_world.normalized().cast<float>();
    const Eigen::Vector3f axis = camera.T_world_camera.linear().col(2).cast<float>();
    const float span = static_cast<float>(out.value_max - out.value_min);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, pixels, 4096), [&](const auto& block) {
        for (size_t i = block.begin(); i != block.end(); ++i) {
            const RayHit& hit = hits[i];
            if (!hit.hit() || (options.cull_back_faces && hit.back_face)) continue;
            const Eigen::Vector3f p = rays[i].origin + hit.range_m * rays[i].direction;
            float value = p.z();
            if (attribute != nullptr) {
                const Eigen::Vector3i& t = mesh_.triangles[hit.primitive_id];
                const Eigen::Vector3f w = Barycentric(p, mesh_.vertices[t[0]], mesh_.vertices[t[1]],
                                                      mesh_.vertices[t[2]]);
                value = w[0] * (*attribute)[t[0]] + w[1] * (*attribute)[t[1]] +
                        w[2] * (*attribute)[t[2]];
            }
            // Eq. (3).
            const float lambert = std::max(0.0f, hit.normal.dot(light));
            const float head = std::abs(hit.normal.dot(rays[i].direction));
            const float w_l = static_cast<float>(options.light_weight);
            const float a = static_cast<float>(options.ambient);
            const float shade = a + (1.0f - a) * (w_l * lambert + (1.0f - w_l) * head);
            const Rgb c = ColorMap(options.color_by, (value - out.value_min) / span);
            auto scale = [shade](std::uint8_t x) {
                return static_cast<std::uint8_t>(std::clamp(std::lround(x * shade), 0L, 255L));
            };
            out.image.Set(static_cast<int>(i % width), static_cast<int>(i / width),
                          {scale(c.r), scale(c.g), scale(c.b)});
            out.depth_m[i] = hit.range_m * rays[i].direction.dot(axis);
        }
    });
    for (float d : out.depth_m) out.hit_pixels += std::isfinite(d) ? 1 : 0;
    return out;
}

}  // namespace sonarmap::render
