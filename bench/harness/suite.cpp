#include "bench/harness/suite.hpp"

#include <algorithm>
#include <cstdio>
#include <set>

namespace sonarmap::bench {
namespace {

constexpr Mode kModes[] = {Mode::kVio, Mode::kSonarOdom, Mode::kSonarPgo, Mode::kFusionOdom,
                           Mode::kFusionPgo};

RunSpec PipelineRun(const DatasetSpec& d, Mode mode, Group group) {
    RunSpec r;
    r.group = group;
    r.dataset_key = d.key;
    r.scene = d.scene;
    r.seed = d.seed;
    r.length_m = d.length_m;
    r.mode = mode;
    r.id = d.key + "/" + ModeId(mode);
    return r;
}

// Ablations of Fusion PGO: each switch of the volume that exists, and depth and the VIO's
// learnt scale (off by default, so their ablations turn them on).
void AddAblations(const DatasetSpec& d, std::vector<RunSpec>* runs) {
    RunSpec base = PipelineRun(d, Mode::kFusionPgo, Group::kAblation);
    RunSpec r = base;
    r.variant = "no_cones", r.use_cones = false;
    runs->push_back(r);
    r = base;
    r.variant = "no_multipath_filter", r.occupancy_gating = false, r.raycast_validation = false;
    runs->push_back(r);
    r = base;
    r.variant = "no_raycast_validation", r.raycast_validation = false;
    runs->push_back(r);
    r = base;
    r.variant = "no_shape_prior", r.shape_prior = false;
    runs->push_back(r);
    r = base;
    r.variant = "depth_on", r.depth = true;
    runs->push_back(r);
    r = base;
    r.variant = "vio_scale", r.vio_scale_window_m = 50.0;
    runs->push_back(r);
    for (RunSpec& each : *runs) {
        if (each.group == Group::kAblation && each.id == base.id) each.id += "/" + each.variant;
    }
}

void AddVoxel(const DatasetSpec& d, double voxel_m, std::vector<RunSpec>* runs) {
    RunSpec r = PipelineRun(d, Mode::kFusionPgo, Group::kScaling);
    char name[32];
    std::snprintf(name, sizeof(name), "voxel_%.2f", voxel_m);
    r.variant = name;
    r.voxel_m = voxel_m;
    r.id += std::string("/") + name;
    runs->push_back(r);
}

void AddLength(const DatasetSpec& d, std::vector<RunSpec>* runs) {
    RunSpec r = PipelineRun(d, Mode::kFusionPgo, Group::kScaling);
    r.variant = "length";
    r.id += "/length";
    runs->push_back(r);
}

// `volume_scans` and `icp_scans`: the first scans the volume and the registration peers get (0:
// all); the registration peers are slow (PCL: ~1 s a scan of ~15 k points here).
void AddPeers(const DatasetSpec& d, size_t volume_scans, size_t icp_scans,
              std::vector<RunSpec>* runs) {
    for (const char* peer : {"sonarmap_volume", "thin_ray", "octomap", "open3d_tsdf",
                             "sonarmap_odometry", "open3d_icp", "pcl_icp"}) {
        RunSpec r;
        r.group = Group::kPeers;
        r.dataset_key = d.key;
        r.scene = d.scene;
        r.seed = d.seed;
        r.length_m = d.length_m;
        r.peer = peer;
        r.max_scans = IsVolumePeer(peer) ? volume_scans : icp_scans;
        r.mode = Mode::kSonarOdom;
        r.variant = peer;
        r.id = d.key + "/peer/" + peer;
        runs->push_back(r);
    }
}

DatasetSpec Data(const std::string& key, const std::string& scene, std::uint64_t seed,
                 double length_m = 0.0, double duration_s = 0.0) {
    return DatasetSpec{key, scene, seed, length_m, duration_s};
}

bool Contains(const std::vector<std::string>& list, const std::string& value) {
    return std::find(list.begin(), list.end(), value) != list.end();
}

}  // namespace

const char* ModeId(Mode mode) {
    switch (mode) {
        case Mode::kVio:
            return "vio";
        case Mode::kSonarOdom:
            return "sonar_odom";
        case Mode::kSonarPgo:
            return "sonar_pgo";
        case Mode::kFusionOdom:
            return "fusion_odom";
        case Mode::kFusionPgo:
            return "fusion_pgo";
    }
    return "?";
}

const char* ModeLabel(Mode mode) {
    switch (mode) {
        case Mode::kVio:
            return "VIO prior alone";
        case Mode::kSonarOdom:
            return "Sonar Odom";
        case Mode::kSonarPgo:
            return "Sonar PGO";
        case Mode::kFusionOdom:
            return "Fusion Odom";
        case Mode::kFusionPgo:
            return "Fusion PGO";
    }
    return "?";
}

bool ModeFromId(const std::string& id, Mode* mode) {
    for (const Mode m : kModes) {
        if (id == ModeId(m)) {
            *mode = m;
            return true;
        }
    }
    return false;
}

bool ModeMaps(Mode mode) { return mode == Mode::kSonarPgo || mode == Mode::kFusionPgo; }

const char* GroupId(Group group) {
    switch (group) {
        case Group::kAccuracy:
            return "accuracy";
        case Group::kAblation:
            return "ablation";
        case Group::kScaling:
            return "scaling";
        case Group::kPeers:
            return "peers";
    }
    return "?";
}

bool IsVolumePeer(const std::string& peer) {
    return peer == "sonarmap_volume" || peer == "thin_ray" || peer == "octomap" ||
           peer == "open3d_tsdf";
}

bool MakeSuite(const std::string& name, Suite* suite) {
    suite->name = name;
    suite->datasets.clear();
    suite->runs.clear();
    std::vector<RunSpec>& runs = suite->runs;
    if (name == "quick") {
        // 20 s of the cave (100 scans, ~7 m) and its first 10 s: every mode, every ablation,
        // a length and a voxel scaling pair, every peer (registration peers on 20 scans).
        const DatasetSpec cave = Data("cave20s_s1", "cave_loop", 1, 0.0, 20.0);
        const DatasetSpec half = Data("cave10s_s1", "cave_loop", 1, 0.0, 10.0);
        suite->datasets = {cave, half};
        for (const Mode m : kModes) runs.push_back(PipelineRun(cave, m, Group::kAccuracy));
        AddAblations(cave, &runs);
        AddLength(half, &runs);
        AddVoxel(cave, 0.20, &runs);
        AddPeers(cave, 0, 20, &runs);
        return true;
    }
    if (name == "full") {
        for (std::uint64_t seed = 1; seed <= 3; ++seed) {
            const std::string s = "_s" + std::to_string(seed);
            suite->datasets.push_back(Data("cave300" + s, "cave_loop", seed, 300.0));
            suite->datasets.push_back(Data("cave700" + s, "cave_loop", seed, 700.0));
            suite->datasets.push_back(Data("cavern" + s, "cavern", seed));
            suite->datasets.push_back(Data("pier" + s, "pier", seed));
            suite->datasets.push_back(Data("container" + s, "container", seed));
        }
        for (const DatasetSpec& d : std::vector<DatasetSpec>(suite->datasets)) {
            for (const Mode m : kModes) runs.push_back(PipelineRun(d, m, Group::kAccuracy));
        }
        const DatasetSpec cave300 = Data("cave300_s1", "cave_loop", 1, 300.0);
        const DatasetSpec cave600 = Data("cave600_s1", "cave_loop", 1, 600.0);
        const DatasetSpec cave1200 = Data("cave1200_s1", "cave_loop", 1, 1200.0);
        suite->datasets.push_back(cave600);
        suite->datasets.push_back(cave1200);
        AddAblations(cave300, &runs);
        AddAblations(Data("container_s1", "container", 1), &runs);
        // Length scaling: x1 is cave300_s1/fusion_pgo of the accuracy table, re-run here so
        // that the three points come from one group.
        for (const DatasetSpec& d : {cave300, cave600, cave1200}) AddLength(d, &runs);
        for (const double v : {0.20, 0.05}) AddVoxel(cave300, v, &runs);  // 0.10: the default
        AddPeers(cave300, 1000, 100, &runs);
        AddPeers(Data("container_s1", "container", 1), 1000, 100, &runs);
        return true;
    }
    return false;
}

Suite Select(const Suite& suite, const RunFilter& f) {
    Suite out;
    out.name = suite.name;
    std::set<std::string> keys;
    for (const RunSpec& r : suite.runs) {
        if (!f.scenes.empty() && !Contains(f.scenes, r.scene) && !Contains(f.scenes, r.dataset_key))
            continue;
        if (!f.seeds.empty() && std::find(f.seeds.begin(), f.seeds.end(), r.seed) == f.seeds.end())
            continue;
        if (!f.modes.empty() && r.peer.empty() && !Contains(f.modes, ModeId(r.mode))) continue;
        if (!f.groups.empty() && !Contains(f.groups, GroupId(r.group))) continue;
        if (!f.runs.empty() &&
            std::none_of(f.runs.begin(), f.runs.end(),
                         [&](const std::string& s) { return r.id.find(s) != std::string::npos; }))
            continue;
        out.runs.push_back(r);
        keys.insert(r.dataset_key);
    }
    for (const DatasetSpec& d : suite.datasets) {
        if (keys.count(d.key)) out.datasets.push_back(d);
    }
    return out;
}

nlohmann::json RunSpecJson(const RunSpec& r) {
    return {{"id", r.id},
            {"group", GroupId(r.group)},
            {"dataset", r.dataset_key},
            {"scene", r.scene},
            {"seed", r.seed},
            {"length_m", r.length_m},
            {"mode", ModeId(r.mode)},
            {"variant", r.variant},
            {"voxel_m", r.voxel_m},
            {"use_cones", r.use_cones},
            {"occupancy_gating", r.occupancy_gating},
            {"raycast_validation", r.raycast_validation},
            {"shape_prior", r.shape_prior},
            {"depth", r.depth},
            {"vio_scale_window_m", r.vio_scale_window_m},
            {"peer", r.peer},
            {"max_scans", r.max_scans}};
}

bool RunSpecFromJson(const nlohmann::json& j, RunSpec* r) {
    try {
        r->id = j.at("id").get<std::string>();
        const std::string group = j.at("group").get<std::string>();
        for (const Group g : {Group::kAccuracy, Group::kAblation, Group::kScaling, Group::kPeers}) {
            if (group == GroupId(g)) r->group = g;
        }
        r->dataset_key = j.at("dataset").get<std::string>();
        r->scene = j.at("scene").get<std::string>();
        r->seed = j.at("seed").get<std::uint64_t>();
        r->length_m = j.at("length_m").get<double>();
        if (!ModeFromId(j.at("mode").get<std::string>(), &r->mode)) return false;
        r->variant = j.at("variant").get<std::string>();
        r->voxel_m = j.at("voxel_m").get<double>();
        r->use_cones = j.at("use_cones").get<bool>();
        r->occupancy_gating = j.at("occupancy_gating").get<bool>();
        r->raycast_validation = j.at("raycast_validation").get<bool>();
        // Results written before the key existed ran without the shape prior.
        r->shape_prior = j.value("shape_prior", false);
        r->depth = j.at("depth").get<bool>();
        // Results written before the key existed ran without the correction.
        r->vio_scale_window_m = j.value("vio_scale_window_m", 0.0);
        r->peer = j.at("peer").get<std::string>();
        r->max_scans = j.at("max_scans").get<size_t>();
        return true;
    } catch (const nlohmann::json::exception&) {
        return false;
    }
}

}  // namespace sonarmap::bench
