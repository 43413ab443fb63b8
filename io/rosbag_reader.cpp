// ReadRosbag and the clouds (io/rosbag_reader.hpp, docs/converters.md). With rosbag_topics.cpp
// and rosbag_navigation.cpp, the only translation units of the library that see ROS.
#include "io/rosbag_reader.hpp"

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/PointCloud2.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <limits>
#include <map>
#include <new>
#include <utility>

#include "io/beam_grid.hpp"
#include "io/point_cloud2.hpp"
#include "io/rosbag_internal.hpp"
#include "io/text.hpp"

namespace sonarmap::io {
namespace {

using rosbag_internal::CheckTopics;
using rosbag_internal::ReadDepth;
using rosbag_internal::ReadGyro;
using rosbag_internal::ReadPrior;
using rosbag_internal::TopicKinds;

double StampOf(const std_msgs::Header& header) { return header.stamp.toSec(); }

CloudLayout LayoutOf(const sensor_msgs::PointCloud2& msg) {
    CloudLayout layout;
    layout.height = msg.height;
    layout.width = msg.width;
    layout.is_bigendian = msg.is_bigendian;
    layout.point_step = msg.point_step;
    layout.row_step = msg.row_step;
    for (const sensor_msgs::PointField& f : msg.fields) {
        layout.fields.push_back({f.name, f.offset, f.datatype, f.count});
    }
    return layout;
}

Status ReadClouds(const std::string& path, const rosbag::Bag& bag, const RosbagReadOptions& options,
                  const ScanSink& sink, RosbagSummary* summary) {
    const BeamGridOptions grid{options.grid_tolerance_px, options.grid_tolerance_m};
    size_t off_grid = 0;
    size_t in_degrees = 0;
    double last_stamp_s = -std::numeric_limits<double>::infinity();
    size_t message = 0;
    int index = 0;
    for (const rosbag::MessageInstance& m :
         rosbag::View(bag, rosbag::TopicQuery(options.cloud_topic))) {
        const std::string where = path + ": topic '" + options.cloud_topic + "' message " +
                                  std::to_string(message++) + ": ";
        const sensor_msgs::PointCloud2::ConstPtr msg = m.instantiate<sensor_msgs::PointCloud2>();
        if (!msg) return ParseError(where + "cannot be read as sensor_msgs/PointCloud2");
        const double stamp_s = StampOf(msg->header);
        if (!(stamp_s > last_stamp_s)) {
            return InvalidArgument(where + "header stamp " + FormatStamp(stamp_s) +
                                   " is not after " + FormatStamp(last_stamp_s) +
                                   " of the previous cloud (scans must be in stamp order)");
        }
        last_stamp_s = stamp_s;
        Result<DecodedCloud> cloud =
            DecodePointCloud2(LayoutOf(*msg), msg->data.data(), msg->data.size(), where);
        if (!cloud.ok()) return cloud.status();
        summary->nan_points_dropped += cloud->nan_points_dropped;
        ++summary->cloud_messages;
        Scan scan;
        scan.stamp_s = stamp_s;
        const bool has_angles = !cloud->yaw.empty() || cloud->points.empty();
        std::optional<BeamGridResult> image;
        if (has_angles) {
            image = PointsToRangeImage(cloud->points, cloud->yaw, cloud->pitch, cloud->intensity,
                                       options.sensor, grid);
        }
        if (image) {
            scan.range = std::move(image->range);
            scan.strength = std::move(image->strength);
            in_degrees += image->degrees ? 1 : 0;
            ++summary->range_image_scans;
        } else {
            if (!cloud->yaw.empty()) ++off_grid;
            if (cloud->points.empty()) {
                ++summary->empty_clouds_skipped;
                continue;
            }
            scan.points = std::move(cloud->points);
            scan.intensity = std::move(cloud->intensity);
            ++summary->point_scans;
        }
        scan.index = index++;
        SONARMAP_RETURN_IF_ERROR(sink(std::move(scan)));
    }
    const std::string what = path + ": topic '" + options.cloud_topic + "': ";
    if (off_grid > 0) {
        summary->warnings.push_back(
            what + std::to_string(off_grid) + " clouds have yaw/pitch fields that do not fit the " +
            std::to_string(options.sensor.width) + " x " + std::to_string(options.sensor.height) +
            " sensor grid; kept as points");
    }
    if (in_degrees > 0) {
        summary->warnings.push_back(what + std::to_string(in_degrees) +
                                    " clouds have yaw/pitch in degrees (read as such)");
    }
    if (summary->empty_clouds_skipped > 0) {
        summary->warnings.push_back(what + std::to_string(summary->empty_clouds_skipped) +
                                    " clouds without a valid point were skipped");
    }
    if (index == 0) return InvalidArgument(what + "no scan with a valid point");
    return Status::Ok();
}

// Runs `read` on the opened bag; every exception rosbag throws becomes an error naming `path`.
template <typename T, typename Read>
Result<T> WithBag(const std::string& path, const Read& read) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) return NotFound(path + ": no such file");
    SONARMAP_RETURN_IF_ERROR(rosbag_internal::CheckBagStructure(path));
    try {
        rosbag::Bag bag;
        bag.open(path, rosbag::bagmode::Read);
        return read(bag);
    } catch (const rosbag::BagUnindexedException&) {
        return ParseError(path +
                          ": the bag has no index (it was not closed when recorded); "
                          "run `rosbag reindex` on it first");
    } catch (const rosbag::BagException& e) {
        return ParseError(path + ": not a readable ROS bag (truncated or corrupt?): " + e.what());
    } catch (const std::bad_alloc&) {
        return ParseError(path + ": corrupt ROS bag: a record asks for more memory than there is");
    } catch (const std::exception& e) {
        return ParseError(path + ": corrupt ROS bag: " + e.what());
    }
}

Status CheckOptions(const std::string& path, const RosbagReadOptions& options) {
    std::string why;
    if (!options.sensor.IsValid(&why)) return InvalidArgument(path + ": sensor model: " + why);
    if (!options.pressure.IsValid(&why)) return InvalidArgument(path + ": pressure: " + why);
    return Status::Ok();
}

}  // namespace

bool PressureToDepth::IsValid(std::string* why) const {
    const bool ok = std::isfinite(water_density_kg_m3) && water_density_kg_m3 > 0.0 &&
                    std::isfinite(gravity_m_s2) && gravity_m_s2 > 0.0 &&
                    std::isfinite(surface_pressure_pa) && surface_pressure_pa >= 0.0;
    if (!ok && why != nullptr) {
        *why = "water density and gravity must be > 0, the surface pressure >= 0 (all finite)";
    }
    return ok;
}

Result<size_t> CheckRosbagTopics(const std::string& path, const RosbagReadOptions& options) {
    SONARMAP_RETURN_IF_ERROR(CheckOptions(path, options));
    return WithBag<size_t>(path, [&](const rosbag::Bag& bag) -> Result<size_t> {
        Result<TopicKinds> kinds = CheckTopics(path, bag, options);
        if (!kinds.ok()) return kinds.status();
        return static_cast<size_t>(
            rosbag::View(bag, rosbag::TopicQuery(options.cloud_topic)).size());
    });
}

Result<RosbagSummary> ReadRosbag(const std::string& path, const RosbagReadOptions& options,
                                 const ScanSink& sink) {
    SONARMAP_RETURN_IF_ERROR(CheckOptions(path, options));
    return WithBag<RosbagSummary>(path, [&](const rosbag::Bag& bag) -> Result<RosbagSummary> {
        // Every topic is checked before anything is read.
        Result<TopicKinds> kinds = CheckTopics(path, bag, options);
        if (!kinds.ok()) return kinds.status();
        RosbagSummary summary;
        if (kinds->prior) {
            SONARMAP_RETURN_IF_ERROR(
                ReadPrior(path, bag, options.prior_topic, *kinds->prior, &summary));
        }
        if (kinds->depth) {
            SONARMAP_RETURN_IF_ERROR(ReadDepth(path, bag, options.depth_topic, *kinds->depth,
                                               options.pressure, &summary));
        }
        if (kinds->imu) {
            SONARMAP_RETURN_IF_ERROR(ReadGyro(path, bag, options.imu_topic, &summary));
        }
        SONARMAP_RETURN_IF_ERROR(ReadClouds(path, bag, options, sink, &summary));
        return summary;
    });
}

}  // namespace sonarmap::io
