// For the YAML readers (io/dataset_yaml.cpp, frontend/config.cpp, engine/pipeline_config.cpp);
// include it only where yaml-cpp is linked. yaml-cpp lets a key appear twice in one map, and the
// value a reader meets last would then win without a word.
#pragma once

#include <yaml-cpp/yaml.h>

#include <map>
#include <string>

#include "core/status.hpp"

namespace sonarmap {

// Ok when each text key of map `node` appears once (anything but a map: Ok, the reader says
// what is wrong with it); else "<where>: line N: key '<prefix><key>' appears twice (first on
// line M)".
inline Status CheckUniqueKeys(const YAML::Node& node, const std::string& where,
                              const std::string& prefix) {
    if (!node.IsMap()) return Status::Ok();
    std::map<std::string, int> first_line;
    for (const auto& entry : node) {
        if (!entry.first.IsScalar()) continue;  // the readers refuse such keys themselves
        const int line = entry.first.Mark().line + 1;
        const auto [it, inserted] = first_line.emplace(entry.first.Scalar(), line);
        if (!inserted) {  // a hostile file's key may be long: 40 characters of it
            return ParseError(where + ": line " + std::to_string(line) + ": key '" + prefix +
                              entry.first.Scalar().substr(0, 40) +
                              "' appears twice (first on line " + std::to_string(it->second) + ")");
        }
    }
    return Status::Ok();
}

}  // namespace sonarmap
