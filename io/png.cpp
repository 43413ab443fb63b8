#include "io/png.hpp"

#include <png.h>

#include <cmath>
#include <csetjmp>
#include <cstdint>
#include <cstring>
#include <vector>

#include "io/atomic_file.hpp"
#include "io/text.hpp"

namespace sonarmap::io {
namespace {

constexpr int kCompressionLevel = 4;  // zlib level: fast, still ~2-3x smaller than raw

// libpng reports through these: the error handler records the message and longjmps back to
// the setjmp of the calling function; warnings are dropped (the library never prints).
struct PngContext {
    const std::uint8_t* data = nullptr;  // reading: the whole file
    size_t size = 0;
    size_t offset = 0;
    std::string* output = nullptr;  // writing: the encoded bytes
    char message[256] = {0};
};

void OnError(png_structp png, png_const_charp message) {
    auto* context = static_cast<PngContext*>(png_get_error_ptr(png));
    std::snprintf(context->message, sizeof(context->message), "%s", message);
    png_longjmp(png, 1);
}

void OnWarning(png_structp, png_const_charp) {}

void ReadBytes(png_structp png, png_bytep out, png_size_t count) {
    auto* context = static_cast<PngContext*>(png_get_io_ptr(png));
    if (count > context->size - context->offset) png_error(png, "file is truncated");
    std::memcpy(out, context->data + context->offset, count);
    context->offset += count;
}

void WriteBytes(png_structp png, png_bytep data, png_size_t count) {
    auto* context = static_cast<PngContext*>(png_get_io_ptr(png));
    context->output->append(reinterpret_cast<const char*>(data), count);
}

void Flush(png_structp) {}

struct DecodedHeader {
    png_uint_32 width = 0;
    png_uint_32 height = 0;
    int bit_depth = 0;
    int color_type = 0;
};

// Decodes `context` into `pixels` (row-major, big-endian 16-bit samples when bit_depth is 16)
// when the header matches the expectation. Only PODs live in this frame (longjmp safety);
// the vectors belong to the caller. Returns 0 on success, 1 on a libpng error (message in
// context), 2 when the header does not match (header filled in).
int Decode(PngContext* context, int want_depth, png_uint_32 want_width, png_uint_32 want_height,
           DecodedHeader* header, std::vector<std::uint8_t>* pixels, std::vector<png_bytep>* rows) {
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, context, OnError, OnWarning);
    if (png == nullptr) return 1;
    png_infop info = png_create_info_struct(png);
    if (info == nullptr) {
        png_destroy_read_struct(&png, nullptr, nullptr);
        return 1;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_read_struct(&png, &info, nullptr);
        return 1;
    }
    png_set_read_fn(png, context, ReadBytes);
    png_set_user_limits(png, 1u << 16, 1u << 16);
    png_read_info(png, info);
    header->width = png_get_image_width(png, info);
    header->height = png_get_image_height(png, info);
    header->bit_depth = png_get_bit_depth(png, info);
    header->color_type = png_get_color_type(png, info);
    if (header->width != want_width || header->height != want_height ||
        header->bit_depth != want_depth || header->color_type != PNG_COLOR_TYPE_GRAY) {
        png_destroy_read_struct(&png, &info, nullptr);
        return 2;
    }
    png_set_interlace_handling(png);
    png_read_update_info(png, info);
    const size_t row_bytes = png_get_rowbytes(png, info);
    if (row_bytes != static_cast<size_t>(want_width) * (want_depth / 8)) {
        png_error(png, "unexpected row size");
    }
    pixels->assign(row_bytes * want_height, 0);
    rows->resize(want_height);
    for (png_uint_32 y = 0; y < want_height; ++y) (*rows)[y] = pixels->data() + y * row_bytes;
    png_read_image(png, rows->data());
    png_read_end(png, nullptr);
    png_destroy_read_struct(&png, &info, nullptr);
    return 0;
}

const char* ColourName(int color_type) {
    switch (color_type) {
        case PNG_COLOR_TYPE_GRAY:
            return "greyscale";
        case PNG_COLOR_TYPE_GRAY_ALPHA:
            return "greyscale+alpha";
        case PNG_COLOR_TYPE_PALETTE:
            return "palette";
        case PNG_COLOR_TYPE_RGB:
            return "RGB";
        case PNG_COLOR_TYPE_RGB_ALPHA:
            return "RGBA";
        default:
            return "unknown colour type";
    }
}

// Reads `path` and decodes it into big-endian samples of `depth` bits.
Status ReadGreyPng(const std::string& path, int depth, int width, int height,
                   std::vector<std::uint8_t>* pixels) {
    if (width <= 0 || height <= 0) {
        return InvalidArgument(path + ": expected image size " + std::to_string(width) + " x " +
                               std::to_string(height) + " is not positive");
    }
    std::string bytes;
    SONARMAP_RETURN_IF_ERROR(ReadFileToString(path, &bytes));
    if (bytes.size() < 8 || png_sig_cmp(reinterpret_cast<png_const_bytep>(bytes.data()), 0, 8)) {
        return ParseError(path + ": is not a PNG file (bad signature)");
    }
    PngContext context;
    context.data = reinterpret_cast<const std::uint8_t*>(bytes.data());
    context.size = bytes.size();
    DecodedHeader header;
    std::vector<png_bytep> rows;
    const int result = Decode(&context, depth, static_cast<png_uint_32>(width),
                              static_cast<png_uint_32>(height), &header, pixels, &rows);
    const std::string expected = "expected " + std::to_string(width) + " x " +
                                 std::to_string(height) + " " + std::to_string(depth) +
                                 "-bit greyscale";
    if (result == 1) {
        return ParseError(path + ": corrupt or truncated PNG (" + context.message + "); " +
                          expected);
    }
    if (result == 2) {
        return ParseError(path + ": " + expected + ", found " + std::to_string(header.width) +
                          " x " + std::to_string(header.height) + " " +
                          std::to_string(header.bit_depth) + "-bit " +
                          ColourName(header.color_type));
    }
    return Status::Ok();
}

// Encodes `rows_data` (big-endian samples) as a greyscale PNG of `depth` bits.
int Encode(PngContext* context, int depth, png_uint_32 width, png_uint_32 height,
           std::vector<png_bytep>* rows) {
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, context, OnError, OnWarning);
    if (png == nullptr) return 1;
    png_infop info = png_create_info_struct(png);
    if (info == nullptr) {
        png_destroy_write_struct(&png, nullptr);
        return 1;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return 1;
    }
    png_set_write_fn(png, context, WriteBytes, Flush);
    png_set_compression_level(png, kCompressionLevel);
    png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB | PNG_FILTER_UP);
    png_set_IHDR(png, info, width, height, depth, PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    png_write_image(png, rows->data());
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    return 0;
}

Status WriteGreyPng(const std::string& path, int depth, int width, int height,
                    std::vector<std::uint8_t>* pixels) {
    const size_t row_bytes = static_cast<size_t>(width) * (depth / 8);
    std::vector<png_bytep> rows(static_cast<size_t>(height));
    for (int y = 0; y < height; ++y) rows[y] = pixels->data() + y * row_bytes;
    std::string encoded;
    PngContext context;
    context.output = &encoded;
    if (Encode(&context, depth, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height),
               &rows) != 0) {
        return IoError(path + ": PNG encoding failed: " + context.message);
    }
    return WriteFileAtomically(path, encoded);
}

Status CheckSize(const std::string& path, int width, int height, size_t count) {
    if (width <= 0 || height <= 0 || count != static_cast<size_t>(width) * height) {
        return InvalidArgument(path + ": image " + std::to_string(width) + " x " +
                               std::to_string(height) + " with " + std::to_string(count) +
                               " pixels cannot be written");
    }
    return Status::Ok();
}

}  // namespace

Result<RangeImage> ReadRangePng(const std::string& path, double range_scale_m, int expected_width,
                                int expected_height) {
    if (!(range_scale_m > 0.0 && std::isfinite(range_scale_m))) {
        return InvalidArgument(path + ": range_scale_m " + FormatDouble(range_scale_m) +
                               " must be positive");
    }
    std::vector<std::uint8_t> pixels;
    SONARMAP_RETURN_IF_ERROR(ReadGreyPng(path, 16, expected_width, expected_height, &pixels));
    RangeImage image(expected_width, expected_height);
    for (size_t i = 0; i < image.range_m.size(); ++i) {
        const unsigned raw = (unsigned{pixels[2 * i]} << 8) | pixels[2 * i + 1];
        image.range_m[i] = static_cast<float>(raw * range_scale_m);
    }
    return image;
}

Status WriteRangePng(const std::string& path, const RangeImage& image, double range_scale_m) {
    SONARMAP_RETURN_IF_ERROR(CheckSize(path, image.width, image.height, image.range_m.size()));
    if (!(range_scale_m > 0.0 && std::isfinite(range_scale_m))) {
        return InvalidArgument(path + ": range_scale_m " + FormatDouble(range_scale_m) +
                               " must be positive");
    }
    std::vector<std::uint8_t> pixels(image.range_m.size() * 2);
    for (size_t i = 0; i < image.range_m.size(); ++i) {
        const float range_m = image.range_m[i];
        if (!(range_m >= 0.0f) || !std::isfinite(range_m)) {
            return InvalidArgument(path + ": pixel (" + std::to_string(i % image.width) + ", " +
                                   std::to_string(i / image.width) + ") has range " +
                                   FormatDouble(range_m) + ", expected a finite value >= 0");
        }
        const double raw = std::min(65535.0, std::round(range_m / range_scale_m));
        const auto value = static_cast<std::uint16_t>(raw);
        pixels[2 * i] = static_cast<std::uint8_t>(value >> 8);
        pixels[2 * i + 1] = static_cast<std::uint8_t>(value & 0xff);
    }
    return WriteGreyPng(path, 16, image.width, image.height, &pixels);
}

Result<ByteImage> ReadBytePng(const std::string& path, int expected_width, int expected_height) {
    ByteImage image(std::max(expected_width, 0), std::max(expected_height, 0));
    SONARMAP_RETURN_IF_ERROR(ReadGreyPng(path, 8, expected_width, expected_height, &image.data));
    return image;
}

Status WriteBytePng(const std::string& path, const ByteImage& image) {
    SONARMAP_RETURN_IF_ERROR(CheckSize(path, image.width, image.height, image.data.size()));
    std::vector<std::uint8_t> pixels = image.data;
    return WriteGreyPng(path, 8, image.width, image.height, &pixels);
}

}  // namespace sonarmap::io
