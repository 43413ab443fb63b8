// sonarmap integrate DATASET --poses FILE.tum --out DIR [--voxel-m V] [--no-cones]
//                    [--no-multipath-filter] [--no-shape-prior] [--no-silence-incidence]
//                    [--eval] [--origin LAT,LON,ALT [--heading-deg H]] [--quiet]
// Maps a dataset from given poses (e.g. its groundtruth.tum): each scan's pose is interpolated
// at its stamp. Writes DIR/mesh.ply (with a per-vertex "confidence"), DIR/map.vdb and
// DIR/report.json (rates, voxels, memory, suppressed echoes; with --eval also the mesh metrics
// against the dataset's ground truth); with --origin also DIR/mesh.georef.json
// (engine/georef.hpp) and an "origin" object in the report.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "engine/cli/commands.hpp"
#include "engine/cli/out_folder.hpp"
#include "engine/cli/progress.hpp"
#include "engine/georef.hpp"
#include "engine/integrate_run.hpp"
#include "engine/mesh_metrics.hpp"
#include "io/atomic_file.hpp"
#include "io/dataset.hpp"
#include "io/ply.hpp"
#include "io/tum.hpp"
#include "volume/sonar_volume.hpp"

namespace sonarmap::cli {
namespace {

struct IntegrateArgs {
    std::string dataset;
    std::string poses;
    std::string out_dir;
    double voxel_m = 0.10;
    bool no_cones = false;
    bool no_multipath_filter = false;
    bool no_silence_incidence = false;
    bool no_spare_surface_band = false;
    bool no_shape_prior = false;
    bool eval = false;
    bool quiet = false;
    size_t max_scans = 0;
    std::string origin;       // LAT,LON,ALT of world (0, 0, 0); empty: not georeferenced
    std::string heading_deg;  // of world +x, clockwise from north; empty: unknown
};

// Peak resident memory of this process (VmHWM), bytes; 0 when unknown.
size_t PeakRssBytes() {
    std::ifstream in("/proc/self/status");
    std::string key;
    while (in >> key) {
        if (key == "VmHWM:") {
            size_t kb = 0;
            in >> kb;
            return kb * 1024;
        }
        in.ignore(1 << 12, '\n');
    }
    return 0;
}

int Fail(const Status& status) {
    std::fprintf(stderr, "sonarmap integrate: %s\n", status.ToString().c_str());
    return kExitBadInput;
}

int RunIntegrate(const IntegrateArgs& args) {
    const Result<std::optional<engine::GeoOrigin>> origin =
        engine::GeoOriginFromArgs(args.origin, args.heading_deg);
    if (!origin.ok()) return Fail(origin.status());
    const Result<io::Dataset> dataset = io::Dataset::Open(args.dataset);
    if (!dataset.ok()) return Fail(dataset.status());
    const Result<Trajectory> poses = io::ReadTum(args.poses);
    if (!poses.ok()) return Fail(poses.status());
    if (poses->empty()) return Fail(InvalidArgument(args.poses + ": no poses"));
    volume::VolumeConfig config;
    config.voxel_size_m = args.voxel_m;
    config.use_cones = !args.no_cones;
    config.raycast_validation = !args.no_multipath_filter;
    config.volumetric_multipath = !args.no_multipath_filter;
    config.silence_incidence = !args.no_silence_incidence;
    config.spare_surface_band = !args.no_spare_surface_band;
    config.validation_cylinders = !args.no_shape_prior;
    config.keep_scans_for_submaps = false;  // fixed poses: nothing will be re-fused
    Result<volume::SonarVolume> volume =
        volume::SonarVolume::Create(config, dataset->info().sensor);
    if (!volume.ok()) return Fail(volume.status());
    Result<OutFolder> out_folder = OutFolder::Make(args.out_dir);
    if (!out_folder.ok()) return Fail(out_folder.status());

    Progress progress("scans", ProgressWanted(args.quiet));
    const Result<engine::IntegrationSummary> run =
        engine::IntegrateDataset(*dataset, *poses, args.poses, &*volume, args.max_scans, {},
                                 [&](size_t done, size_t total) { progress.Update(done, total); });
    progress.Finish();
    if (!run.ok()) return Fail(run.status());
    const size_t n = run->scans;
    const double integrate_s = run->integrate_s, wall_s = run->wall_s;
    const size_t echoes = run->echoes, pixels = run->pixels;
    const size_t fine_blocks = run->fine_blocks, coarse_blocks = run->coarse_blocks;
    const nlohmann::json suppressed_per_scan = run->suppressed_per_scan;

    const auto mesh_start = std::chrono::steady_clock::now();
    const TriangleMesh mesh = volume->ExtractMesh();
    const double mesh_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - mesh_start).count();
    const std::string mesh_path = args.out_dir + "/mesh.ply";
    const std::string map_path = args.out_dir + "/map.vdb";
    const Status mesh_written = io::WritePlyMesh(mesh_path, mesh);
    if (!mesh_written.ok()) return Fail(mesh_written);
    const Status sidecar = engine::UpdateGeorefSidecar(mesh_path, *origin ? &**origin : nullptr);
    if (!sidecar.ok()) return Fail(sidecar);
    const Status map_written = volume->Save(map_path);
    if (!map_written.ok()) return Fail(map_written);

    const volume::VolumeStats vs = volume->Stats();
    nlohmann::json j;
    j["dataset"] = args.dataset;
    j["poses"] = args.poses;
    j["voxel_m"] = args.voxel_m;
    j["cones"] = !args.no_cones;
    j["multipath_filter"] = !args.no_multipath_filter;
    j["silence_incidence"] = !args.no_silence_incidence;
    j["spare_surface_band"] = !args.no_spare_surface_band;
    j["shape_prior"] = !args.no_shape_prior && !args.no_multipath_filter;
    if (*origin) j["origin"] = engine::GeoOriginJson(**origin);
    j["scans"] = n;
    j["integrate_s"] = integrate_s;
    j["wall_s"] = wall_s;
    j["scans_per_s"] = integrate_s > 0 ? n / integrate_s : 0.0;
    j["beams_per_s"] = integrate_s > 0 ? pixels / integrate_s : 0.0;
    j["echoes"] = echoes;
    j["fine_blocks_per_scan"] = n > 0 ? double(fine_blocks) / n : 0.0;
    j["coarse_blocks_per_scan"] = n > 0 ? double(coarse_blocks) / n : 0.0;
    j["tsdf_voxels"] = vs.tsdf_voxels;
    j["occupancy_leaves"] = vs.occupancy_leaves;
    j["occupancy_tiles"] = vs.occupancy_tiles;
    j["grid_memory_bytes"] = vs.grid_memory_bytes;
    j["peak_rss_bytes"] = PeakRssBytes();
    j["suppressed_echoes"] = vs.suppressed_multipath;
    j["suppressed_echoes_per_scan"] = suppressed_per_scan;
    j["mesh_s"] = mesh_s;
    j["mesh_vertices"] = mesh.vertices.size();
    j["mesh_triangles"] = mesh.triangles.size();
    if (args.eval) {
        engine::MeshEvalOptions eval_options;
        eval_options.scan_limit = n;
        const Result<engine::MeshEvaluation> e =
            engine::EvaluateMesh(mesh, *dataset, *poses, eval_options);
        if (!e.ok()) return Fail(e.status());
        j["eval"] = {
            {"mean_distance_m", e->mean_distance_m}, {"median_distance_m", e->median_distance_m},
            {"p95_distance_m", e->p95_distance_m},   {"completeness", e->completeness},
            {"direct_points", e->direct_points},     {"ghost_survival", e->ghost_survival},
            {"ghost_points", e->ghost_points}};
    }
    const Status report = io::WriteFileAtomically(args.out_dir + "/report.json", j.dump(2) + "\n");
    if (!report.ok()) return Fail(report);
    std::printf(
        "integrated %zu scans in %.1f s (%.1f scans/s, %.2f M beams/s integrating)\n"
        "  %zu TSDF voxels, %.1f MB grids, %.1f MB peak RSS, %zu echoes suppressed\n"
        "  mesh: %zu vertices, %zu triangles -> %s, map -> %s\n",
        n, wall_s, j["scans_per_s"].get<double>(), j["beams_per_s"].get<double>() / 1e6,
        vs.tsdf_voxels, vs.grid_memory_bytes / 1e6, PeakRssBytes() / 1e6, vs.suppressed_multipath,
        mesh.vertices.size(), mesh.triangles.size(), mesh_path.c_str(), map_path.c_str());
    if (args.eval) {
        const auto& e = j["eval"];
        std::printf(
            "  eval: mean %.4f m, median %.4f m, completeness %.1f%%, ghosts %.1f%% of %zu\n",
            e["mean_distance_m"].get<double>(), e["median_distance_m"].get<double>(),
            100 * e["completeness"].get<double>(), 100 * e["ghost_survival"].get<double>(),
            e["ghost_points"].get<size_t>());
    }
    out_folder->Keep();
    return kExitOk;
}

}  // namespace

void AddIntegrateCommand(CLI::App& app, CommandList* commands) {
    auto args = std::make_shared<IntegrateArgs>();
    CLI::App* sub = app.add_subcommand(
        "integrate", "Map a dataset from given poses into a mesh (.ply) and a volume (.vdb)");
    sub->add_option("dataset", args->dataset, "Dataset folder")->required();
    sub->add_option("--poses", args->poses, "T_world_sonar trajectory (TUM), e.g. groundtruth.tum")
        ->required();
    sub->add_option("--out", args->out_dir, "Output folder (mesh.ply, map.vdb, report.json)")
        ->required();
    sub->add_option("--voxel-m", args->voxel_m, "Voxel size in metres (0.02 .. 0.5)")
        ->capture_default_str();
    sub->add_flag("--no-cones", args->no_cones, "Thin rays instead of beam cones");
    sub->add_flag("--no-multipath-filter", args->no_multipath_filter,
                  "No raycast validation and no occupancy gating of ghosts");
    sub->add_flag("--no-shape-prior", args->no_shape_prior,
                  "Raycast validation without completing the cylinders it fits (tanks, pipes; "
                  "docs/volume.md, shape prior)");
    sub->add_flag("--no-silence-incidence", args->no_silence_incidence,
                  "Silent beams carve mapped surfaces whatever the angle they meet them at "
                  "(docs/volume.md, Eq. 2c off)");
    sub->add_flag("--no-spare-surface-band", args->no_spare_surface_band,
                  "Echoes farther along a surface carve the voxels at the surface a cone saw "
                  "(docs/volume.md, Eq. 2d off)");
    sub->add_flag("--eval", args->eval,
                  "Score the mesh against the dataset's ground truth into report.json");
    sub->add_flag("--quiet", args->quiet, "No progress line");
    sub->add_option("--max-scans", args->max_scans, "Only the first N scans (0 = all)");
    AddGeoOriginOptions(sub, &args->origin, &args->heading_deg);
    commands->emplace_back(sub, [args] { return RunIntegrate(*args); });
}

}  // namespace sonarmap::cli
