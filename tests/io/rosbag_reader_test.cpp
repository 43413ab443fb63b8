// ReadRosbag against bags written by rosbag's own C++ writer from a simulated dive.
#include "io/rosbag_reader.hpp"

#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <std_msgs/Float64.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>

#include "tests/io/bag_test_util.hpp"
#include "tests/io/test_util.hpp"

namespace sonarmap::io::testing {
namespace {

struct ReadBack {
    Status status;
    RosbagSummary summary;
    std::vector<Scan> scans;
};

ReadBack Read(const std::string& path, const RosbagReadOptions& options) {
    ReadBack back;
    auto summary = ReadRosbag(path, options, [&](Scan&& scan) {
        back.scans.push_back(std::move(scan));
        return Status::Ok();
    });
    if (summary.ok()) {
        back.summary = std::move(summary).value();
    } else {
        back.status = summary.status();
    }
    return back;
}

RosbagReadOptions AllTopics() {
    RosbagReadOptions options;
    options.cloud_topic = kCloudTopic;
    options.prior_topic = kPriorTopic;
    options.depth_topic = kDepthTopic;
    return options;
}

TEST(RosbagReaderTest, RoundTripKeepsPointsStampsPriorAndDepth) {
    const SimulatedRun& run = SimulatedContainer();
    ASSERT_GE(run.scans.size(), 4u);
    TempDir dir;
    WriteBag(dir.File("run.bag"), run, BagContent{});
    const ReadBack back = Read(dir.File("run.bag"), AllTopics());
    ASSERT_TRUE(back.status.ok()) << back.status.ToString();

    // Scans without yaw/pitch stay points: the same points in the same order, same stamps.
    ASSERT_EQ(back.scans.size(), run.scans.size());
    EXPECT_EQ(back.summary.point_scans, run.scans.size());
    EXPECT_EQ(back.summary.range_image_scans, 0u);
    for (size_t i = 0; i < run.scans.size(); ++i) {
        std::vector<int> pixels;
        const auto expected = RangeImageToPoints(run.scans[i].range, run.sensor, &pixels);
        const Scan& scan = back.scans[i];
        EXPECT_EQ(scan.index, static_cast<int>(i));
        EXPECT_NEAR(scan.stamp_s, kBagEpochS + run.scans[i].stamp_s, 1e-9) << "scan " << i;
        EXPECT_TRUE(scan.range.empty());
        ASSERT_EQ(scan.points.size(), expected.size()) << "scan " << i;
        ASSERT_EQ(scan.intensity.size(), expected.size());
        for (size_t k = 0; k < expected.size(); ++k) {
            ASSERT_EQ(scan.points[k], expected[k]) << "scan " << i << " point " << k;
            ASSERT_EQ(scan.intensity[k],
                      TestIntensity(pixels[k] % run.sensor.width, pixels[k] / run.sensor.width));
        }
    }
    // The prior: every pose, stamp within a nanosecond, pose to double precision.
    ASSERT_EQ(back.summary.prior.size(), run.prior.size());
    for (size_t i = 0; i < run.prior.size(); ++i) {
        EXPECT_NEAR(back.summary.prior[i].stamp_s, kBagEpochS + run.prior[i].stamp_s, 1e-9);
        EXPECT_TRUE(back.summary.prior[i].pose.isApprox(run.prior[i].pose, 1e-12)) << i;
    }
    // Depth through pressure and back: within a micrometre.
    ASSERT_EQ(back.summary.depth.size(), run.depth.size());
    for (size_t i = 0; i < run.depth.size(); ++i) {
        EXPECT_NEAR(back.summary.depth[i].stamp_s, kBagEpochS + run.depth[i].stamp_s, 1e-9);
        EXPECT_NEAR(back.summary.depth[i].depth_m, run.depth[i].depth_m, 1e-6);
    }
    EXPECT_TRUE(back.summary.warnings.empty());
}

// Yaw/pitch fields put every point back on its pixel: the range image, pixel for pixel.
TEST(RosbagReaderTest, YawPitchFieldsKeepTheBeamStructure) {
    const SimulatedRun& run = SimulatedContainer();
    for (const bool degrees : {false, true}) {
        TempDir dir;
        BagContent content;
        content.yaw_pitch = true;
        content.degrees = degrees;
        WriteBag(dir.File("run.bag"), run, content);
        const ReadBack back = Read(dir.File("run.bag"), AllTopics());
        ASSERT_TRUE(back.status.ok()) << back.status.ToString();
        ASSERT_EQ(back.scans.size(), run.scans.size());
        EXPECT_EQ(back.summary.range_image_scans, run.scans.size());
        for (size_t i = 0; i < run.scans.size(); ++i) {
            const RangeImage& truth = run.scans[i].range;
            const Scan& scan = back.scans[i];
            ASSERT_EQ(scan.range.width, truth.width);
            ASSERT_EQ(scan.range.height, truth.height);
            ASSERT_TRUE(scan.points.empty());
            ASSERT_TRUE(scan.strength.has_value());
            int valid = 0;
            for (int py = 0; py < truth.height; ++py) {
                for (int px = 0; px < truth.width; ++px) {
                    ASSERT_EQ(scan.range.at(px, py) > 0, truth.at(px, py) > 0) << px << "," << py;
                    ASSERT_NEAR(scan.range.at(px, py), truth.at(px, py), 1e-5);
                    if (truth.at(px, py) > 0) {
                        ++valid;
                        ASSERT_EQ(scan.strength->at(px, py), TestIntensity(px, py));
                    }
                }
            }
            EXPECT_GT(valid, 1000) << "scan " << i;
            EXPECT_EQ(scan.range.ValidCount(), truth.ValidCount());
        }
        EXPECT_EQ(back.summary.warnings.size(), degrees ? 1u : 0u);
    }
}

TEST(RosbagReaderTest, AnglesOffTheGridStayPoints) {
    TempDir dir;
    BagContent content;
    content.yaw_pitch = true;
    content.yaw_offset_px = 0.4;
    WriteBag(dir.File("run.bag"), SimulatedContainer(), content);
    const ReadBack back = Read(dir.File("run.bag"), AllTopics());
    ASSERT_TRUE(back.status.ok()) << back.status.ToString();
    EXPECT_EQ(back.summary.range_image_scans, 0u);
    EXPECT_EQ(back.summary.point_scans, back.scans.size());
    ASSERT_EQ(back.summary.warnings.size(), 1u);
    EXPECT_TRUE(HasText(back.summary.warnings[0], "do not fit the 256 x 64 sensor grid"));
}

TEST(RosbagReaderTest, NanPointsAreDroppedAndCounted) {
    const SimulatedRun& run = SimulatedContainer();
    TempDir dir;
    BagContent content;
    content.nan_points_per_scan = 3;
    WriteBag(dir.File("run.bag"), run, content);
    const ReadBack back = Read(dir.File("run.bag"), AllTopics());
    ASSERT_TRUE(back.status.ok()) << back.status.ToString();
    EXPECT_EQ(back.summary.nan_points_dropped, 3 * run.scans.size());
    for (size_t i = 0; i < run.scans.size(); ++i) {
        EXPECT_EQ(back.scans[i].points.size(),
                  static_cast<size_t>(run.scans[i].range.ValidCount()));
        for (const Eigen::Vector3f& p : back.scans[i].points) ASSERT_TRUE(p.allFinite());
    }
}

TEST(RosbagReaderTest, MissingTopicSaysWhichTopicsTheBagHas) {
    TempDir dir;
    WriteBag(dir.File("run.bag"), SimulatedContainer(), BagContent{});
    RosbagReadOptions options = AllTopics();
    options.cloud_topic = "/sonar/cloud";
    const ReadBack back = Read(dir.File("run.bag"), options);
    ASSERT_FALSE(back.status.ok());
    EXPECT_EQ(back.status.code(), ErrorCode::kNotFound);
    EXPECT_TRUE(HasText(back.status.message(), dir.File("run.bag")));
    EXPECT_TRUE(HasText(back.status.message(), "no cloud topic '/sonar/cloud'"));
    EXPECT_TRUE(HasText(back.status.message(),
                        "/odom (nav_msgs/Odometry), /pressure "
                        "(sensor_msgs/FluidPressure), /sonar/points "
                        "(sensor_msgs/PointCloud2)"));
    EXPECT_TRUE(back.scans.empty());
}

TEST(RosbagReaderTest, WrongMessageTypeSaysExpectedAndFound) {
    TempDir dir;
    WriteBag(dir.File("run.bag"), SimulatedContainer(), BagContent{});
    RosbagReadOptions options = AllTopics();
    options.depth_topic = kPriorTopic;  // Odometry where depth is expected
    const ReadBack back = Read(dir.File("run.bag"), options);
    ASSERT_FALSE(back.status.ok());
    EXPECT_EQ(back.status.code(), ErrorCode::kInvalidArgument);
    EXPECT_TRUE(HasText(back.status.message(),
                        "depth topic '/odom' carries nav_msgs/Odometry (md5 "
                        "cd5e73d190d741a2f92e81eda573aca7), expected sensor_msgs/FluidPressure"));
    EXPECT_TRUE(HasText(back.status.message(), "std_msgs/Float64"));
    EXPECT_TRUE(back.scans.empty());  // checked before anything is read

    options = AllTopics();
    options.cloud_topic = kDepthTopic;
    const ReadBack cloud = Read(dir.File("run.bag"), options);
    EXPECT_TRUE(HasText(cloud.status.message(), "expected sensor_msgs/PointCloud2"));

    options = AllTopics();
    options.imu_topic = kDepthTopic;  // FluidPressure where sensor_msgs/Imu is expected
    const ReadBack imu = Read(dir.File("run.bag"), options);
    EXPECT_TRUE(
        HasText(imu.status.message(), "IMU topic '/pressure' carries sensor_msgs/FluidPressure"))
        << imu.status.ToString();
    EXPECT_TRUE(HasText(imu.status.message(), "expected sensor_msgs/Imu"));
    options.imu_topic = "/no_imu";
    EXPECT_TRUE(HasText(Read(dir.File("run.bag"), options).status.message(),
                        "no IMU topic '/no_imu' in the bag"));
}

TEST(RosbagReaderTest, FloatDepthTopicIsDepthInMetres) {
    TempDir dir;
    WriteBag(dir.File("run.bag"), SimulatedContainer(), BagContent{});
    {
        rosbag::Bag bag;
        bag.open(dir.File("run.bag"), rosbag::bagmode::Append);
        std_msgs::Float64 depth;
        for (int i = 0; i < 3; ++i) {
            depth.data = 2.0 + 0.5 * i;
            bag.write("/depth", ros::Time(10.0 + i), depth);
        }
        bag.close();
    }
    RosbagReadOptions options = AllTopics();
    options.depth_topic = "/depth";
    const ReadBack back = Read(dir.File("run.bag"), options);
    ASSERT_TRUE(back.status.ok()) << back.status.ToString();
    ASSERT_EQ(back.summary.depth.size(), 3u);
    EXPECT_DOUBLE_EQ(back.summary.depth[2].depth_m, 3.0);
    EXPECT_DOUBLE_EQ(back.summary.depth[2].stamp_s, 12.0);  // bag time: Float64 has no header
}

TEST(RosbagReaderTest, CloudStampsOutOfOrderAreAnError) {
    TempDir dir;
    BagContent content;
    content.reverse_scan_stamps = true;
    WriteBag(dir.File("run.bag"), SimulatedContainer(), content);
    const ReadBack back = Read(dir.File("run.bag"), AllTopics());
    ASSERT_FALSE(back.status.ok());
    EXPECT_TRUE(HasText(back.status.message(), "topic '/sonar/points' message 1: header stamp"));
    EXPECT_TRUE(HasText(back.status.message(), "is not after"));
}

// A bag cut anywhere, or garbage, is an error naming the file: never a crash or an exception.
TEST(RosbagReaderTest, TruncatedOrGarbageBagIsAnError) {
    TempDir dir;
    WriteBag(dir.File("run.bag"), SimulatedContainer(), BagContent{});
    const std::string bytes = ReadBytes(dir.File("run.bag"));
    ASSERT_GT(bytes.size(), 10000u);
    const std::string cut = dir.File("cut.bag");
    for (const size_t size : {size_t{0}, size_t{12}, size_t{4000}, size_t{4200}, bytes.size() / 3,
                              bytes.size() / 2, bytes.size() - 100, bytes.size() - 1}) {
        WriteBytes(cut, bytes.substr(0, size));
        const ReadBack back = Read(cut, AllTopics());
        ASSERT_FALSE(back.status.ok()) << "cut at " << size;
        EXPECT_TRUE(HasText(back.status.message(), cut)) << "cut at " << size;
    }
    WriteBytes(cut, std::string(5000, 'x'));
    EXPECT_TRUE(HasText(Read(cut, AllTopics()).status.message(), "not a readable ROS bag"));
    const ReadBack missing = Read(dir.File("none.bag"), AllTopics());
    EXPECT_EQ(missing.status.code(), ErrorCode::kNotFound);
}

// Flipped bits in the bag header, the chunk and index records (where rosbag trusts offsets)
// or anywhere: every read ends with the scans or with an error naming the file, never a crash.
TEST(RosbagReaderTest, CorruptBytesAreAnErrorNotACrash) {
    TempDir dir;
    std::mt19937 rng(7);
    size_t errors = 0, reads = 0;
    for (const bool lz4 : {false, true}) {
        BagContent content;
        content.lz4 = lz4;
        content.yaw_pitch = true;
        WriteBag(dir.File("run.bag"), SimulatedContainer(), content);
        const std::string good = ReadBytes(dir.File("run.bag"));
        const std::string bad = dir.File("bad.bag");
        for (int trial = 0; trial < 100; ++trial) {
            std::string bytes = good;
            for (int k = 0; k < 1 + trial % 3; ++k) {
                const size_t where = trial % 3 == 0   ? 13 + rng() % 4200  // bag header record
                                     : trial % 3 == 1 ? bytes.size() - 1 - rng() % 3000  // index
                                                      : rng() % bytes.size();
                bytes[where] = static_cast<char>(bytes[where] ^ (1 << (rng() % 8)));
            }
            WriteBytes(bad, bytes);
            const ReadBack back = Read(bad, AllTopics());
            ++reads;
            if (back.status.ok()) {
                EXPECT_LE(back.scans.size(), SimulatedContainer().scans.size());
            } else {
                ++errors;
                ASSERT_TRUE(HasText(back.status.message(), bad)) << "trial " << trial;
            }
        }
    }
    EXPECT_GT(errors, reads / 10);  // the damage was seen, not read past
}

// rosbag trusts the offsets in its index records; one pointing into the middle of a message
// made it read out of bounds. Each index record ("op=\x04", fields sorted: conn, count, op,
// ver; then data_len and {uint64 time, uint32 offset} entries) gets a bad first offset.
TEST(RosbagReaderTest, DamagedIndexOffsetIsAnErrorNotACrash) {
    TempDir dir;
    for (const bool lz4 : {false, true}) {
        BagContent content;
        content.lz4 = lz4;
        WriteBag(dir.File("run.bag"), SimulatedContainer(), content);
        const std::string good = ReadBytes(dir.File("run.bag"));
        int records = 0;
        for (size_t op = good.find(std::string("op=\x04", 4)); op != std::string::npos;
             op = good.find(std::string("op=\x04", 4), op + 1)) {
            const size_t ver = good.find("ver=", op);
            ASSERT_NE(ver, std::string::npos);
            const size_t first_offset = ver + 4 + 4 + 4 + 8;  // ver value, data_len, time
            for (const std::uint32_t shift : {1u, 7u, 1000u, 0x40000000u}) {
                std::string bytes = good;
                std::uint32_t offset = 0;
                std::memcpy(&offset, bytes.data() + first_offset, 4);
                offset += shift;
                std::memcpy(bytes.data() + first_offset, &offset, 4);
                WriteBytes(dir.File("bad.bag"), bytes);
                const ReadBack back = Read(dir.File("bad.bag"), AllTopics());
                ASSERT_FALSE(back.status.ok()) << "index record at " << op << ", shift " << shift;
                EXPECT_TRUE(HasText(back.status.message(), "does not point at a message"));
            }
            ++records;
        }
        EXPECT_GE(records, 3) << (lz4 ? "lz4" : "uncompressed");
    }
}

}  // namespace
}  // namespace sonarmap::io::testing
