#include "bench/harness/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "render/plot.hpp"

namespace sonarmap::bench {
namespace {

using nlohmann::json;

const char* kModeIds[] = {"vio", "sonar_odom", "sonar_pgo", "fusion_odom", "fusion_pgo"};
const char* kModeLabels[] = {"VIO prior alone (SVIn-like)", "Sonar Odom", "Sonar PGO",
                             "Fusion Odom", "Fusion PGO"};

std::string F(double v, int precision = 3) {
    if (!std::isfinite(v)) return "-";
    char text[64];
    std::snprintf(text, sizeof(text), "%.*f", precision, v);
    return text;
}

double Num(const json& j, const std::string& pointer, double fallback = NAN) {
    const json::json_pointer p(pointer);
    if (!j.contains(p) || !j.at(p).is_number()) return fallback;
    return j.at(p).get<double>();
}

std::string Str(const json& j, const char* key) {
    return j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : "";
}

// The successful runs, by id.
std::map<std::string, const json*> OkRuns(const json& results) {
    std::map<std::string, const json*> runs;
    if (!results.contains("runs")) return runs;
    for (const json& r : results.at("runs")) {  // pointers into `results`, not into a copy
        if (r.value("ok", false)) runs[r["spec"]["id"].get<std::string>()] = &r;
    }
    return runs;
}

// Datasets in the order they first appear among accuracy runs.
std::vector<std::string> AccuracyDatasets(const json& results) {
    std::vector<std::string> keys;
    for (const json& r : results.value("runs", json::array())) {
        const std::string key = r["spec"]["dataset"];
        if (r["spec"]["group"] == "accuracy" &&
            std::find(keys.begin(), keys.end(), key) == keys.end())
            keys.push_back(key);
    }
    return keys;
}

const json* Find(const std::map<std::string, const json*>& runs, const std::string& id) {
    const auto it = runs.find(id);
    return it == runs.end() ? nullptr : it->second;
}

double PeakMb(const json& run) { return Num(run, "/process/peak_rss_kb") / 1024.0; }

struct ScalingPoint {
    double x = 0.0, cost_s = 0.0, per_scan_ms = 0.0, peak_mb = 0.0;
    double load = NAN;   // the machine's load as the run started (NaN: not recorded)
    std::string commit;  // which code made it ("-": not recorded)
    std::string id;
};

ScalingPoint PointOf(const json& r, double x) {
    ScalingPoint p;
    p.x = x;
    p.cost_s = Num(r, "/result/map_wall_s");
    p.per_scan_ms = 1e3 * p.cost_s / Num(r, "/result/scans");
    p.peak_mb = Num(r, "/process/peak_rss_kb") / 1024.0;
    p.load = Num(r, "/process/load_average_start");
    p.commit = r.contains("code") ? Str(r["code"], "git_commit").substr(0, 7) : "-";
    p.id = r["spec"]["id"];
    return p;
}

// Length scaling: Fusion PGO at 0.10 m on seed-1 cave_loop datasets. The scaling group's own
// runs (variant "length": x1, x2, x4 of the 300 m cave, made together) when there are two or
// more of them; else any default or length runs of those datasets.
std::vector<ScalingPoint> LengthPoints(const json& results) {
    std::map<std::string, ScalingPoint> own, any;
    for (const json& r : results.value("runs", json::array())) {
        const json& s = r["spec"];
        if (!r.value("ok", false) || s["scene"] != "cave_loop" || s["seed"] != 1 ||
            s["mode"] != "fusion_pgo" || s["peer"] != "" ||
            (s["variant"] != "default" && s["variant"] != "length") ||
            std::abs(s["voxel_m"].get<double>() - 0.10) > 1e-9)
            continue;
        const ScalingPoint p = PointOf(r, Num(r, "/result/trajectory/path_length_m"));
        if (s["variant"] == "length") own[s["dataset"]] = p;
        if (s["variant"] == "length" || !any.count(s["dataset"])) any[s["dataset"]] = p;
    }
    std::vector<ScalingPoint> points;
    for (const auto& [key, p] : own.size() >= 2 ? own : any) points.push_back(p);
    std::sort(points.begin(), points.end(), [](auto& a, auto& b) { return a.x < b.x; });
    return points;
}

// Voxel scaling: Fusion PGO runs of the voxel group and the default run of the same dataset.
std::vector<ScalingPoint> VoxelPoints(const json& results) {
    std::set<std::string> datasets;
    for (const json& r : results.value("runs", json::array())) {
        if (r["spec"]["variant"].get<std::string>().rfind("voxel_", 0) == 0)
            datasets.insert(r["spec"]["dataset"]);
    }
    std::vector<ScalingPoint> points;
    if (datasets.empty()) return points;
    const std::string key = *datasets.begin();
    for (const json& r : results.value("runs", json::array())) {
        const json& s = r["spec"];
        if (!r.value("ok", false) || s["dataset"] != key || s["mode"] != "fusion_pgo" ||
            s["peer"] != "")
            continue;
        const std::string v = s["variant"];
        if (v != "default" && v.rfind("voxel_", 0) != 0) continue;
        points.push_back(PointOf(r, s["voxel_m"].get<double>()));
    }
    std::sort(points.begin(), points.end(), [](auto& a, auto& b) { return a.x > b.x; });
    return points;
}

std::string MeshCells(const json& run) {
    if (!run.contains("result") || !run["result"].contains("mesh")) return "- | - | -";
    return F(Num(run, "/result/mesh/accuracy_mean_m"), 4) + " | " +
           F(100.0 * Num(run, "/result/mesh/completeness"), 1) + " % | " +
           F(100.0 * Num(run, "/result/mesh/ghost_survival"), 1) + " %";
}

void PaperTable(const json& results, const std::map<std::string, const json*>& runs,
                std::string* md) {
    std::vector<std::string> keys;
    for (const std::string& key : AccuracyDatasets(results)) {
        if (key.rfind("cave700", 0) == 0) keys.push_back(key);
    }
    if (keys.empty()) keys = AccuracyDatasets(results);
    *md += "## The paper's table: re-visitation (end-point) error, m\n\n";
    *md +=
        "Field data: the paper's published figures on a real ~700 m cave loop. Simulated: "
        "this run, sonarmap on simulated datasets (anchored end-point error of the last pose, "
        "`engine/trajectory_metrics.hpp`). The two are different dives and sensors; compare "
        "the ordering of the rows, not the metres.\n\n| mode | **field data** (paper, ~700 m)";
    for (const std::string& k : keys) *md += " | simulated " + k;
    *md += " |\n| --- | ---";
    for (size_t i = 0; i < keys.size(); ++i) *md += " | ---";
    *md += " |\n";
    for (int m = 0; m < 5; ++m) {
        *md += std::string("| ") + kModeLabels[m] + " | " + F(PaperFigureM(kModeIds[m]), 2);
        for (const std::string& k : keys) {
            const json* r = Find(runs, k + "/" + kModeIds[m]);
            *md += " | " + (r ? F(Num(*r, "/result/trajectory/end_point_error_m"), 2) : "-");
        }
        *md += " |\n";
    }
    *md += "\n";
}

// "accepted (false)" of a PGO run, "-" where its loops were not scored against the truth.
std::string LoopCell(const json& run, bool pgo) {
    const std::string accepted = F(Num(run, "/result/loops_accepted"), 0);
    if (!pgo) return accepted;
    if (!run["result"].contains("loop_truth")) return accepted + " (?)";
    return accepted + " (" + F(Num(run, "/result/loop_truth/false"), 0) + ")";
}

void AccuracyTable(const json& results, const std::map<std::string, const json*>& runs,
                   std::string* md) {
    *md +=
        "## Accuracy (simulated, ground truth)\n\n| dataset | mode | path m | end-point m | "
        "ATE m | RTE % | loops (false) | mesh mean dist m | completeness | ghost survival |\n"
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for (const std::string& k : AccuracyDatasets(results)) {
        for (int m = 0; m < 5; ++m) {
            const json* r = Find(runs, k + "/" + kModeIds[m]);
            if (!r) continue;
            *md += "| " + k + " | " + kModeLabels[m] + " | " +
                   F(Num(*r, "/result/trajectory/path_length_m"), 1) + " | " +
                   F(Num(*r, "/result/trajectory/end_point_error_m")) + " | " +
                   F(Num(*r, "/result/trajectory/ate_rmse_m")) + " | " +
                   F(Num(*r, "/result/trajectory/rte_percent"), 2) + " | " +
                   LoopCell(*r, m == 2 || m == 4) + " | " + MeshCells(*r) + " |\n";
        }
    }
    *md +=
        "\nRTE is 0 where the path is shorter than the shortest segment (10 m). Mesh "
        "figures only for the mapped (PGO) modes. Loops: accepted, and in brackets how many "
        "of them are false, i.e. more than 0.5 m or 2 deg off the true relative pose "
        "(`engine/loop_metrics.hpp`, as `sonarmap eval`); \"?\": not scored.\n\n";
}

// The scene part of a dataset key: "cave700_s2" -> "cave700".
std::string SceneOf(const std::string& key) {
    const size_t s = key.rfind("_s");
    return s == std::string::npos ? key : key.substr(0, s);
}

// Mean and range of one figure over the seeds: "0.123 (0.100-0.150)".
std::string Spread(const std::vector<double>& v, int precision) {
    if (v.empty()) return "-";
    double sum = 0.0;
    for (double x : v) sum += x;
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    if (v.size() == 1) return F(sum, precision);
    return F(sum / v.size(), precision) + " (" + F(*lo, precision) + "-" + F(*hi, precision) + ")";
}

// Every scene with more than one seed: mean and range of each figure over its seeds.
void SeedTable(const json& results, const std::map<std::string, const json*>& runs,
               std::string* md) {
    std::vector<std::string> scenes;
    std::map<std::string, std::vector<std::string>> keys;
    for (const std::string& k : AccuracyDatasets(results)) {
        const std::string scene = SceneOf(k);
        if (!keys.count(scene)) scenes.push_back(scene);
        keys[scene].push_back(k);
    }
    std::string rows;
    for (const std::string& scene : scenes) {
        for (int m = 0; m < 5; ++m) {
            const bool maps = m == 2 || m == 4;  // the PGO modes close loops
            std::vector<double> end, ate, rte, mesh;
            double loops = 0.0, false_loops = 0.0;
            bool scored = true;
            std::string seeds;
            for (const std::string& k : keys[scene]) {
                const json* r = Find(runs, k + "/" + kModeIds[m]);
                if (!r) continue;
                seeds += (seeds.empty() ? "" : ",") + k.substr(scene.size() + 2);
                end.push_back(Num(*r, "/result/trajectory/end_point_error_m"));
                ate.push_back(Num(*r, "/result/trajectory/ate_rmse_m"));
                rte.push_back(Num(*r, "/result/trajectory/rte_percent"));
                const double d = Num(*r, "/result/mesh/accuracy_mean_m");
                if (std::isfinite(d)) mesh.push_back(d);
                loops += Num(*r, "/result/loops_accepted", 0.0);
                if ((*r)["result"].contains("loop_truth")) {
                    false_loops += Num(*r, "/result/loop_truth/false", 0.0);
                } else if (maps) {
                    scored = false;
                }
            }
            if (end.size() < 2) continue;
            rows += "| " + scene + " | " + kModeLabels[m] + " | " + seeds + " | " + Spread(end, 3) +
                    " | " + Spread(ate, 3) + " | " + Spread(rte, 2) + " | " +
                    (maps ? F(loops, 0) + " (" + (scored ? F(false_loops, 0) : "?") + ")"
                          : std::string("-")) +
                    " | " + Spread(mesh, 4) + " |\n";
        }
    }
    if (rows.empty()) return;
    *md +=
        "## Over the seeds (mean, range in brackets)\n\n| scene | mode | seeds | end-point m | "
        "ATE m | RTE % | loops (false), all seeds | mesh mean dist m |\n| --- | --- | --- | "
        "--- | --- | --- | --- | --- |\n" +
        rows +
        "\nEach seed is a different simulated dive of the same scene (its own route noise, "
        "sensor noise and VIO errors). \"?\": a seed's loops were not scored against the "
        "truth.\n\n";
}

void AblationTable(const json& results, const std::map<std::string, const json*>& runs,
                   std::string* md) {
    std::string rows;
    for (const json& r : results.value("runs", json::array())) {
        if (r["spec"]["group"] != "ablation") continue;
        const std::string key = r["spec"]["dataset"];
        const json* base = Find(runs, key + "/fusion_pgo");
        const json* a = Find(runs, r["spec"]["id"]);
        if (!a) continue;
        if (base && rows.find("| " + key + " | default") == std::string::npos) {
            rows += "| " + key + " | default (Fusion PGO) | " +
                    F(Num(*base, "/result/trajectory/end_point_error_m")) + " | " +
                    F(Num(*base, "/result/trajectory/ate_rmse_m")) + " | " + MeshCells(*base) +
                    " | " + F(Num(*base, "/result/suppressed_multipath"), 0) + " |\n";
        }
        rows += "| " + key + " | " + r["spec"]["variant"].get<std::string>() + " | " +
                F(Num(*a, "/result/trajectory/end_point_error_m")) + " | " +
                F(Num(*a, "/result/trajectory/ate_rmse_m")) + " | " + MeshCells(*a) + " | " +
                F(Num(*a, "/result/suppressed_multipath"), 0) + " |\n";
    }
    if (rows.empty()) return;
    *md +=
        "## Ablations (Fusion PGO)\n\n| dataset | variant | end-point m | ATE m | mesh mean "
        "dist m | completeness | ghost survival | suppressed echoes |\n| --- | --- | --- | "
        "--- | --- | --- | --- | --- |\n" +
        rows +
        "\nSwitches: `no_cones` = `VolumeConfig::use_cones` false (thin rays); "
        "`no_multipath_filter` = occupancy gating (`volumetric_multipath`) and raycast "
        "validation both off (as `integrate --no-multipath-filter`); "
        "`no_raycast_validation` = `raycast_validation` off, gating kept; `no_shape_prior` = "
        "`validation_cylinders` off (no cylinders completed for validation, as `integrate "
        "--no-shape-prior`); `depth_on` = "
        "`PipelineConfig::depth` on (the default pipeline runs without depth, so this "
        "ablation adds it rather than removes it); `vio_scale` = "
        "`prior.vio_scale_window_m` 50 m, the VIO's scale learnt from the registration (off "
        "by default, so this ablation also adds it). Every ablation the issue names exists as "
        "a switch; none is listed as not available.\n\n";
}

void SpeedTable(const json& results, std::string* md) {
    *md +=
        "## Speed: ms per scan by stage, whole-run rates\n\n| run | scans | preprocess | "
        "odometry | loop search + verification | of it: search | of it: verification | "
        "optimization | integration | meshing | scans/s | real-time factor | peak RSS MB | "
        "load at start |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | "
        "--- | --- | --- |\n";
    for (const json& r : results.value("runs", json::array())) {
        if (!r.value("ok", false) || r["spec"]["peer"] != "") continue;
        const double n = Num(r, "/result/scans");
        auto ms = [&](const char* stage) {
            return F(1e3 * Num(r, std::string("/result/stages_s/") + stage) / n, 2);
        };
        *md += "| " + r["spec"]["id"].get<std::string>() + " | " + F(n, 0) + " | " +
               ms("preprocess") + " | " + ms("odometry") + " | " +
               ms("loop_search_and_verification") + " | " + ms("loop_search") + " | " +
               ms("verification") + " | " + ms("optimization") + " | " + ms("integration") + " | " +
               ms("meshing") + " | " + F(Num(r, "/result/scans_per_s"), 1) + " | " +
               F(Num(r, "/result/real_time_factor"), 2) + "x | " + F(PeakMb(r), 0) + " | " +
               (r["process"].contains("load_average_start")
                    ? F(Num(r, "/process/load_average_start"), 1)
                    : std::string("-")) +
               " |\n";
    }
    *md +=
        "\nStages: steady-clock time summed inside `engine::Pipeline` (`PipelineSummary`), "
        "per scan of the run. `odometry` is registration and local-map update (Register "
        "minus Preprocess). Loop search and verification are one backend call "
        "(`LoopCloser::Process`), timed as a whole; inside it each candidate's verification "
        "(scan-to-submap ICP and the consistency check) is timed, and search is the rest (the "
        "distance scan over the keyframes and the region rule). Runs made before that split "
        "show - in its two columns. Integration is the deferred fusion "
        "of the whole dive at Finish (as `sonarmap map`). scans/s and the real-time factor "
        "(dataset duration / wall) use the wall time of reading, mapping and the final "
        "optimisation (not meshing and writing). Peak RSS: `ru_maxrss` from `wait4` of the "
        "run's own child process (dataset reading, mapping, meshing, scoring). Load at "
        "start: the machine's 1-minute load average as the run started (- where not "
        "recorded); on this 2-core machine above 2 means the run shared the cores.\n\n";
}

void ScalingSection(const json& results, std::string* md) {
    const std::vector<ScalingPoint> length = LengthPoints(results);
    const std::vector<ScalingPoint> voxel = VoxelPoints(results);
    if (length.size() < 2 && voxel.size() < 2) return;
    *md += "## Scaling (Fusion PGO)\n\n";
    if (length.size() >= 2) {
        std::vector<double> x, y;
        *md +=
            "| run | path m | map wall s | ms per scan | peak RSS MB | load at start | commit "
            "|\n| --- | --- | --- | --- | --- | --- | --- |\n";
        for (const ScalingPoint& p : length) {
            *md += "| " + p.id + " | " + F(p.x, 1) + " | " + F(p.cost_s, 1) + " | " +
                   F(p.per_scan_ms, 1) + " | " + F(p.peak_mb, 0) + " | " + F(p.load, 1) + " | " +
                   p.commit + " |\n";
            x.push_back(p.x), y.push_back(p.cost_s);
        }
        const double b = FitExponent(x, y);
        *md += "\nFit wall = a L^b over dive length L: **b = " + F(b, 2) + "**. " +
               (b <= 1.1 ? "Cost grows no faster than linearly with dive length (b <= 1.1)."
                         : "Cost grows **faster than linearly** with dive length (b > 1.1).") +
               "\n\n";
    }
    if (voxel.size() >= 2) {
        std::vector<double> x, y;
        *md +=
            "| run | voxel m | map wall s | ms per scan | peak RSS MB | load at start | commit "
            "|\n| --- | --- | --- | --- | --- | --- | --- |\n";
        for (const ScalingPoint& p : voxel) {
            *md += "| " + p.id + " | " + F(p.x, 2) + " | " + F(p.cost_s, 1) + " | " +
                   F(p.per_scan_ms, 1) + " | " + F(p.peak_mb, 0) + " | " + F(p.load, 1) + " | " +
                   p.commit + " |\n";
            x.push_back(1.0 / p.x), y.push_back(p.cost_s);
        }
        *md += "\nFit wall = a (1/voxel)^b: b = " + F(FitExponent(x, y), 2) +
               " (2 would be surface-proportional work, 3 volume-proportional).\n\n";
    }
}

void PeerSection(const json& results, const std::map<std::string, const json*>& runs,
                 std::string* md, std::string* headline) {
    std::set<std::string> keys;
    for (const json& r : results.value("runs", json::array())) {
        if (r["spec"]["group"] == "peers") keys.insert(r["spec"]["dataset"]);
    }
    for (const std::string& key : keys) {
        const json* ours = Find(runs, key + "/peer/sonarmap_volume");
        *md += "## Peers on " + key + " (same scans at ground-truth poses, same run)\n\n";
        *md +=
            "| volume | version | scans | scans/s | ratio sonarmap / peer (rate) | mesh mean "
            "dist m | completeness | ghost survival | peak RSS MB |\n| --- | --- | --- | --- "
            "| --- | --- | --- | --- | --- |\n";
        for (const char* peer : {"sonarmap_volume", "thin_ray", "octomap", "open3d_tsdf"}) {
            const json* r = Find(runs, key + "/peer/" + peer);
            if (!r) {
                *md +=
                    std::string("| ") + peer + " | not available | - | - | - | - | - | - | - |\n";
                continue;
            }
            const double rate = Num(*r, "/result/scans_per_s");
            const double ratio = ours ? Num(*ours, "/result/scans_per_s") / rate : NAN;
            *md += std::string("| ") + peer + " | " + Str((*r)["result"], "version") + " | " +
                   F(Num(*r, "/result/scans"), 0) + " | " + F(rate, 1) + " | " +
                   (std::string(peer) == "sonarmap_volume" ? "1" : F(ratio, 2)) + " | " +
                   MeshCells(*r) + " | " + F(PeakMb(*r), 0) + " |\n";
            if (!ours || std::string(peer) == "sonarmap_volume") continue;
            std::string line = std::string("- ") + key + ", volume vs " + peer + ": rate ratio " +
                               F(ratio, 2) + (ratio < 1.0 ? " — **sonarmap is slower**" : "");
            const double ours_acc = Num(*ours, "/result/mesh/accuracy_mean_m");
            const double peer_acc = Num(*r, "/result/mesh/accuracy_mean_m");
            if (std::isfinite(peer_acc)) {
                line += "; mean surface distance " + F(ours_acc, 4) + " vs " + F(peer_acc, 4) +
                        " m" + (ours_acc > peer_acc ? " — **sonarmap is less accurate**" : "");
                const double oc = Num(*ours, "/result/mesh/completeness");
                const double pc = Num(*r, "/result/mesh/completeness");
                line += "; completeness " + F(100 * oc, 1) + " vs " + F(100 * pc, 1) + " %" +
                        (oc < pc ? " — **sonarmap is less complete**" : "");
            }
            *headline += line + "\n";
        }
        *md +=
            "\nsonarmap_volume: our default volume (cones, coarse carving, occupancy gating, "
            "raycast validation); thin_ray: the same with thin rays, TSDF band only, no filters "
            "(the VDBFusion-style baseline); octomap: `insertPointCloud` of the echoes, same "
            "resolution and 15 m max range (occupancy only, no surface to score); open3d_tsdf: "
            "ScalableTSDFVolume, same voxel and truncation, each scan a pinhole depth image "
            "(bench/peers/open3d_tsdf_peer.cpp). Rates are integration only (data prepared "
            "beforehand); peers use their own threading (OctoMap serial, Open3D OpenMP, ours "
            "TBB), all on the same cores; the peer runs go one at a time, after "
            "the pipeline runs.\n\n";
        const json* our_reg = Find(runs, key + "/peer/sonarmap_odometry");
        *md +=
            "| registration | version | scans | scans/s | ratio sonarmap / peer (rate) | "
            "end-point m | ATE m | RTE % | peak RSS MB |\n| --- | --- | --- | --- | --- | --- "
            "| --- | --- | --- |\n";
        for (const char* peer : {"sonarmap_odometry", "open3d_icp", "pcl_icp"}) {
            const json* r = Find(runs, key + "/peer/" + peer);
            if (!r) {
                *md +=
                    std::string("| ") + peer + " | not available | - | - | - | - | - | - | - |\n";
                continue;
            }
            const double rate = Num(*r, "/result/scans_per_s");
            const double ratio = our_reg ? Num(*our_reg, "/result/scans_per_s") / rate : NAN;
            *md += std::string("| ") + peer + " | " + Str((*r)["result"], "version") + " | " +
                   F(Num(*r, "/result/scans"), 0) + " | " + F(rate, 1) + " | " +
                   (std::string(peer) == "sonarmap_odometry" ? "1" : F(ratio, 2)) + " | " +
                   F(Num(*r, "/result/trajectory/end_point_error_m")) + " | " +
                   F(Num(*r, "/result/trajectory/ate_rmse_m")) + " | " +
                   F(Num(*r, "/result/trajectory/rte_percent"), 2) + " | " + F(PeakMb(*r), 0) +
                   " |\n";
            if (!our_reg || std::string(peer) == "sonarmap_odometry") continue;
            const double oa = Num(*our_reg, "/result/trajectory/ate_rmse_m");
            const double pa = Num(*r, "/result/trajectory/ate_rmse_m");
            *headline += std::string("- ") + key + ", registration vs " + peer + ": rate ratio " +
                         F(ratio, 2) + (ratio < 1.0 ? " — **sonarmap is slower**" : "") + "; ATE " +
                         F(oa) + " vs " + F(pa) + " m" +
                         (oa > pa ? " — **sonarmap is less accurate**" : "") + "\n";
        }
        *md +=
            "\nsonarmap_odometry: our Sonar Odom (scan to local map, constant-velocity prior, "
            "adaptive threshold); the peers register each scan to the previous one, point to "
            "point, 0.5 m max correspondence, 30 iterations, initial guess the previous "
            "relative motion (the same constant-velocity rule), on the same preprocessed "
            "points. Rates exclude preprocessing for all three.\n\n";
    }
}

}  // namespace

double PaperFigureM(const std::string& mode_id) {
    static const std::map<std::string, double> kPaper = {{"vio", 17.02},
                                                         {"sonar_odom", 250.34},
                                                         {"sonar_pgo", 21.51},
                                                         {"fusion_odom", 238.71},
                                                         {"fusion_pgo", 6.76}};
    const auto it = kPaper.find(mode_id);
    return it == kPaper.end() ? NAN : it->second;
}

double FitExponent(const std::vector<double>& x, const std::vector<double>& y) {
    // b = cov(log x, log y) / var(log x)
    std::vector<double> lx, ly;
    for (size_t i = 0; i < x.size() && i < y.size(); ++i) {
        if (x[i] > 0.0 && y[i] > 0.0) lx.push_back(std::log(x[i])), ly.push_back(std::log(y[i]));
    }
    if (lx.size() < 2) return NAN;
    double mx = 0, my = 0;
    for (size_t i = 0; i < lx.size(); ++i) mx += lx[i], my += ly[i];
    mx /= lx.size(), my /= ly.size();
    double sxy = 0, sxx = 0;
    for (size_t i = 0; i < lx.size(); ++i) {
        sxy += (lx[i] - mx) * (ly[i] - my), sxx += (lx[i] - mx) * (lx[i] - mx);
    }
    return sxx > 0.0 ? sxy / sxx : NAN;
}

Result<std::vector<std::string>> WritePlots(const json& results, const std::string& out_dir) {
    std::vector<std::string> files;
    const render::Rgb colors[] = {
        {120, 120, 120}, {200, 60, 40}, {240, 150, 30}, {40, 110, 200}, {30, 160, 80}};
    const std::map<std::string, const json*> runs = OkRuns(results);
    std::vector<std::string> scenes_plotted;  // one plot per scene: its first seed's dataset
    for (const std::string& key : AccuracyDatasets(results)) {
        const std::string scene = SceneOf(key);
        if (std::find(scenes_plotted.begin(), scenes_plotted.end(), scene) != scenes_plotted.end())
            continue;
        std::vector<render::PlotSeries> series;
        for (int m = 0; m < 5; ++m) {
            const json* r = Find(runs, key + "/" + kModeIds[m]);
            if (!r || !(*r)["result"].contains("error_curve")) continue;
            render::PlotSeries s;
            s.label = kModeLabels[m];
            s.color = colors[m];
            for (const json& p : (*r)["result"]["error_curve"]) {
                s.x.push_back(p[0]), s.y.push_back(p[1]);
            }
            if (s.x.size() >= 2) series.push_back(s);
        }
        if (series.empty()) continue;
        scenes_plotted.push_back(scene);
        render::PlotOptions o;
        o.title = key + ": position error along the dive (SE(3)-aligned)";
        o.x_label = "distance along the true path, m";
        o.y_label = "position error, m";
        o.size = {1024, 600};
        Result<render::Image> image = render::PlotLines(series, {}, o);
        if (!image.ok()) return image.status();
        const std::string name = "error_" + key + ".png";
        SONARMAP_RETURN_IF_ERROR(render::WritePng(out_dir + "/" + name, *image));
        files.push_back(name);
    }
    auto scaling_plot = [&](const std::vector<ScalingPoint>& points, const std::string& name,
                            const std::string& title, const std::string& x_label) -> Status {
        if (points.size() < 2) return Status::Ok();
        render::PlotSeries s;
        s.label = "map wall time";
        s.color = colors[4];
        render::PlotSeries linear;
        linear.label = "linear from the first point";
        linear.color = colors[0];
        for (const ScalingPoint& p : points) {
            s.x.push_back(p.x), s.y.push_back(p.cost_s);
            linear.x.push_back(p.x);
            linear.y.push_back(points.front().cost_s * p.x / points.front().x);
        }
        render::PlotOptions o;
        o.title = title;
        o.x_label = x_label;
        o.y_label = "wall time, s";
        o.size = {800, 500};
        std::vector<render::PlotSeries> all = {s};
        if (name == "scaling_length.png") all.push_back(linear);
        Result<render::Image> image = render::PlotLines(all, {}, o);
        if (!image.ok()) return image.status();
        SONARMAP_RETURN_IF_ERROR(render::WritePng(out_dir + "/" + name, *image));
        files.push_back(name);
        return Status::Ok();
    };
    SONARMAP_RETURN_IF_ERROR(scaling_plot(LengthPoints(results), "scaling_length.png",
                                          "Fusion PGO cost vs dive length", "dive length, m"));
    SONARMAP_RETURN_IF_ERROR(scaling_plot(VoxelPoints(results), "scaling_voxel.png",
                                          "Fusion PGO cost vs voxel size", "voxel size, m"));
    return files;
}

namespace {

// "- Runs by commit: ..." : which code made the runs (runs kept from invocations before the
// harness recorded it per run are counted as not recorded).
std::string RunsByCommit(const json& results) {
    std::map<std::string, int> count;
    for (const json& r : results.value("runs", json::array())) {
        if (!r.contains("code")) {
            ++count["not recorded"];
            continue;
        }
        const std::string commit = Str(r["code"], "git_commit").substr(0, 7);
        ++count[commit + (r["code"].value("git_dirty", false) ? " (uncommitted changes)" : "")];
    }
    if (count.empty()) return {};
    std::string md = "- Runs by commit:";
    const char* separator = " ";
    for (const auto& [commit, n] : count) {
        md += separator + commit + " " + std::to_string(n);
        separator = ", ";
    }
    return md + "\n";
}

}  // namespace

std::string ReportMarkdown(const json& results) {
    const std::map<std::string, const json*> runs = OkRuns(results);
    const json& m = results["machine"];
    std::string md = "# sonarmap benchmark report (suite: " + Str(results, "suite") + ")\n\n";
    md +=
        "Generated by `sonarmap bench` from `results.json`; every figure below is from **one "
        "run** of each configuration, on one machine, at one time. Do not edit by hand: "
        "re-run the command.\n\n";
    md += "- Machine: " + Str(m, "cpu_model") + ", " + F(Num(m, "/cores"), 0) + " cores, " +
          F(Num(m, "/memory_gb"), 1) + " GB\n";
    md += "- Date (UTC): " + Str(results, "date_utc") + "\n";
    md += "- Commit of the last invocation: " + Str(results, "git_commit") +
          (results.value("git_dirty", false) ? " (working tree with uncommitted changes)" : "") +
          "\n";
    md += RunsByCommit(results);
    md += "- sonarmap " + Str(results, "sonarmap_version") + "; peers compiled: ";
    for (const json& p : results.value("peers_compiled", json::array()))
        md += p.get<std::string>() + " ";
    md += "\n- Command: `" + Str(results, "command") + "`; machine load average at start " +
          F(Num(results, "/load_average_start"), 2) + ", jobs " + F(Num(results, "/jobs"), 0) +
          "\n";
    size_t failed = 0, total = 0;
    for (const json& r : results.value("runs", json::array())) {
        ++total;
        if (!r.value("ok", false)) ++failed;
    }
    md += "- Runs: " + std::to_string(total) + " (" + std::to_string(failed) + " failed)\n\n";

    std::string peers_md, headline;
    PeerSection(results, runs, &peers_md, &headline);
    if (!headline.empty()) {
        md += "## Headline: sonarmap / peer ratios (same scans, same run)\n\n" + headline +
              "\nRatios > 1: sonarmap faster. Absolute times are in the tables below.\n\n";
    }
    PaperTable(results, runs, &md);
    AccuracyTable(results, runs, &md);
    SeedTable(results, runs, &md);
    AblationTable(results, runs, &md);
    md += peers_md;
    SpeedTable(results, &md);
    ScalingSection(results, &md);
    if (failed > 0) {
        md += "## Failed runs\n\n";
        for (const json& r : results["runs"]) {
            if (!r.value("ok", false))
                md += "- " + r["spec"]["id"].get<std::string>() + ": " + Str(r, "error") + "\n";
        }
        md += "\n";
    }
    if (results.contains("plots") && !results["plots"].empty()) {
        md += "## Plots\n\n";
        for (const json& p : results["plots"])
            md += "![" + p.get<std::string>() + "](" + p.get<std::string>() + ")\n";
        md += "\n";
    }
    return md;
}

}  // namespace sonarmap::bench
