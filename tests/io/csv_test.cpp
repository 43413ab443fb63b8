#include "io/csv.hpp"

#include <gtest/gtest.h>

#include "tests/io/test_util.hpp"

namespace sonarmap::io {
namespace {

using testing::HasText;
using testing::TempDir;
using testing::WriteBytes;

TEST(CsvTest, ReadsColumnsByName) {
    TempDir dir;
    const std::string path = dir.File("t.csv");
    WriteBytes(path, "a, b ,name\r\n1,2.5,x\n\n-3,1e-3,y\n");
    Result<CsvTable> table = CsvTable::Read(path, {"b", "a"});
    ASSERT_TRUE(table.ok()) << table.status().ToString();
    ASSERT_EQ(table->RowCount(), 2u);
    EXPECT_EQ(*table->GetInt(1, "a"), -3);
    EXPECT_DOUBLE_EQ(*table->GetDouble(0, "b"), 2.5);
    EXPECT_DOUBLE_EQ(*table->GetDouble(1, "b"), 1e-3);
    EXPECT_EQ(*table->GetString(1, "name"), "y");
    EXPECT_EQ(table->rows()[1].line, 4);  // the blank line still counts
}

TEST(CsvTest, BadNumberNamesFileLineAndColumn) {
    TempDir dir;
    const std::string path = dir.File("t.csv");
    WriteBytes(path, "x,y\n1,2\n3,abc\n");
    Result<CsvTable> table = CsvTable::Read(path);
    ASSERT_TRUE(table.ok());
    Result<double> value = table->GetDouble(1, "y");
    ASSERT_FALSE(value.ok());
    EXPECT_EQ(value.status().message(), path + ":3: column 'y': 'abc' is not a number");
    EXPECT_FALSE(table->GetInt(0, "x").ok() && table->GetInt(1, "y").ok());
}

TEST(CsvTest, NanIsNotAFiniteNumber) {
    TempDir dir;
    const std::string path = dir.File("t.csv");
    WriteBytes(path, "x\nnan\n");
    Result<CsvTable> table = CsvTable::Read(path);
    ASSERT_TRUE(table.ok());
    Result<double> value = table->GetDouble(0, "x");
    ASSERT_FALSE(value.ok());
    EXPECT_TRUE(HasText(value.status().message(), path + ":2: column 'x'"));
}

TEST(CsvTest, WrongColumnCountNamesTheLine) {
    TempDir dir;
    const std::string path = dir.File("t.csv");
    WriteBytes(path, "x,y\n1,2\n3\n");
    Result<CsvTable> table = CsvTable::Read(path);
    ASSERT_FALSE(table.ok());
    EXPECT_TRUE(HasText(table.status().message(), path + ":3: expected 2 columns"));
}

TEST(CsvTest, MissingColumnAndMissingFile) {
    TempDir dir;
    const std::string path = dir.File("t.csv");
    WriteBytes(path, "x,y\n1,2\n");
    Result<CsvTable> table = CsvTable::Read(path, {"z"});
    ASSERT_FALSE(table.ok());
    EXPECT_TRUE(HasText(table.status().message(), "missing column 'z'"));
    Result<CsvTable> missing = CsvTable::Read(dir.File("none.csv"));
    EXPECT_EQ(missing.status().code(), ErrorCode::kNotFound);
    EXPECT_TRUE(HasText(missing.status().message(), dir.File("none.csv")));
}

TEST(CsvTest, WriterRoundTrips) {
    TempDir dir;
    const std::string path = dir.File("w.csv");
    ASSERT_TRUE(WriteCsv(path, {"a", "b"}, {{"1", "x"}, {"2", "y"}}).ok());
    Result<CsvTable> table = CsvTable::Read(path, {"a", "b"});
    ASSERT_TRUE(table.ok());
    ASSERT_EQ(table->RowCount(), 2u);
    EXPECT_EQ(*table->GetString(1, "b"), "y");
    EXPECT_FALSE(WriteCsv(path, {"a"}, {{"1", "2"}}).ok());
    EXPECT_FALSE(WriteCsv(path, {"a"}, {{"1,2"}}).ok());
}

}  // namespace
}  // namespace sonarmap::io
