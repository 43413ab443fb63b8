// loop_probe: what a loop match's error comes from, on a simulated dive (a measurement tool,
// never a test). It re-runs one loop verification of a `sonarmap map` output folder offline
// (backend::LoopCloser::Verify, the pipeline's default loop settings) with the parts of the
// input swapped for the truth one at a time, and prints the match's error against the true
// relative pose:
//
//   loop_probe DATASET RUN_DIR --query Q --target T [--windows estimate|truth|odometry]
//              [--start windows|truth] [--ranges reported|direct|truth]
//              [--keep-materials 1,3] [--truth-materials 1] [--no-gravity]
//              [--surfaces default|on|off] [--shift X Y Z] [--submap-window W]
//              [--degenerate-ratio R] [--anchor [--anchor-sigma S]]
//
// Q and T are keyframe numbers (loops.csv's `query` and `target`). The keyframes' scans come
// from DATASET, their poses from RUN_DIR/keyframes.csv (the run's final estimates),
// groundtruth.tum (truth) or RUN_DIR/odometry.tum; the match starts from the same poses (so
// from the true relative pose with --windows truth; --shift moves the query's side of the
// match by X Y Z metres in the query keyframe's frame first, to see where a match lands from
// a wrong start; --start truth starts it from the true relative pose whatever the windows'
// poses are). --submap-window and --degenerate-ratio (both thresholds) override the pipeline's
// loop settings. With --no-gravity the scans are preprocessed as a sonar-only run's are
// (footprint test and re-angling, frontend::PreprocessFor). --surfaces turns the
// surface-consistent refinement of loops (refine_surfaces) on or off against the default.
// --anchor also registers q (from the verified pose) and t (from its own) point to point, with
// the sonar-only odometry's registration (threshold sigma S, default 0.1 m), against t's submap
// without t, and prints the loop T_t_q those two give beside the verified one.
// Ranges: as reported; only the direct pixels
// (the labels); or each direct pixel's axis ray-cast against the truth mesh. The truth mesh's
// triangle labels (material ids, sim/materials.hpp) pick the pixels kept (--keep-materials)
// and, with direct ranges, those given their true range (--truth-materials).
//
//   loop_probe DATASET --range-bias [--from N] [--to M]
//
// The reported range minus the axis truth of the direct pixels of scans N..M-1 (every 2nd
// column), by material and by incidence (10-degree bins): mean and rms.
// docs/benchmarks.md, "Session 22", has both in use on the pier and the container; "Session 26"
// uses --shift; "Session 32" --start and --degenerate-ratio.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "backend/loop_closure.hpp"
#include "core/raycaster.hpp"
#include "core/scan.hpp"
#include "frontend/odometry.hpp"
#include "frontend/preprocess.hpp"
#include "frontend/registration.hpp"
#include "frontend/voxel_hash_map.hpp"
#include "io/csv.hpp"
#include "io/dataset.hpp"
#include "io/tum.hpp"

namespace {

using namespace sonarmap;

struct Args {
    std::string dataset, run_dir, windows = "estimate", ranges = "reported", start = "windows";
    std::string keep_materials, truth_materials, surfaces = "default";
    std::vector<double> shift;  // query-side start offset, m in the query keyframe's frame
    int query = -1, target = -1, from = 0, to = 300, submap_window = -1;
    double degenerate_ratio = -1.0;
    bool range_bias = false, no_gravity = false, anchor = false;
    double anchor_sigma_m = 0.1;
};

int Fail(const Status& status) {
    std::fprintf(stderr, "loop_probe: %s\n", status.ToString().c_str());
    return 1;
}

Result<std::set<int>> ParseIds(const std::string& text) {
    std::set<int> ids;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        try {
            ids.insert(std::stoi(item));
        } catch (const std::exception&) {
            return InvalidArgument("material list '" + text + "': '" + item + "' is not an id");
        }
    }
    return ids;
}

// The truth along pixel (px, py)'s axis from T_world_sonar: range (0: none) and material.
struct AxisTruth {
    float range_m = 0.0f;
    int material = -1;
    double incidence_deg = 0.0;
};
AxisTruth CastAxis(const Raycaster& truth, const TriangleMesh& mesh, const SensorModel& sensor,
                   const Eigen::Isometry3d& T_world_sonar, int px, int py) {
    Ray ray;
    ray.origin = T_world_sonar.translation().cast<float>();
    ray.direction = (T_world_sonar.linear() * sensor.Direction(px, py)).cast<float>();
    const RayHit hit = truth.Cast(ray);
    AxisTruth out;
    if (!hit.hit()) return out;
    out.range_m = hit.range_m;
    out.material = mesh.triangle_labels.empty() ? -1 : mesh.triangle_labels[hit.primitive_id];
    const double c = std::min(1.0f, std::abs(hit.normal.dot(ray.direction)));
    out.incidence_deg = std::acos(c) * 180.0 / M_PI;
    return out;
}

int RangeBias(const Args& args, const io::Dataset& dataset, const Trajectory& truth,
              const TriangleMesh& mesh, const Raycaster& raycaster) {
    const SensorModel& sensor = dataset.info().sensor;
    struct Sum {
        double sum = 0.0, sum_sq = 0.0;
        long count = 0;
    };
    std::map<std::pair<int, int>, Sum> bins;  // (material, incidence bin)
    const int to = std::min<int>(args.to, static_cast<int>(dataset.ScanCount()));
    for (int i = std::max(0, args.from); i < to; ++i) {
        const Result<Scan> scan = dataset.LoadScan(static_cast<size_t>(i));
        if (!scan.ok()) return Fail(scan.status());
        const Result<ByteImage> labels = dataset.LoadLabels(static_cast<size_t>(i));
        if (!labels.ok()) return Fail(labels.status());
        const std::optional<Eigen::Isometry3d> pose = truth.Interpolate(scan->stamp_s);
        if (!pose) continue;
        for (int py = 0; py < sensor.height; ++py) {
            for (int px = 0; px < sensor.width; px += 2) {
                const float r = scan->range.range_m[static_cast<size_t>(py * sensor.width + px)];
                if (!(r > 0.0f) || labels->at(px, py) != static_cast<int>(PixelLabel::kDirect)) {
                    continue;
                }
                const AxisTruth axis = CastAxis(raycaster, mesh, sensor, *pose, px, py);
                const double d = r - axis.range_m;
                if (!(axis.range_m > 0.0f) || std::abs(d) > 1.0) continue;  // across an edge
                Sum& s =
                    bins[{axis.material, std::min(8, static_cast<int>(axis.incidence_deg / 10))}];
                s.sum += d, s.sum_sq += d * d, ++s.count;
            }
        }
    }
    std::printf("material incidence_deg pixels mean_m rms_m\n");
    for (const auto& [key, s] : bins) {
        if (s.count < 100) continue;
        std::printf("%d %d-%d %ld %+.4f %.4f\n", key.first, 10 * key.second,
                    key.second == 8 ? 90 : 10 * key.second + 10, s.count, s.sum / s.count,
                    std::sqrt(s.sum_sq / s.count));
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    Args args;
    CLI::App app("Where a loop match's error comes from (docs/benchmarks.md, Session 22)");
    app.add_option("dataset", args.dataset, "Simulated dataset folder")->required();
    app.add_option("run_dir", args.run_dir, "Output folder of `sonarmap map` on it");
    app.add_option("--query", args.query, "Query keyframe (loops.csv)");
    app.add_option("--target", args.target, "Target keyframe (loops.csv)");
    app.add_option("--start", args.start,
                   "Match start: windows (as the poses say) or truth (the true T_t_q)")
        ->check(CLI::IsMember({"windows", "truth"}));
    app.add_option("--submap-window", args.submap_window,
                   "w of the target's submap (default: the pipeline's)");
    app.add_option("--degenerate-ratio", args.degenerate_ratio,
                   "The match's degeneracy threshold (default: the pipeline's)");
    app.add_option("--windows", args.windows, "Keyframe poses: estimate, truth or odometry")
        ->check(CLI::IsMember({"estimate", "truth", "odometry"}));
    app.add_option("--ranges", args.ranges, "reported, direct (labels) or truth (axis ray cast)")
        ->check(CLI::IsMember({"reported", "direct", "truth"}));
    app.add_option("--keep-materials", args.keep_materials, "Keep only pixels on these ids");
    app.add_option("--truth-materials", args.truth_materials,
                   "With --ranges direct: the true range on these ids");
    app.add_option("--surfaces", args.surfaces,
                   "The surface-consistent refinement of loops: default, on or off")
        ->check(CLI::IsMember({"default", "on", "off"}));
    app.add_option("--shift", args.shift, "Start the query side this far off (x y z, m, its frame)")
        ->expected(3);
    app.add_flag("--no-gravity", args.no_gravity, "Sonar-only keyframes (no tilt constraint)");
    app.add_flag("--anchor", args.anchor,
                 "Also re-anchor the loop: q and t both registered point to point (the "
                 "sonar-only odometry's registration) against t's submap without t");
    app.add_option("--anchor-sigma", args.anchor_sigma_m,
                   "--anchor: the registration's threshold sigma (gate 3 sigma, kernel sigma/3)");
    app.add_flag("--range-bias", args.range_bias, "Reported minus true range by incidence");
    app.add_option("--from", args.from, "--range-bias: first scan");
    app.add_option("--to", args.to, "--range-bias: one past the last scan");
    CLI11_PARSE(app, argc, argv);

    const Result<io::Dataset> dataset = io::Dataset::Open(args.dataset);
    if (!dataset.ok()) return Fail(dataset.status());
    const Result<Trajectory> truth = dataset->LoadGroundTruth();
    if (!truth.ok()) return Fail(truth.status());
    const Result<TriangleMesh> mesh = dataset->LoadGroundTruthMesh();
    if (!mesh.ok()) return Fail(mesh.status());
    Raycaster raycaster;
    if (const Result<std::uint32_t> id = raycaster.AddMesh(*mesh); !id.ok()) {
        return Fail(id.status());
    }
    if (Status s = raycaster.Commit(); !s.ok()) return Fail(s);
    if (args.range_bias) return RangeBias(args, *dataset, *truth, *mesh, raycaster);

    if (args.run_dir.empty() || args.query < 0 || args.target < 0) {
        return Fail(InvalidArgument("a loop needs RUN_DIR, --query and --target"));
    }
    const Result<std::set<int>> keep = ParseIds(args.keep_materials);
    if (!keep.ok()) return Fail(keep.status());
    const Result<std::set<int>> true_range = ParseIds(args.truth_materials);
    if (!true_range.ok()) return Fail(true_range.status());
    if (!true_range->empty() && args.ranges != "direct") {
        return Fail(InvalidArgument("--truth-materials goes with --ranges direct"));
    }

    if (app.count("--submap-window") > 0 && args.submap_window < 0) {
        return Fail(InvalidArgument("--submap-window must not be negative"));
    }
    if (app.count("--degenerate-ratio") > 0 && !(args.degenerate_ratio >= 0.0)) {
        return Fail(InvalidArgument("--degenerate-ratio must not be negative"));
    }
    if (!(args.anchor_sigma_m > 0.0) || !std::isfinite(args.anchor_sigma_m)) {
        return Fail(InvalidArgument("--anchor-sigma must be a positive number of metres"));
    }
    if (args.start == "truth" && !args.no_gravity) {
        // With gravity the query side is a window of keyframes placed from q's pose.
        return Fail(InvalidArgument("--start truth goes with --no-gravity"));
    }
    backend::LoopClosureConfig config;
    config.gravity_aligned_keyframes = !args.no_gravity;
    if (args.submap_window >= 0) config.submap_window = args.submap_window;
    if (args.degenerate_ratio >= 0.0) {  // with gravity and without
        config.degenerate_ratio = config.no_gravity_degenerate_ratio = args.degenerate_ratio;
    }
    if (args.surfaces != "default") config.refine_surfaces = args.surfaces == "on";
    std::string why;
    if (!config.IsValid(&why)) return Fail(InvalidArgument("loop settings: " + why));

    // The keyframes: scan index and estimate from keyframes.csv (qx qy qz qw).
    const std::string keyframes_path = args.run_dir + "/keyframes.csv";
    const Result<io::CsvTable> table = io::CsvTable::Read(
        keyframes_path, {"index", "timestamp_s", "tx", "ty", "tz", "qx", "qy", "qz", "qw"});
    if (!table.ok()) return Fail(table.status());
    const int n = static_cast<int>(table->RowCount());
    if (args.query >= n || args.target >= n) {
        return Fail(InvalidArgument(keyframes_path + ": has " + std::to_string(n) +
                                    " keyframes, not " + std::to_string(args.query) + " and " +
                                    std::to_string(args.target)));
    }
    Result<Trajectory> odometry = Trajectory();
    if (args.windows == "odometry") odometry = io::ReadTum(args.run_dir + "/odometry.tum");
    if (!odometry.ok()) return Fail(odometry.status());

    const int reach = std::max(config.submap_window, config.query_window_keyframes);
    const SensorModel& sensor = dataset->info().sensor;
    // The run's preprocessing: sonar-only (no gravity) runs use the footprint test and
    // re-angling (frontend::PreprocessFor), fusion runs do not.
    frontend::OdometryConfig run_config;
    run_config.prior.kind =
        args.no_gravity ? frontend::PriorKind::kConstantVelocity : frontend::PriorKind::kVio;
    const frontend::PreprocessConfig preprocess = frontend::PreprocessFor(run_config);
    std::vector<frontend::Keyframe> keyframes(static_cast<size_t>(n));
    std::vector<Eigen::Isometry3d> T_world_keyframe(static_cast<size_t>(n));
    std::vector<Eigen::Isometry3d> T_true(static_cast<size_t>(n));
    for (int k = 0; k < n; ++k) {
        const auto value = [&](const char* column) { return table->GetDouble(k, column); };
        Result<std::int64_t> scan_index = table->GetInt(k, "index");
        if (!scan_index.ok()) return Fail(scan_index.status());
        double v[8];
        const char* columns[] = {"timestamp_s", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};
        for (int c = 0; c < 8; ++c) {
            const Result<double> x = value(columns[c]);
            if (!x.ok()) return Fail(x.status());
            v[c] = *x;
        }
        Eigen::Isometry3d estimate = Eigen::Isometry3d::Identity();
        estimate.linear() =
            Eigen::Quaterniond(v[7], v[4], v[5], v[6]).normalized().toRotationMatrix();
        estimate.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
        const std::optional<Eigen::Isometry3d> true_pose = truth->Interpolate(v[0]);
        if (!true_pose) {
            return Fail(InvalidArgument(table->Where(k) + "no ground truth at this keyframe"));
        }
        T_true[k] = *true_pose;
        T_world_keyframe[k] = estimate;
        if (args.windows == "truth") T_world_keyframe[k] = *true_pose;
        if (args.windows == "odometry") {
            const std::optional<Eigen::Isometry3d> odo = odometry->Interpolate(v[0]);
            if (!odo) return Fail(InvalidArgument(table->Where(k) + "no odometry pose"));
            T_world_keyframe[k] = *odo;
        }
        keyframes[k].scan_index = static_cast<int>(*scan_index);
        keyframes[k].stamp_s = v[0];
        keyframes[k].T_world_sonar = T_world_keyframe[k];
        if (std::abs(k - args.query) > reach && std::abs(k - args.target) > reach) continue;

        Result<Scan> scan = dataset->LoadScan(static_cast<size_t>(*scan_index));
        if (!scan.ok()) return Fail(scan.status());
        const bool by_pixel = args.ranges != "reported" || !keep->empty() || !true_range->empty();
        if (by_pixel) {
            const Result<ByteImage> labels = dataset->LoadLabels(static_cast<size_t>(*scan_index));
            if (!labels.ok()) return Fail(labels.status());
            for (int py = 0; py < sensor.height; ++py) {
                for (int px = 0; px < sensor.width; ++px) {
                    float& r = scan->range.range_m[static_cast<size_t>(py * sensor.width + px)];
                    if (!(r > 0.0f)) continue;
                    const bool direct = labels->at(px, py) == static_cast<int>(PixelLabel::kDirect);
                    if (args.ranges != "reported" && !direct) {
                        r = 0.0f;
                        continue;
                    }
                    const AxisTruth axis = CastAxis(raycaster, *mesh, sensor, *true_pose, px, py);
                    if (!keep->empty() && !keep->count(axis.material)) r = 0.0f;
                    if (r > 0.0f && (args.ranges == "truth" || true_range->count(axis.material))) {
                        r = axis.range_m;
                    }
                }
            }
        }
        for (const Eigen::Vector3d& p : frontend::Preprocess(*scan, sensor, preprocess)) {
            keyframes[k].points_sonar.push_back(p.cast<float>());
        }
    }

    if (args.shift.size() == 3) {
        for (const double x : args.shift) {
            if (!std::isfinite(x)) return Fail(InvalidArgument("--shift needs finite metres"));
        }
        // The query side's keyframes moved together, so the window keeps its shape.
        const Eigen::Vector3d d = T_world_keyframe[args.query].linear() *
                                  Eigen::Vector3d(args.shift[0], args.shift[1], args.shift[2]);
        for (int k = 0; k < n; ++k) {
            if (std::abs(k - args.query) <= config.QueryWindow()) {
                T_world_keyframe[k].translation() += d;
            }
        }
    }
    if (args.start == "truth") {  // only the start moves: the query side is q's own scan
        T_world_keyframe[args.query] =
            T_world_keyframe[args.target] * T_true[args.target].inverse() * T_true[args.query];
    }
    const backend::LoopCloser closer(config);
    const backend::LoopCandidate c =
        closer.Verify(keyframes, T_world_keyframe, 100.0, args.query, args.target);
    const Eigen::Isometry3d true_relative = T_true[args.target].inverse() * T_true[args.query];
    const Eigen::Isometry3d error = true_relative.inverse() * c.T_target_query;
    const Eigen::Vector3d e = error.translation();
    std::printf(
        "q%d t%d windows %s ranges %s: %s; inliers %.2f overlap %.2f; error %.3f m %.2f deg, "
        "(%.3f, %.3f, %.3f) m in the query's frame\n",
        args.query, args.target, args.windows.c_str(), args.ranges.c_str(), c.reason.c_str(),
        c.inlier_ratio, c.overlap, e.norm(),
        Eigen::AngleAxisd(error.linear()).angle() * 180.0 / M_PI, e.x(), e.y(), e.z());
    if (args.anchor) {
        // t's submap without t, in t's frame, downsampled as the odometry's local map is.
        frontend::OdometryConfig odometry_config;
        odometry_config.prior.kind = frontend::PriorKind::kConstantVelocity;
        const double voxel_m = odometry_config.map.voxel_size_m;
        frontend::VoxelHashMap map(voxel_m, 1e6, odometry_config.map.max_points_per_voxel);
        const auto dense = [&](int k) {  // keyframe k's points, all of them, its own frame
            std::vector<Eigen::Vector3d> points;
            for (const Eigen::Vector3f& p : keyframes[k].points_sonar) {
                points.push_back(p.cast<double>());
            }
            return points;
        };
        const Eigen::Isometry3d T_t_world = T_world_keyframe[args.target].inverse();
        for (int k = args.target - config.submap_window; k <= args.target + config.submap_window;
             ++k) {
            if (k < 0 || k >= n || k == args.target) continue;
            std::vector<Eigen::Vector3d> points =
                frontend::VoxelDownsample(dense(k), 0.5 * voxel_m);
            const Eigen::Isometry3d T_t_k = T_t_world * T_world_keyframe[k];
            for (Eigen::Vector3d& p : points) p = T_t_k * p;
            map.AddPoints(points);
        }
        const frontend::RegistrationConfig registration =
            frontend::RegistrationFor(odometry_config, true);
        const double sigma = args.anchor_sigma_m;
        const frontend::RegistrationResult q_in_submap = frontend::RegisterScan(
            dense(args.query), map, c.T_target_query, 3.0 * sigma, sigma / 3.0, registration);
        const frontend::RegistrationResult t_in_submap =
            frontend::RegisterScan(dense(args.target), map, Eigen::Isometry3d::Identity(),
                                   3.0 * sigma, sigma / 3.0, registration);
        const Eigen::Isometry3d anchored =
            t_in_submap.T_world_sonar.inverse() * q_in_submap.T_world_sonar;
        const auto describe = [&](const char* name, const Eigen::Isometry3d& T) {
            const Eigen::Isometry3d err = true_relative.inverse() * T;
            const Eigen::AngleAxisd aa(err.linear());
            const Eigen::Vector3d rv = aa.angle() * aa.axis() * 180.0 / M_PI;
            std::printf("%s error %.3f m %.2f deg (roll %+.2f pitch %+.2f yaw %+.2f)\n", name,
                        err.translation().norm(), aa.angle() * 180.0 / M_PI, rv.x(), rv.y(),
                        rv.z());
        };
        describe("verified", c.T_target_query);
        describe("q in submap (t as the odometry has it)", q_in_submap.T_world_sonar);
        describe("anchored (t and q both in the submap)", anchored);
        std::printf("anchor: q %d / t %d correspondences, %d / %d iterations\n",
                    q_in_submap.correspondences, t_in_submap.correspondences,
                    q_in_submap.iterations, t_in_submap.iterations);
    }
    // Machine-readable: the match's and the true T_t_q (tx ty tz qx qy qz qw each).
    for (const Eigen::Isometry3d* T : {&c.T_target_query, &true_relative}) {
        const Eigen::Quaterniond q(T->linear());
        std::printf("%s %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n",
                    T == &true_relative ? "true" : "match", T->translation().x(),
                    T->translation().y(), T->translation().z(), q.x(), q.y(), q.z(), q.w());
    }
    return 0;
}
