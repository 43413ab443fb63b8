#include "io/rip_message.hpp"

#include <cmath>
#include <cstdio>

#include "io/proto/sonar_protocol.pb.h"

namespace sonarmap::io {
namespace {

namespace wl = waterlinked::sonar::protocol;

constexpr int kMaxSide = 4096;  // pixels; the Sonar 3D-15 sends 256 x 64

double StampOf(const wl::Header& header) {
    const auto& t = header.timestamp();
    return static_cast<double>(t.seconds()) + 1e-9 * static_cast<double>(t.nanos());
}

void SetHeader(double stamp_s, std::uint32_t sequence_id, wl::Header* header) {
    const double seconds = std::floor(stamp_s);
    header->mutable_timestamp()->set_seconds(static_cast<std::int64_t>(seconds));
    header->mutable_timestamp()->set_nanos(
        std::min(999999999, static_cast<int>(std::lround((stamp_s - seconds) * 1e9))));
    header->set_sequence_id(sequence_id);
}

// Checks what every image needs: a sane size, finite positive angles, a finite stamp.
Status CheckImaging(const char* what, const SonarGeometry& g, double stamp_s) {
    const std::string name = what;
    if (g.width <= 0 || g.height <= 0 || g.width > kMaxSide || g.height > kMaxSide) {
        return ParseError(name + ": image size " + std::to_string(g.width) + " x " +
                          std::to_string(g.height) + " (expected 1 .. " + std::to_string(kMaxSide) +
                          " a side)");
    }
    if (!(g.fov_horizontal_deg > 0.0 && g.fov_horizontal_deg < 360.0) ||
        !(g.fov_vertical_deg > 0.0 && g.fov_vertical_deg < 180.0)) {
        return ParseError(name + ": field of view " + std::to_string(g.fov_horizontal_deg) + " x " +
                          std::to_string(g.fov_vertical_deg) +
                          " deg (expected 0 < h < 360, 0 < v < 180)");
    }
    if (!std::isfinite(stamp_s)) return ParseError(name + ": header timestamp is not finite");
    return Status::Ok();
}

// The fields RangeImage and BitmapImageGreyscale8 share: header and imaging geometry (sides
// clamped so that a hostile size cannot overflow the pixel count; CheckImaging rejects them).
template <typename Proto, typename Image>
void ReadHeaderAndGeometry(const Proto& proto, Image* image) {
    image->stamp_s = StampOf(proto.header());
    image->sequence_id = proto.header().sequence_id();
    SonarGeometry& g = image->geometry;
    g.width = static_cast<int>(std::min<std::uint32_t>(proto.width(), kMaxSide + 1));
    g.height = static_cast<int>(std::min<std::uint32_t>(proto.height(), kMaxSide + 1));
    g.fov_horizontal_deg = proto.fov_horizontal();
    g.fov_vertical_deg = proto.fov_vertical();
    g.range_m = proto.range();
    g.speed_of_sound_mps = proto.speed_of_sound();
    g.frequency = proto.frequency();
}

// The inverse of ReadHeaderAndGeometry, for the encoders.
template <typename Proto, typename Image>
void WriteHeaderAndGeometry(const Image& image, Proto* proto) {
    SetHeader(image.stamp_s, image.sequence_id, proto->mutable_header());
    const SonarGeometry& g = image.geometry;
    proto->set_speed_of_sound(static_cast<float>(g.speed_of_sound_mps));
    proto->set_range(static_cast<float>(g.range_m));
    proto->set_frequency(g.frequency);
    proto->set_width(static_cast<std::uint32_t>(g.width));
    proto->set_height(static_cast<std::uint32_t>(g.height));
    proto->set_fov_horizontal(static_cast<float>(g.fov_horizontal_deg));
    proto->set_fov_vertical(static_cast<float>(g.fov_vertical_deg));
}

Result<RipMessage> DecodeRange(const std::string& value, RipMessage message) {
    wl::RangeImage proto;
    if (!proto.ParseFromString(value)) return ParseError("RangeImage: not a valid protobuf");
    RipRangeImage image;
    ReadHeaderAndGeometry(proto, &image);
    SonarGeometry& g = image.geometry;
    g.pixel_scale_m = proto.image_pixel_scale();
    SONARMAP_RETURN_IF_ERROR(CheckImaging("RangeImage", g, image.stamp_s));
    if (!(g.pixel_scale_m > 0.0 && g.pixel_scale_m < 1.0)) {
        return ParseError("RangeImage: image_pixel_scale " + std::to_string(g.pixel_scale_m) +
                          " m (expected 0 < scale < 1)");
    }
    const size_t expected = static_cast<size_t>(g.width) * g.height;
    if (static_cast<size_t>(proto.image_pixel_data_size()) != expected) {
        return ParseError("RangeImage: " + std::to_string(proto.image_pixel_data_size()) +
                          " pixel values for " + std::to_string(g.width) + " x " +
                          std::to_string(g.height) + " (expected " + std::to_string(expected) +
                          ")");
    }
    image.pixels.assign(proto.image_pixel_data().begin(), proto.image_pixel_data().end());
    message.range = std::move(image);
    return message;
}

Result<RipMessage> DecodeBitmap(const std::string& value, RipMessage message) {
    wl::BitmapImageGreyscale8 proto;
    if (!proto.ParseFromString(value)) {
        return ParseError("BitmapImageGreyscale8: not a valid protobuf");
    }
    RipBitmapImage image;
    ReadHeaderAndGeometry(proto, &image);
    image.signal_strength = proto.type() == wl::SIGNAL_STRENGTH_IMAGE;
    const SonarGeometry& g = image.geometry;
    SONARMAP_RETURN_IF_ERROR(CheckImaging("BitmapImageGreyscale8", g, image.stamp_s));
    const size_t expected = static_cast<size_t>(g.width) * g.height;
    if (proto.image_pixel_data().size() != expected) {
        return ParseError(
            "BitmapImageGreyscale8: " + std::to_string(proto.image_pixel_data().size()) +
            " pixel bytes for " + std::to_string(g.width) + " x " + std::to_string(g.height) +
            " (expected " + std::to_string(expected) + ")");
    }
    image.pixels.assign(proto.image_pixel_data().begin(), proto.image_pixel_data().end());
    message.bitmap = std::move(image);
    return message;
}

}  // namespace

bool SonarGeometry::SameImaging(const SonarGeometry& other) const {
    const bool scale_ok =
        pixel_scale_m == 0.0 || other.pixel_scale_m == 0.0 || pixel_scale_m == other.pixel_scale_m;
    return width == other.width && height == other.height &&
           fov_horizontal_deg == other.fov_horizontal_deg &&
           fov_vertical_deg == other.fov_vertical_deg && scale_ok;
}

std::string SonarGeometry::ToString() const {
    char buffer[160];
    std::snprintf(buffer, sizeof(buffer), "%d x %d px, %g x %g deg, scale %g m", width, height,
                  fov_horizontal_deg, fov_vertical_deg, pixel_scale_m);
    return buffer;
}

Result<RipMessage> DecodeRipPacket(std::string_view packet) {
    wl::Packet proto;
    if (!proto.ParseFromArray(packet.data(), static_cast<int>(packet.size()))) {
        return ParseError("payload is not a protobuf Packet");
    }
    RipMessage message;
    message.type_url = proto.msg().type_url();
    const std::string& url = message.type_url;
    const std::string prefix = kRipTypeUrlPrefix;
    const std::string name =
        url.compare(0, prefix.size(), prefix) == 0 ? url.substr(prefix.size()) : std::string();
    if (name == "RangeImage") {
        message.type = RipMessageType::kRangeImage;
        return DecodeRange(proto.msg().value(), std::move(message));
    }
    if (name == "BitmapImageGreyscale8") {
        message.type = RipMessageType::kBitmapGreyscale8;
        return DecodeBitmap(proto.msg().value(), std::move(message));
    }
    message.type = name == "ImuBatch" ? RipMessageType::kImuBatch : RipMessageType::kUnknown;
    return message;
}

std::string EncodeRipRangeImage(const RipRangeImage& image) {
    wl::RangeImage proto;
    WriteHeaderAndGeometry(image, &proto);
    proto.set_image_pixel_scale(static_cast<float>(image.geometry.pixel_scale_m));
    for (std::uint32_t v : image.pixels) proto.add_image_pixel_data(v);
    return EncodeRipAny(std::string(kRipTypeUrlPrefix) + "RangeImage", proto.SerializeAsString());
}

std::string EncodeRipBitmapImage(const RipBitmapImage& image) {
    wl::BitmapImageGreyscale8 proto;
    WriteHeaderAndGeometry(image, &proto);
    proto.set_type(image.signal_strength ? wl::SIGNAL_STRENGTH_IMAGE : wl::SHADED_IMAGE);
    proto.set_image_pixel_data(std::string(image.pixels.begin(), image.pixels.end()));
    return EncodeRipAny(std::string(kRipTypeUrlPrefix) + "BitmapImageGreyscale8",
                        proto.SerializeAsString());
}

std::string EncodeRipAny(const std::string& type_url, std::string_view value) {
    wl::Packet proto;
    proto.mutable_msg()->set_type_url(type_url);
    proto.mutable_msg()->set_value(std::string(value));
    return proto.SerializeAsString();
}

}  // namespace sonarmap::io
