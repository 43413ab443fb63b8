// The PLY container below io/ply.hpp: header parsing and a bounds-checked element reader for
// ascii, binary_little_endian and binary_big_endian files with any scalar type (char..double)
// and list properties. Element counts are checked against the file size before anything is
// read or allocated, so a header that lies fails fast.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/status.hpp"

namespace sonarmap::io {

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };
enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

// Bytes of one value of `type` in a binary file.
int PlyTypeSize(PlyType type);

struct PlyProperty {
    std::string name;
    PlyType type = PlyType::kFloat32;  // the value type (the item type for lists)
    bool is_list = false;
    PlyType count_type = PlyType::kUint8;  // lists only
};

struct PlyElement {
    std::string name;
    std::uint64_t count = 0;
    std::vector<PlyProperty> properties;
    // Index of a property by name, or -1.
    int PropertyIndex(const std::string& property) const;
};

struct PlyHeader {
    PlyFormat format = PlyFormat::kBinaryLittleEndian;
    std::vector<PlyElement> elements;
    size_t data_offset = 0;  // first byte after "end_header\n"
    int header_lines = 0;    // lines up to and including end_header
};

// Parses the header of the PLY file content `bytes` (read from `path`, named in errors).
[[nodiscard]] Result<PlyHeader> ParsePlyHeader(const std::string& path, const std::string& bytes);

// One item of an element: scalars[p] is the value of scalar property p (the count for a list
// property p), lists[p] the values of list property p.
struct PlyItem {
    std::vector<double> scalars;
    std::vector<std::vector<double>> lists;
};

// Called once per element before its items; returns false to skip the element's values.
using PlyElementBegin = std::function<bool(size_t element_index, const PlyElement& element)>;
// Called per item of elements not skipped; an error stops the read and is returned.
using PlyItemVisitor =
    std::function<Status(size_t element_index, std::uint64_t item, const PlyItem& values)>;

// Reads every element of `bytes` after the header, in file order.
[[nodiscard]] Status ReadPlyElements(const std::string& path, const std::string& bytes,
                                     const PlyHeader& header, const PlyElementBegin& begin,
                                     const PlyItemVisitor& visit);

}  // namespace sonarmap::io
