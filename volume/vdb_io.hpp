// .vdb files of a map: the grids "tsdf", "weight" and "occupancy" plus file metadata
// (sonarmap version, voxel size, truncation, sensor model, free-form keys). Written atomically:
// a temporary file in the same folder, renamed over the target when complete.
#pragma once

#include <map>
#include <string>

#include "core/sensor_model.hpp"
#include "core/status.hpp"

namespace sonarmap::volume {

struct Grids;

struct VdbMetadata {
    std::string sonarmap_version;
    double voxel_size_m = 0.0;
    double truncation_m = 0.0;
    SensorModel sensor;
    std::map<std::string, std::string> extra;
};

[[nodiscard]] Status WriteVdb(const std::string& path, const Grids& grids,
                              const VdbMetadata& metadata);
// Fails (naming the file) when it is missing, unreadable, or lacks a grid or a key.
[[nodiscard]] Status ReadVdb(const std::string& path, Grids* grids, VdbMetadata* metadata);

}  // namespace sonarmap::volume
