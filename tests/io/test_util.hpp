// Helpers of the io tests: a fresh temporary folder per test, removed afterwards.
#pragma once

#include <gtest/gtest.h>

#include <string>

namespace sonarmap::io::testing {

class TempDir {
  public:
    TempDir();
    ~TempDir();
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;

    const std::string& path() const { return path_; }
    // `name` inside the folder.
    std::string File(const std::string& name) const { return path_ + "/" + name; }

  private:
    std::string path_;
};

// Writes `bytes` to `path` (non-atomic, for building bad inputs).
void WriteBytes(const std::string& path, const std::string& bytes);
// The whole content of `path`, empty when it cannot be read.
std::string ReadBytes(const std::string& path);

// Success when `part` occurs in `text`; the failure message shows both.
inline ::testing::AssertionResult HasText(const std::string& text, const std::string& part) {
    if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << "'" << text << "' does not contain '" << part << "'";
}

}  // namespace sonarmap::io::testing
