// The renderer's image buffer and its PNG files. An Image is row-major RGB, 3 bytes a pixel,
// origin top-left: pixel (x, y) starts at byte 3 * (y * width + x). OpenCV stays in the .cpp
// files of render/: callers see only this buffer.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/status.hpp"

namespace sonarmap::render {

struct Rgb {
    std::uint8_t r = 0;
    std::uint8_t g = 0;
    std::uint8_t b = 0;
    bool operator==(const Rgb& o) const { return r == o.r && g == o.g && b == o.b; }
    bool operator!=(const Rgb& o) const { return !(*this == o); }
};

class Image {
  public:
    Image() = default;
    // width x height pixels of `fill`; sizes must be positive (an assert).
    Image(int width, int height, Rgb fill = {});

    int width() const { return width_; }
    int height() const { return height_; }
    bool empty() const { return rgb_.empty(); }
    bool Contains(int x, int y) const { return x >= 0 && y >= 0 && x < width_ && y < height_; }
    Rgb At(int x, int y) const;
    void Set(int x, int y, Rgb color);
    std::uint8_t* data() { return rgb_.data(); }
    const std::uint8_t* data() const { return rgb_.data(); }

  private:
    int width_ = 0;
    int height_ = 0;
    std::vector<std::uint8_t> rgb_;
};

// Size limits of rendered pictures, pixels.
constexpr int kMinImageSide = 64;
constexpr int kMaxImageSide = 8192;

struct ImageSize {
    int width = 1024;
    int height = 768;
};

// "WxH" (e.g. "1024x768"), each side in [kMinImageSide, kMaxImageSide]; anything else is an
// InvalidArgument that quotes the text.
[[nodiscard]] Result<ImageSize> ParseImageSize(const std::string& text);

// `image` resampled to width x height (area averaging when shrinking: the anti-aliasing of a
// supersampled render). Sizes must be positive (an assert).
Image Resize(const Image& image, int width, int height);

// Writes `image` as an 8-bit RGB PNG, atomically (io/atomic_file.hpp). An empty image is an
// error.
[[nodiscard]] Status WritePng(const std::string& path, const Image& image);
// Reads a PNG (any bit depth or colour type; converted to 8-bit RGB).
[[nodiscard]] Result<Image> ReadPng(const std::string& path);

}  // namespace sonarmap::render
