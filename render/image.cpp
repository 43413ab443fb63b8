#include "render/image.hpp"

#include <cassert>
#include <cstring>
#include <exception>
#include <fstream>
#include <iterator>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/atomic_file.hpp"

namespace sonarmap::render {

Image::Image(int width, int height, Rgb fill) : width_(width), height_(height) {
    assert(width > 0 && height > 0);
    rgb_.resize(static_cast<size_t>(width) * static_cast<size_t>(height) * 3);
    for (size_t i = 0; i < rgb_.size(); i += 3) {
        rgb_[i] = fill.r;
        rgb_[i + 1] = fill.g;
        rgb_[i + 2] = fill.b;
    }
}

Rgb Image::At(int x, int y) const {
    assert(Contains(x, y));
    const size_t i = 3 * (static_cast<size_t>(y) * static_cast<size_t>(width_) + x);
    return {rgb_[i], rgb_[i + 1], rgb_[i + 2]};
}

void Image::Set(int x, int y, Rgb color) {
    assert(Contains(x, y));
    const size_t i = 3 * (static_cast<size_t>(y) * static_cast<size_t>(width_) + x);
    rgb_[i] = color.r;
    rgb_[i + 1] = color.g;
    rgb_[i + 2] = color.b;
}

Result<ImageSize> ParseImageSize(const std::string& text) {
    const std::string limits = " (WxH, each side " + std::to_string(kMinImageSide) + " to " +
                               std::to_string(kMaxImageSide) + " pixels)";
    // Digits, 'x' or 'X', digits; at most 5 digits a side (no overflow below).
    const size_t x = text.find_first_of("xX");
    auto digits = [](const std::string& part) {
        return !part.empty() && part.size() <= 5 &&
               part.find_first_not_of("0123456789") == std::string::npos;
    };
    if (x == std::string::npos || !digits(text.substr(0, x)) || !digits(text.substr(x + 1))) {
        return InvalidArgument("image size '" + text + "' is not WxH" + limits);
    }
    ImageSize size;
    size.width = std::stoi(text.substr(0, x));
    size.height = std::stoi(text.substr(x + 1));
    for (int side : {size.width, size.height}) {
        if (side < kMinImageSide || side > kMaxImageSide) {
            return InvalidArgument("image size '" + text + "' is out of range" + limits);
        }
    }
    return size;
}

Image Resize(const Image& image, int width, int height) {
    assert(width > 0 && height > 0 && !image.empty());
    if (image.width() == width && image.height() == height) return image;
    Image out(width, height);
    const cv::Mat in(image.height(), image.width(), CV_8UC3,
                     const_cast<std::uint8_t*>(image.data()));
    cv::Mat resized(height, width, CV_8UC3, out.data());
    cv::resize(in, resized, resized.size(), 0, 0, cv::INTER_AREA);
    return out;
}

Status WritePng(const std::string& path, const Image& image) {
    if (image.empty()) return InvalidArgument(path + ": cannot write an empty image");
    std::vector<unsigned char> bytes;
    try {
        const cv::Mat rgb(image.height(), image.width(), CV_8UC3,
                          const_cast<std::uint8_t*>(image.data()));
        cv::Mat bgr;
        cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
        if (!cv::imencode(".png", bgr, bytes, {cv::IMWRITE_PNG_COMPRESSION, 6})) {
            return Status(ErrorCode::kInternal, path + ": PNG encoding failed");
        }
    } catch (const cv::Exception& e) {
        return Status(ErrorCode::kInternal, path + ": PNG encoding failed: " + e.what());
    }
    return io::WriteFileAtomically(path, std::string(bytes.begin(), bytes.end()));
}

Result<Image> ReadPng(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return NotFound(path + ": cannot open: " + std::strerror(errno));
    const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                           std::istreambuf_iterator<char>());
    if (bytes.empty()) return ParseError(path + ": empty file, not a PNG");
    try {
        const cv::Mat bgr = cv::imdecode(bytes, cv::IMREAD_COLOR);
        if (bgr.empty()) return ParseError(path + ": not a readable image");
        Image image(bgr.cols, bgr.rows);
        cv::Mat rgb(bgr.rows, bgr.cols, CV_8UC3, image.data());
        cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
        return image;
    } catch (const cv::Exception& e) {
        return ParseError(path + ": not a readable image: " + e.what());
    }
}

}  // namespace sonarmap::render
