// Drawing over rendered pictures: 3-D paths and markers projected through a Camera, text,
// legends, a scale bar, a north arrow and a colour bar. Lines and text are anti-aliased
// (OpenCV); sizes are in pixels at `scale` 1 (pass 2 when drawing on a 2x supersampled image).
#pragma once

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "render/camera.hpp"
#include "render/image.hpp"
#include "render/mesh_renderer.hpp"

namespace sonarmap::render {

struct PathStyle {
    Rgb color;
    double thickness_px = 2.0;
    // Hidden parts (behind the rendered surface, by the depth buffer) are drawn thin in a
    // lighter colour; without a depth buffer everything counts as visible.
    bool show_hidden = true;
};

// Draws the polyline through `points_world`. `depth_m` is a MeshRender's depth buffer of the
// same camera, or null. A point is hidden when it lies more than 2 % (and 5 cm) behind the
// surface at its pixel. Returns how many of the polyline's points projected inside the image.
size_t DrawPath(const std::vector<Eigen::Vector3d>& points_world, const Camera& camera,
                const std::vector<float>* depth_m, const PathStyle& style, double scale,
                Image* image);

enum class Marker { kCircle, kFilledCircle, kSquare, kTriangle, kCross };

// Draws `marker` of `size_px` (diameter) at the projection of `p_world`, with a dark outline.
// Returns false when the point is behind the camera or outside the image.
bool DrawMarker(const Eigen::Vector3d& p_world, const Camera& camera, Marker marker, Rgb color,
                double size_px, double scale, Image* image);

// Width in pixels of `text` as DrawText draws it.
int TextWidth(const std::string& text, double height_px, double scale);

// Text with its top-left corner at pixel (x, y), with a light halo for legibility.
void DrawText(const std::string& text, int x, int y, Rgb color, double height_px, double scale,
              Image* image);

struct LegendEntry {
    std::string label;
    Rgb color;
    enum class Kind { kLine, kMarker } kind = Kind::kLine;
    Marker marker = Marker::kCircle;
    bool outlined = false;  // a line over a dark outline (as DrawPath callers draw light paths)
};

// Width and height in pixels of the legend DrawLegend draws.
std::pair<int, int> LegendSize(const std::vector<LegendEntry>& entries, double scale);

// A boxed legend with its top-left corner at (x, y).
void DrawLegend(const std::vector<LegendEntry>& entries, int x, int y, double scale, Image* image);

// A 1-2-5 scale bar of about a fifth of the width, bottom-left, for an orthographic camera.
void DrawScaleBar(const Camera& camera, double scale, Image* image);

// An arrow labelled N at the top-right (image up = north in a top view).
void DrawNorthArrow(double scale, Image* image);

// A vertical colour bar at the right edge with `value_min` and `value_max` labelled (to
// `digits` decimals) and a title ("height (m)").
void DrawColorBar(ColorBy color_by, double value_min, double value_max, const std::string& title,
                  int digits, double scale, Image* image);

// A round step (1, 2 or 5 times a power of ten) close to `target`.
double NiceStep(double target);

}  // namespace sonarmap::render
