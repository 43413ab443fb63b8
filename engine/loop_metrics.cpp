#include "engine/loop_metrics.hpp"

#include <algorithm>
#include <cmath>

#include "io/csv.hpp"

namespace sonarmap::engine {
namespace {

double Median(std::vector<double> values) {
    if (values.empty()) return 0.0;
    const size_t mid = values.size() / 2;
    std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid),
                     values.end());
    return values[mid];
}

// The true pose of scan `index` (a loops.csv field), or an error naming the row.
Result<Eigen::Isometry3d> TruePose(const io::CsvTable& table, size_t row, const char* column,
                                   const std::vector<double>& stamps, const Trajectory& truth,
                                   double max_offset_s, size_t* index) {
    const Result<std::int64_t> value = table.GetInt(row, column);
    if (!value.ok()) return value.status();
    if (*value < 0 || static_cast<std::uint64_t>(*value) >= stamps.size()) {
        return InvalidArgument(table.Where(row) + "column '" + column + "': scan " +
                               std::to_string(*value) + " is not in the dataset (" +
                               std::to_string(stamps.size()) + " scans)");
    }
    *index = static_cast<size_t>(*value);
    const std::optional<Eigen::Isometry3d> pose = truth.Nearest(stamps[*index], max_offset_s);
    if (!pose) {
        return InvalidArgument(table.Where(row) + "column '" + column + "': scan " +
                               std::to_string(*index) + " has no ground-truth pose");
    }
    return *pose;
}

}  // namespace

Result<LoopMetrics> EvaluateLoops(const std::string& loops_csv,
                                  const std::vector<double>& scan_stamps_s, const Trajectory& truth,
                                  const LoopErrorOptions& options) {
    const Result<io::CsvTable> table = io::CsvTable::Read(
        loops_csv,
        {"query_scan", "target_scan", "accepted", "tx", "ty", "tz", "qx", "qy", "qz", "qw"});
    if (!table.ok()) return table.status();
    LoopMetrics metrics;
    metrics.options = options;
    metrics.candidates = table->RowCount();
    std::vector<double> translation_errors, rotation_errors;
    for (size_t row = 0; row < table->RowCount(); ++row) {
        const Result<std::int64_t> accepted = table->GetInt(row, "accepted");
        if (!accepted.ok()) return accepted.status();
        if (*accepted != 1) continue;
        LoopError loop;
        const Result<Eigen::Isometry3d> target =
            TruePose(*table, row, "target_scan", scan_stamps_s, truth, options.max_stamp_offset_s,
                     &loop.target_scan);
        if (!target.ok()) return target.status();
        const Result<Eigen::Isometry3d> query =
            TruePose(*table, row, "query_scan", scan_stamps_s, truth, options.max_stamp_offset_s,
                     &loop.query_scan);
        if (!query.ok()) return query.status();
        double v[7];
        const char* columns[7] = {"tx", "ty", "tz", "qx", "qy", "qz", "qw"};
        for (int k = 0; k < 7; ++k) {
            const Result<double> value = table->GetDouble(row, columns[k]);
            if (!value.ok()) return value.status();
            v[k] = *value;
        }
        Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
        if (!(q.norm() > 1e-6)) {
            return InvalidArgument(table->Where(row) + "the loop's quaternion is zero");
        }
        q.normalize();
        const Eigen::Isometry3d T_true = target->inverse() * *query;
        loop.translation_error_m =
            (Eigen::Vector3d(v[0], v[1], v[2]) - T_true.translation()).norm();
        const Eigen::AngleAxisd delta(T_true.rotation().transpose() * q.toRotationMatrix());
        loop.rotation_error_deg = std::abs(delta.angle()) * 180.0 / M_PI;
        loop.is_false = loop.translation_error_m > options.false_translation_m ||
                        loop.rotation_error_deg > options.false_rotation_deg;
        metrics.false_loops += loop.is_false ? 1 : 0;
        translation_errors.push_back(loop.translation_error_m);
        rotation_errors.push_back(loop.rotation_error_deg);
        metrics.loops.push_back(loop);
    }
    metrics.accepted = metrics.loops.size();
    if (!metrics.loops.empty()) {
        metrics.max_translation_error_m =
            *std::max_element(translation_errors.begin(), translation_errors.end());
        metrics.max_rotation_error_deg =
            *std::max_element(rotation_errors.begin(), rotation_errors.end());
        metrics.median_translation_error_m = Median(translation_errors);
        metrics.median_rotation_error_deg = Median(rotation_errors);
    }
    return metrics;
}

}  // namespace sonarmap::engine
