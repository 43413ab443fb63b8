// Georeferencing (engine/georef.hpp): --origin parsing and validation, the ENU rotation of a
// heading, and the sidecar written next to a mesh by Pipeline::Save.
#include "engine/georef.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/pipeline.hpp"

namespace sonarmap::engine {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
    return fs::temp_directory_path() /
           ("sonarmap_georef_test_" + name + "_" + std::to_string(::getpid()));
}

nlohmann::json ReadJson(const fs::path& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return nlohmann::json::parse(s.str());
}

TEST(GeorefTest, ParsesLatLonAlt) {
    const Result<GeoOrigin> o = ParseGeoOrigin("59.9139, 10.7522,-3.5");
    ASSERT_TRUE(o.ok()) << o.status().ToString();
    EXPECT_DOUBLE_EQ(o->latitude_deg, 59.9139);
    EXPECT_DOUBLE_EQ(o->longitude_deg, 10.7522);
    EXPECT_DOUBLE_EQ(o->altitude_m, -3.5);
    EXPECT_FALSE(o->heading_deg);
    const Result<GeoOrigin> edges = ParseGeoOrigin("-90,180,0", "359.5");
    ASSERT_TRUE(edges.ok()) << edges.status().ToString();
    EXPECT_DOUBLE_EQ(*edges->heading_deg, 359.5);
}

TEST(GeorefTest, RejectsBadOriginsWithTheReason) {
    const struct {
        const char* origin;
        const char* heading;
        const char* why;
    } cases[] = {
        {"", "", "expected LAT,LON,ALT"},
        {"59.9,10.7", "", "found 2 fields"},
        {"59.9,10.7,0,4", "", "found 4 fields"},
        {"nan,10.7,0", "", "latitude 'nan' is not a finite number"},
        {"59.9,inf,0", "", "longitude 'inf' is not a finite number"},
        {"59.9,10.7,abc", "", "altitude 'abc'"},
        {"59.9,10.7,", "", "altitude ''"},
        {"59.9N,10.7E,0", "", "latitude '59.9N'"},
        {"1e400,0,0", "", "latitude"},
        {"91,0,0", "", "latitude 91 is outside [-90, 90]"},
        {"0,-180.5,0", "", "longitude -180.5 is outside [-180, 180]"},
        {"0,0,20000", "", "altitude 20000 is outside"},
        {"0,0,0", "360", "heading 360 is outside [0, 360)"},
        {"0,0,0", "-1", "heading -1 is outside"},
        {"0,0,0", "nan", "heading 'nan' is not a finite number"},
        {"0,0,0", "north", "heading 'north'"},
    };
    for (const auto& c : cases) {
        const Result<GeoOrigin> o = ParseGeoOrigin(c.origin, c.heading);
        ASSERT_FALSE(o.ok()) << c.origin << " / " << c.heading;
        EXPECT_NE(o.status().message().find(c.why), std::string::npos)
            << c.origin << " / " << c.heading << ": " << o.status().message();
    }
    EXPECT_FALSE(GeoOriginFromArgs("", "45").ok());  // a heading alone
    const auto none = GeoOriginFromArgs("", "");
    ASSERT_TRUE(none.ok());
    EXPECT_FALSE(*none);
}

// Eq. (1): heading 90 deg is x east (the identity); 0 deg is x north, y west; 30 deg puts world
// +x at (sin 30, cos 30) in (east, north).
TEST(GeorefTest, HeadingGivesTheEnuRotation) {
    GeoOrigin o;
    EXPECT_FALSE(EnuFromWorld(o));
    o.heading_deg = 90.0;
    EXPECT_TRUE(EnuFromWorld(o)->isApprox(Eigen::Matrix3d::Identity(), 1e-12));
    o.heading_deg = 0.0;
    EXPECT_TRUE((*EnuFromWorld(o) * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY()));
    EXPECT_TRUE((*EnuFromWorld(o) * Eigen::Vector3d::UnitY()).isApprox(-Eigen::Vector3d::UnitX()));
    o.heading_deg = 30.0;
    const Eigen::Matrix3d R = *EnuFromWorld(o);
    EXPECT_TRUE((R * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d(0.5, std::sqrt(0.75), 0)));
    EXPECT_TRUE((R * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitZ()));
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
}

TEST(GeorefTest, SidecarNextToTheMeshParses) {
    const fs::path dir = TempDir("sidecar");
    fs::create_directories(dir);
    EXPECT_EQ(GeorefSidecarPath((dir / "mesh.ply").string()), (dir / "mesh.georef.json").string());
    GeoOrigin o = *ParseGeoOrigin("-33.85,151.21,0.5", "45");
    ASSERT_TRUE(WriteGeorefSidecar((dir / "mesh.ply").string(), o).ok());
    const nlohmann::json j = ReadJson(dir / "mesh.georef.json");
    EXPECT_EQ(j["format"], "sonarmap-georef");
    EXPECT_EQ(j["mesh"], "mesh.ply");
    EXPECT_DOUBLE_EQ(j["origin"]["latitude_deg"].get<double>(), -33.85);
    EXPECT_DOUBLE_EQ(j["origin"]["longitude_deg"].get<double>(), 151.21);
    EXPECT_DOUBLE_EQ(j["origin"]["altitude_m"].get<double>(), 0.5);
    EXPECT_DOUBLE_EQ(j["heading_deg"].get<double>(), 45.0);
    EXPECT_NEAR(j["R_enu_world"][0][0].get<double>(), std::sqrt(0.5), 1e-12);
    EXPECT_FALSE(j["sonarmap_version"].get<std::string>().empty());

    o.heading_deg.reset();
    ASSERT_TRUE(WriteGeorefSidecar((dir / "mesh.ply").string(), o).ok());
    const nlohmann::json unknown = ReadJson(dir / "mesh.georef.json");
    EXPECT_TRUE(unknown["R_enu_world"].is_null());
    EXPECT_NE(unknown["heading"].get<std::string>().find("unknown"), std::string::npos);

    o.latitude_deg = std::nan("");
    EXPECT_FALSE(WriteGeorefSidecar((dir / "bad.ply").string(), o).ok());
    EXPECT_FALSE(fs::exists(dir / "bad.georef.json"));
    fs::remove_all(dir);
}

// What `sonarmap map --origin` does: Pipeline::Save puts the origin in report.json and the
// sidecar next to mesh.ply (a pipeline that saw no scans still writes its files).
TEST(GeorefTest, PipelineSaveWritesTheSidecarAndTheReportOrigin) {
    const fs::path dir = TempDir("pipeline");
    fs::remove_all(dir);
    Result<Pipeline> pipeline = Pipeline::Create(PipelineConfig{});
    ASSERT_TRUE(pipeline.ok()) << pipeline.status().ToString();
    const GeoOrigin origin = *ParseGeoOrigin("10,20,-1");
    SaveOptions save;
    save.origin = &origin;
    const Status saved = pipeline->Save(dir.string(), save);
    ASSERT_TRUE(saved.ok()) << saved.ToString();
    ASSERT_TRUE(fs::exists(dir / "mesh.ply"));
    const nlohmann::json sidecar = ReadJson(dir / "mesh.georef.json");
    EXPECT_DOUBLE_EQ(sidecar["origin"]["longitude_deg"].get<double>(), 20.0);
    EXPECT_TRUE(sidecar["heading_deg"].is_null());
    const nlohmann::json report = ReadJson(dir / "report.json");
    EXPECT_DOUBLE_EQ(report["origin"]["latitude_deg"].get<double>(), 10.0);
    EXPECT_DOUBLE_EQ(report["origin"]["altitude_m"].get<double>(), -1.0);

    // Saved again without an origin: the stale sidecar goes with the old mesh.
    ASSERT_TRUE(pipeline->Save(dir.string()).ok());
    EXPECT_FALSE(fs::exists(dir / "mesh.georef.json"));
    EXPECT_FALSE(ReadJson(dir / "report.json").contains("origin"));
    fs::remove_all(dir);
}

}  // namespace
}  // namespace sonarmap::engine
