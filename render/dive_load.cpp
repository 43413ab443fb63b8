// LoadDive and AnchoredError (render/dive.hpp): the files of a mapped dive.
#include <filesystem>

#include "io/csv.hpp"
#include "io/dataset.hpp"
#include "io/ply.hpp"
#include "io/tum.hpp"
#include "render/dive.hpp"

namespace sonarmap::render {
namespace {

namespace fs = std::filesystem;

bool Exists(const std::string& path) {
    std::error_code ec;
    return fs::exists(path, ec);
}

// Accepted rows of loops.csv, placed at the keyframes.csv poses of their keyframes.
Result<std::vector<DiveLoop>> LoadLoops(const std::string& loops_path,
                                        const std::string& keyframes_path) {
    Result<io::CsvTable> loops = io::CsvTable::Read(loops_path, {"query", "target", "accepted"});
    if (!loops.ok()) return loops.status();
    Result<io::CsvTable> keyframes =
        io::CsvTable::Read(keyframes_path, {"timestamp_s", "tx", "ty", "tz"});
    if (!keyframes.ok()) return keyframes.status();
    auto position = [&](size_t row) -> Result<Eigen::Vector3d> {
        Eigen::Vector3d p;
        const char* axes[] = {"tx", "ty", "tz"};
        for (int k = 0; k < 3; ++k) {
            Result<double> v = keyframes->GetDouble(row, axes[k]);
            if (!v.ok()) return v.status();
            p[k] = *v;
        }
        return p;
    };
    std::vector<DiveLoop> out;
    for (size_t row = 0; row < loops->RowCount(); ++row) {
        Result<std::int64_t> accepted = loops->GetInt(row, "accepted");
        if (!accepted.ok()) return accepted.status();
        if (*accepted == 0) continue;
        Result<std::int64_t> query = loops->GetInt(row, "query");
        if (!query.ok()) return query.status();
        Result<std::int64_t> target = loops->GetInt(row, "target");
        if (!target.ok()) return target.status();
        const auto count = static_cast<std::int64_t>(keyframes->RowCount());
        if (*query < 0 || *query >= count || *target < 0 || *target >= count) {
            return ParseError(loops->Where(row) + "keyframe " + std::to_string(*query) + " or " +
                              std::to_string(*target) + " is not in " + keyframes_path + " (" +
                              std::to_string(count) + " keyframes)");
        }
        DiveLoop loop;
        loop.query = static_cast<size_t>(*query);
        loop.target = static_cast<size_t>(*target);
        Result<double> stamp = keyframes->GetDouble(loop.query, "timestamp_s");
        if (!stamp.ok()) return stamp.status();
        loop.stamp_query_s = *stamp;
        Result<Eigen::Vector3d> pq = position(loop.query);
        if (!pq.ok()) return pq.status();
        Result<Eigen::Vector3d> pt = position(loop.target);
        if (!pt.ok()) return pt.status();
        loop.p_query_world = *pq;
        loop.p_target_world = *pt;
        out.push_back(loop);
    }
    return out;
}

}  // namespace

Result<DiveInputs> LoadDive(const std::string& out_dir, const std::string& truth_dataset) {
    std::error_code ec;
    if (!fs::is_directory(out_dir, ec)) {
        return NotFound(out_dir + ": no such folder (the output folder of `sonarmap map`)");
    }
    const std::string dir = out_dir + "/";
    DiveInputs inputs;
    std::string estimate_path = dir + "trajectory.tum";
    inputs.estimate_name = "optimised";
    if (!Exists(estimate_path)) {
        estimate_path = dir + "odometry.tum";
        inputs.estimate_name = "odometry";
        if (!Exists(estimate_path)) {
            return NotFound(out_dir +
                            ": has neither trajectory.tum nor odometry.tum (run `sonarmap map`)");
        }
        inputs.notes.push_back("no trajectory.tum: drawing odometry.tum");
    }
    Result<Trajectory> estimate = io::ReadTum(estimate_path);
    if (!estimate.ok()) return estimate.status();
    if (estimate->empty()) return ParseError(estimate_path + ": has no poses");
    inputs.estimate = std::move(estimate).value();
    if (inputs.estimate_name == "optimised" && Exists(dir + "odometry.tum")) {
        Result<Trajectory> odometry = io::ReadTum(dir + "odometry.tum");
        if (!odometry.ok()) return odometry.status();
        if (!odometry->empty()) inputs.odometry = std::move(odometry).value();
    }

    if (Exists(dir + "mesh.ply")) {
        Result<TriangleMesh> mesh = io::ReadPlyMesh(dir + "mesh.ply");
        if (!mesh.ok()) return mesh.status();
        if (mesh->triangles.empty()) {
            return InvalidArgument(dir +
                                   "mesh.ply: has no triangles, nothing to render (an "
                                   "empty map; without mesh.ply the pictures show the "
                                   "trajectory only)");
        }
        inputs.mesh = std::move(mesh).value();
    } else {
        inputs.notes.push_back("no mesh.ply: pictures of the trajectory only");
    }

    if (Exists(dir + "loops.csv")) {
        if (!Exists(dir + "keyframes.csv")) {
            inputs.notes.push_back("loops.csv without keyframes.csv: loop closures not drawn");
        } else {
            Result<std::vector<DiveLoop>> loops =
                LoadLoops(dir + "loops.csv", dir + "keyframes.csv");
            if (!loops.ok()) return loops.status();
            inputs.loops = std::move(loops).value();
        }
    }

    if (!truth_dataset.empty()) {
        Result<io::Dataset> dataset = io::Dataset::Open(truth_dataset);
        if (!dataset.ok()) return dataset.status();
        if (!dataset->info().groundtruth) {
            return NotFound(truth_dataset + ": the dataset has no groundtruth.tum");
        }
        Result<Trajectory> truth = dataset->LoadGroundTruth();
        if (!truth.ok()) return truth.status();
        inputs.truth = std::move(truth).value();
    }
    return inputs;
}

Result<ErrorProfile> AnchoredError(const Trajectory& estimate, const Trajectory& truth) {
    constexpr double kMaxGapS = 1.0;  // truth samples farther apart than this are a gap
    ErrorProfile profile;
    std::optional<Eigen::Vector3d> last_gt;
    bool anchored = false;
    double distance_m = 0.0;
    for (const StampedPose& est : estimate.poses()) {
        const std::optional<Eigen::Isometry3d> gt = truth.Interpolate(est.stamp_s, kMaxGapS);
        if (!gt) continue;
        if (!anchored) {
            profile.T_est_gt = est.pose * gt->inverse();  // Eq. (4)
            anchored = true;
        }
        if (last_gt) distance_m += (gt->translation() - *last_gt).norm();
        last_gt = gt->translation();
        const Eigen::Vector3d p_gt_in_est = profile.T_est_gt * gt->translation();
        profile.distance_m.push_back(distance_m);
        profile.stamp_s.push_back(est.stamp_s);
        profile.error_m.push_back((p_gt_in_est - est.pose.translation()).norm());
    }
    if (profile.error_m.size() < 2) {
        return InvalidArgument("the truth covers " + std::to_string(profile.error_m.size()) +
                               " of the estimate's " + std::to_string(estimate.size()) +
                               " stamps; at least 2 are needed (is it the right dataset?)");
    }
    return profile;
}

}  // namespace sonarmap::render
