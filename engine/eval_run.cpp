#include "engine/eval_run.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "engine/metrics_json.hpp"
#include "io/atomic_file.hpp"
#include "io/dataset.hpp"
#include "io/ply.hpp"
#include "io/text.hpp"
#include "io/tum.hpp"

#ifndef SONARMAP_VERSION
#define SONARMAP_VERSION "unknown"
#endif

namespace sonarmap::engine {
namespace {

namespace fs = std::filesystem;

std::string Join(const std::string& dir, const std::string& name) {
    return (fs::path(dir) / name).string();
}

bool IsFile(const std::string& path) {
    std::error_code ec;
    return fs::is_regular_file(path, ec);
}

Status Prefixed(const std::string& prefix, const Status& status) {
    return Status(status.code(), prefix + status.message());
}

// The estimate: the named file, else what map (trajectory.tum) or odometry (odometry.tum) wrote.
Result<std::string> EstimateFile(const std::string& out_dir, const EvalOptions& options) {
    if (!options.trajectory.empty()) {
        if (!IsFile(options.trajectory)) {
            return NotFound(options.trajectory + ": estimated trajectory not found");
        }
        return options.trajectory;
    }
    for (const char* name : {"trajectory.tum", "odometry.tum"}) {
        const std::string path = Join(out_dir, name);
        if (IsFile(path)) return path;
    }
    return NotFound(out_dir +
                    ": neither trajectory.tum nor odometry.tum is there (sonarmap map and "
                    "odometry write them; for an integrate folder name the poses with "
                    "--trajectory FILE.tum)");
}

std::string Range(const Trajectory& t) {
    return io::FormatStamp(t.StartS()) + " .. " + io::FormatStamp(t.EndS()) + " s";
}

// Whether the true positions lie on a line: the rotation about it is then not observable.
bool IsStraight(const Trajectory& truth, double ratio) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const StampedPose& p : truth.poses()) mean += p.pose.translation();
    mean /= static_cast<double>(truth.size());
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    for (const StampedPose& p : truth.poses()) {
        const Eigen::Vector3d d = p.pose.translation() - mean;
        scatter += d * d.transpose();
    }
    // Singular values of the positions are the square roots of the scatter's eigenvalues.
    const Eigen::Vector3d s = Eigen::JacobiSVD<Eigen::Matrix3d>(scatter).singularValues();
    return !(std::sqrt(s(1)) > ratio * std::sqrt(s(0)));
}

// Scans of the dataset up to the estimate's last stamp (the ones the run could have mapped).
size_t ScansWithin(const io::Dataset& dataset, double end_s) {
    size_t n = 0;
    while (n < dataset.ScanCount() && dataset.scans()[n].stamp_s <= end_s) ++n;
    return n;
}

// The "scans" count of OUT_DIR/report.json (map and integrate map the first n scans), or empty
// when there is no report or it does not say; `note` gets why a report was not usable.
std::optional<size_t> ReportedScans(const std::string& out_dir, std::string* note) {
    const std::string path = Join(out_dir, "report.json");
    if (!IsFile(path)) return std::nullopt;
    std::string text;
    const Status read = io::ReadFileToString(path, &text);
    const nlohmann::ordered_json j =
        read.ok() ? nlohmann::ordered_json::parse(text, nullptr, false) : nlohmann::ordered_json();
    if (!read.ok() || j.is_discarded() || !j.is_object()) {
        *note = path + " is not readable JSON: every scan up to the estimate's end was scored";
        return std::nullopt;
    }
    const auto scans = j.find("scans");
    if (scans == j.end() || !scans->is_number_unsigned()) return std::nullopt;
    return scans->get<size_t>();
}

TriangleMesh Transformed(TriangleMesh mesh, const Eigen::Isometry3d& T) {
    const Eigen::Isometry3f Tf = T.cast<float>();
    for (Eigen::Vector3f& v : mesh.vertices) v = Tf * v;
    for (Eigen::Vector3f& n : mesh.vertex_normals) n = Tf.linear() * n;
    return mesh;
}

Status EvaluateLoopsOf(const io::Dataset& dataset, const Trajectory& truth,
                       const EvalOptions& options, EvalReport* report) {
    const std::string path = Join(report->out_dir, "loops.csv");
    if (!IsFile(path)) return Status::Ok();
    std::vector<double> stamps;
    stamps.reserve(dataset.ScanCount());
    for (const auto& scan : dataset.scans()) stamps.push_back(scan.stamp_s);
    LoopErrorOptions loop_options = options.loop_options;
    loop_options.max_stamp_offset_s = options.max_stamp_offset_s;
    Result<LoopMetrics> loops = EvaluateLoops(path, stamps, truth, loop_options);
    if (!loops.ok()) {
        return Prefixed("the loops against " + report->truth_file + ": ", loops.status());
    }
    report->loops_file = path;
    report->loops = std::move(loops).value();
    return Status::Ok();
}

Status EvaluateMeshOf(const io::Dataset& dataset, const Trajectory& estimate,
                      const Trajectory& truth, const EvalOptions& options,
                      const std::function<void(size_t, size_t)>& progress, EvalReport* report) {
    const std::string mesh_path = Join(report->out_dir, "mesh.ply");
    if (!options.mesh) {
        report->mesh_note = "trajectory metrics only (mesh evaluation switched off)";
        return Status::Ok();
    }
    if (!IsFile(mesh_path)) {
        report->mesh_note = mesh_path + " not found: trajectory metrics only";
        return Status::Ok();
    }
    const io::DatasetInfo& info = dataset.info();
    const char* hint = " (use --no-mesh for trajectory metrics only)";
    if (!info.groundtruth_mesh) {
        return NotFound(Join(dataset.directory(), "groundtruth_mesh.ply") +
                        ": not found: dataset.yaml names no ground-truth mesh, needed to score " +
                        mesh_path + hint);
    }
    if (!info.labels) {
        return NotFound(Join(dataset.directory(), "labels") +
                        ": not found: dataset.yaml names no labels folder, needed for "
                        "completeness and ghost survival" +
                        hint);
    }
    Result<TriangleMesh> mesh = io::ReadPlyMesh(mesh_path);
    if (!mesh.ok()) return mesh.status();

    MeshAlignment alignment = options.mesh_alignment;
    if (alignment == MeshAlignment::kSe3 && IsStraight(truth, options.straight_path_ratio)) {
        alignment = MeshAlignment::kAnchored;
        report->mesh_note =
            "the true path is a straight line, so the SE(3) alignment leaves the roll about it "
            "free: the mesh was aligned at the first pose instead";
    }
    report->mesh_alignment = alignment;
    report->T_truth_estimate =
        alignment == MeshAlignment::kSe3        ? report->trajectory.T_truth_estimate_aligned
        : alignment == MeshAlignment::kAnchored ? report->trajectory.T_truth_estimate_anchored
                                                : Eigen::Isometry3d::Identity();
    report->mesh_scans = ScansWithin(dataset, estimate.EndS() + options.max_stamp_offset_s);
    std::string report_note;
    if (const std::optional<size_t> mapped = ReportedScans(report->out_dir, &report_note)) {
        report->mesh_scans = std::min(report->mesh_scans, *mapped);
    }
    if (!report_note.empty()) {
        report->mesh_note += (report->mesh_note.empty() ? "" : "; ") + report_note;
    }
    if (report->mesh_scans == 0) {  // (a scan_limit of 0 would mean every scan)
        return InvalidArgument(mesh_path + ": no scan of " + dataset.directory() +
                               " was mapped (the estimate ends at " +
                               io::FormatStamp(estimate.EndS()) + " s; report.json's scans)");
    }
    MeshEvalOptions mesh_options = options.mesh_options;
    mesh_options.scan_limit = report->mesh_scans;
    report->mesh_options = mesh_options;
    if (mesh->empty()) {
        report->mesh_note += (report->mesh_note.empty() ? "" : "; ") + mesh_path + " is empty";
    }
    // The scans' rays are cast from the true poses: labels and the true mesh live there.
    Result<MeshEvaluation> scored =
        EvaluateMesh(Transformed(std::move(mesh).value(), report->T_truth_estimate), dataset, truth,
                     mesh_options, progress);
    if (!scored.ok()) {
        return Prefixed(mesh_path + " against " + dataset.directory() + ": ", scored.status());
    }
    report->mesh = *scored;
    report->mesh_file = mesh_path;
    return Status::Ok();
}

nlohmann::ordered_json PoseJson(const Eigen::Isometry3d& T) {
    Eigen::Quaterniond q(T.linear());
    q.normalize();
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();
    const Eigen::Vector3d& t = T.translation();
    return {{"tx_ty_tz", {t.x(), t.y(), t.z()}}, {"qx_qy_qz_qw", {q.x(), q.y(), q.z(), q.w()}}};
}

// A ratio or a mean over no samples is undefined: null, not 0.
nlohmann::ordered_json OrNull(double value, size_t samples) {
    return samples > 0 ? nlohmann::ordered_json(value) : nlohmann::ordered_json(nullptr);
}

}  // namespace

const char* MeshAlignmentName(MeshAlignment alignment) {
    switch (alignment) {
        case MeshAlignment::kSe3:
            return "se3";
        case MeshAlignment::kAnchored:
            return "anchored";
        case MeshAlignment::kNone:
            return "none";
    }
    return "unknown";
}

Result<EvalReport> EvaluateRun(const std::string& out_dir, const std::string& dataset_dir,
                               const EvalOptions& options,
                               const std::function<void(size_t, size_t)>& progress) {
    std::error_code ec;
    if (!fs::is_directory(out_dir, ec)) return NotFound(out_dir + ": output folder not found");
    EvalReport report;
    report.out_dir = out_dir;
    report.dataset = dataset_dir;
    report.rte_step_poses = std::max<size_t>(1, options.rte_step_poses);
    report.max_stamp_offset_s = options.max_stamp_offset_s;
    if (!(options.max_stamp_offset_s >= 0.0)) {
        return InvalidArgument("the stamp tolerance must be >= 0 s");
    }

    Result<std::string> estimate_file = EstimateFile(out_dir, options);
    if (!estimate_file.ok()) return estimate_file.status();
    report.estimate_file = *estimate_file;
    const Result<Trajectory> estimate = io::ReadTum(report.estimate_file);
    if (!estimate.ok()) return estimate.status();
    if (estimate->empty()) return InvalidArgument(report.estimate_file + ": no poses");

    const Result<io::Dataset> dataset = io::Dataset::Open(dataset_dir);
    if (!dataset.ok()) return dataset.status();
    if (!dataset->info().groundtruth) {
        return NotFound(Join(dataset_dir, "groundtruth.tum") +
                        ": not found: dataset.yaml names no ground truth (simulated datasets "
                        "have one)");
    }
    report.truth_file = dataset->PathOf(*dataset->info().groundtruth);
    const Result<Trajectory> truth = io::ReadTum(report.truth_file);
    if (!truth.ok()) return truth.status();
    if (truth->empty()) return InvalidArgument(report.truth_file + ": no poses");
    report.estimate_poses = estimate->size();
    report.truth_poses = truth->size();

    Result<TrajectoryMetrics> metrics =
        EvaluateTrajectory(*estimate, *truth, options.max_stamp_offset_s, report.rte_step_poses);
    if (!metrics.ok()) {
        return Status(metrics.status().code(),
                      report.estimate_file + " (" + std::to_string(estimate->size()) + " poses, " +
                          Range(*estimate) + ") against " + report.truth_file + " (" +
                          Range(*truth) + "): " + metrics.status().message() + " within " +
                          io::FormatDouble(options.max_stamp_offset_s) +
                          " s; at least 2 are needed");
    }
    report.trajectory = std::move(metrics).value();
    SONARMAP_RETURN_IF_ERROR(EvaluateLoopsOf(*dataset, *truth, options, &report));
    SONARMAP_RETURN_IF_ERROR(
        EvaluateMeshOf(*dataset, *estimate, *truth, options, progress, &report));
    return report;
}

std::string EvalReportJsonText(const EvalReport& r) {
    const TrajectoryMetrics& t = r.trajectory;
    nlohmann::ordered_json j;
    j["format"] = "sonarmap-eval";
    j["version"] = 1;
    j["sonarmap_version"] = SONARMAP_VERSION;
    j["out_dir"] = r.out_dir;
    j["dataset"] = r.dataset;
    j["estimate"] = {{"file", r.estimate_file}, {"poses", r.estimate_poses}};
    j["truth"] = {{"file", r.truth_file}, {"poses", r.truth_poses}};
    j["matching"] = {{"by", "stamp: the nearest ground-truth pose"},
                     {"max_stamp_offset_s", r.max_stamp_offset_s},
                     {"matched_poses", t.matched_poses}};
    nlohmann::ordered_json by_length = nlohmann::ordered_json::array();
    for (size_t k = 0; k < t.rte_percent_by_length.size(); ++k) {
        const size_t n = k < t.rte_segments_by_length.size() ? t.rte_segments_by_length[k] : 0;
        by_length.push_back({{"length_m", 10.0 * static_cast<double>(k + 1)},
                             {"percent", OrNull(t.rte_percent_by_length[k], n)},
                             {"segments", n}});
    }
    j["trajectory"] = {{"path_length_m", t.path_length_m},
                       {"ate_rmse_m", t.ate_rmse_m},
                       {"ate_anchored_rmse_m", t.ate_anchored_rmse_m},
                       {"rte_percent", OrNull(t.rte_percent, t.rte_segments)},
                       {"rte_segments", t.rte_segments},
                       {"rte_step_poses", r.rte_step_poses},
                       {"rte_by_length", by_length},
                       {"end_point_error_m", t.end_point_error_m},
                       {"z_rmse_m", t.z_rmse_m},
                       {"T_truth_estimate_aligned", PoseJson(t.T_truth_estimate_aligned)},
                       {"T_truth_estimate_anchored", PoseJson(t.T_truth_estimate_anchored)}};
    j["mesh_evaluated"] = r.mesh.has_value();
    if (r.mesh) {
        const MeshEvaluation& m = *r.mesh;
        const MeshEvalOptions& o = r.mesh_options;
        j["mesh"] = {{"file", r.mesh_file},
                     {"vertices", m.vertices},
                     {"alignment", MeshAlignmentName(r.mesh_alignment)},
                     {"T_truth_estimate", PoseJson(r.T_truth_estimate)},
                     {"scans", r.mesh_scans},
                     {"scan_stride", o.scan_stride},
                     {"pixel_stride", o.pixel_stride},
                     {"accuracy",
                      {{"mean_m", OrNull(m.mean_distance_m, m.vertices)},
                       {"median_m", OrNull(m.median_distance_m, m.vertices)},
                       {"p95_m", OrNull(m.p95_distance_m, m.vertices)},
                       {"cap_m", o.accuracy_cap_m}}},
                     {"completeness",
                      {{"ratio", OrNull(m.completeness, m.direct_points)},
                       {"true_points", m.direct_points},
                       {"radius_m", o.completeness_radius_m}}},
                     {"ghost_survival",
                      {{"ratio", OrNull(m.ghost_survival, m.ghost_points)},
                       {"ghost_points", m.ghost_points},
                       {"radius_m", o.ghost_radius_m},
                       {"min_truth_distance_m", o.ghost_min_truth_distance_m}}}};
    } else {
        j["mesh"] = nullptr;
    }
    j["mesh_note"] = r.mesh_note;
    j["loops"] = r.loops ? LoopMetricsJson(*r.loops, r.loops_file) : nlohmann::json(nullptr);
    return j.dump(2) + "\n";
}

Status WriteEvalJson(const std::string& path, const EvalReport& report) {
    return io::WriteFileAtomically(path, EvalReportJsonText(report));
}

}  // namespace sonarmap::engine
