#include "volume/vdb_io.hpp"

#include <unistd.h>

#include <cstdio>
#include <exception>

#include "volume/grid_handle.hpp"
#include "volume/grids.hpp"

namespace sonarmap::volume {
namespace {

void PutDouble(openvdb::MetaMap* m, const std::string& key, double v) {
    m->insertMeta("sonarmap_" + key, openvdb::DoubleMetadata(v));
}

bool GetDouble(const openvdb::MetaMap& m, const std::string& key, double* v) {
    const auto meta = m.getMetadata<openvdb::DoubleMetadata>("sonarmap_" + key);
    if (!meta) return false;
    *v = meta->value();
    return true;
}

}  // namespace

Grids Grids::Create(double voxel_size_m, float truncation_m) {
    InitializeOpenVdb();
    Grids g;
    const auto xform = openvdb::math::Transform::createLinearTransform(voxel_size_m);
    g.tsdf = openvdb::FloatGrid::create(truncation_m);
    g.tsdf->setName("tsdf");
    g.tsdf->setGridClass(openvdb::GRID_LEVEL_SET);
    g.weight = openvdb::FloatGrid::create(0.0f);
    g.weight->setName("weight");
    g.occupancy = openvdb::FloatGrid::create(0.0f);
    g.occupancy->setName("occupancy");
    for (auto* grid : {g.tsdf.get(), g.weight.get(), g.occupancy.get()}) grid->setTransform(xform);
    return g;
}

Grids Grids::DeepCopy() const {
    return {tsdf->deepCopy(), weight->deepCopy(), occupancy->deepCopy()};
}

void InitializeOpenVdb() { openvdb::initialize(); }

Status WriteVdb(const std::string& path, const Grids& grids, const VdbMetadata& metadata) {
    InitializeOpenVdb();
    openvdb::MetaMap meta;
    meta.insertMeta("sonarmap_version", openvdb::StringMetadata(metadata.sonarmap_version));
    PutDouble(&meta, "voxel_size_m", metadata.voxel_size_m);
    PutDouble(&meta, "truncation_m", metadata.truncation_m);
    const SensorModel& s = metadata.sensor;
    PutDouble(&meta, "sensor_width", s.width);
    PutDouble(&meta, "sensor_height", s.height);
    PutDouble(&meta, "sensor_fov_horizontal_deg", s.fov_horizontal_deg);
    PutDouble(&meta, "sensor_fov_vertical_deg", s.fov_vertical_deg);
    PutDouble(&meta, "sensor_beam_width_horizontal_deg", s.beam_width_horizontal_deg);
    PutDouble(&meta, "sensor_beam_width_vertical_deg", s.beam_width_vertical_deg);
    PutDouble(&meta, "sensor_range_min_m", s.range_min_m);
    PutDouble(&meta, "sensor_range_max_m", s.range_max_m);
    PutDouble(&meta, "sensor_range_scale_m", s.range_scale_m);
    PutDouble(&meta, "sensor_rate_hz", s.rate_hz);
    PutDouble(&meta, "sensor_frequency_hz", s.frequency_hz);
    for (const auto& [k, v] : metadata.extra) {
        meta.insertMeta("extra_" + k, openvdb::StringMetadata(v));
    }
    const std::string tmp = path + ".tmp." + std::to_string(::getpid());
    try {
        openvdb::io::File file(tmp);
        openvdb::GridCPtrVec out{grids.tsdf, grids.weight, grids.occupancy};
        file.write(out, meta);
        file.close();
    } catch (const std::exception& e) {
        std::remove(tmp.c_str());
        return IoError(path + ": cannot write: " + e.what());
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        std::remove(tmp.c_str());
        return IoError(path + ": cannot rename the temporary file into place");
    }
    return Status::Ok();
}

Status ReadVdb(const std::string& path, Grids* grids, VdbMetadata* metadata) {
    InitializeOpenVdb();
    try {
        openvdb::io::File file(path);
        file.open();
        const openvdb::MetaMap::Ptr meta = file.getMetadata();
        Grids g;
        for (const char* name : {"tsdf", "weight", "occupancy"}) {
            if (!file.hasGrid(name)) return ParseError(path + ": no grid \"" + name + "\"");
            auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid(name));
            if (!grid) return ParseError(path + ": grid \"" + name + "\" is not a float grid");
            (std::string(name) == "tsdf"     ? g.tsdf
             : std::string(name) == "weight" ? g.weight
                                             : g.occupancy) = grid;
        }
        file.close();
        VdbMetadata m;
        const auto version = meta->getMetadata<openvdb::StringMetadata>("sonarmap_version");
        if (!version) return ParseError(path + ": not a sonarmap map (no sonarmap_version)");
        m.sonarmap_version = version->value();
        double v[13];
        const char* keys[13] = {"voxel_size_m",
                                "truncation_m",
                                "sensor_width",
                                "sensor_height",
                                "sensor_fov_horizontal_deg",
                                "sensor_fov_vertical_deg",
                                "sensor_beam_width_horizontal_deg",
                                "sensor_beam_width_vertical_deg",
                                "sensor_range_min_m",
                                "sensor_range_max_m",
                                "sensor_range_scale_m",
                                "sensor_rate_hz",
                                "sensor_frequency_hz"};
        for (int i = 0; i < 13; ++i) {
            if (!GetDouble(*meta, keys[i], &v[i])) {
                return ParseError(path + ": metadata key sonarmap_" + keys[i] + " is missing");
            }
        }
        m.voxel_size_m = v[0], m.truncation_m = v[1];
        m.sensor.width = static_cast<int>(v[2]), m.sensor.height = static_cast<int>(v[3]);
        m.sensor.fov_horizontal_deg = v[4], m.sensor.fov_vertical_deg = v[5];
        m.sensor.beam_width_horizontal_deg = v[6], m.sensor.beam_width_vertical_deg = v[7];
        m.sensor.range_min_m = v[8], m.sensor.range_max_m = v[9];
        m.sensor.range_scale_m = v[10], m.sensor.rate_hz = v[11], m.sensor.frequency_hz = v[12];
        for (auto it = meta->beginMeta(); it != meta->endMeta(); ++it) {
            if (it->first.rfind("extra_", 0) == 0) m.extra[it->first.substr(6)] = it->second->str();
        }
        *grids = g;
        *metadata = m;
    } catch (const std::exception& e) {
        return IoError(path + ": cannot read: " + e.what());
    }
    return Status::Ok();
}

}  // namespace sonarmap::volume

namespace sonarmap::volume {

void GridsDeleter::operator()(Grids* grids) const { delete grids; }

GridsPtr CreateGrids(double voxel_size_m, float truncation_m) {
    return GridsPtr(new Grids(Grids::Create(voxel_size_m, truncation_m)));
}

GridCounts CountGrids(const Grids& grids) {
    GridCounts c;
    c.tsdf_voxels = grids.weight->tree().activeVoxelCount();
    c.occupancy_leaves = grids.occupancy->tree().leafCount();
    c.occupancy_tiles = grids.occupancy->tree().activeTileCount();
    c.memory_bytes = grids.tsdf->tree().memUsage() + grids.weight->tree().memUsage() +
                     grids.occupancy->tree().memUsage();
    return c;
}

void PruneUniformOccupancy(Grids* grids) { grids->occupancy->tree().prune(0.0f); }

VoxelValues VoxelAt(const Grids& grids, const Eigen::Vector3d& p_world) {
    const openvdb::Coord ijk = grids.tsdf->transform().worldToIndexNodeCentered(
        openvdb::Vec3d(p_world.x(), p_world.y(), p_world.z()));
    return {grids.tsdf->tree().getValue(ijk), grids.weight->tree().getValue(ijk),
            grids.occupancy->tree().getValue(ijk)};
}

}  // namespace sonarmap::volume
