// Range and label images as PNG (libpng). Range PNGs are 16-bit greyscale: value x
// range_scale_m = metres, 0 = no return. Label and strength PNGs are 8-bit greyscale.
// Encoding is deterministic: the same image always gives the same bytes (no time chunk,
// fixed compression level and filters), so simulated datasets are byte-identical.
#pragma once

#include <string>

#include "core/scan.hpp"
#include "core/status.hpp"

namespace sonarmap::io {

// Reads a 16-bit greyscale PNG of expected_width x expected_height pixels. Any other size, bit
// depth or colour type, a truncated or corrupt file, or not-a-PNG is an error naming the path
// and what was expected.
[[nodiscard]] Result<RangeImage> ReadRangePng(const std::string& path, double range_scale_m,
                                              int expected_width, int expected_height);
// Writes round(range / range_scale_m), clamped to 65535; NaN, infinite or negative ranges are
// errors naming the pixel.
[[nodiscard]] Status WriteRangePng(const std::string& path, const RangeImage& image,
                                   double range_scale_m);

// Reads an 8-bit greyscale PNG of expected_width x expected_height pixels.
[[nodiscard]] Result<ByteImage> ReadBytePng(const std::string& path, int expected_width,
                                            int expected_height);
[[nodiscard]] Status WriteBytePng(const std::string& path, const ByteImage& image);

}  // namespace sonarmap::io
