#include "io/text.hpp"

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <system_error>

namespace sonarmap::io {

Status ReadFileToString(const std::string& path, std::string* bytes) {
    std::error_code ec;
    const std::filesystem::file_status st = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(st)) return NotFound(path + ": no such file");
    if (std::filesystem::is_directory(st)) return IoError(path + ": is a directory, not a file");
    std::ifstream in(path, std::ios::binary);
    if (!in) return IoError(path + ": cannot open for reading: " + std::strerror(errno));
    in.seekg(0, std::ios::end);
    const std::streamoff size = in.tellg();
    in.seekg(0, std::ios::beg);
    if (size < 0) return IoError(path + ": cannot determine the file size");
    bytes->assign(static_cast<size_t>(size), '\0');
    if (size > 0 && !in.read(bytes->data(), size)) {
        return IoError(path + ": read failed after " + std::to_string(in.gcount()) + " of " +
                       std::to_string(size) + " bytes");
    }
    return Status::Ok();
}

bool ParseDouble(std::string_view text, double* value) {
    if (!text.empty() && text.front() == '+') text.remove_prefix(1);
    if (text.empty()) return false;
    const char* end = text.data() + text.size();
    const auto [ptr, ec] = std::from_chars(text.data(), end, *value);
    return ec == std::errc() && ptr == end;
}

bool ParseInt64(std::string_view text, std::int64_t* value) {
    if (!text.empty() && text.front() == '+') text.remove_prefix(1);
    if (text.empty()) return false;
    const char* end = text.data() + text.size();
    const auto [ptr, ec] = std::from_chars(text.data(), end, *value);
    return ec == std::errc() && ptr == end;
}

std::string_view Trim(std::string_view text) {
    constexpr std::string_view kSpace = " \t\r\n";
    const size_t begin = text.find_first_not_of(kSpace);
    if (begin == std::string_view::npos) return {};
    const size_t end = text.find_last_not_of(kSpace);
    return text.substr(begin, end - begin + 1);
}

std::vector<std::string_view> SplitWhitespace(std::string_view text) {
    std::vector<std::string_view> tokens;
    text = Trim(text);
    size_t pos = 0;
    while (pos < text.size()) {
        const size_t begin = text.find_first_not_of(" \t", pos);
        if (begin == std::string_view::npos) break;
        size_t end = text.find_first_of(" \t", begin);
        if (end == std::string_view::npos) end = text.size();
        tokens.push_back(text.substr(begin, end - begin));
        pos = end;
    }
    return tokens;
}

std::string FormatDouble(double value) {
    char buffer[64];
    const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
    if (ec != std::errc()) return "nan";
    return std::string(buffer, ptr);
}

std::string FormatStamp(double stamp_s) {
    char buffer[64];
    std::snprintf(buffer, sizeof(buffer), "%.9f", stamp_s);
    return buffer;
}

std::string Where(const std::string& path, int line) {
    return path + ":" + std::to_string(line) + ": ";
}

std::vector<TextLine> NonEmptyLines(std::string_view text) {
    std::vector<TextLine> lines;
    int number = 0;
    size_t pos = 0;
    while (pos < text.size()) {
        size_t end = text.find('\n', pos);
        if (end == std::string_view::npos) end = text.size();
        const std::string_view line = Trim(text.substr(pos, end - pos));
        pos = end + 1;
        ++number;
        if (!line.empty()) lines.push_back({number, line});
    }
    return lines;
}

}  // namespace sonarmap::io
