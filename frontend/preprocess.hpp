// Scan preprocessing for registration: no-return pixels dropped, ranges cropped, isolated
// pixels removed by a range-image neighbourhood test, and (as configured) returns whose echo
// came from off the beam's axis removed by a footprint test, the rest re-angled. The result stays
// dense: sonar scans hold 5-12 k returns, not LiDAR's 100 k, so every surviving point is a
// registration source point; only what enters the local map is downsampled (VoxelDownsample).
//
// The footprint test. A beam is 2.4 deg tall and its pixels are 0.625 deg apart, so a column
// samples a surface about four times per beam height. The sensor reports the strongest echo
// of the whole footprint; on a surface met at a slant the footprint spans a range of ranges,
// and the echo that wins may come from up to +-1.8 deg off the axis (fading decides). Placed
// on the axis, such a point sits r x the offset off the surface: ~0.1 m at 8 m for a row's
// worth. Its neighbours' footprints overlap it, and most of their echoes come from near their
// axes, so the line through the neighbours' ranges (row offset d = -k..k, d != 0, on the same
// surface) predicts the range at the pixel's axis, r_fit, and its change per row, g. The
// return is dropped when
//   |r - r_fit| > column_fit_tolerance_rows |g| + column_fit_noise_m
// i.e. when its echo came from more than that share of a row off the axis. A pixel with fewer
// than 3 such neighbours (an edge, the image border) is kept. "On the same surface" is judged
// against the pixel's own range (neighbour_tolerance_m + column_fit_tolerance_ratio r |d|), so
// on a surface met so obliquely that its range grows by more than about that per row (~0.5 m a
// row at 10 m), an off-axis echo's far-side neighbours drop out and it is kept too. On simulated
// cavern scans it drops ~22 % of the returns. What it is for: sonar-only odometry tips over
// where a view fixes the tilt poorly, and the scattered grazing points are what tips it
// (docs/benchmarks.md, "Session 30": with one ray per beam, no footprint, cavern sonar-only RTE
// is 0.53 % against 4.64 %).
//
// Re-angling (column_fit_reangle_rows > 0). A return the test keeps still came from up to 0.6
// rows off its axis. Where the line through its neighbours' ranges meets its range, it came
// from: t = (r - r_fit) g / (g^2 + column_fit_noise_m^2) rows off the axis (the noise term: a
// surface met head-on, g -> 0, says nothing about t), clamped to +-column_fit_reangle_rows, and
// the point is placed at r along the direction of row py + t. Only where |g| <=
// column_fit_reangle_max_m_per_row: re-angling the grazed returns too tipped the 700 m cave
// (docs/benchmarks.md, "Session 31"; why is not settled: a line through 1 / r, which is exact
// on a plane, tipped it as well).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/scan.hpp"
#include "core/sensor_model.hpp"
#include "frontend/config.hpp"

namespace sonarmap::frontend {

// Points of `scan` in the sonar frame (p_sonar, metres). A range image is filtered as above;
// unstructured points are only cropped by range. Non-finite ranges and points are dropped.
std::vector<Eigen::Vector3d> Preprocess(const Scan& scan, const SensorModel& sensor,
                                        const PreprocessConfig& config);

// The unit direction of every pixel of `sensor`'s range image, row-major
// (SensorModel::Direction(px, py)): what Preprocess computes per return, once per sensor.
std::vector<Eigen::Vector3d> PixelDirections(const SensorModel& sensor);

// As above with `directions` = PixelDirections(sensor) (borrowed): the same points, without two
// sine-cosine pairs per return.
std::vector<Eigen::Vector3d> Preprocess(const Scan& scan, const SensorModel& sensor,
                                        const std::vector<Eigen::Vector3d>& directions,
                                        const PreprocessConfig& config);

// One point per cell of a `voxel_m` grid (the first one seen), in input order.
std::vector<Eigen::Vector3d> VoxelDownsample(const std::vector<Eigen::Vector3d>& points,
                                             double voxel_m);
// The same as indices into `points`, increasing.
std::vector<size_t> VoxelDownsampleIndices(const std::vector<Eigen::Vector3d>& points,
                                           double voxel_m);

}  // namespace sonarmap::frontend
