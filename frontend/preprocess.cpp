#include "frontend/preprocess.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "frontend/voxel_hash_map.hpp"

namespace sonarmap::frontend {
namespace {

bool InRange(double range_m, const PreprocessConfig& config) {
    return std::isfinite(range_m) && range_m >= config.range_min_m && range_m <= config.range_max_m;
}

// The line through the ranges of pixel (px, py)'s column neighbours on the same surface as its
// range r (preprocess.hpp): the fitted range at the pixel's axis and its change per row. False
// when fewer than 3 neighbours qualify (an edge, the image border): the pixel cannot be judged.
struct ColumnFit {
    double at_axis_m = 0.0;
    double per_row_m = 0.0;
};

bool FitColumn(const RangeImage& image, int px, int py, double r, const PreprocessConfig& config,
               ColumnFit* fit) {
    const int rows = config.column_fit_rows;
    double n = 0.0, sum_d = 0.0, sum_dd = 0.0, sum_r = 0.0, sum_dr = 0.0;
    for (int d = -rows; d <= rows; ++d) {
        const int qy = py + d;
        if (d == 0 || qy < 0 || qy >= image.height) continue;
        const double rq = image.at(px, qy);
        const double tolerance_m =
            config.neighbour_tolerance_m + config.column_fit_tolerance_ratio * r * std::abs(d);
        if (!(rq > 0.0) || std::abs(rq - r) > tolerance_m) continue;
        n += 1.0, sum_d += d, sum_dd += d * d, sum_r += rq, sum_dr += d * rq;
    }
    const double det = n * sum_dd - sum_d * sum_d;
    if (n < 3.0 || !(det > 0.0)) return false;
    fit->at_axis_m = (sum_dd * sum_r - sum_d * sum_dr) / det;
    fit->per_row_m = (n * sum_dr - sum_d * sum_r) / det;
    return true;
}

// The footprint test: true when r misses the fit by more than the allowed share of a row's
// range change.
bool OffAxis(const ColumnFit& fit, double r, const PreprocessConfig& config) {
    return std::abs(r - fit.at_axis_m) >
           config.column_fit_tolerance_rows * std::abs(fit.per_row_m) + config.column_fit_noise_m;
}

// The row offset where the fit meets r, (r - r_fit) g / (g^2 + noise^2) (a surface met head-on,
// g -> 0, says nothing about the offset), within +-column_fit_reangle_rows; 0 where the surface
// is grazed (|g| > column_fit_reangle_max_m_per_row).
double ReangleRows(const ColumnFit& fit, double r, const PreprocessConfig& config) {
    const double g = fit.per_row_m;
    if (std::abs(g) > config.column_fit_reangle_max_m_per_row) return 0.0;
    const double noise = config.column_fit_noise_m;
    const double denominator = g * g + noise * noise;
    if (!(denominator > 0.0)) return 0.0;  // column_fit_noise_m 0 on a head-on surface
    const double rows = (r - fit.at_axis_m) * g / denominator;
    return std::clamp(rows, -config.column_fit_reangle_rows, config.column_fit_reangle_rows);
}

}  // namespace

std::vector<Eigen::Vector3d> PixelDirections(const SensorModel& sensor) {
    std::vector<Eigen::Vector3d> directions;
    directions.reserve(static_cast<size_t>(sensor.width) * static_cast<size_t>(sensor.height));
    for (int py = 0; py < sensor.height; ++py) {
        for (int px = 0; px < sensor.width; ++px) directions.push_back(sensor.Direction(px, py));
    }
    return directions;
}

std::vector<Eigen::Vector3d> Preprocess(const Scan& scan, const SensorModel& sensor,
                                        const PreprocessConfig& config) {
    return Preprocess(scan, sensor, {}, config);
}

namespace {

// Neighbourhood test: pixel (px, py) with range r survives when at least min_neighbours of its
// 8 neighbours q hold a return with |r_q - r| <= tol_m + tol_ratio * r. Row py's survivors, in
// pixel order, appended to `points`.
void PreprocessRow(const RangeImage& image, int py, const SensorModel& sensor,
                   const std::vector<Eigen::Vector3d>& directions, const PreprocessConfig& config,
                   std::vector<Eigen::Vector3d>* points) {
    // p = r d(px, py) (SensorModel::PixelToPoint), d from the table when it fits the image.
    const bool tabulated = directions.size() == static_cast<size_t>(image.width) * image.height;
    for (int px = 0; px < image.width; ++px) {
        const double r = image.at(px, py);
        if (!InRange(r, config)) continue;
        const double tolerance_m =
            config.neighbour_tolerance_m + config.neighbour_tolerance_ratio * r;
        int neighbours = 0;
        for (int dy = -1; dy <= 1 && neighbours < config.min_neighbours; ++dy) {
            const int qy = py + dy;
            if (qy < 0 || qy >= image.height) continue;
            for (int dx = -1; dx <= 1; ++dx) {
                const int qx = px + dx;
                if ((dx == 0 && dy == 0) || qx < 0 || qx >= image.width) continue;
                const double rq = image.at(qx, qy);
                if (rq > 0.0 && std::abs(rq - r) <= tolerance_m) ++neighbours;
            }
        }
        if (neighbours < config.min_neighbours) continue;
        double rows_off = 0.0;
        if (config.column_fit_rows > 0) {
            ColumnFit fit;
            if (FitColumn(image, px, py, r, config, &fit)) {
                if (OffAxis(fit, r, config)) continue;
                if (config.column_fit_reangle_rows > 0.0) rows_off = ReangleRows(fit, r, config);
            }
        }
        if (rows_off == 0.0) {
            points->push_back(tabulated ? r * directions[static_cast<size_t>(py) * image.width + px]
                                        : sensor.PixelToPoint(px, py, r));
            continue;
        }
        // Re-angled between two rows of the table: their directions are 0.6 deg apart, so the
        // normalised blend is the direction at py + rows_off to ~1e-7 rad.
        const double y = py + rows_off;
        const int y0 = static_cast<int>(std::floor(y));
        if (!tabulated || y0 < 0 || y0 + 1 >= image.height) {
            points->push_back(sensor.PixelToPoint(px, y, r));
            continue;
        }
        const double f = y - y0;
        const size_t at = static_cast<size_t>(y0) * image.width + px;
        points->push_back(
            r * ((1.0 - f) * directions[at] + f * directions[at + image.width]).normalized());
    }
}

}  // namespace

std::vector<Eigen::Vector3d> Preprocess(const Scan& scan, const SensorModel& sensor,
                                        const std::vector<Eigen::Vector3d>& directions,
                                        const PreprocessConfig& config) {
    std::vector<Eigen::Vector3d> points;
    if (!scan.range.empty()) {
        // Rows in parallel (each reads the image, writes its own list), joined in row order:
        // the same points in the same order as one pass. This runs on the odometry's thread
        // before each registration; one pass was ~10 % of a sonar-only run's time on it.
        const RangeImage& image = scan.range;
        std::vector<std::vector<Eigen::Vector3d>> rows(static_cast<size_t>(image.height));
        tbb::parallel_for(tbb::blocked_range<int>(0, image.height, 4),
                          [&](const tbb::blocked_range<int>& range) {
                              for (int py = range.begin(); py != range.end(); ++py) {
                                  std::vector<Eigen::Vector3d>& row = rows[static_cast<size_t>(py)];
                                  row.reserve(static_cast<size_t>(image.width));
                                  PreprocessRow(image, py, sensor, directions, config, &row);
                              }
                          });
        size_t total = 0;
        for (const std::vector<Eigen::Vector3d>& row : rows) total += row.size();
        points.reserve(total);
        for (const std::vector<Eigen::Vector3d>& row : rows) {
            points.insert(points.end(), row.begin(), row.end());
        }
        return points;
    }
    points.reserve(scan.points.size());
    for (const Eigen::Vector3f& p : scan.points) {
        const Eigen::Vector3d p_sonar = p.cast<double>();
        if (!p_sonar.allFinite() || !InRange(p_sonar.norm(), config)) continue;
        points.push_back(p_sonar);
    }
    return points;
}

std::vector<Eigen::Vector3d> VoxelDownsample(const std::vector<Eigen::Vector3d>& points,
                                             double voxel_m) {
    std::vector<Eigen::Vector3d> kept;
    const std::vector<size_t> indices = VoxelDownsampleIndices(points, voxel_m);
    kept.reserve(indices.size());
    for (const size_t i : indices) kept.push_back(points[i]);
    return kept;
}

std::vector<size_t> VoxelDownsampleIndices(const std::vector<Eigen::Vector3d>& points,
                                           double voxel_m) {
    // The voxels seen so far: an open-addressing set of packed keys (21 bits an axis, as
    // VoxelHashMap's), power-of-two size at least twice the points; the first point of each
    // voxel is kept, in input order.
    constexpr std::uint64_t kMask = (std::uint64_t{1} << 21) - 1;
    constexpr std::uint64_t kFree = ~std::uint64_t{0};
    size_t size = 16;
    while (size < 2 * points.size()) size *= 2;
    std::vector<std::uint64_t> seen(size, kFree);
    std::vector<size_t> kept;
    kept.reserve(points.size());
    for (size_t i = 0; i < points.size(); ++i) {
        const Voxel v = ToVoxel(points[i], voxel_m);
        const std::uint64_t key = ((static_cast<std::uint64_t>(v.x()) & kMask) << 42) |
                                  ((static_cast<std::uint64_t>(v.y()) & kMask) << 21) |
                                  (static_cast<std::uint64_t>(v.z()) & kMask);
        size_t slot = VoxelHash{}(v) & (size - 1);
        while (seen[slot] != kFree && seen[slot] != key) slot = (slot + 1) & (size - 1);
        if (seen[slot] == key) continue;
        seen[slot] = key;
        kept.push_back(i);
    }
    return kept;
}

}  // namespace sonarmap::frontend
