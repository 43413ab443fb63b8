// Line plots (the position error along a dive): axes with 1-2-5 ticks, one polyline a series,
// vertical marks (loop closures), a legend.
#pragma once

#include <string>
#include <vector>

#include "core/status.hpp"
#include "render/image.hpp"

namespace sonarmap::render {

struct PlotSeries {
    std::string label;
    std::vector<double> x;  // increasing is not required; drawn in the given order
    std::vector<double> y;  // same length as x
    Rgb color;
    double thickness_px = 2.0;
};

struct PlotMarks {
    std::string label;      // in the legend
    std::vector<double> x;  // a dashed vertical line at each
    Rgb color;
};

struct PlotOptions {
    std::string title;
    std::string x_label;
    std::string y_label;
    ImageSize size;
    double scale = 1.0;       // drawing scale (2 for a 2x supersampled picture)
    bool y_from_zero = true;  // the y axis starts at 0 (errors)
};

// Errors: no series, a series with x and y of different lengths or fewer than 2 points, a
// value that is not finite, an image size outside the limits of render/image.hpp.
[[nodiscard]] Result<Image> PlotLines(const std::vector<PlotSeries>& series,
                                      const std::vector<PlotMarks>& marks,
                                      const PlotOptions& options);

}  // namespace sonarmap::render
