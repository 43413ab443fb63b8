#include "render/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "render/draw.hpp"

namespace sonarmap::render {
namespace {

std::string TickLabel(double value, double step) {
    const int digits = step >= 1.0 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
    char text[32];
    std::snprintf(text, sizeof(text), "%.*f", digits, std::abs(value) < 1e-12 ? 0.0 : value);
    return text;
}

cv::Scalar Color(Rgb c) { return cv::Scalar(c.r, c.g, c.b); }

}  // namespace

Result<Image> PlotLines(const std::vector<PlotSeries>& series, const std::vector<PlotMarks>& marks,
                        const PlotOptions& options) {
    if (series.empty()) return InvalidArgument("plot: no series to draw");
    const double s = options.scale;
    if (!(s >= 1.0 && s <= 4.0)) return InvalidArgument("plot: scale must be in [1, 4]");
    const int width = static_cast<int>(std::lround(options.size.width * s));
    const int height = static_cast<int>(std::lround(options.size.height * s));
    if (options.size.width < kMinImageSide || options.size.height < kMinImageSide ||
        options.size.width > kMaxImageSide || options.size.height > kMaxImageSide) {
        return InvalidArgument("plot: image size out of range");
    }
    double x_min = std::numeric_limits<double>::infinity(), x_max = -x_min;
    double y_min = x_min, y_max = -x_min;
    for (const PlotSeries& line : series) {
        if (line.x.size() != line.y.size()) {
            return InvalidArgument("plot: series '" + line.label + "' has " +
                                   std::to_string(line.x.size()) + " x and " +
                                   std::to_string(line.y.size()) + " y values");
        }
        if (line.x.size() < 2) {
            return InvalidArgument("plot: series '" + line.label + "' needs at least 2 points");
        }
        for (size_t i = 0; i < line.x.size(); ++i) {
            if (!std::isfinite(line.x[i]) || !std::isfinite(line.y[i])) {
                return InvalidArgument("plot: series '" + line.label + "' point " +
                                       std::to_string(i) + " is not finite");
            }
            x_min = std::min(x_min, line.x[i]);
            x_max = std::max(x_max, line.x[i]);
            y_min = std::min(y_min, line.y[i]);
            y_max = std::max(y_max, line.y[i]);
        }
    }
    if (options.y_from_zero) y_min = std::min(0.0, y_min);
    if (!(x_max > x_min)) x_max = x_min + 1.0;
    if (!(y_max > y_min)) y_max = y_min + 1.0;
    const double y_step = NiceStep((y_max - y_min) / 5.0);
    y_max = std::ceil(y_max / y_step - 1e-9) * y_step;
    y_min = std::floor(y_min / y_step + 1e-9) * y_step;
    const double x_step = NiceStep((x_max - x_min) / 8.0);
    x_max = x_min + std::ceil((x_max - x_min) / x_step - 1e-9) * x_step;

    Image image(width, height, {255, 255, 255});
    cv::Mat view(height, width, CV_8UC3, image.data());
    auto px = [s](double v) { return std::max(1, static_cast<int>(std::lround(v * s))); };
    const int left = px(70), right = px(20), top = px(40), bottom = px(56);
    const cv::Rect frame(left, top, width - left - right, height - top - bottom);
    auto to_u = [&](double x) { return frame.x + (x - x_min) / (x_max - x_min) * frame.width; };
    auto to_v = [&](double y) {
        return frame.y + frame.height - (y - y_min) / (y_max - y_min) * frame.height;
    };
    auto point = [](double u, double v) {
        return cv::Point(static_cast<int>(std::lround(u * 16)),
                         static_cast<int>(std::lround(v * 16)));
    };
    const Rgb ink{30, 30, 30};

    // Grid and tick labels.
    for (double y = y_min; y <= y_max + 0.5 * y_step; y += y_step) {
        const int v = static_cast<int>(std::lround(to_v(y)));
        cv::line(view, {frame.x, v}, {frame.x + frame.width, v}, cv::Scalar(225, 225, 225), px(1));
        const std::string label = TickLabel(y, y_step);
        const int text_w = static_cast<int>(label.size()) * px(7);
        DrawText(label, frame.x - text_w - px(8), v - px(6), ink, 11.0, s, &image);
    }
    for (double x = std::ceil(x_min / x_step - 1e-9) * x_step; x <= x_max + 1e-9; x += x_step) {
        const int u = static_cast<int>(std::lround(to_u(x)));
        cv::line(view, {u, frame.y}, {u, frame.y + frame.height}, cv::Scalar(225, 225, 225), px(1));
        const std::string label = TickLabel(x, x_step);
        DrawText(label, u - static_cast<int>(label.size()) * px(7) / 2,
                 frame.y + frame.height + px(6), ink, 11.0, s, &image);
    }

    // Vertical marks, dashed.
    for (const PlotMarks& m : marks) {
        for (double x : m.x) {
            if (!std::isfinite(x) || x < x_min || x > x_max) continue;
            const double u = to_u(x);
            const double dash = 6.0 * s;
            for (double v = frame.y; v < frame.y + frame.height; v += 2.0 * dash) {
                cv::line(view, point(u, v),
                         point(u, std::min(v + dash, double(frame.y + frame.height))),
                         Color(m.color), px(1.0), cv::LINE_AA, 4);
            }
        }
    }

    // Series.
    for (const PlotSeries& line : series) {
        std::vector<cv::Point> points;
        points.reserve(line.x.size());
        for (size_t i = 0; i < line.x.size(); ++i)
            points.push_back(point(to_u(line.x[i]), to_v(line.y[i])));
        cv::polylines(view, points, false, Color(line.color), px(line.thickness_px), cv::LINE_AA,
                      4);
    }
    cv::rectangle(view, frame, Color(ink), px(1));

    // Labels, title, legend.
    DrawText(options.x_label,
             frame.x + frame.width / 2 - static_cast<int>(options.x_label.size()) * px(7) / 2,
             height - px(24), ink, 13.0, s, &image);
    DrawText(options.y_label, px(8), px(14), ink, 13.0, s, &image);
    DrawText(options.title,
             frame.x + frame.width / 2 - static_cast<int>(options.title.size()) * px(8) / 2, px(12),
             ink, 15.0, s, &image);
    std::vector<LegendEntry> entries;
    for (const PlotSeries& line : series) entries.push_back({line.label, line.color});
    for (const PlotMarks& m : marks) {
        if (!m.x.empty()) entries.push_back({m.label, m.color});
    }
    DrawLegend(entries, frame.x + px(10), frame.y + px(10), s, &image);
    return image;
}

}  // namespace sonarmap::render
