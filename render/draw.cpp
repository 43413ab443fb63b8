#include "render/draw.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace sonarmap::render {
namespace {

constexpr int kShift = 4;  // OpenCV sub-pixel bits of line coordinates
constexpr double kOne = 1 << kShift;
constexpr double kMaxCoordinate = 1e6;  // pixels; farther points are clipped by OpenCV anyway

// The image as a cv::Mat header (no copy; channels in r, g, b order).
cv::Mat View(Image* image) {
    return cv::Mat(image->height(), image->width(), CV_8UC3, image->data());
}

cv::Scalar Color(Rgb c) { return cv::Scalar(c.r, c.g, c.b); }

cv::Point Fixed(double u, double v) {
    // Pixel (i, j) covers [i, i + 1): OpenCV puts integer coordinates at pixel centres.
    u = std::clamp(u - 0.5, -kMaxCoordinate, kMaxCoordinate);
    v = std::clamp(v - 0.5, -kMaxCoordinate, kMaxCoordinate);
    return {static_cast<int>(std::lround(u * kOne)), static_cast<int>(std::lround(v * kOne))};
}

int Px(double size, double scale) {
    return std::max(1, static_cast<int>(std::lround(size * scale)));
}

Rgb Lighter(Rgb c, double t) {
    auto mix = [t](std::uint8_t x) {
        return static_cast<std::uint8_t>(std::lround(x + (255 - x) * t));
    };
    return {mix(c.r), mix(c.g), mix(c.b)};
}

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kFontPxAtScale1 = 22.0;  // cap height of kFont at fontScale 1

struct TextMetrics {
    double font_scale;
    int thickness;
    cv::Size size;
    int baseline;
};

TextMetrics Measure(const std::string& text, double height_px, double scale) {
    TextMetrics m;
    m.font_scale = height_px * scale / kFontPxAtScale1;
    m.thickness = std::max(1, static_cast<int>(std::lround(height_px * scale / 12.0)));
    m.baseline = 0;
    m.size = cv::getTextSize(text, kFont, m.font_scale, m.thickness, &m.baseline);
    return m;
}

}  // namespace

double NiceStep(double target) {
    if (!(target > 0.0) || !std::isfinite(target)) return 1.0;
    const double power = std::pow(10.0, std::floor(std::log10(target)));
    const double f = target / power;
    const double nice = f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0;
    return nice * power;
}

size_t DrawPath(const std::vector<Eigen::Vector3d>& points_world, const Camera& camera,
                const std::vector<float>* depth_m, const PathStyle& style, double scale,
                Image* image) {
    cv::Mat view = View(image);
    const size_t width = static_cast<size_t>(image->width());
    const bool use_depth = depth_m != nullptr && depth_m->size() == width * image->height();
    auto visible = [&](const Eigen::Vector3d& uvz) {
        if (!use_depth) return true;
        const int x = static_cast<int>(std::floor(uvz.x()));
        const int y = static_cast<int>(std::floor(uvz.y()));
        if (!image->Contains(x, y)) return true;
        const double surface = (*depth_m)[static_cast<size_t>(y) * width + x];
        return uvz.z() <= surface + std::max(0.05, 0.02 * surface);
    };
    struct Piece {
        cv::Point a, b;
        bool visible;
    };
    // Projections as (valid, u v depth): no std::optional here, GCC 12 misreads its payload.
    struct Projected {
        bool valid = false;
        Eigen::Vector3d uvz = Eigen::Vector3d::Zero();
    };
    auto project = [&camera](const Eigen::Vector3d& p) {
        Projected out;
        const std::optional<Eigen::Vector3d> uvz = camera.Project(p);
        if (uvz) out = {true, *uvz};
        return out;
    };
    std::vector<Piece> pieces;
    size_t inside = 0;
    Projected previous;
    for (size_t i = 0; i < points_world.size(); ++i) {
        const Projected current = project(points_world[i]);
        if (current.valid && image->Contains(static_cast<int>(std::floor(current.uvz.x())),
                                             static_cast<int>(std::floor(current.uvz.y())))) {
            ++inside;
        }
        if (i > 0 && current.valid && previous.valid) {
            // Samples every ~3 px along the segment, each with its own visibility.
            const double length_px = (current.uvz.head<2>() - previous.uvz.head<2>()).norm();
            const int steps = std::clamp(static_cast<int>(std::ceil(length_px / 3.0)), 1, 200);
            Projected last = previous;
            for (int k = 1; k <= steps; ++k) {
                const double t = static_cast<double>(k) / steps;
                const Eigen::Vector3d p =
                    points_world[i - 1] + t * (points_world[i] - points_world[i - 1]);
                const Projected q = k == steps ? current : project(p);
                if (q.valid && last.valid) {
                    const Eigen::Vector3d mid = 0.5 * (q.uvz + last.uvz);
                    pieces.push_back({Fixed(last.uvz.x(), last.uvz.y()),
                                      Fixed(q.uvz.x(), q.uvz.y()), visible(mid)});
                }
                last = q;
            }
        }
        previous = current;
    }
    const int thick = Px(style.thickness_px, scale);
    if (style.show_hidden) {
        const cv::Scalar hidden = Color(Lighter(style.color, 0.45));
        for (const Piece& p : pieces) {
            if (!p.visible) cv::line(view, p.a, p.b, hidden, Px(1.0, scale), cv::LINE_AA, kShift);
        }
    }
    for (const Piece& p : pieces) {
        if (p.visible) cv::line(view, p.a, p.b, Color(style.color), thick, cv::LINE_AA, kShift);
    }
    return inside;
}

namespace {

// `marker` centred at pixel coordinates (u, v).
void MarkerAt(double u, double v, Marker marker, Rgb color, double size_px, double scale,
              Image* image) {
    cv::Mat view = View(image);
    const cv::Point c = Fixed(u, v);
    const int r = static_cast<int>(std::lround(0.5 * size_px * scale * kOne));
    const cv::Scalar outline(30, 30, 30);
    const int line = Px(1.5, scale), outline_line = line + Px(1.5, scale);
    switch (marker) {
        case Marker::kCircle:
            cv::circle(view, c, r, outline, outline_line, cv::LINE_AA, kShift);
            cv::circle(view, c, r, Color(color), line, cv::LINE_AA, kShift);
            break;
        case Marker::kFilledCircle:
            cv::circle(view, c, r, Color(color), cv::FILLED, cv::LINE_AA, kShift);
            cv::circle(view, c, r, outline, Px(1.0, scale), cv::LINE_AA, kShift);
            break;
        case Marker::kSquare: {
            const cv::Point d(r, r);
            cv::rectangle(view, c - d, c + d, Color(color), cv::FILLED, cv::LINE_AA, kShift);
            cv::rectangle(view, c - d, c + d, outline, Px(1.0, scale), cv::LINE_AA, kShift);
            break;
        }
        case Marker::kTriangle: {
            const std::vector<cv::Point> corners = {
                c + cv::Point(0, -r), c + cv::Point(r, r * 4 / 5), c + cv::Point(-r, r * 4 / 5)};
            cv::fillConvexPoly(view, corners, Color(color), cv::LINE_AA, kShift);
            cv::polylines(view, corners, true, outline, Px(1.0, scale), cv::LINE_AA, kShift);
            break;
        }
        case Marker::kCross: {
            const cv::Point d1(r, r), d2(r, -r);
            cv::line(view, c - d1, c + d1, outline, outline_line, cv::LINE_AA, kShift);
            cv::line(view, c - d2, c + d2, outline, outline_line, cv::LINE_AA, kShift);
            cv::line(view, c - d1, c + d1, Color(color), line, cv::LINE_AA, kShift);
            cv::line(view, c - d2, c + d2, Color(color), line, cv::LINE_AA, kShift);
            break;
        }
    }
}

}  // namespace

bool DrawMarker(const Eigen::Vector3d& p_world, const Camera& camera, Marker marker, Rgb color,
                double size_px, double scale, Image* image) {
    const std::optional<Eigen::Vector3d> uvz = camera.Project(p_world);
    if (!uvz) return false;
    if (!image->Contains(static_cast<int>(std::floor(uvz->x())),
                         static_cast<int>(std::floor(uvz->y())))) {
        return false;
    }
    MarkerAt(uvz->x(), uvz->y(), marker, color, size_px, scale, image);
    return true;
}

int TextWidth(const std::string& text, double height_px, double scale) {
    return Measure(text, height_px, scale).size.width;
}

void DrawText(const std::string& text, int x, int y, Rgb color, double height_px, double scale,
              Image* image) {
    cv::Mat view = View(image);
    const TextMetrics m = Measure(text, height_px, scale);
    const cv::Point origin(x, y + m.size.height);  // OpenCV anchors text at the baseline
    cv::putText(view, text, origin, kFont, m.font_scale, cv::Scalar(255, 255, 255),
                m.thickness + Px(2.0, scale), cv::LINE_AA);
    cv::putText(view, text, origin, kFont, m.font_scale, Color(color), m.thickness, cv::LINE_AA);
}

namespace {

constexpr double kLegendTextPx = 13.0;
constexpr double kLegendRowPx = 22.0;
constexpr double kLegendPadPx = 8.0;
constexpr double kLegendSamplePx = 28.0;

}  // namespace

std::pair<int, int> LegendSize(const std::vector<LegendEntry>& entries, double scale) {
    if (entries.empty()) return {0, 0};
    const int row = Px(kLegendRowPx, scale), pad = Px(kLegendPadPx, scale);
    int text_w = 0;
    for (const LegendEntry& e : entries) {
        text_w = std::max(text_w, Measure(e.label, kLegendTextPx, scale).size.width);
    }
    return {3 * pad + Px(kLegendSamplePx, scale) + text_w,
            2 * pad + row * static_cast<int>(entries.size())};
}

void DrawLegend(const std::vector<LegendEntry>& entries, int x, int y, double scale, Image* image) {
    if (entries.empty()) return;
    const double text_px = kLegendTextPx;
    const int row = Px(kLegendRowPx, scale), pad = Px(kLegendPadPx, scale);
    const int sample = Px(kLegendSamplePx, scale);
    const auto [box_w, box_h] = LegendSize(entries, scale);
    cv::Mat view = View(image);
    const cv::Rect box(x, y, box_w, box_h);
    cv::Mat roi = view(box & cv::Rect(0, 0, view.cols, view.rows));
    roi.convertTo(roi, -1, 0.25, 0.75 * 255.0);  // translucent white
    cv::rectangle(view, box, cv::Scalar(120, 120, 120), Px(1.0, scale));
    for (size_t k = 0; k < entries.size(); ++k) {
        const LegendEntry& e = entries[k];
        const int cy = y + pad + row * static_cast<int>(k) + row / 2;
        const int x0 = x + pad;
        if (e.kind == LegendEntry::Kind::kLine) {
            if (e.outlined) {
                cv::line(view, {x0, cy}, {x0 + sample, cy}, cv::Scalar(30, 30, 30), Px(5.0, scale),
                         cv::LINE_AA);
            }
            cv::line(view, {x0, cy}, {x0 + sample, cy}, Color(e.color), Px(3.0, scale),
                     cv::LINE_AA);
        } else {
            MarkerAt(x0 + 0.5 * sample + 0.5, cy + 0.5, e.marker, e.color, 12.0, scale, image);
        }
        const TextMetrics m = Measure(e.label, text_px, scale);
        DrawText(e.label, x0 + sample + pad, cy - m.size.height / 2, {20, 20, 20}, text_px, scale,
                 image);
    }
}

void DrawScaleBar(const Camera& camera, double scale, Image* image) {
    if (camera.projection != Camera::Projection::kOrthographic) return;
    const double length_m = NiceStep(0.2 * image->width() * camera.metres_per_pixel);
    const int length_px = static_cast<int>(std::lround(length_m / camera.metres_per_pixel));
    const int x0 = Px(20.0, scale), y0 = image->height() - Px(24.0, scale);
    const int tick = Px(6.0, scale), thick = Px(3.0, scale);
    cv::Mat view = View(image);
    const cv::Scalar black(20, 20, 20);
    cv::line(view, {x0, y0}, {x0 + length_px, y0}, black, thick);
    cv::line(view, {x0, y0 - tick}, {x0, y0 + tick}, black, thick);
    cv::line(view, {x0 + length_px, y0 - tick}, {x0 + length_px, y0 + tick}, black, thick);
    char label[32];
    std::snprintf(label, sizeof(label), "%g m", length_m);
    const TextMetrics m = Measure(label, 13.0, scale);
    DrawText(label, x0 + length_px / 2 - m.size.width / 2,
             y0 - tick - Px(4.0, scale) - m.size.height, {20, 20, 20}, 13.0, scale, image);
}

void DrawNorthArrow(double scale, Image* image) {
    cv::Mat view = View(image);
    const int x = image->width() - Px(30.0, scale), y = Px(18.0, scale);
    const int len = Px(30.0, scale);
    cv::arrowedLine(view, {x, y + len + Px(16.0, scale)}, {x, y + Px(16.0, scale)},
                    cv::Scalar(20, 20, 20), Px(2.0, scale), cv::LINE_AA, 0, 0.35);
    const TextMetrics m = Measure("N", 13.0, scale);
    DrawText("N", x - m.size.width / 2, y - Px(2.0, scale), {20, 20, 20}, 13.0, scale, image);
}

void DrawColorBar(ColorBy color_by, double value_min, double value_max, const std::string& title,
                  int digits, double scale, Image* image) {
    cv::Mat view = View(image);
    const int bar_w = Px(14.0, scale);
    const int bar_h = std::max(Px(60.0, scale), image->height() * 2 / 5);
    const int x0 = image->width() - Px(70.0, scale);
    const int y0 = (image->height() - bar_h) / 2;
    for (int j = 0; j < bar_h; ++j) {
        const Rgb c = ColorMap(color_by, 1.0 - static_cast<double>(j) / std::max(1, bar_h - 1));
        cv::line(view, {x0, y0 + j}, {x0 + bar_w - 1, y0 + j}, Color(c), 1);
    }
    cv::rectangle(view, cv::Rect(x0, y0, bar_w, bar_h), cv::Scalar(60, 60, 60), Px(1.0, scale));
    auto label = [&](double value, int y) {
        char text[32];
        std::snprintf(text, sizeof(text), "%.*f", digits, value);
        const TextMetrics m = Measure(text, 12.0, scale);
        DrawText(text, x0 + bar_w + Px(4.0, scale), y - m.size.height / 2, {20, 20, 20}, 12.0,
                 scale, image);
    };
    label(value_max, y0);
    label(0.5 * (value_min + value_max), y0 + bar_h / 2);
    label(value_min, y0 + bar_h);
    const TextMetrics m = Measure(title, 12.0, scale);
    DrawText(title, std::min(x0, image->width() - m.size.width - Px(4.0, scale)),
             y0 - m.size.height - Px(10.0, scale), {20, 20, 20}, 12.0, scale, image);
}

}  // namespace sonarmap::render
