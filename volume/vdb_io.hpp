// .vdb files of a map: the grids "tsdf", "weight" and "occupancy" plus file metadata
// (sonarmap version, voxel size, truncation, sensor model, free-form keys), then one line of
// sonarmap's own, "SONARMAP-CRC32:" and the CRC-32 of the bytes before it (other VDB tools
// never read past the grids). Written atomically: a temporary file in the same folder, renamed
// over the target when complete.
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
// Fails (naming the file) when it is missing or unreadable; when its checksum line is missing
// (cut short, or not written by sonarmap) or does not match (damaged), before OpenVDB reads
// it; when OpenVDB's reader crashes, hangs or asks for unbounded memory on it (a file changed
// and signed again: OpenVDB parses the bytes only in a child process, core/isolated.hpp, which
// sends the grids back as flat leaves and tiles, rebuilt here with checked reads); when it
// lacks a grid or a key; when a grid's
// voxels are not the metadata's (size, an axis-aligned frame at the origin) or it holds a
// non-finite value or a negative weight. The values of the metadata are checked by the volume
// that takes them (SonarVolume::Load: VolumeConfig and SensorModel).
[[nodiscard]] Status ReadVdb(const std::string& path, Grids* grids, VdbMetadata* metadata);

}  // namespace sonarmap::volume
