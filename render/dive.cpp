// RenderDive (render/dive.hpp): the top view, the perspective view and the error plot.
#include "render/dive.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "render/camera.hpp"
#include "render/draw.hpp"
#include "render/plot.hpp"

namespace sonarmap::render {
namespace {

// Colours of everything drawn over the mesh (chosen to stand out on the turbo and the
// red-yellow-green maps: dark outlines, white and black cores).
constexpr Rgb kEstimate{255, 255, 255};
constexpr Rgb kOdometry{40, 90, 220};
constexpr Rgb kTruth{20, 20, 20};
constexpr Rgb kLoop{230, 0, 200};
constexpr Rgb kStart{255, 255, 255};
constexpr Rgb kEnd{20, 20, 20};
constexpr Rgb kBackground{250, 250, 250};
constexpr Rgb kInk{20, 20, 20};
// Room for the colour bar (right), the scale bar and the caption (bottom).
constexpr FrameMargins kTopMargins{36, 36, 110, 60};
constexpr FrameMargins kPerspectiveMargins{24, 24, 110, 48};
constexpr double kPerspectiveFovDeg = 40.0;
constexpr size_t kMaxFitPoints = 200000;

std::vector<Eigen::Vector3d> Positions(const Trajectory& trajectory,
                                       const Eigen::Isometry3d& T = Eigen::Isometry3d::Identity()) {
    std::vector<Eigen::Vector3d> points;
    points.reserve(trajectory.size());
    for (const StampedPose& p : trajectory.poses()) points.push_back(T * p.pose.translation());
    return points;
}

// What the views are drawn from: each path in the estimate's world frame.
struct Scene {
    std::vector<Eigen::Vector3d> estimate, odometry, truth;
    std::vector<Eigen::Vector3d> fit;  // points the cameras frame
};

Scene MakeScene(const DiveInputs& inputs, const std::optional<ErrorProfile>& error) {
    Scene scene;
    scene.estimate = Positions(inputs.estimate);
    if (inputs.odometry) scene.odometry = Positions(*inputs.odometry);
    if (inputs.truth && error) scene.truth = Positions(*inputs.truth, error->T_est_gt);
    scene.fit = scene.estimate;
    scene.fit.insert(scene.fit.end(), scene.truth.begin(), scene.truth.end());
    if (inputs.mesh) {
        const size_t n = inputs.mesh->vertices.size();
        const size_t step = std::max<size_t>(1, n / kMaxFitPoints);
        for (size_t i = 0; i < n; i += step) {
            scene.fit.push_back(inputs.mesh->vertices[i].cast<double>());
        }
    }
    return scene;
}

// A path drawn over a dark outline so it reads on any colour.
void DrawOutlinedPath(const std::vector<Eigen::Vector3d>& points, const Camera& camera,
                      const std::vector<float>* depth, Rgb color, double thickness, double scale,
                      Image* image) {
    PathStyle outline{{30, 30, 30}, thickness + 1.0, false};
    if (color.r + color.g + color.b < 120) outline.color = {240, 240, 240};
    DrawPath(points, camera, depth, outline, scale, image);
    DrawPath(points, camera, depth, PathStyle{color, thickness, true}, scale, image);
}

void DrawOverlays(const DiveInputs& inputs, const Scene& scene, const Camera& camera,
                  const std::vector<float>* depth, double scale, Image* image) {
    if (!scene.odometry.empty()) {
        DrawPath(scene.odometry, camera, depth, PathStyle{kOdometry, 0.75, false}, scale, image);
    }
    if (!scene.truth.empty()) {
        DrawPath(scene.truth, camera, depth, PathStyle{kTruth, 0.75, true}, scale, image);
    }
    DrawOutlinedPath(scene.estimate, camera, depth, kEstimate, 1.0, scale, image);
    for (const DiveLoop& loop : inputs.loops) {
        DrawPath({loop.p_query_world, loop.p_target_world}, camera, nullptr,
                 PathStyle{kLoop, 1.0, false}, scale, image);
        DrawMarker(loop.p_query_world, camera, Marker::kCircle, kLoop, 7.0, scale, image);
    }
    DrawMarker(scene.estimate.front(), camera, Marker::kSquare, kStart, 12.0, scale, image);
    DrawMarker(scene.estimate.back(), camera, Marker::kTriangle, kEnd, 13.0, scale, image);
}

std::vector<LegendEntry> Legend(const DiveInputs& inputs, const Scene& scene) {
    std::vector<LegendEntry> entries;
    entries.push_back(
        {inputs.estimate_name == "optimised" ? "estimate (optimised)" : "odometry", kEstimate});
    entries.back().outlined = true;
    if (!scene.odometry.empty()) entries.push_back({"odometry (before loops)", kOdometry});
    if (!scene.truth.empty()) entries.push_back({"truth (anchored at start)", kTruth});
    if (!inputs.loops.empty()) {
        entries.push_back({std::to_string(inputs.loops.size()) + " loop closures", kLoop,
                           LegendEntry::Kind::kMarker, Marker::kCircle});
    }
    entries.push_back({"start", kStart, LegendEntry::Kind::kMarker, Marker::kSquare});
    entries.push_back({"end", kEnd, LegendEntry::Kind::kMarker, Marker::kTriangle});
    return entries;
}

// Top-left corner of the w x h box, among the four image corners (off the colour bar and the
// north arrow on the right, the scale bar and caption at the bottom), that covers the fewest
// pixels already drawn.
std::pair<int, int> EmptiestCorner(const Image& image, std::pair<int, int> size, double scale) {
    const auto [w, h] = size;
    const int pad = static_cast<int>(12 * scale);
    const int right = image.width() - w - static_cast<int>(120 * scale);
    const int bottom = image.height() - h - static_cast<int>(90 * scale);
    std::pair<int, int> best{pad, pad};
    size_t best_ink = std::numeric_limits<size_t>::max();
    for (const std::pair<int, int>& corner :
         {std::pair<int, int>{pad, pad}, {right, pad}, {pad, bottom}, {right, bottom}}) {
        if (corner.first < 0 || corner.second < 0) continue;
        size_t ink = 0;
        for (int j = corner.second; j < std::min(image.height(), corner.second + h); j += 2) {
            for (int i = corner.first; i < std::min(image.width(), corner.first + w); i += 2) {
                ink += image.At(i, j) != kBackground ? 1 : 0;
            }
        }
        if (ink < best_ink) {
            best_ink = ink;
            best = corner;
        }
    }
    return best;
}

// Azimuth (render/camera.hpp: 0 = looking north, 90 = looking east) of the horizontal
// principal axis of `points`: the direction the scene is longest in.
double PrincipalAzimuthDeg(const std::vector<Eigen::Vector3d>& points) {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const Eigen::Vector3d& p : points) mean += p.head<2>();
    mean /= static_cast<double>(points.size());
    Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();
    for (const Eigen::Vector3d& p : points) {
        const Eigen::Vector2d d = p.head<2>() - mean;
        covariance += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(covariance);
    const Eigen::Vector2d axis = solver.eigenvectors().col(1);  // largest eigenvalue
    return std::atan2(axis.x(), axis.y()) * 180.0 / 3.14159265358979323846;
}

std::string ColorTitle(ColorBy color_by) {
    return color_by == ColorBy::kHeight ? "height (m)" : "confidence";
}

Image Finish(const Image& big, const ImageSize& size) {
    return Resize(big, size.width, size.height);
}

// One view: the mesh (when there is one) shaded through `camera`, then everything over it.
Result<Image> RenderView(const DiveInputs& inputs, const Scene& scene, const MeshRenderer* renderer,
                         const Camera& camera, const DiveRenderOptions& options,
                         const std::string& caption, size_t* mesh_pixels) {
    const double scale = options.supersample;
    Image image(camera.width, camera.height, kBackground);
    std::vector<float> depth;
    ShadeOptions shade;
    shade.color_by = options.color_by;
    shade.background = kBackground;
    if (renderer != nullptr) {
        Result<MeshRender> rendered = renderer->Render(camera, shade);
        if (!rendered.ok()) return rendered.status();
        image = std::move(rendered->image);
        depth = std::move(rendered->depth_m);
        if (mesh_pixels != nullptr) *mesh_pixels = rendered->hit_pixels;
        const int digits = options.color_by == ColorBy::kHeight ? 1 : 2;
        DrawColorBar(options.color_by, rendered->value_min, rendered->value_max,
                     ColorTitle(options.color_by), digits, scale, &image);
    }
    DrawOverlays(inputs, scene, camera, depth.empty() ? nullptr : &depth, scale, &image);
    const std::vector<LegendEntry> legend = Legend(inputs, scene);
    const auto [x, y] = EmptiestCorner(image, LegendSize(legend, scale), scale);
    DrawLegend(legend, x, y, scale, &image);
    // Bottom right, clear of the scale bar.
    DrawText(
        caption,
        std::max(0, image.width() - TextWidth(caption, 13.0, scale) - static_cast<int>(12 * scale)),
        image.height() - static_cast<int>(scale * 30), kInk, 13.0, scale, &image);
    return Finish(image, options.size);
}

Result<Image> ErrorPlot(const DiveInputs& inputs, const ErrorProfile& error,
                        const DiveRenderOptions& options) {
    std::vector<PlotSeries> series;
    if (inputs.odometry && inputs.truth) {
        Result<ErrorProfile> odometry = AnchoredError(*inputs.odometry, *inputs.truth);
        if (odometry.ok()) {
            char label[96];
            std::snprintf(label, sizeof(label),
                          "odometry (before loop closure): max %.2f m, end %.2f m",
                          *std::max_element(odometry->error_m.begin(), odometry->error_m.end()),
                          odometry->error_m.back());
            series.push_back({label, odometry->distance_m, odometry->error_m, kOdometry, 1.5});
        }
    }
    char label[96];
    std::snprintf(label, sizeof(label), "%s: max %.2f m, end %.2f m",
                  inputs.estimate_name == "optimised" ? "estimate (optimised)" : "odometry",
                  *std::max_element(error.error_m.begin(), error.error_m.end()),
                  error.error_m.back());
    series.push_back({label, error.distance_m, error.error_m, {220, 40, 30}, 2.0});
    PlotMarks loops{"accepted loop closure (at its later keyframe)", {}, {240, 140, 230}};
    for (const DiveLoop& loop : inputs.loops) {
        const auto it =
            std::lower_bound(error.stamp_s.begin(), error.stamp_s.end(), loop.stamp_query_s);
        if (it != error.stamp_s.end()) {
            loops.x.push_back(error.distance_m[static_cast<size_t>(it - error.stamp_s.begin())]);
        }
    }
    PlotOptions plot;
    plot.title = "position error along the dive, anchored at the first pose";
    plot.x_label = "distance swum along the true path (m)";
    plot.y_label = "error (m)";
    plot.size = options.size;
    plot.scale = options.supersample;
    Result<Image> image = PlotLines(series, {loops}, plot);
    if (!image.ok()) return image.status();
    return Finish(*image, options.size);
}

}  // namespace

bool DiveRenderOptions::IsValid(std::string* why) const {
    auto fail = [why](const std::string& message) {
        if (why != nullptr) *why = message;
        return false;
    };
    if (size.width < kMinImageSide || size.height < kMinImageSide || size.width > kMaxImageSide ||
        size.height > kMaxImageSide) {
        return fail("image size " + std::to_string(size.width) + "x" + std::to_string(size.height) +
                    " out of range (each side " + std::to_string(kMinImageSide) + " to " +
                    std::to_string(kMaxImageSide) + ")");
    }
    if (supersample < 1 || supersample > 4) return fail("supersample must be 1 to 4");
    if (!std::isfinite(perspective_azimuth_offset_deg)) return fail("azimuth offset not finite");
    if (!(perspective_elevation_deg >= 5.0 && perspective_elevation_deg <= 89.0)) {
        return fail("perspective elevation must be 5 to 89 degrees");
    }
    if (static_cast<long long>(size.width) * size.height * supersample * supersample >
        64LL * 1024 * 1024) {
        return fail("image too large to supersample (more than 64 Mpixel)");
    }
    return true;
}

Result<DiveRenderSummary> RenderDive(const DiveInputs& inputs, const DiveRenderOptions& options,
                                     const std::string& out_dir) {
    std::string why;
    if (!options.IsValid(&why)) return InvalidArgument(why);
    if (inputs.estimate.empty()) return InvalidArgument("no trajectory to draw");
    std::error_code ec;
    if (!std::filesystem::is_directory(out_dir, ec)) {
        return NotFound(out_dir + ": output folder does not exist");
    }
    std::optional<ErrorProfile> error;
    if (inputs.truth) {
        Result<ErrorProfile> profile = AnchoredError(inputs.estimate, *inputs.truth);
        if (!profile.ok())
            return Status(profile.status().code(), "truth: " + profile.status().message());
        error = std::move(profile).value();
    }
    std::optional<MeshRenderer> renderer;
    if (inputs.mesh) {
        Result<MeshRenderer> created = MeshRenderer::Create(*inputs.mesh);
        if (!created.ok()) return created.status();
        renderer = std::move(created).value();
    }
    const Scene scene = MakeScene(inputs, error);
    const double s = options.supersample;
    const int w = options.size.width, h = options.size.height;
    const std::string dir = out_dir + "/";
    const std::string colour = std::string("colour = ") + ColorByName(options.color_by);
    DiveRenderSummary summary;

    const Camera top = TopViewCamera(scene.fit, w, h, kTopMargins).Scaled(s);
    Result<Image> top_image =
        RenderView(inputs, scene, renderer ? &*renderer : nullptr, top, options,
                   "top view, cut away through the ceiling; " + colour, &summary.mesh_pixels_top);
    if (!top_image.ok()) return top_image.status();
    // The scale bar and north arrow belong to the final pixel size: draw them after Finish.
    const Camera top_final = TopViewCamera(scene.fit, w, h, kTopMargins);
    DrawScaleBar(top_final, 1.0, &*top_image);
    DrawNorthArrow(1.0, &*top_image);
    SONARMAP_RETURN_IF_ERROR(WritePng(dir + "render_top.png", *top_image));
    summary.files.push_back(dir + "render_top.png");

    // Along the scene's long axis, turned by the options' offset so the walls show.
    double azimuth_deg = PrincipalAzimuthDeg(scene.fit) + options.perspective_azimuth_offset_deg;
    azimuth_deg = std::fmod(std::fmod(azimuth_deg, 360.0) + 360.0, 360.0);
    const Camera perspective =
        OrbitCamera(scene.fit, azimuth_deg, options.perspective_elevation_deg, kPerspectiveFovDeg,
                    w, h, kPerspectiveMargins)
            .Scaled(s);
    char caption[120];
    std::snprintf(caption, sizeof(caption),
                  "perspective looking towards azimuth %.0f deg (0 = north), %.0f deg down; ",
                  azimuth_deg, options.perspective_elevation_deg);
    Result<Image> perspective_image = RenderView(inputs, scene, renderer ? &*renderer : nullptr,
                                                 perspective, options, caption + colour, nullptr);
    if (!perspective_image.ok()) return perspective_image.status();
    SONARMAP_RETURN_IF_ERROR(WritePng(dir + "render_perspective.png", *perspective_image));
    summary.files.push_back(dir + "render_perspective.png");

    if (error) {
        Result<Image> plot = ErrorPlot(inputs, *error, options);
        if (!plot.ok()) return plot.status();
        SONARMAP_RETURN_IF_ERROR(WritePng(dir + "render_error.png", *plot));
        summary.files.push_back(dir + "render_error.png");
        summary.max_error_m = *std::max_element(error->error_m.begin(), error->error_m.end());
        summary.final_error_m = error->error_m.back();
    }
    return summary;
}

}  // namespace sonarmap::render
