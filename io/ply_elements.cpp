// The element reader of io/ply_format.hpp: bounds-checked values, ascii or binary.
#include <cmath>
#include <cstring>
#include <string_view>

#include "io/ply_format.hpp"
#include "io/text.hpp"

namespace sonarmap::io {
namespace {

bool IsInteger(PlyType type) { return type != PlyType::kFloat32 && type != PlyType::kFloat64; }

// Sequential reader of values in the data section, binary or ascii, never past the end.
class Cursor {
  public:
    Cursor(const std::string& bytes, const PlyHeader& header)
        : bytes_(bytes),
          format_(header.format),
          pos_(header.data_offset),
          line_(header.header_lines + 1) {}

    size_t Remaining() const { return bytes_.size() - pos_; }
    int line() const { return line_; }

    // Reads one value; false at the end of the data or on a malformed ascii token (`bad`
    // then holds the token).
    bool Read(PlyType type, double* value, std::string* bad) {
        return format_ == PlyFormat::kAscii ? ReadAscii(type, value, bad) : ReadBinary(type, value);
    }

  private:
    bool ReadBinary(PlyType type, double* value) {
        const int size = PlyTypeSize(type);
        if (Remaining() < static_cast<size_t>(size)) return false;
        unsigned char raw[8];
        std::memcpy(raw, bytes_.data() + pos_, size);
        pos_ += size;
        const bool swap = (format_ == PlyFormat::kBinaryBigEndian) != IsHostBigEndian();
        if (swap) {
            for (int i = 0; i < size / 2; ++i) std::swap(raw[i], raw[size - 1 - i]);
        }
        switch (type) {
            case PlyType::kInt8:
                *value = Load<std::int8_t>(raw);
                break;
            case PlyType::kUint8:
                *value = Load<std::uint8_t>(raw);
                break;
            case PlyType::kInt16:
                *value = Load<std::int16_t>(raw);
                break;
            case PlyType::kUint16:
                *value = Load<std::uint16_t>(raw);
                break;
            case PlyType::kInt32:
                *value = Load<std::int32_t>(raw);
                break;
            case PlyType::kUint32:
                *value = Load<std::uint32_t>(raw);
                break;
            case PlyType::kFloat32:
                *value = Load<float>(raw);
                break;
            case PlyType::kFloat64:
                *value = Load<double>(raw);
                break;
        }
        return true;
    }

    bool ReadAscii(PlyType type, double* value, std::string* bad) {
        while (pos_ < bytes_.size() && std::strchr(" \t\r\n", bytes_[pos_]) != nullptr) {
            if (bytes_[pos_] == '\n') ++line_;
            ++pos_;
        }
        if (pos_ >= bytes_.size()) return false;
        const size_t begin = pos_;
        while (pos_ < bytes_.size() && std::strchr(" \t\r\n", bytes_[pos_]) == nullptr) ++pos_;
        const std::string_view token(bytes_.data() + begin, pos_ - begin);
        if (!ParseDouble(token, value) || (IsInteger(type) && *value != std::floor(*value))) {
            *bad = std::string(token.substr(0, 40));
            return false;
        }
        return true;
    }

    template <typename T>
    static double Load(const unsigned char* raw) {
        T v;
        std::memcpy(&v, raw, sizeof(T));
        return static_cast<double>(v);
    }

    static bool IsHostBigEndian() {
        const std::uint16_t probe = 1;
        unsigned char first;
        std::memcpy(&first, &probe, 1);
        return first == 0;
    }

    const std::string& bytes_;
    PlyFormat format_;
    size_t pos_;
    int line_;
};

}  // namespace

Status ReadPlyElements(const std::string& path, const std::string& bytes, const PlyHeader& header,
                       const PlyElementBegin& begin, const PlyItemVisitor& visit) {
    Cursor cursor(bytes, header);
    PlyItem item;
    for (size_t e = 0; e < header.elements.size(); ++e) {
        const PlyElement& element = header.elements[e];
        const bool wanted = begin(e, element);
        item.scalars.assign(element.properties.size(), 0.0);
        item.lists.resize(element.properties.size());
        for (std::uint64_t i = 0; i < element.count; ++i) {
            for (size_t p = 0; p < element.properties.size(); ++p) {
                const PlyProperty& property = element.properties[p];
                std::string bad;
                const auto fail = [&](const std::string& what) {
                    const std::string where = header.format == PlyFormat::kAscii
                                                  ? Where(path, cursor.line())
                                                  : path + ": ";
                    return ParseError(where + "element '" + element.name + "' item " +
                                      std::to_string(i) + " of " + std::to_string(element.count) +
                                      ", property '" + property.name + "': " + what);
                };
                const auto read_failure = [&]() {
                    return bad.empty() ? fail("file is truncated (expected more data)")
                                       : fail("'" + bad + "' is not a valid value");
                };
                double value = 0.0;
                if (!cursor.Read(property.is_list ? property.count_type : property.type, &value,
                                 &bad)) {
                    return read_failure();
                }
                item.scalars[p] = value;
                if (!property.is_list) continue;
                const size_t min_bytes =
                    header.format == PlyFormat::kAscii ? 2 : PlyTypeSize(property.type);
                if (value < 0 || value * min_bytes > cursor.Remaining() + 1.0) {
                    return fail("list length " + FormatDouble(value) +
                                " is negative or longer than the rest of the file");
                }
                std::vector<double>& list = item.lists[p];
                list.resize(static_cast<size_t>(value));
                for (double& v : list) {
                    if (!cursor.Read(property.type, &v, &bad)) return read_failure();
                }
            }
            if (wanted) SONARMAP_RETURN_IF_ERROR(visit(e, i, item));
        }
    }
    return Status::Ok();
}

}  // namespace sonarmap::io
