#include "io/png.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tests/io/test_util.hpp"

namespace sonarmap::io {
namespace {

using testing::HasText;
using testing::ReadBytes;
using testing::TempDir;
using testing::WriteBytes;

constexpr double kScale = 50.0 / 65536.0;

// A range image whose ranges are exact multiples of kScale (what a recording holds).
RangeImage QuantizedImage(int width, int height) {
    RangeImage image(width, height);
    for (int py = 0; py < height; ++py) {
        for (int px = 0; px < width; ++px) {
            const int raw = (px * 131 + py * 977) % 20000;  // 0 (no return) .. 15.3 m
            image.at(px, py) = static_cast<float>(raw * kScale);
        }
    }
    return image;
}

TEST(PngTest, RangeRoundTripIsExactForQuantizedRanges) {
    TempDir dir;
    const RangeImage image = QuantizedImage(256, 64);
    ASSERT_TRUE(WriteRangePng(dir.File("r.png"), image, kScale).ok());
    Result<RangeImage> read = ReadRangePng(dir.File("r.png"), kScale, 256, 64);
    ASSERT_TRUE(read.ok()) << read.status().ToString();
    ASSERT_EQ(read->width, 256);
    ASSERT_EQ(read->height, 64);
    EXPECT_EQ(read->range_m, image.range_m);
    EXPECT_EQ(read->ValidCount(), image.ValidCount());
}

TEST(PngTest, EncodingIsDeterministic) {
    TempDir dir;
    const RangeImage image = QuantizedImage(256, 64);
    ASSERT_TRUE(WriteRangePng(dir.File("a.png"), image, kScale).ok());
    ASSERT_TRUE(WriteRangePng(dir.File("b.png"), image, kScale).ok());
    const std::string a = ReadBytes(dir.File("a.png"));
    EXPECT_FALSE(a.empty());
    EXPECT_EQ(a, ReadBytes(dir.File("b.png")));
}

TEST(PngTest, RangesAreRoundedAndClamped) {
    TempDir dir;
    RangeImage image(4, 2);
    image.at(0, 0) = static_cast<float>(10.4 * kScale);  // rounds to 10
    image.at(1, 0) = 1000.0f;                            // beyond 65535 units: clamped
    ASSERT_TRUE(WriteRangePng(dir.File("r.png"), image, kScale).ok());
    Result<RangeImage> read = ReadRangePng(dir.File("r.png"), kScale, 4, 2);
    ASSERT_TRUE(read.ok());
    EXPECT_FLOAT_EQ(read->at(0, 0), static_cast<float>(10 * kScale));
    EXPECT_FLOAT_EQ(read->at(1, 0), static_cast<float>(65535 * kScale));
    EXPECT_EQ(read->at(2, 0), 0.0f);
}

TEST(PngTest, NanOrNegativeRangeIsAnError) {
    TempDir dir;
    RangeImage image(4, 2);
    image.at(3, 1) = std::numeric_limits<float>::quiet_NaN();
    Status status = WriteRangePng(dir.File("r.png"), image, kScale);
    EXPECT_FALSE(status.ok());
    EXPECT_TRUE(HasText(status.message(), "pixel (3, 1)"));
    image.at(3, 1) = -1.0f;
    EXPECT_FALSE(WriteRangePng(dir.File("r.png"), image, kScale).ok());
}

TEST(PngTest, WrongSizeIsAnErrorSayingWhatWasExpected) {
    TempDir dir;
    const std::string path = dir.File("r.png");
    ASSERT_TRUE(WriteRangePng(path, QuantizedImage(128, 64), kScale).ok());
    Result<RangeImage> read = ReadRangePng(path, kScale, 256, 64);
    ASSERT_FALSE(read.ok());
    EXPECT_TRUE(HasText(read.status().message(), path));
    EXPECT_TRUE(HasText(read.status().message(), "expected 256 x 64 16-bit greyscale"));
    EXPECT_TRUE(HasText(read.status().message(), "found 128 x 64"));
}

TEST(PngTest, EightBitWhereSixteenExpectedIsAnError) {
    TempDir dir;
    const std::string path = dir.File("b.png");
    ASSERT_TRUE(WriteBytePng(path, ByteImage(256, 64)).ok());
    Result<RangeImage> read = ReadRangePng(path, kScale, 256, 64);
    ASSERT_FALSE(read.ok());
    EXPECT_TRUE(HasText(read.status().message(), path));
    EXPECT_TRUE(HasText(read.status().message(), "found 256 x 64 8-bit greyscale"));
    // And the other way round.
    ASSERT_TRUE(WriteRangePng(path, QuantizedImage(256, 64), kScale).ok());
    EXPECT_FALSE(ReadBytePng(path, 256, 64).ok());
}

TEST(PngTest, TruncatedFileIsAnError) {
    TempDir dir;
    const std::string path = dir.File("r.png");
    ASSERT_TRUE(WriteRangePng(path, QuantizedImage(256, 64), kScale).ok());
    const std::string bytes = ReadBytes(path);
    for (size_t keep : {bytes.size() / 2, size_t{40}, size_t{9}}) {
        WriteBytes(path, bytes.substr(0, keep));
        Result<RangeImage> read = ReadRangePng(path, kScale, 256, 64);
        ASSERT_FALSE(read.ok()) << keep;
        EXPECT_TRUE(HasText(read.status().message(), path));
    }
}

TEST(PngTest, NotAPngIsAnError) {
    TempDir dir;
    const std::string path = dir.File("x.png");
    WriteBytes(path, "this is not an image at all");
    Result<RangeImage> read = ReadRangePng(path, kScale, 256, 64);
    ASSERT_FALSE(read.ok());
    EXPECT_TRUE(HasText(read.status().message(), path + ": is not a PNG"));
    Result<ByteImage> missing = ReadBytePng(dir.File("none.png"), 2, 2);
    EXPECT_EQ(missing.status().code(), ErrorCode::kNotFound);
}

TEST(PngTest, ByteImageRoundTrip) {
    TempDir dir;
    ByteImage image(256, 64);
    for (size_t i = 0; i < image.data.size(); ++i) image.data[i] = static_cast<uint8_t>(i % 4);
    ASSERT_TRUE(WriteBytePng(dir.File("l.png"), image).ok());
    Result<ByteImage> read = ReadBytePng(dir.File("l.png"), 256, 64);
    ASSERT_TRUE(read.ok()) << read.status().ToString();
    EXPECT_EQ(read->data, image.data);
    EXPECT_FALSE(ReadBytePng(dir.File("l.png"), 64, 256).ok());
}

}  // namespace
}  // namespace sonarmap::io
