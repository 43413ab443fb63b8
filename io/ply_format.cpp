#include "io/ply_format.hpp"

#include <cmath>
#include <cstring>
#include <string_view>

#include "io/text.hpp"

namespace sonarmap::io {
namespace {

bool ParseType(std::string_view name, PlyType* type) {
    static const struct {
        const char* name;
        PlyType type;
    } kTypes[] = {{"char", PlyType::kInt8},      {"int8", PlyType::kInt8},
                  {"uchar", PlyType::kUint8},    {"uint8", PlyType::kUint8},
                  {"short", PlyType::kInt16},    {"int16", PlyType::kInt16},
                  {"ushort", PlyType::kUint16},  {"uint16", PlyType::kUint16},
                  {"int", PlyType::kInt32},      {"int32", PlyType::kInt32},
                  {"uint", PlyType::kUint32},    {"uint32", PlyType::kUint32},
                  {"float", PlyType::kFloat32},  {"float32", PlyType::kFloat32},
                  {"double", PlyType::kFloat64}, {"float64", PlyType::kFloat64}};
    for (const auto& entry : kTypes) {
        if (name == entry.name) {
            *type = entry.type;
            return true;
        }
    }
    return false;
}

bool IsInteger(PlyType type) { return type != PlyType::kFloat32 && type != PlyType::kFloat64; }

// Fewest bytes one item of `element` can take: the fixed part in binary, one digit and a
// separator per value in ascii.
size_t MinItemBytes(const PlyElement& element, PlyFormat format) {
    size_t bytes = 0;
    for (const PlyProperty& p : element.properties) {
        if (format == PlyFormat::kAscii) {
            bytes += 2;
        } else {
            bytes += PlyTypeSize(p.is_list ? p.count_type : p.type);
        }
    }
    return bytes;
}

}  // namespace

int PlyTypeSize(PlyType type) {
    switch (type) {
        case PlyType::kInt8:
        case PlyType::kUint8:
            return 1;
        case PlyType::kInt16:
        case PlyType::kUint16:
            return 2;
        case PlyType::kInt32:
        case PlyType::kUint32:
        case PlyType::kFloat32:
            return 4;
        case PlyType::kFloat64:
            return 8;
    }
    return 8;
}

int PlyElement::PropertyIndex(const std::string& property) const {
    for (size_t i = 0; i < properties.size(); ++i) {
        if (properties[i].name == property) return static_cast<int>(i);
    }
    return -1;
}

Result<PlyHeader> ParsePlyHeader(const std::string& path, const std::string& bytes) {
    if (bytes.compare(0, 3, "ply") != 0) return ParseError(path + ": is not a PLY file");
    PlyHeader header;
    bool have_format = false;
    size_t pos = 0;
    int line = 0;
    while (true) {
        const size_t end = bytes.find('\n', pos);
        if (end == std::string::npos) {
            return ParseError(path + ": truncated PLY header (no end_header)");
        }
        ++line;
        const std::string_view text = Trim(std::string_view(bytes).substr(pos, end - pos));
        pos = end + 1;
        const std::vector<std::string_view> tokens = SplitWhitespace(text);
        const std::string where = Where(path, line);
        if (line == 1) {
            if (text != "ply")
                return ParseError(where + "expected 'ply', found '" +
                                  std::string(text.substr(0, 40)) + "'");
            continue;
        }
        if (tokens.empty() || tokens[0] == "comment" || tokens[0] == "obj_info") continue;
        if (tokens[0] == "end_header") break;
        if (tokens[0] == "format") {
            if (tokens.size() != 3 || tokens[2] != "1.0") {
                return ParseError(where + "expected 'format <encoding> 1.0'");
            }
            if (tokens[1] == "ascii") {
                header.format = PlyFormat::kAscii;
            } else if (tokens[1] == "binary_little_endian") {
                header.format = PlyFormat::kBinaryLittleEndian;
            } else if (tokens[1] == "binary_big_endian") {
                header.format = PlyFormat::kBinaryBigEndian;
            } else {
                return ParseError(where + "unknown encoding '" + std::string(tokens[1]) +
                                  "', expected ascii, binary_little_endian or binary_big_endian");
            }
            have_format = true;
        } else if (tokens[0] == "element") {
            std::int64_t count = 0;
            if (tokens.size() != 3 || !ParseInt64(tokens[2], &count) || count < 0) {
                return ParseError(where + "expected 'element <name> <count >= 0>'");
            }
            header.elements.push_back(
                {std::string(tokens[1]), static_cast<std::uint64_t>(count), {}});
        } else if (tokens[0] == "property") {
            if (header.elements.empty()) {
                return ParseError(where + "property before any element");
            }
            PlyProperty property;
            bool ok = false;
            if (tokens.size() == 5 && tokens[1] == "list") {
                property.is_list = true;
                ok = ParseType(tokens[2], &property.count_type) && IsInteger(property.count_type) &&
                     ParseType(tokens[3], &property.type);
                property.name = std::string(tokens[4]);
            } else if (tokens.size() == 3) {
                ok = ParseType(tokens[1], &property.type);
                property.name = std::string(tokens[2]);
            }
            if (!ok) {
                return ParseError(where +
                                  "expected 'property <type> <name>' or 'property list "
                                  "<integer type> <type> <name>', found '" +
                                  std::string(text.substr(0, 80)) + "'");
            }
            header.elements.back().properties.push_back(property);
        } else {
            return ParseError(where + "unknown header keyword '" +
                              std::string(tokens[0].substr(0, 40)) + "'");
        }
    }
    if (!have_format) return ParseError(path + ": PLY header has no format line");
    header.data_offset = pos;
    header.header_lines = line;
    // Fail fast on counts the file cannot hold, before any allocation.
    const size_t available = bytes.size() - pos;
    long double needed = 0.0L;
    for (const PlyElement& element : header.elements) {
        if (element.count > 0 && element.properties.empty()) {
            return ParseError(path + ": element '" + element.name + "' has " +
                              std::to_string(element.count) + " items but no properties");
        }
        needed += static_cast<long double>(element.count) * MinItemBytes(element, header.format);
    }
    // An ascii file may omit the separator after its last value.
    if (needed > static_cast<long double>(available) + 1.0L) {
        return ParseError(path + ": truncated or lying header: the elements need at least " +
                          std::to_string(static_cast<unsigned long long>(needed)) +
                          " bytes, the file has " + std::to_string(available) +
                          " after the header");
    }
    return header;
}

}  // namespace sonarmap::io
