#include "io/dataset.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include "io/png.hpp"
#include "tests/io/test_util.hpp"

namespace sonarmap::io {
namespace {

using testing::HasText;
using testing::ReadBytes;
using testing::TempDir;
using testing::WriteBytes;

SensorModel SmallSensor() {
    SensorModel sensor;
    sensor.width = 32;
    sensor.height = 8;
    sensor.fov_horizontal_deg = 60.0;
    sensor.beam_width_vertical_deg = 2.1;
    sensor.range_min_m = 0.25;
    sensor.range_max_m = 12.5;
    sensor.range_scale_m = 0.001;
    sensor.rate_hz = 7.5;
    sensor.frequency_hz = 2.4e6;
    return sensor;
}

Eigen::Isometry3d Pose(double angle, const Eigen::Vector3d& t) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() =
        Eigen::AngleAxisd(angle, Eigen::Vector3d(0.2, -1, 0.5).normalized()).toRotationMatrix();
    pose.translation() = t;
    return pose;
}

// Everything a simulated dataset holds, so the round trip can compare every field.
struct Content {
    SensorModel sensor = SmallSensor();
    std::vector<Scan> scans;
    std::vector<ByteImage> labels;
    Trajectory prior, groundtruth;
    Eigen::Isometry3d T_sonar_camera = Pose(0.3, {0.1, -0.05, 0.2});
    std::vector<DepthSample> depth;
    Eigen::Isometry3d T_sonar_gyro = Pose(-0.7, {0.02, 0.0, -0.1});
    std::vector<GyroSample> gyro;  // rates in the gyro frame
    TriangleMesh mesh;
    std::map<std::string, std::string> metadata = {
        {"scene", "cave_loop"}, {"seed", "42"}, {"note", "a \"quoted\": value, # not a comment"}};
};

Content MakeContent() {
    Content c;
    for (int i = 0; i < 4; ++i) {
        Scan scan;
        scan.stamp_s = 100.0 + 0.2 * i + 1e-9 * i;
        scan.range = RangeImage(c.sensor.width, c.sensor.height);
        ByteImage labels(c.sensor.width, c.sensor.height);
        for (size_t p = 0; p < scan.range.range_m.size(); ++p) {
            const int raw = static_cast<int>((p * 37 + i * 11) % 9000);
            scan.range.range_m[p] = static_cast<float>(raw * c.sensor.range_scale_m);
            labels.data[p] = static_cast<uint8_t>(raw == 0 ? 0 : 1 + p % 3);
        }
        c.scans.push_back(scan);
        c.labels.push_back(labels);
        EXPECT_TRUE(c.groundtruth.Append(scan.stamp_s, Pose(0.1 * i, {i * 0.5, 1.0, -3.0})).ok());
    }
    for (int i = 0; i < 20; ++i) {
        EXPECT_TRUE(c.prior.Append(99.95 + 0.05 * i, Pose(-0.01 * i, {0.01 * i, 0, 0})).ok());
        c.depth.push_back({99.9 + 0.1 * i, 3.0 + 0.001 * i});
        c.gyro.push_back({99.9 + 0.01 * i, Eigen::Vector3d(0.1 * i, -0.02, 1e-5 * i)});
    }
    c.mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    c.mesh.triangles = {{0, 1, 2}};
    c.mesh.triangle_labels = {3};
    return c;
}

void WriteDataset(const std::string& dir, const Content& c) {
    Result<DatasetWriter> writer = DatasetWriter::Create(dir, c.sensor);
    ASSERT_TRUE(writer.ok()) << writer.status().ToString();
    for (size_t i = 0; i < c.scans.size(); ++i) {
        ASSERT_TRUE(writer->AddScan(c.scans[i], &c.labels[i]).ok());
    }
    writer->SetPriorOdometry(c.prior, c.T_sonar_camera);
    writer->SetDepth(c.depth, -1.5);
    writer->SetGyro(c.gyro, c.T_sonar_gyro);
    writer->SetGroundTruth(c.groundtruth);
    writer->SetGroundTruthMesh(c.mesh);
    for (const auto& [key, value] : c.metadata) writer->SetMetadata(key, value);
    EXPECT_EQ(writer->ScanCount(), c.scans.size());
    const Status finished = writer->Finish();
    ASSERT_TRUE(finished.ok()) << finished.ToString();
}

void ExpectSameTrajectory(const Trajectory& a, const Trajectory& b) {
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) {
        EXPECT_NEAR(a[i].stamp_s, b[i].stamp_s, 1e-9);
        EXPECT_LT((a[i].pose.matrix() - b[i].pose.matrix()).cwiseAbs().maxCoeff(), 1e-9);
    }
}

TEST(DatasetTest, RoundTripKeepsEveryField) {
    TempDir dir;
    const Content c = MakeContent();
    WriteDataset(dir.path(), c);
    Result<Dataset> dataset = Dataset::Open(dir.path());
    ASSERT_TRUE(dataset.ok()) << dataset.status().ToString();
    const DatasetInfo& info = dataset->info();
    EXPECT_EQ(info.version, 1);
    EXPECT_EQ(info.sensor.width, c.sensor.width);
    EXPECT_EQ(info.sensor.height, c.sensor.height);
    EXPECT_EQ(info.sensor.fov_horizontal_deg, c.sensor.fov_horizontal_deg);
    EXPECT_EQ(info.sensor.fov_vertical_deg, c.sensor.fov_vertical_deg);
    EXPECT_EQ(info.sensor.beam_width_horizontal_deg, c.sensor.beam_width_horizontal_deg);
    EXPECT_EQ(info.sensor.beam_width_vertical_deg, c.sensor.beam_width_vertical_deg);
    EXPECT_EQ(info.sensor.range_min_m, c.sensor.range_min_m);
    EXPECT_EQ(info.sensor.range_max_m, c.sensor.range_max_m);
    EXPECT_EQ(info.sensor.range_scale_m, c.sensor.range_scale_m);
    EXPECT_EQ(info.sensor.rate_hz, c.sensor.rate_hz);
    EXPECT_EQ(info.sensor.frequency_hz, c.sensor.frequency_hz);
    EXPECT_EQ(info.scans_index, "scans/index.csv");
    ASSERT_TRUE(info.prior_odometry.has_value());
    EXPECT_EQ(info.prior_odometry->file, "prior_odometry.tum");
    EXPECT_TRUE(info.prior_odometry->T_sonar_camera.isApprox(c.T_sonar_camera, 1e-15));
    ASSERT_TRUE(info.depth.has_value());
    EXPECT_EQ(info.depth->z_surface_m, -1.5);
    ASSERT_TRUE(info.gyro.has_value());
    EXPECT_EQ(info.gyro->file, "gyro.csv");
    EXPECT_TRUE(info.gyro->T_sonar_gyro.isApprox(c.T_sonar_gyro, 1e-15));
    EXPECT_EQ(info.groundtruth, std::optional<std::string>("groundtruth.tum"));
    EXPECT_EQ(info.groundtruth_mesh, std::optional<std::string>("groundtruth_mesh.ply"));
    EXPECT_EQ(info.labels, std::optional<std::string>("labels"));
    EXPECT_EQ(info.metadata, c.metadata);

    ASSERT_EQ(dataset->ScanCount(), c.scans.size());
    for (size_t i = 0; i < c.scans.size(); ++i) {
        EXPECT_EQ(dataset->scans()[i].index, static_cast<int>(i));
        EXPECT_NEAR(dataset->scans()[i].stamp_s, c.scans[i].stamp_s, 1e-9);
        Result<Scan> scan = dataset->LoadScan(i);
        ASSERT_TRUE(scan.ok()) << scan.status().ToString();
        EXPECT_EQ(scan->index, static_cast<int>(i));
        EXPECT_EQ(scan->range.range_m, c.scans[i].range.range_m);
        Result<ByteImage> labels = dataset->LoadLabels(i);
        ASSERT_TRUE(labels.ok()) << labels.status().ToString();
        EXPECT_EQ(labels->data, c.labels[i].data);
    }
    Result<Trajectory> prior = dataset->LoadPriorOdometry();
    ASSERT_TRUE(prior.ok());
    ExpectSameTrajectory(*prior, c.prior);
    Result<Trajectory> groundtruth = dataset->LoadGroundTruth();
    ASSERT_TRUE(groundtruth.ok());
    ExpectSameTrajectory(*groundtruth, c.groundtruth);
    Result<std::vector<DepthSample>> depth = dataset->LoadDepth();
    ASSERT_TRUE(depth.ok());
    ASSERT_EQ(depth->size(), c.depth.size());
    for (size_t i = 0; i < c.depth.size(); ++i) {
        EXPECT_NEAR((*depth)[i].stamp_s, c.depth[i].stamp_s, 1e-9);
        EXPECT_EQ((*depth)[i].depth_m, c.depth[i].depth_m);
    }
    // The gyro's rates come back in the sonar frame: R_sonar_gyro w.
    Result<std::vector<GyroSample>> gyro = dataset->LoadGyro();
    ASSERT_TRUE(gyro.ok()) << gyro.status().ToString();
    ASSERT_EQ(gyro->size(), c.gyro.size());
    for (size_t i = 0; i < c.gyro.size(); ++i) {
        EXPECT_NEAR((*gyro)[i].stamp_s, c.gyro[i].stamp_s, 1e-9);
        const Eigen::Vector3d expected = c.T_sonar_gyro.linear() * c.gyro[i].rate_rad_s;
        EXPECT_LT(((*gyro)[i].rate_rad_s - expected).norm(), 1e-15) << i;
        if (i > 0) {
            EXPECT_GT(((*gyro)[i].rate_rad_s - c.gyro[i].rate_rad_s).norm(), 1e-3) << i;
        }
    }
    Result<TriangleMesh> mesh = dataset->LoadGroundTruthMesh();
    ASSERT_TRUE(mesh.ok());
    EXPECT_EQ(mesh->vertices, c.mesh.vertices);
    EXPECT_EQ(mesh->triangles, c.mesh.triangles);
    EXPECT_EQ(mesh->triangle_labels, c.mesh.triangle_labels);
    EXPECT_EQ(dataset->LoadScan(99).status().code(), ErrorCode::kOutOfRange);
}

TEST(DatasetTest, PointScansAndMinimalDataset) {
    TempDir dir;
    Result<DatasetWriter> writer = DatasetWriter::Create(dir.path(), SmallSensor());
    ASSERT_TRUE(writer.ok());
    Scan scan;
    scan.stamp_s = 1.0;
    scan.points = {{1, 2, 3}, {4, 5, 6}};
    scan.intensity = {0.5f, 0.25f};
    ASSERT_TRUE(writer->AddScan(scan).ok());
    scan.stamp_s = 1.0;
    EXPECT_FALSE(writer->AddScan(scan).ok());  // not after the previous stamp
    ASSERT_TRUE(writer->Finish().ok());
    Result<Dataset> dataset = Dataset::Open(dir.path());
    ASSERT_TRUE(dataset.ok()) << dataset.status().ToString();
    EXPECT_EQ(dataset->scans()[0].file, "scans/000000.ply");
    Result<Scan> read = dataset->LoadScan(0);
    ASSERT_TRUE(read.ok());
    EXPECT_EQ(read->points, scan.points);
    EXPECT_EQ(read->intensity, scan.intensity);
    EXPECT_FALSE(dataset->info().prior_odometry.has_value());
    EXPECT_EQ(dataset->LoadLabels(0).status().code(), ErrorCode::kNotFound);
    EXPECT_EQ(dataset->LoadPriorOdometry().status().code(), ErrorCode::kNotFound);
    EXPECT_EQ(dataset->LoadDepth().status().code(), ErrorCode::kNotFound);
    EXPECT_EQ(dataset->LoadGroundTruth().status().code(), ErrorCode::kNotFound);
}

TEST(DatasetTest, WriterOutputIsDeterministicAndReplacesOldDatasets) {
    TempDir dir;
    const Content c = MakeContent();
    WriteDataset(dir.File("a"), c);
    WriteDataset(dir.File("b"), c);
    for (const char* file : {"dataset.yaml", "scans/index.csv", "scans/000003.png",
                             "labels/000002.png", "groundtruth.tum", "depth.csv"}) {
        EXPECT_EQ(ReadBytes(dir.File(std::string("a/") + file)),
                  ReadBytes(dir.File(std::string("b/") + file)))
            << file;
    }
    // A smaller dataset written over "a" leaves none of the old scans behind.
    Result<DatasetWriter> writer = DatasetWriter::Create(dir.File("a"), SmallSensor());
    ASSERT_TRUE(writer.ok());
    EXPECT_FALSE(std::filesystem::exists(dir.File("a/dataset.yaml")));
    ASSERT_TRUE(writer->AddScan(c.scans[0]).ok());
    ASSERT_TRUE(writer->Finish().ok());
    EXPECT_FALSE(std::filesystem::exists(dir.File("a/scans/000001.png")));
    EXPECT_FALSE(std::filesystem::exists(dir.File("a/groundtruth.tum")));
    Result<Dataset> dataset = Dataset::Open(dir.File("a"));
    ASSERT_TRUE(dataset.ok());
    EXPECT_EQ(dataset->ScanCount(), 1u);
}

// A valid dataset in a fresh folder, then one file changed: each case checks its error.
class BadDatasetTest : public ::testing::Test {
  protected:
    void SetUp() override { WriteDataset(dir_.path(), MakeContent()); }
    std::string File(const std::string& name) const { return dir_.File(name); }
    void Replace(const std::string& name, const std::string& from, const std::string& to) {
        std::string text = ReadBytes(File(name));
        const size_t at = text.find(from);
        ASSERT_NE(at, std::string::npos) << from;
        WriteBytes(File(name), text.replace(at, from.size(), to));
    }
    Status OpenStatus() const { return Dataset::Open(dir_.path()).status(); }

    TempDir dir_;
};

TEST_F(BadDatasetTest, MissingDatasetYaml) {
    std::filesystem::remove(File("dataset.yaml"));
    EXPECT_EQ(OpenStatus().code(), ErrorCode::kNotFound);
    EXPECT_TRUE(HasText(OpenStatus().message(), File("dataset.yaml")));
    EXPECT_EQ(Dataset::Open(File("nowhere")).status().code(), ErrorCode::kNotFound);
}

TEST_F(BadDatasetTest, BadYamlSyntaxNamesTheLine) {
    WriteBytes(File("dataset.yaml"), "format: sonarmap-dataset\nversion: 1\nsensor: [1, 2\n");
    EXPECT_EQ(OpenStatus().code(), ErrorCode::kParseError);
    EXPECT_TRUE(HasText(OpenStatus().message(), File("dataset.yaml") + ":"));
    WriteBytes(File("dataset.yaml"), "format: sonarmap-dataset\nversion: 1\n  bad: indent\n");
    EXPECT_TRUE(HasText(OpenStatus().message(), File("dataset.yaml") + ":3:"));
}

TEST_F(BadDatasetTest, DuplicateKeyIsAnError) {
    WriteBytes(File("dataset.yaml"), ReadBytes(File("dataset.yaml")) + "sensor: {width: 4}\n");
    EXPECT_TRUE(HasText(OpenStatus().message(), "key 'sensor' appears twice"));
}

TEST_F(BadDatasetTest, MissingSensorKey) {
    Replace("dataset.yaml", "  rate_hz: 7.5\n", "");
    EXPECT_TRUE(HasText(OpenStatus().message(), "missing key 'sensor.rate_hz'"));
    EXPECT_TRUE(HasText(OpenStatus().message(), File("dataset.yaml")));
}

// A misspelt key inside a section is named, with the keys it could have been: read as absent,
// T_sonar_gyro would fall back to identity and turn every gyro rate wrongly, unsaid.
TEST_F(BadDatasetTest, MisspeltSectionKeysAreErrors) {
    Replace("dataset.yaml", "T_sonar_gyro:", "T_sonar_gyr:");
    EXPECT_TRUE(HasText(OpenStatus().message(),
                        "gyro: unknown key 'T_sonar_gyr' (known: file, T_sonar_gyro)"))
        << OpenStatus().ToString();
    EXPECT_TRUE(HasText(OpenStatus().message(), File("dataset.yaml") + ":"));
    Replace("dataset.yaml", "T_sonar_gyr:", "T_sonar_gyro:");
    Replace("dataset.yaml", "T_sonar_gyro:", "file: gyro.csv\n  T_sonar_gyro:");  // file twice
    EXPECT_TRUE(HasText(OpenStatus().message(), "key 'gyro.file' appears twice (first on line"))
        << OpenStatus().ToString();
    Replace("dataset.yaml", "file: gyro.csv\n  T_sonar_gyro:", "T_sonar_gyro:");
    Replace("dataset.yaml", "  rate_hz: 7.5\n", "  rate_hx: 7.5\n");
    EXPECT_TRUE(HasText(OpenStatus().message(), "sensor: unknown key 'rate_hx' (known: width,"))
        << OpenStatus().ToString();
    Replace("dataset.yaml", "  rate_hx: 7.5\n", "  rate_hz: 7.5\n");
    ASSERT_TRUE(OpenStatus().ok()) << OpenStatus().ToString();
    // Top-level keys stay open (docs/dataset.md): another tool's extra entry is no error.
    WriteBytes(File("dataset.yaml"), ReadBytes(File("dataset.yaml")) + "survey: {site: A}\n");
    EXPECT_TRUE(OpenStatus().ok()) << OpenStatus().ToString();
}

TEST_F(BadDatasetTest, OptionalSensorKeysHaveDefaults) {
    Replace("dataset.yaml", "  range_min_m: 0.25\n", "");
    Result<Dataset> dataset = Dataset::Open(dir_.path());
    ASSERT_TRUE(dataset.ok()) << dataset.status().ToString();
    EXPECT_EQ(dataset->info().sensor.range_min_m, 0.3);
}

TEST_F(BadDatasetTest, WrongTypeNamesTheKeyAndLine) {
    Replace("dataset.yaml", "  width: 32", "  width: wide");
    EXPECT_TRUE(HasText(OpenStatus().message(),
                        File("dataset.yaml") + ":4: sensor.width: 'wide' is not an integer"));
    Replace("dataset.yaml", "  width: wide", "  width: 32");
    Replace("dataset.yaml", "  fov_vertical_deg: 40", "  fov_vertical_deg: [40]");
    EXPECT_TRUE(HasText(OpenStatus().message(), "sensor.fov_vertical_deg"));
}

TEST_F(BadDatasetTest, WrongFormatOrVersion) {
    Replace("dataset.yaml", "format: sonarmap-dataset", "format: something-else");
    EXPECT_TRUE(HasText(OpenStatus().message(), ":1: format: expected 'sonarmap-dataset'"));
    Replace("dataset.yaml", "format: something-else", "format: sonarmap-dataset");
    Replace("dataset.yaml", "version: 1", "version: 2");
    EXPECT_TRUE(HasText(OpenStatus().message(), "unsupported version 2"));
}

TEST_F(BadDatasetTest, InvalidSensorModelOrExtrinsic) {
    Replace("dataset.yaml", "  rate_hz: 7.5", "  rate_hz: -1");
    EXPECT_TRUE(HasText(OpenStatus().message(), "rate_hz"));
    Replace("dataset.yaml", "  rate_hz: -1", "  rate_hz: 7.5");
    Replace("dataset.yaml", "T_sonar_camera: [", "T_sonar_camera: [2, ");
    EXPECT_TRUE(HasText(OpenStatus().message(), "prior_odometry.T_sonar_camera"));
}

TEST_F(BadDatasetTest, NonIncreasingStampsInIndex) {
    Replace("scans/index.csv", "2,100.400000002", "2,100.100000000");
    EXPECT_TRUE(HasText(OpenStatus().message(),
                        File("scans/index.csv") +
                            ":4: timestamp 100.100000000 is not after 100.200000001 of line 3"));
}

TEST_F(BadDatasetTest, IndicesOutOfOrder) {
    Replace("scans/index.csv", "2,100.4", "5,100.4");
    EXPECT_TRUE(HasText(OpenStatus().message(), File("scans/index.csv") + ":4: index 5"));
}

TEST_F(BadDatasetTest, ListedScanFileIsMissing) {
    std::filesystem::remove(File("scans/000001.png"));
    EXPECT_EQ(OpenStatus().code(), ErrorCode::kNotFound);
    EXPECT_TRUE(HasText(OpenStatus().message(), File("scans/index.csv") + ":3: scan 1"));
    EXPECT_TRUE(HasText(OpenStatus().message(), "000001.png"));
}

TEST_F(BadDatasetTest, PathsMustStayInsideTheDataset) {
    // A hostile dataset must not make the readers open files elsewhere.
    Replace("scans/index.csv", "scans/000001.png", "../../etc/000001.png");
    EXPECT_EQ(OpenStatus().code(), ErrorCode::kParseError);
    EXPECT_TRUE(HasText(OpenStatus().message(), File("scans/index.csv") + ":3: file"));
    EXPECT_TRUE(HasText(OpenStatus().message(), "inside the dataset folder"));
    Replace("scans/index.csv", "../../etc/000001.png", "scans/000001.png");
    ASSERT_TRUE(OpenStatus().ok()) << OpenStatus().ToString();
    Replace("dataset.yaml", "groundtruth: \"groundtruth.tum\"", "groundtruth: \"/etc/passwd\"");
    EXPECT_TRUE(HasText(OpenStatus().message(), "groundtruth '/etc/passwd' must be a path inside"));
}

TEST_F(BadDatasetTest, MissingOptionalFile) {
    std::filesystem::remove(File("groundtruth.tum"));
    EXPECT_EQ(OpenStatus().code(), ErrorCode::kNotFound);
    EXPECT_TRUE(HasText(OpenStatus().message(), "groundtruth"));
}

TEST_F(BadDatasetTest, WrongImageSizeNamesScanAndFile) {
    ASSERT_TRUE(WriteRangePng(File("scans/000002.png"), RangeImage(16, 8), 0.001).ok());
    Result<Dataset> dataset = Dataset::Open(dir_.path());
    ASSERT_TRUE(dataset.ok());
    Result<Scan> scan = dataset->LoadScan(2);
    ASSERT_FALSE(scan.ok());
    EXPECT_TRUE(HasText(scan.status().message(), "scan 2"));
    EXPECT_TRUE(HasText(scan.status().message(), File("scans/000002.png")));
    EXPECT_TRUE(HasText(scan.status().message(), "expected 32 x 8"));
}

TEST_F(BadDatasetTest, EightBitScanImage) {
    ASSERT_TRUE(WriteBytePng(File("scans/000001.png"), ByteImage(32, 8)).ok());
    Result<Dataset> dataset = Dataset::Open(dir_.path());
    ASSERT_TRUE(dataset.ok());
    Result<Scan> scan = dataset->LoadScan(1);
    ASSERT_FALSE(scan.ok());
    EXPECT_TRUE(HasText(scan.status().message(), "scan 1"));
    EXPECT_TRUE(HasText(scan.status().message(), "16-bit"));
    EXPECT_TRUE(dataset->LoadScan(0).ok());
}

TEST_F(BadDatasetTest, NanInGroundTruth) {
    std::string text = ReadBytes(File("groundtruth.tum"));
    const size_t line3 = text.find('\n', text.find('\n', text.find('\n') + 1) + 1) + 1;
    text.replace(text.find(' ', line3), 1, " nan ");
    WriteBytes(File("groundtruth.tum"), text);
    Result<Dataset> dataset = Dataset::Open(dir_.path());
    ASSERT_TRUE(dataset.ok());
    Result<Trajectory> groundtruth = dataset->LoadGroundTruth();
    ASSERT_FALSE(groundtruth.ok());
    EXPECT_TRUE(HasText(groundtruth.status().message(), File("groundtruth.tum") + ":4:"));
}

TEST_F(BadDatasetTest, TruncatedGroundTruthMesh) {
    const std::string bytes = ReadBytes(File("groundtruth_mesh.ply"));
    WriteBytes(File("groundtruth_mesh.ply"), bytes.substr(0, bytes.size() - 5));
    Result<Dataset> dataset = Dataset::Open(dir_.path());
    ASSERT_TRUE(dataset.ok());
    Result<TriangleMesh> mesh = dataset->LoadGroundTruthMesh();
    ASSERT_FALSE(mesh.ok());
    EXPECT_TRUE(HasText(mesh.status().message(), File("groundtruth_mesh.ply")));
}

TEST_F(BadDatasetTest, BadDepthValue) {
    Replace("depth.csv", "3.001", "deep");
    Result<Dataset> dataset = Dataset::Open(dir_.path());
    ASSERT_TRUE(dataset.ok());
    EXPECT_TRUE(HasText(dataset->LoadDepth().status().message(),
                        File("depth.csv") + ":3: column 'depth_m': 'deep' is not a number"));
}

// Finite values that no sensor reads are corrupt samples: the file, line and column.
TEST_F(BadDatasetTest, DepthAndRatesNoSensorReadsAreErrors) {
    Replace("depth.csv", "3.001", "1e308");
    Result<Dataset> dataset = Dataset::Open(dir_.path());
    ASSERT_TRUE(dataset.ok());
    EXPECT_TRUE(HasText(dataset->LoadDepth().status().message(),
                        File("depth.csv") + ":3: column 'depth_m': 1e+308 m is no depth " +
                            "(expected -100 to 12000 m, positive down)"))
        << dataset->LoadDepth().status().ToString();
    Replace("depth.csv", "1e308", "-101");
    EXPECT_TRUE(HasText(dataset->LoadDepth().status().message(), ":3: column 'depth_m': -101 m"))
        << dataset->LoadDepth().status().ToString();
    Replace("depth.csv", "-101", "10900");
    EXPECT_TRUE(dataset->LoadDepth().ok()) << dataset->LoadDepth().status().ToString();

    Replace("gyro.csv", "99.910000000,0.1,", "99.910000000,-150,");
    EXPECT_TRUE(HasText(dataset->LoadGyro().status().message(),
                        File("gyro.csv") + ":3: column 'wx_rad_s': -150 rad/s is beyond any gyro"))
        << dataset->LoadGyro().status().ToString();
    Replace("gyro.csv", "99.910000000,-150,", "99.910000000,-35,");
    EXPECT_TRUE(dataset->LoadGyro().ok()) << dataset->LoadGyro().status().ToString();
}

TEST_F(BadDatasetTest, BadGyroRowsNameTheFileLineAndColumn) {
    Replace("gyro.csv", "99.910000000,0.1,", "99.910000000,nan,");
    Result<Dataset> dataset = Dataset::Open(dir_.path());
    ASSERT_TRUE(dataset.ok());
    EXPECT_TRUE(HasText(dataset->LoadGyro().status().message(),
                        File("gyro.csv") + ":3: column 'wx_rad_s': 'nan' is not a finite number"))
        << dataset->LoadGyro().status().ToString();
    Replace("gyro.csv", "99.910000000,nan,", "99.890000000,0.1,");
    EXPECT_TRUE(HasText(dataset->LoadGyro().status().message(),
                        File("gyro.csv") + ":3: timestamp 99.890000000 is not after 99.900000000"))
        << dataset->LoadGyro().status().ToString();
    WriteBytes(File("gyro.csv"), "timestamp_s,wx_rad_s,wy_rad_s\n1.0,0,0\n");
    EXPECT_TRUE(HasText(dataset->LoadGyro().status().message(), "wz_rad_s"))
        << dataset->LoadGyro().status().ToString();
    Replace("dataset.yaml", "T_sonar_gyro: [", "T_sonar_gyro: [2, ");
    EXPECT_TRUE(HasText(OpenStatus().message(), "gyro.T_sonar_gyro"));
}

}  // namespace
}  // namespace sonarmap::io
