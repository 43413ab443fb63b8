// Text helpers shared by the io readers and writers: whole-file reads, strict number parsing
// (no locale, no trailing garbage), and number formatting that round-trips exactly.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/status.hpp"

namespace sonarmap::io {

// Reads the whole file at `path` into `bytes`. NotFound when it does not exist, IoError when it
// cannot be read; the message names the path.
[[nodiscard]] Status ReadFileToString(const std::string& path, std::string* bytes);

// Strict parsers: the whole of `text` must be the number (a leading '+' is allowed). Doubles
// accept "nan"/"inf"; callers check finiteness.
[[nodiscard]] bool ParseDouble(std::string_view text, double* value);
[[nodiscard]] bool ParseInt64(std::string_view text, std::int64_t* value);

// `text` without leading and trailing spaces, tabs, CR and LF.
std::string_view Trim(std::string_view text);
// Splits on runs of spaces and tabs (CR/LF are trimmed first).
std::vector<std::string_view> SplitWhitespace(std::string_view text);

// The non-empty lines of a text, trimmed, with their 1-based line numbers (views into `text`).
struct TextLine {
    int number = 0;
    std::string_view text;
};
std::vector<TextLine> NonEmptyLines(std::string_view text);

// The shortest decimal form that parses back to exactly `value` ("0.1", "1e-05").
std::string FormatDouble(double value);
// A stamp with 9 decimals ("12.345000000"): nanosecond resolution.
std::string FormatStamp(double stamp_s);

// "path:line: " prefix for messages; line is 1-based.
std::string Where(const std::string& path, int line);

}  // namespace sonarmap::io
