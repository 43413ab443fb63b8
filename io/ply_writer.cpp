// The writing half of io/ply.hpp.
#include <charconv>
#include <cstdint>

#include "io/atomic_file.hpp"
#include "io/ply.hpp"

namespace sonarmap::io {
namespace {

// Accumulates the data section and hands it to the stream in large chunks.
class PlyWriter {
  public:
    PlyWriter(std::ostream& out, PlyEncoding encoding) : out_(out), encoding_(encoding) {}

    void Float(float v) {
        if (encoding_ == PlyEncoding::kAscii) {
            char text[32];
            const auto result = std::to_chars(text, text + sizeof(text), v);
            Separator();
            buffer_.append(text, result.ptr);
        } else {
            Raw(&v, sizeof(v));
        }
    }
    void Int(std::int32_t v) {
        if (encoding_ == PlyEncoding::kAscii) {
            Separator();
            buffer_ += std::to_string(v);
        } else {
            Raw(&v, sizeof(v));
        }
    }
    void UChar(std::uint8_t v) {
        if (encoding_ == PlyEncoding::kAscii) {
            Separator();
            buffer_ += std::to_string(v);
        } else {
            Raw(&v, 1);
        }
    }
    void EndItem() {
        if (encoding_ == PlyEncoding::kAscii) buffer_ += '\n';
        first_ = true;
        if (buffer_.size() > (1u << 20)) Flush();
    }
    bool Finish() {
        Flush();
        return out_.good();
    }

  private:
    void Separator() {
        if (!first_) buffer_ += ' ';
        first_ = false;
    }
    // PLY binary_little_endian; every supported host (x86, ARM) is little-endian.
    void Raw(const void* v, size_t size) { buffer_.append(static_cast<const char*>(v), size); }
    void Flush() {
        out_.write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
        buffer_.clear();
    }

    std::ostream& out_;
    PlyEncoding encoding_;
    std::string buffer_;
    bool first_ = true;
};

Status CheckAttributes(const std::string& path,
                       const std::map<std::string, std::vector<float>>& attributes, size_t count,
                       bool with_normals) {
    for (const auto& [name, values] : attributes) {
        const bool reserved = name == "x" || name == "y" || name == "z" ||
                              (with_normals && (name == "nx" || name == "ny" || name == "nz"));
        if (name.empty() || reserved || name.find_first_of(" \t\r\n") != std::string::npos) {
            return InvalidArgument(path + ": attribute name '" + name +
                                   "' cannot be a PLY property");
        }
        if (values.size() != count) {
            return InvalidArgument(path + ": attribute '" + name + "' has " +
                                   std::to_string(values.size()) + " values for " +
                                   std::to_string(count) + " vertices");
        }
    }
    return Status::Ok();
}

std::string HeaderStart(PlyEncoding encoding, size_t vertex_count, bool normals,
                        const std::map<std::string, std::vector<float>>& attributes) {
    std::string header = "ply\nformat ";
    header += encoding == PlyEncoding::kAscii ? "ascii" : "binary_little_endian";
    header +=
        " 1.0\ncomment written by sonarmap\nelement vertex " + std::to_string(vertex_count) + "\n";
    header += "property float x\nproperty float y\nproperty float z\n";
    if (normals) header += "property float nx\nproperty float ny\nproperty float nz\n";
    for (const auto& entry : attributes) header += "property float " + entry.first + "\n";
    return header;
}

void WriteVertices(PlyWriter* writer, const std::vector<Eigen::Vector3f>& points,
                   const std::vector<Eigen::Vector3f>* normals,
                   const std::map<std::string, std::vector<float>>& attributes) {
    for (size_t i = 0; i < points.size(); ++i) {
        for (int k = 0; k < 3; ++k) writer->Float(points[i][k]);
        if (normals != nullptr) {
            for (int k = 0; k < 3; ++k) writer->Float((*normals)[i][k]);
        }
        for (const auto& entry : attributes) writer->Float(entry.second[i]);
        writer->EndItem();
    }
}

}  // namespace

Status WritePlyMesh(const std::string& path, const TriangleMesh& mesh, PlyEncoding encoding) {
    std::string why;
    if (!mesh.IsValid(&why)) return InvalidArgument(path + ": invalid mesh: " + why);
    const bool normals = !mesh.vertex_normals.empty();
    SONARMAP_RETURN_IF_ERROR(
        CheckAttributes(path, mesh.vertex_attributes, mesh.vertices.size(), normals));
    const bool labels = !mesh.triangle_labels.empty();
    std::string header =
        HeaderStart(encoding, mesh.vertices.size(), normals, mesh.vertex_attributes);
    header += "element face " + std::to_string(mesh.triangles.size()) +
              "\nproperty list uchar int vertex_indices\n";
    if (labels) header += "property int label\n";
    header += "end_header\n";
    return WriteFileAtomically(path, [&](std::ostream& out) {
        out << header;
        PlyWriter writer(out, encoding);
        WriteVertices(&writer, mesh.vertices, normals ? &mesh.vertex_normals : nullptr,
                      mesh.vertex_attributes);
        for (size_t i = 0; i < mesh.triangles.size(); ++i) {
            writer.UChar(3);
            for (int k = 0; k < 3; ++k) writer.Int(mesh.triangles[i][k]);
            if (labels) writer.Int(mesh.triangle_labels[i]);
            writer.EndItem();
        }
        return writer.Finish();
    });
}

Status WritePlyPoints(const std::string& path, const PointCloud& cloud, PlyEncoding encoding) {
    for (size_t i = 0; i < cloud.points.size(); ++i) {
        if (!cloud.points[i].allFinite()) {
            return InvalidArgument(path + ": point " + std::to_string(i) + " is not finite");
        }
    }
    SONARMAP_RETURN_IF_ERROR(CheckAttributes(path, cloud.attributes, cloud.points.size(), false));
    const std::string header =
        HeaderStart(encoding, cloud.points.size(), false, cloud.attributes) + "end_header\n";
    return WriteFileAtomically(path, [&](std::ostream& out) {
        out << header;
        PlyWriter writer(out, encoding);
        WriteVertices(&writer, cloud.points, nullptr, cloud.attributes);
        return writer.Finish();
    });
}

}  // namespace sonarmap::io
