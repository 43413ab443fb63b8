#include "io/tum.hpp"

#include <cmath>
#include <string_view>

#include "io/atomic_file.hpp"
#include "io/text.hpp"

namespace sonarmap::io {

Result<Trajectory> ReadTum(const std::string& path) {
    std::string bytes;
    SONARMAP_RETURN_IF_ERROR(ReadFileToString(path, &bytes));
    static const char* kColumns[8] = {"timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};
    Trajectory trajectory;
    int previous_line = 0;
    for (const TextLine& text_line : NonEmptyLines(bytes)) {
        const int line_number = text_line.number;
        const std::string_view line = text_line.text;
        if (line.front() == '#') continue;
        const std::string where = Where(path, line_number);
        const std::vector<std::string_view> tokens = SplitWhitespace(line);
        if (tokens.size() != 8) {
            return ParseError(where +
                              "expected 8 columns (timestamp tx ty tz qx qy qz qw), found " +
                              std::to_string(tokens.size()));
        }
        double v[8];
        for (int k = 0; k < 8; ++k) {
            if (!ParseDouble(tokens[k], &v[k]) || !std::isfinite(v[k])) {
                return ParseError(where + kColumns[k] + ": '" +
                                  std::string(tokens[k].substr(0, 40)) +
                                  "' is not a finite number");
            }
        }
        if (!trajectory.empty() && !(v[0] > trajectory.EndS())) {
            return ParseError(where + "timestamp " + FormatStamp(v[0]) + " is not after " +
                              FormatStamp(trajectory.EndS()) + " of line " +
                              std::to_string(previous_line));
        }
        Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);  // Eigen's constructor order is w x y z
        const double norm = q.norm();
        if (!(norm >= 0.9 && norm <= 1.1)) {
            return ParseError(where + "quaternion norm " + FormatDouble(norm) +
                              " is not close to 1 (expected within [0.9, 1.1])");
        }
        q.normalize();
        Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
        pose.linear() = q.toRotationMatrix();
        pose.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
        const Status appended = trajectory.Append(v[0], pose);
        if (!appended.ok()) return ParseError(where + appended.message());
        previous_line = line_number;
    }
    return trajectory;
}

Status WriteTum(const std::string& path, const Trajectory& trajectory) {
    std::string text = "# timestamp tx ty tz qx qy qz qw\n";
    for (size_t i = 0; i < trajectory.size(); ++i) {
        const StampedPose& sample = trajectory[i];
        if (!std::isfinite(sample.stamp_s) || !IsValidPose(sample.pose)) {
            return InvalidArgument(path + ": pose " + std::to_string(i) + " is not valid");
        }
        Eigen::Quaterniond q(sample.pose.linear());
        q.normalize();
        if (q.w() < 0.0) q.coeffs() = -q.coeffs();
        const Eigen::Vector3d& t = sample.pose.translation();
        text += FormatStamp(sample.stamp_s);
        for (double value : {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()}) {
            text += ' ';
            text += FormatDouble(value);
        }
        text += '\n';
    }
    return WriteFileAtomically(path, text);
}

}  // namespace sonarmap::io
