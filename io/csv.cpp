#include "io/csv.hpp"

#include <cmath>
#include <string_view>

#include "io/atomic_file.hpp"
#include "io/text.hpp"

namespace sonarmap::io {
namespace {

std::vector<std::string> SplitFields(std::string_view line) {
    std::vector<std::string> fields;
    size_t begin = 0;
    while (true) {
        const size_t comma = line.find(',', begin);
        const std::string_view field =
            line.substr(begin, comma == std::string_view::npos ? line.npos : comma - begin);
        fields.emplace_back(Trim(field));
        if (comma == std::string_view::npos) break;
        begin = comma + 1;
    }
    return fields;
}

std::string JoinHeader(const std::vector<std::string>& header) {
    std::string text;
    for (size_t i = 0; i < header.size(); ++i) text += (i ? "," : "") + header[i];
    return text;
}

}  // namespace

Result<CsvTable> CsvTable::Read(const std::string& path,
                                const std::vector<std::string>& required_columns) {
    std::string bytes;
    SONARMAP_RETURN_IF_ERROR(ReadFileToString(path, &bytes));
    if (bytes.find('\0') != std::string::npos) {
        return ParseError(path + ": is not a text file (it holds NUL bytes)");
    }
    CsvTable table;
    table.path_ = path;
    bool have_header = false;
    for (const TextLine& text_line : NonEmptyLines(bytes)) {
        const int line_number = text_line.number;
        std::vector<std::string> fields = SplitFields(text_line.text);
        if (!have_header) {
            table.header_ = std::move(fields);
            have_header = true;
            for (size_t i = 0; i < table.header_.size(); ++i) {
                if (table.header_[i].empty()) {
                    return ParseError(io::Where(path, line_number) + "header column " +
                                      std::to_string(i + 1) + " has no name");
                }
            }
            continue;
        }
        if (fields.size() != table.header_.size()) {
            return ParseError(io::Where(path, line_number) + "expected " +
                              std::to_string(table.header_.size()) + " columns (" +
                              JoinHeader(table.header_) + "), found " +
                              std::to_string(fields.size()));
        }
        table.rows_.push_back({line_number, std::move(fields)});
    }
    if (!have_header) return ParseError(path + ": is empty, expected a header row");
    for (const std::string& column : required_columns) {
        if (table.ColumnIndex(column) < 0) {
            return ParseError(io::Where(path, 1) + "missing column '" + column + "' (header is " +
                              JoinHeader(table.header_) + ")");
        }
    }
    return table;
}

int CsvTable::ColumnIndex(const std::string& name) const {
    for (size_t i = 0; i < header_.size(); ++i) {
        if (header_[i] == name) return static_cast<int>(i);
    }
    return -1;
}

std::string CsvTable::Where(size_t row) const {
    return io::Where(path_, row < rows_.size() ? rows_[row].line : 0);
}

Result<const std::string*> CsvTable::Field(size_t row, const std::string& column) const {
    if (row >= rows_.size()) {
        return OutOfRange(path_ + ": row " + std::to_string(row) + " does not exist (" +
                          std::to_string(rows_.size()) + " rows)");
    }
    const int index = ColumnIndex(column);
    if (index < 0) return NotFound(path_ + ": no column '" + column + "'");
    return &rows_[row].fields[static_cast<size_t>(index)];
}

Result<std::string> CsvTable::GetString(size_t row, const std::string& column) const {
    Result<const std::string*> field = Field(row, column);
    if (!field.ok()) return field.status();
    return **field;
}

Result<double> CsvTable::GetDouble(size_t row, const std::string& column) const {
    Result<const std::string*> field = Field(row, column);
    if (!field.ok()) return field.status();
    double value = 0.0;
    if (!ParseDouble(**field, &value)) {
        return ParseError(Where(row) + "column '" + column + "': '" + **field +
                          "' is not a number");
    }
    if (!std::isfinite(value)) {
        return ParseError(Where(row) + "column '" + column + "': '" + **field +
                          "' is not a finite number");
    }
    return value;
}

Result<std::int64_t> CsvTable::GetInt(size_t row, const std::string& column) const {
    Result<const std::string*> field = Field(row, column);
    if (!field.ok()) return field.status();
    std::int64_t value = 0;
    if (!ParseInt64(**field, &value)) {
        return ParseError(Where(row) + "column '" + column + "': '" + **field +
                          "' is not an integer");
    }
    return value;
}

Status WriteCsv(const std::string& path, const std::vector<std::string>& header,
                const std::vector<std::vector<std::string>>& rows) {
    for (size_t r = 0; r < rows.size(); ++r) {
        if (rows[r].size() != header.size()) {
            return InvalidArgument(path + ": row " + std::to_string(r) + " has " +
                                   std::to_string(rows[r].size()) + " fields for " +
                                   std::to_string(header.size()) + " columns");
        }
        for (const std::string& field : rows[r]) {
            if (field.find_first_of(",\n\r") != std::string::npos) {
                return InvalidArgument(path + ": field '" + field +
                                       "' holds a comma or a line break");
            }
        }
    }
    std::string text = JoinHeader(header) + "\n";
    for (const std::vector<std::string>& row : rows) text += JoinHeader(row) + "\n";
    return WriteFileAtomically(path, text);
}

}  // namespace sonarmap::io
