// A small CSV reader and writer for the dataset's tables (scans/index.csv, depth.csv).
// Format: a header row of column names, then one row a record; fields separated by ',',
// surrounding spaces ignored, no quoting (fields never contain ','); blank lines skipped.
// Every error names the file, the 1-based line and the column.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/status.hpp"

namespace sonarmap::io {

struct CsvRow {
    int line = 0;                     // 1-based line number in the file
    std::vector<std::string> fields;  // one per header column
};

class CsvTable {
  public:
    // Reads `path`; every row must have as many fields as the header. When `required_columns`
    // is not empty, each of them must be in the header.
    [[nodiscard]] static Result<CsvTable> Read(
        const std::string& path, const std::vector<std::string>& required_columns = {});

    const std::string& path() const { return path_; }
    const std::vector<std::string>& header() const { return header_; }
    const std::vector<CsvRow>& rows() const { return rows_; }
    size_t RowCount() const { return rows_.size(); }
    // Index of a column, or -1.
    int ColumnIndex(const std::string& name) const;

    // Typed getters of row `row` (0-based data row) and column `column`; errors read
    // "file:line: column 'x': 'abc' is not a number".
    [[nodiscard]] Result<std::string> GetString(size_t row, const std::string& column) const;
    // A finite number (NaN and infinities are errors).
    [[nodiscard]] Result<double> GetDouble(size_t row, const std::string& column) const;
    [[nodiscard]] Result<std::int64_t> GetInt(size_t row, const std::string& column) const;

    // "file:line: " of data row `row`.
    std::string Where(size_t row) const;

  private:
    Result<const std::string*> Field(size_t row, const std::string& column) const;

    std::string path_;
    std::vector<std::string> header_;
    std::vector<CsvRow> rows_;
};

// Writes a header and rows (each with header.size() fields) to `path`, atomically.
[[nodiscard]] Status WriteCsv(const std::string& path, const std::vector<std::string>& header,
                              const std::vector<std::vector<std::string>>& rows);

}  // namespace sonarmap::io
