#include "bench/harness/check.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "render/image.hpp"

namespace sonarmap::bench {
namespace {

using nlohmann::json;

// Every number under `j` is finite (NaN and infinity are written as null by nlohmann).
void CheckFinite(const json& j, const std::string& where, std::vector<std::string>* problems) {
    if (j.is_null()) {
        problems->push_back(where + " is null (not finite)");
    } else if (j.is_number_float() && !std::isfinite(j.get<double>())) {
        problems->push_back(where + " is not finite");
    } else if (j.is_object()) {
        for (auto it = j.begin(); it != j.end(); ++it)
            CheckFinite(*it, where + "/" + it.key(), problems);
    } else if (j.is_array()) {
        for (size_t i = 0; i < j.size(); ++i)
            CheckFinite(j[i], where + "/" + std::to_string(i), problems);
    }
}

void Require(const json& result, const std::string& pointer, bool positive, const std::string& id,
             std::vector<std::string>* problems) {
    const json::json_pointer p(pointer);
    if (!result.contains(p) || !result.at(p).is_number()) {
        problems->push_back(id + ": no number at " + pointer);
    } else if (positive && !(result.at(p).get<double>() > 0.0)) {
        problems->push_back(id + ": " + pointer + " is not > 0");
    }
}

}  // namespace

std::vector<std::string> CheckOutputs(const std::string& out_dir,
                                      const std::vector<RunSpec>& expected) {
    std::vector<std::string> problems;
    std::ifstream in(out_dir + "/results.json");
    if (!in) return {out_dir + "/results.json: missing"};
    json results;
    try {
        in >> results;
    } catch (const json::exception& e) {
        return {out_dir + "/results.json: " + e.what()};
    }
    std::vector<std::string> compiled = results.value("peers_compiled", std::vector<std::string>{});
    compiled.insert(compiled.end(), {"sonarmap_volume", "thin_ray", "sonarmap_odometry"});
    std::map<std::string, const json*> runs;
    if (!results.is_object() || !results.contains("runs")) return {"results.json: no runs"};
    for (const json& r : results.at("runs")) runs[r["spec"]["id"]] = &r;  // into `results`
    for (const RunSpec& spec : expected) {
        if (!spec.peer.empty() &&
            std::find(compiled.begin(), compiled.end(), spec.peer) == compiled.end())
            continue;
        const auto it = runs.find(spec.id);
        if (it == runs.end()) {
            problems.push_back(spec.id + ": missing from results.json");
            continue;
        }
        const json& r = *it->second;
        if (!r.value("ok", false)) {
            problems.push_back(spec.id + ": failed: " + r.value("error", std::string("?")));
            continue;
        }
        const json& result = r["result"];
        CheckFinite(result, spec.id, &problems);
        Require(r, "/process/peak_rss_kb", true, spec.id, &problems);
        if (!r.contains("code") || r["code"].value("git_commit", std::string()).empty())
            problems.push_back(spec.id + ": no code/git_commit (which commit made the run)");
        Require(result, "/scans", true, spec.id, &problems);
        Require(result, "/scans_per_s", true, spec.id, &problems);
        const bool trajectory = spec.peer.empty() || !IsVolumePeer(spec.peer);
        if (trajectory) {
            for (const char* key : {"end_point_error_m", "ate_rmse_m", "rte_percent"})
                Require(result, std::string("/trajectory/") + key, false, spec.id, &problems);
        }
        if (spec.peer.empty()) {
            for (const char* stage : {"preprocess", "odometry", "loop_search_and_verification",
                                      "optimization", "integration", "meshing"})
                Require(result, std::string("/stages_s/") + stage, false, spec.id, &problems);
            Require(result, "/real_time_factor", true, spec.id, &problems);
        }
        if (spec.peer.empty() && ModeMaps(spec.mode)) {  // loops.csv scored against the truth
            for (const char* key : {"accepted", "false", "max_rotation_error_deg"})
                Require(result, std::string("/loop_truth/") + key, false, spec.id, &problems);
        }
        const bool mesh = (spec.peer.empty() && ModeMaps(spec.mode)) ||
                          (IsVolumePeer(spec.peer) && spec.peer != "octomap");
        if (mesh) {
            for (const char* key : {"accuracy_mean_m", "completeness", "ghost_survival"})
                Require(result, std::string("/mesh/") + key, false, spec.id, &problems);
            Require(result, "/mesh/vertices", true, spec.id, &problems);
        }
    }
    std::ifstream report(out_dir + "/report.md");
    std::stringstream text;
    text << report.rdbuf();
    if (text.str().find("# sonarmap benchmark report") == std::string::npos)
        problems.push_back(out_dir + "/report.md: missing or without its title");
    const json plots = results.value("plots", json::array());
    if (plots.empty()) problems.push_back("results.json lists no plots");
    for (const json& p : plots) {
        const Result<render::Image> image = render::ReadPng(out_dir + "/" + p.get<std::string>());
        if (!image.ok()) {
            problems.push_back(image.status().ToString());
        } else if (image->width() <= 0 || image->height() <= 0) {
            problems.push_back(p.get<std::string>() + ": empty image");
        }
    }
    return problems;
}

}  // namespace sonarmap::bench
