#include "io/atomic_file.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include "tests/io/test_util.hpp"

namespace sonarmap::io {
namespace {

using testing::ReadBytes;
using testing::TempDir;

size_t FileCount(const std::string& folder) {
    size_t count = 0;
    for (const auto& entry : std::filesystem::directory_iterator(folder)) {
        (void)entry;
        ++count;
    }
    return count;
}

TEST(AtomicFileTest, WritesTheBytes) {
    TempDir dir;
    ASSERT_TRUE(WriteFileAtomically(dir.File("a.txt"), std::string("hello\n")).ok());
    EXPECT_EQ(ReadBytes(dir.File("a.txt")), "hello\n");
    EXPECT_EQ(FileCount(dir.path()), 1u);  // no temporary left behind
}

TEST(AtomicFileTest, FailedWriteKeepsTheOldFileAndLeavesNoTemporary) {
    TempDir dir;
    const std::string path = dir.File("a.txt");
    ASSERT_TRUE(WriteFileAtomically(path, std::string("old")).ok());
    const Status status = WriteFileAtomically(path, [](std::ostream& out) {
        out << "half of the new content";
        return false;  // the producer failed midway
    });
    EXPECT_FALSE(status.ok());
    EXPECT_NE(status.message().find(path), std::string::npos);
    EXPECT_EQ(ReadBytes(path), "old");
    EXPECT_EQ(FileCount(dir.path()), 1u);
}

TEST(AtomicFileTest, MissingFolderIsAnErrorNamingThePath) {
    TempDir dir;
    const std::string path = dir.File("no/such/folder/a.txt");
    const Status status = WriteFileAtomically(path, std::string("x"));
    EXPECT_EQ(status.code(), ErrorCode::kNotFound);
    EXPECT_NE(status.message().find(path), std::string::npos);
}

TEST(AtomicFileTest, SyncOptionWrites) {
    TempDir dir;
    AtomicWriteOptions options;
    options.sync = true;
    ASSERT_TRUE(
        WriteFileAtomically(
            dir.File("s.txt"), [](std::ostream& out) { return bool(out << "synced"); }, options)
            .ok());
    EXPECT_EQ(ReadBytes(dir.File("s.txt")), "synced");
}

}  // namespace
}  // namespace sonarmap::io
