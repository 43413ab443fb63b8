// Image buffer, PNG files and the --size parser.
#include "render/image.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include "tests/io/test_util.hpp"

namespace sonarmap::render {
namespace {

using io::testing::HasText;
using io::testing::TempDir;
using io::testing::WriteBytes;

TEST(Image, PngRoundTripKeepsSizeAndPixels) {
    TempDir dir;
    Image image(97, 65, {10, 20, 30});
    image.Set(0, 0, {255, 0, 0});
    image.Set(96, 64, {0, 255, 0});
    image.Set(50, 10, {1, 2, 3});
    ASSERT_TRUE(WritePng(dir.File("a.png"), image).ok());
    const Result<Image> back = ReadPng(dir.File("a.png"));
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(back->width(), 97);
    EXPECT_EQ(back->height(), 65);
    EXPECT_EQ(back->At(0, 0), (Rgb{255, 0, 0}));
    EXPECT_EQ(back->At(96, 64), (Rgb{0, 255, 0}));
    EXPECT_EQ(back->At(50, 10), (Rgb{1, 2, 3}));
    EXPECT_EQ(back->At(20, 20), (Rgb{10, 20, 30}));
    // Atomic: nothing but the picture is left in the folder.
    size_t files = 0;
    for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir.path())) {
        ++files;
    }
    EXPECT_EQ(files, 1u);
}

TEST(Image, WriteErrorsNameTheProblem) {
    TempDir dir;
    const Status missing_folder = WritePng(dir.File("no/such/folder.png"), Image(8, 8));
    EXPECT_FALSE(missing_folder.ok());
    EXPECT_TRUE(HasText(missing_folder.message(), "does not exist"));
    const Status empty = WritePng(dir.File("e.png"), Image());
    EXPECT_FALSE(empty.ok());
    EXPECT_TRUE(HasText(empty.message(), "empty image"));
}

TEST(Image, ReadRejectsWhatIsNotAnImage) {
    TempDir dir;
    EXPECT_EQ(ReadPng(dir.File("none.png")).status().code(), ErrorCode::kNotFound);
    WriteBytes(dir.File("junk.png"), "\x89PNG this is not one");
    const Result<Image> junk = ReadPng(dir.File("junk.png"));
    EXPECT_EQ(junk.status().code(), ErrorCode::kParseError);
    EXPECT_TRUE(HasText(junk.status().message(), "junk.png"));
}

TEST(Image, ResizeAveragesDown) {
    Image image(4, 2, {0, 0, 0});
    for (int x = 0; x < 4; x += 2) image.Set(x, 0, {200, 200, 200});
    const Image half = Resize(image, 2, 1);
    ASSERT_EQ(half.width(), 2);
    EXPECT_EQ(half.At(0, 0), (Rgb{50, 50, 50}));  // one white pixel of four
}

TEST(ImageSize, ParsesWxH) {
    const Result<ImageSize> size = ParseImageSize("1024x768");
    ASSERT_TRUE(size.ok());
    EXPECT_EQ(size->width, 1024);
    EXPECT_EQ(size->height, 768);
    EXPECT_TRUE(ParseImageSize("64X64").ok());
}

TEST(ImageSize, RejectsBadSizes) {
    for (const char* bad : {"", "1024", "1024x", "x768", "axb", "-64x64", "0x0", "63x64", "64x9000",
                            "1024x768x3", "1e3x500", " 64x64"}) {
        const Result<ImageSize> size = ParseImageSize(bad);
        EXPECT_FALSE(size.ok()) << bad;
        EXPECT_EQ(size.status().code(), ErrorCode::kInvalidArgument) << bad;
        EXPECT_TRUE(HasText(size.status().message(), "WxH")) << bad;
    }
}

}  // namespace
}  // namespace sonarmap::render
