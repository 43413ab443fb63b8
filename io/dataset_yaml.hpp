// dataset.yaml <-> DatasetInfo. Keys and units are in docs/dataset.md.
#pragma once

#include <string>

#include "core/status.hpp"
#include "io/dataset.hpp"

namespace sonarmap::io {

// Parses the text of dataset.yaml (`path` is named in errors, with the line of the key).
[[nodiscard]] Result<DatasetInfo> ParseDatasetYaml(const std::string& path,
                                                   const std::string& text);
// Deterministic YAML text of `info` (fixed key order, shortest exact numbers).
std::string FormatDatasetYaml(const DatasetInfo& info);

}  // namespace sonarmap::io
