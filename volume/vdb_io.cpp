#include "volume/vdb_io.hpp"

#include <openvdb/io/Stream.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include "core/isolated.hpp"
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

// A grid of a map file that the volume can use as it is: the voxel size the metadata gives, on
// an axis-aligned uniform transform (the one Grids::Create makes), and finite values (weights
// also >= 0). Otherwise the reason, naming the grid; "" when it is fine.
std::string GridProblem(const openvdb::FloatGrid& grid, double voxel_size_m) {
    const std::string name = "grid \"" + grid.getName() + "\"";
    const openvdb::math::Transform& xform = grid.transform();
    if (!xform.isLinear() || !xform.hasUniformScale()) return name + " has a non-uniform transform";
    const double size = xform.voxelSize()[0];
    if (!(std::abs(size - voxel_size_m) <= 1e-9 * voxel_size_m)) {
        return name + " has " + std::to_string(size) + " m voxels, the metadata says " +
               std::to_string(voxel_size_m) + " m";
    }
    const openvdb::Vec3d origin = xform.indexToWorld(openvdb::Vec3d(0.0));
    const openvdb::Vec3d unit_x = xform.indexToWorld(openvdb::Vec3d(1.0, 0.0, 0.0)) - origin;
    if (origin != openvdb::Vec3d(0.0) || !(std::abs(unit_x[0] - size) <= 1e-9 * size)) {
        return name + " is moved or rotated against the map's frame";
    }
    const bool weight = grid.getName() == "weight";
    if (!std::isfinite(grid.background())) return name + " has a non-finite background value";
    for (auto it = grid.cbeginValueOn(); it; ++it) {
        const float v = *it;
        if (!std::isfinite(v) || (weight && v < 0.0f)) {
            const openvdb::Coord c = it.getCoord();
            return name + " holds " + std::to_string(v) + " at voxel (" + std::to_string(c.x()) +
                   ", " + std::to_string(c.y()) + ", " + std::to_string(c.z()) + ")";
        }
    }
    return "";
}

// A map file ends in this line, after OpenVDB's bytes: "SONARMAP-CRC32:" and the CRC-32
// (zlib) of everything before it, 8 hex digits. OpenVDB reads the grids at the offsets its own
// header gives and never looks past the last grid, so other VDB tools read the file as before.
// OpenVDB itself checks nothing: a flipped byte or a cut in a leaf's data made it crash or
// read garbage (scripts/fuzz_inputs.py --target vdb).
constexpr char kTrailerTag[] = "SONARMAP-CRC32:";
constexpr size_t kTagLength = sizeof(kTrailerTag) - 1;
constexpr size_t kTrailerLength = kTagLength + 8 + 1;  // tag, 8 hex digits, newline

// CRC-32 of the first `length` bytes of `in` (read from its start); false on a read error.
bool Crc32OfPrefix(std::istream& in, std::uint64_t length, std::uint32_t* crc_out) {
    in.seekg(0);
    std::vector<char> buffer(1 << 20);
    uLong crc = crc32(0L, Z_NULL, 0);
    while (length > 0) {
        const size_t n = static_cast<size_t>(std::min<std::uint64_t>(length, buffer.size()));
        if (!in.read(buffer.data(), static_cast<std::streamsize>(n))) return false;
        crc = crc32(crc, reinterpret_cast<const Bytef*>(buffer.data()), static_cast<uInt>(n));
        length -= n;
    }
    *crc_out = static_cast<std::uint32_t>(crc);
    return true;
}

std::uint32_t Crc32(const std::vector<char>& bytes) {
    uLong crc = crc32(0L, Z_NULL, 0);
    for (size_t at = 0; at < bytes.size();) {
        const size_t n = std::min<size_t>(bytes.size() - at, 1u << 30);
        crc = crc32(crc, reinterpret_cast<const Bytef*>(bytes.data() + at), static_cast<uInt>(n));
        at += n;
    }
    return static_cast<std::uint32_t>(crc);
}

Status AppendTrailer(const std::string& tmp, const std::string& path) {
    std::error_code ec;
    const std::uint64_t size = std::filesystem::file_size(tmp, ec);
    std::uint32_t crc = 0;
    {
        std::ifstream in(tmp, std::ios::binary);
        if (ec || !in || !Crc32OfPrefix(in, size, &crc)) {
            return IoError(path + ": cannot read back the temporary file to checksum it");
        }
    }
    char line[kTrailerLength + 1];
    std::snprintf(line, sizeof(line), "%s%08x\n", kTrailerTag, static_cast<unsigned>(crc));
    std::ofstream out(tmp, std::ios::binary | std::ios::app);
    out.write(line, static_cast<std::streamsize>(kTrailerLength));
    out.close();
    if (!out) return IoError(path + ": cannot write the checksum");
    return Status::Ok();
}

// The bytes of the map file before its trailer, read once. The file must end in the trailer of
// a checksum that matches: a map that was cut short or changed after sonarmap wrote it is
// refused before OpenVDB parses a byte of it.
Status ReadCheckedBytes(const std::string& path, std::vector<char>* bytes) {
    std::error_code ec;
    const std::uint64_t size = std::filesystem::file_size(path, ec);
    std::ifstream in(path, std::ios::binary);
    if (ec || !in) return IoError(path + ": cannot read");
    if (size < kTrailerLength) {
        return ParseError(path +
                          ": no sonarmap checksum at its end: the file was cut short, or "
                          "sonarmap did not write it");
    }
    try {
        bytes->resize(static_cast<size_t>(size));
    } catch (const std::bad_alloc&) {
        return OutOfRange(path + ": " + std::to_string(size) + " bytes do not fit in memory");
    }
    if (!in.read(bytes->data(), static_cast<std::streamsize>(size))) {
        return IoError(path + ": cannot read its " + std::to_string(size) + " bytes");
    }
    const char* trailer = bytes->data() + size - kTrailerLength;
    if (std::string(trailer, kTagLength) != kTrailerTag || trailer[kTrailerLength - 1] != '\n') {
        return ParseError(path +
                          ": no sonarmap checksum at its end: the file was cut short, or "
                          "sonarmap did not write it");
    }
    const std::string digits(trailer + kTagLength, 8);
    char* end = nullptr;
    const unsigned long stored = std::strtoul(digits.c_str(), &end, 16);
    if (end != digits.c_str() + 8) {
        return ParseError(path + ": unreadable checksum '" + digits + "' at its end");
    }
    bytes->resize(static_cast<size_t>(size - kTrailerLength));
    const std::uint32_t crc = Crc32(*bytes);
    if (crc != stored) {
        char text[128];
        std::snprintf(text, sizeof(text),
                      ": damaged: the checksum of its %llu bytes is %08x, its end says %s",
                      static_cast<unsigned long long>(bytes->size()), static_cast<unsigned>(crc),
                      digits.c_str());
        return ParseError(path + text);
    }
    return Status::Ok();
}

// A read-only, seekable stream buffer over bytes the caller keeps alive (no copy).
class MemoryBuffer : public std::streambuf {
  public:
    explicit MemoryBuffer(const std::vector<char>& bytes) {
        char* begin = const_cast<char*>(bytes.data());  // never written: no overflow/putback
        setg(begin, begin, begin + bytes.size());
    }

  protected:
    pos_type seekoff(off_type off, std::ios_base::seekdir dir,
                     std::ios_base::openmode which) override {
        if (!(which & std::ios_base::in)) return pos_type(off_type(-1));
        const off_type base = dir == std::ios_base::beg   ? 0
                              : dir == std::ios_base::cur ? gptr() - eback()
                                                          : egptr() - eback();
        return seekpos(pos_type(base + off), which);
    }
    pos_type seekpos(pos_type pos, std::ios_base::openmode which) override {
        const off_type at = off_type(pos);
        if (!(which & std::ios_base::in) || at < 0 || at > egptr() - eback()) {
            return pos_type(off_type(-1));
        }
        setg(eback(), eback() + at, egptr());
        return pos;
    }
};

// OpenVDB's reading of `bytes` (the file's, checksum checked) and sonarmap's checks of what it
// read. OpenVDB itself validates little: run it where a crash cannot hurt first (ReadVdb).
Status ParseVdb(const std::string& path, const std::vector<char>& bytes, Grids* grids,
                VdbMetadata* metadata) {
    try {
        MemoryBuffer buffer(bytes);
        std::istream in(&buffer);
        openvdb::io::Stream stream(in, /*delayLoad=*/false);
        const openvdb::MetaMap::Ptr meta = stream.getMetadata();
        const openvdb::GridPtrVecPtr all = stream.getGrids();
        if (!meta || !all) return ParseError(path + ": OpenVDB read no grids or metadata");
        Grids g;
        for (const char* name : {"tsdf", "weight", "occupancy"}) {
            openvdb::FloatGrid::Ptr found;
            for (const openvdb::GridBase::Ptr& base : *all) {
                if (!base || base->getName() != name) continue;
                if (found) return ParseError(path + ": two grids named \"" + name + "\"");
                found = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
                if (!found) {
                    return ParseError(path + ": grid \"" + name + "\" is not a float grid");
                }
            }
            if (!found) return ParseError(path + ": no grid \"" + name + "\"");
            (std::string(name) == "tsdf"     ? g.tsdf
             : std::string(name) == "weight" ? g.weight
                                             : g.occupancy) = found;
        }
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
        if (!(m.voxel_size_m > 0.0) || !std::isfinite(m.voxel_size_m)) {
            return ParseError(path + ": metadata sonarmap_voxel_size_m is " +
                              std::to_string(m.voxel_size_m) + ", expected a size > 0 m");
        }
        for (const auto* grid : {g.tsdf.get(), g.weight.get(), g.occupancy.get()}) {
            const std::string problem = GridProblem(*grid, m.voxel_size_m);
            if (!problem.empty()) return ParseError(path + ": " + problem);
        }
        for (auto it = meta->beginMeta(); it != meta->endMeta(); ++it) {
            if (it->first.rfind("extra_", 0) == 0) m.extra[it->first.substr(6)] = it->second->str();
        }
        *grids = g;
        *metadata = m;
    } catch (const std::bad_alloc&) {
        return OutOfRange(path +
                          ": reading it needs more memory than is available, or than a map of " +
                          std::to_string(bytes.size()) + " bytes may need: damaged?");
    } catch (const std::exception& e) {
        return IoError(path + ": cannot read: " + e.what());
    } catch (...) {
        return IoError(path + ": cannot read: OpenVDB failed on it");
    }
    return Status::Ok();
}

// The grids and metadata the child read, as flat bytes for the parent (ReadVdb). OpenVDB
// never parses a byte of the file in the caller's process: the parent rebuilds the trees from
// this with checked reads. First the metadata; then per grid: the background; the leaves, each its
// origin (3 int32), its value mask (8 uint64) and its 512 values; the tiles (inactive tiles at the
// background left out), each its origin, level (1-3), state and value.
class FlatWriter {
  public:
    template <typename T>
    void Put(const T& v) {
        out_.append(reinterpret_cast<const char*>(&v), sizeof(T));
    }
    void PutBytes(const void* data, size_t n) { out_.append(static_cast<const char*>(data), n); }
    void PutString(const std::string& v) {
        Put<std::uint64_t>(v.size());
        out_ += v;
    }
    std::string& bytes() { return out_; }

  private:
    std::string out_;
};

class FlatReader {
  public:
    explicit FlatReader(const std::string& in) : in_(in) {}
    template <typename T>
    bool Get(T* v) {
        return GetBytes(v, sizeof(T));
    }
    bool GetBytes(void* out, size_t n) {
        if (n > in_.size() - at_) return false;
        std::memcpy(out, in_.data() + at_, n);
        at_ += n;
        return true;
    }
    bool GetString(std::string* v) {
        std::uint64_t n = 0;
        if (!Get(&n) || n > in_.size() - at_) return false;
        v->assign(in_, at_, n);
        at_ += n;
        return true;
    }
    size_t left() const { return in_.size() - at_; }

  private:
    const std::string& in_;
    size_t at_ = 0;
};

using LeafT = openvdb::FloatTree::LeafNodeType;
constexpr int kMaskWords = LeafT::NodeMaskType::WORD_COUNT;
constexpr size_t kLeafBytes = 3 * 4 + kMaskWords * 8 + LeafT::SIZE * 4;

void PutGrid(const openvdb::FloatGrid& grid, FlatWriter* w) {
    const openvdb::FloatTree& tree = grid.tree();
    const float background = tree.background();
    w->Put(background);
    w->Put<std::uint64_t>(tree.leafCount());
    for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
        const openvdb::Coord o = leaf->origin();
        for (int k = 0; k < 3; ++k) w->Put<std::int32_t>(o[k]);
        for (int k = 0; k < kMaskWords; ++k) {
            w->Put<std::uint64_t>(leaf->getValueMask().getWord<std::uint64_t>(k));
        }
        w->PutBytes(leaf->buffer().data(), LeafT::SIZE * sizeof(float));
    }
    std::vector<std::pair<openvdb::Coord, std::pair<int, float>>> tiles;
    std::vector<char> on;
    auto it = tree.cbeginValueAll();
    it.setMaxDepth(openvdb::FloatTree::ValueAllCIter::LEAF_DEPTH - 1);  // tiles, not voxels
    for (; it; ++it) {
        if (!it.isValueOn() && *it == background) continue;
        tiles.push_back({it.getCoord(), {static_cast<int>(it.getLevel()), *it}});
        on.push_back(it.isValueOn() ? 1 : 0);
    }
    w->Put<std::uint64_t>(tiles.size());
    for (size_t i = 0; i < tiles.size(); ++i) {
        for (int k = 0; k < 3; ++k) w->Put<std::int32_t>(tiles[i].first[k]);
        w->Put<std::uint8_t>(static_cast<std::uint8_t>(tiles[i].second.first));
        w->Put<std::uint8_t>(static_cast<std::uint8_t>(on[i]));
        w->Put(tiles[i].second.second);
    }
}

// A coordinate OpenVDB can hold with room to spare (the volume refuses poses past 2^30 voxels).
bool CoordInRange(const std::int32_t c[3]) {
    for (int k = 0; k < 3; ++k) {
        if (c[k] < -(1 << 30) || c[k] > (1 << 30)) return false;
    }
    return true;
}

// The grid PutGrid wrote, rebuilt; false when the bytes are not such a grid.
bool GetGrid(FlatReader* r, const std::string& name, double voxel_size_m,
             openvdb::FloatGrid::Ptr* out) {
    float background = 0.0f;
    std::uint64_t leaves = 0;
    if (!r->Get(&background) || !std::isfinite(background) || !r->Get(&leaves)) return false;
    if (leaves > r->left() / kLeafBytes) return false;
    openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(background);
    grid->setName(name);
    grid->setTransform(openvdb::math::Transform::createLinearTransform(voxel_size_m));
    if (name == "tsdf") grid->setGridClass(openvdb::GRID_LEVEL_SET);
    openvdb::FloatTree& tree = grid->tree();
    for (std::uint64_t i = 0; i < leaves; ++i) {
        std::int32_t o[3];
        std::uint64_t words[kMaskWords];
        if (!r->GetBytes(o, sizeof(o)) || !r->GetBytes(words, sizeof(words))) return false;
        if (!CoordInRange(o) || ((o[0] | o[1] | o[2]) & (LeafT::DIM - 1)) != 0) return false;
        const openvdb::Coord origin(o[0], o[1], o[2]);
        if (tree.probeConstLeaf(origin) != nullptr) return false;  // a leaf given twice
        LeafT* leaf = tree.touchLeaf(origin);
        if (!r->GetBytes(leaf->buffer().data(), LeafT::SIZE * sizeof(float))) return false;
        LeafT::NodeMaskType mask;
        for (int k = 0; k < kMaskWords; ++k) mask.getWord<std::uint64_t>(k) = words[k];
        leaf->setValueMask(mask);
    }
    std::uint64_t tiles = 0;
    if (!r->Get(&tiles) || tiles > r->left() / (3 * 4 + 2 + 4)) return false;
    for (std::uint64_t i = 0; i < tiles; ++i) {
        std::int32_t o[3];
        std::uint8_t level = 0, on = 0;
        float value = 0.0f;
        if (!r->GetBytes(o, sizeof(o)) || !r->Get(&level) || !r->Get(&on) || !r->Get(&value)) {
            return false;
        }
        if (!CoordInRange(o) || level < 1 || level > 3 || on > 1) return false;
        tree.addTile(level, openvdb::Coord(o[0], o[1], o[2]), value, on == 1);
    }
    *out = grid;
    return true;
}

void PutMetadata(const VdbMetadata& m, FlatWriter* w) {
    w->PutString(m.sonarmap_version);
    const SensorModel& s = m.sensor;
    for (double v : {m.voxel_size_m, m.truncation_m, static_cast<double>(s.width),
                     static_cast<double>(s.height), s.fov_horizontal_deg, s.fov_vertical_deg,
                     s.beam_width_horizontal_deg, s.beam_width_vertical_deg, s.range_min_m,
                     s.range_max_m, s.range_scale_m, s.rate_hz, s.frequency_hz}) {
        w->Put(v);
    }
    w->Put<std::uint64_t>(m.extra.size());
    for (const auto& [k, v] : m.extra) w->PutString(k), w->PutString(v);
}

bool GetMetadata(FlatReader* r, VdbMetadata* m) {
    double v[13];
    if (!r->GetString(&m->sonarmap_version) || !r->GetBytes(v, sizeof(v))) return false;
    for (double x : v) {
        if (!std::isfinite(x)) return false;
    }
    // Integers in the metadata are whole and small (SensorModel checks the rest).
    if (v[2] != std::floor(v[2]) || v[3] != std::floor(v[3]) || std::abs(v[2]) > 1e6 ||
        std::abs(v[3]) > 1e6) {
        return false;
    }
    m->voxel_size_m = v[0], m->truncation_m = v[1];
    m->sensor.width = static_cast<int>(v[2]), m->sensor.height = static_cast<int>(v[3]);
    m->sensor.fov_horizontal_deg = v[4], m->sensor.fov_vertical_deg = v[5];
    m->sensor.beam_width_horizontal_deg = v[6], m->sensor.beam_width_vertical_deg = v[7];
    m->sensor.range_min_m = v[8], m->sensor.range_max_m = v[9];
    m->sensor.range_scale_m = v[10], m->sensor.rate_hz = v[11], m->sensor.frequency_hz = v[12];
    std::uint64_t n = 0;
    if (!r->Get(&n) || n > r->left() / 16) return false;
    for (std::uint64_t i = 0; i < n; ++i) {
        std::string k, value;
        if (!r->GetString(&k) || !r->GetString(&value)) return false;
        m->extra[k] = value;
    }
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
    const Status trailer = AppendTrailer(tmp, path);
    if (!trailer.ok()) {
        std::remove(tmp.c_str());
        return trailer;
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        std::remove(tmp.c_str());
        return IoError(path + ": cannot rename the temporary file into place");
    }
    return Status::Ok();
}

Status ReadVdb(const std::string& path, Grids* grids, VdbMetadata* metadata) {
    InitializeOpenVdb();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) return NotFound(path + ": no such file");
    std::vector<char> bytes;
    SONARMAP_RETURN_IF_ERROR(ReadCheckedBytes(path, &bytes));
    // A checksum only says the bytes are the ones that were signed. Someone may have changed a
    // map and signed it again, and OpenVDB's reader trusts every count and offset in a file:
    // such files made it crash (heap corruption), loop, or allocate without bound, and under
    // AddressSanitizer it overflows heap buffers (io::bloscFromStream) on files it then reads
    // to the end. So OpenVDB parses the bytes only in a child process, which may fail any way
    // it likes, with a deadline (20 times a normal read's ~25 ms per MB, plus 30 s) and a memory
    // cap (its grids in memory are 3-6 times the file). It sends back what it read as flat
    // leaves and tiles, and this process rebuilds the grids from those with checked reads.
    const double megabytes = static_cast<double>(bytes.size()) / 1e6;
    IsolationLimits limits;
    limits.timeout_s = 30.0 + 0.5 * megabytes;
    limits.extra_memory_bytes = (size_t{1} << 30) + 16 * bytes.size();
    limits.max_result_bytes = (size_t{1} << 30) + 16 * bytes.size();
    std::string flat;
    const std::string reader = path + ": OpenVDB's reader";
    const Status isolated = RunIsolated(
        reader, limits,
        [&](std::string* result) {
            Grids g;
            VdbMetadata m;
            const Status parsed = ParseVdb(path, bytes, &g, &m);
            if (!parsed.ok()) return parsed;
            FlatWriter w;
            size_t leaves = 0;
            for (const auto* grid : {g.tsdf.get(), g.weight.get(), g.occupancy.get()}) {
                leaves += grid->tree().leafCount();
            }
            w.bytes().reserve(leaves * kLeafBytes + (size_t{1} << 20));
            PutMetadata(m, &w);
            for (const auto* grid : {g.tsdf.get(), g.weight.get(), g.occupancy.get()}) {
                PutGrid(*grid, &w);
            }
            result->swap(w.bytes());
            return Status::Ok();
        },
        &flat);
    if (!isolated.ok()) {
        // A crash or a hang of the reader means the file is damaged, though its checksum
        // matches; a process that could not be started says only that (no verdict on the file).
        const std::string& said = isolated.message();
        for (const char* how :
             {" crashed", " did not finish", " needs more memory", " returned more than"}) {
            if (said.rfind(reader + how, 0) == 0) {
                return Status(isolated.code(), path + ": damaged although its checksum matches: " +
                                                   said.substr(path.size() + 2));
            }
        }
        return isolated;
    }
    std::vector<char>().swap(bytes);  // the file's bytes are not needed any more
    // The child's answer is checked as input: a reader that corrupted its heap without
    // crashing may have sent anything.
    const Status bad = ParseError(path +
                                  ": damaged: what OpenVDB's reader (in its own process) sent "
                                  "back is not a whole map");
    try {
        FlatReader r(flat);
        VdbMetadata m;
        if (!GetMetadata(&r, &m) || !(m.voxel_size_m > 0.0)) return bad;
        std::vector<openvdb::FloatGrid::Ptr> read(3);
        const char* names[3] = {"tsdf", "weight", "occupancy"};
        for (int k = 0; k < 3; ++k) {
            if (!GetGrid(&r, names[k], m.voxel_size_m, &read[k])) return bad;
            const std::string problem = GridProblem(*read[k], m.voxel_size_m);
            if (!problem.empty()) return ParseError(path + ": " + problem);
        }
        if (r.left() != 0) return bad;
        Grids g;
        g.tsdf = read[0], g.weight = read[1], g.occupancy = read[2];
        *grids = g;
        *metadata = m;
    } catch (const std::bad_alloc&) {
        return OutOfRange(path + ": rebuilding its grids needs more memory than is available");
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
