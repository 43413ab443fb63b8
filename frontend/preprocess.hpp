// Scan preprocessing for registration: no-return pixels dropped, ranges cropped, isolated
// pixels removed by a range-image neighbourhood test. The result stays dense: sonar scans hold
// 5-12 k returns, not LiDAR's 100 k, so every surviving point is a registration source point;
// only what enters the local map is downsampled (VoxelDownsample).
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
