// sonarmap mesh MAP.vdb --out FILE.ply|.obj|.stl [--min-weight W] [--min-log-odds L]
//               [--no-occupancy-gate] [--origin LAT,LON,ALT [--heading-deg H]] [--quiet]
// Meshes a saved map again (the map.vdb of map, integrate or listen) without re-running the
// dive: into another format (OBJ, STL for survey and CAD tools), or with other gates (a higher
// --min-weight keeps only well-observed surface, --no-occupancy-gate also keeps what later views
// saw through). With the default gates the mesh is the one the run wrote (volume/meshing.hpp).
// With --origin, FILE's georeferencing sidecar as integrate and map write it (engine/georef.hpp);
// without, a stale sidecar of FILE is removed. The map file's checksum is checked first
// (volume/vdb_io.hpp): a damaged map is refused, never half read.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "engine/cli/commands.hpp"
#include "engine/georef.hpp"
#include "io/mesh_writers.hpp"
#include "volume/meshing.hpp"
#include "volume/sonar_volume.hpp"

namespace sonarmap::cli {
namespace {

struct MeshArgs {
    std::string map;
    std::string out;
    double min_weight = volume::MeshOptions{}.min_weight;
    double min_log_odds = volume::MeshOptions{}.min_log_odds;
    bool no_occupancy_gate = false;
    bool quiet = false;
    std::string origin;       // LAT,LON,ALT of world (0, 0, 0); empty: not georeferenced
    std::string heading_deg;  // of world +x, clockwise from north; empty: unknown
};

int Fail(const std::string& message) {
    std::fprintf(stderr, "sonarmap mesh: %s\n", message.c_str());
    return kExitBadInput;
}

int RunMesh(const MeshArgs& args) {
    // Everything that can be refused without the map is refused before it is read.
    const std::string format = io::MeshFormatProblem(args.out);
    if (!format.empty()) return Fail(format);
    if (!std::isfinite(args.min_weight) || args.min_weight < 0.0) {
        return Fail("--min-weight " + std::to_string(args.min_weight) +
                    ": expected a finite weight >= 0");
    }
    if (!std::isfinite(args.min_log_odds)) return Fail("--min-log-odds must be finite");
    const Result<std::optional<engine::GeoOrigin>> origin =
        engine::GeoOriginFromArgs(args.origin, args.heading_deg);
    if (!origin.ok()) return Fail(origin.status().message());

    const Result<volume::SonarVolume> map = volume::SonarVolume::Load(args.map);
    if (!map.ok()) return Fail(map.status().message());
    volume::MeshOptions options;
    options.min_weight = args.min_weight;
    options.min_log_odds = args.min_log_odds;
    options.gate_occupancy = !args.no_occupancy_gate;
    const TriangleMesh mesh = map->ExtractMesh(options);
    const Status written = io::WriteMesh(args.out, mesh);
    if (!written.ok()) return Fail(written.message());
    const Status sidecar = engine::UpdateGeorefSidecar(args.out, *origin ? &**origin : nullptr);
    if (!sidecar.ok()) return Fail(sidecar.message());
    if (mesh.triangles.empty()) {
        // Not an error (a map of open water has no surface), but never a silent empty file.
        char gates[96];
        std::snprintf(gates, sizeof(gates),
                      args.no_occupancy_gate ? "min weight %g" : "min weight %g, min log-odds %g",
                      args.min_weight, args.min_log_odds);
        std::fprintf(stderr, "sonarmap mesh: warning: no surface passes the gates (%s)\n", gates);
    }
    if (!args.quiet) {
        std::printf("mesh: %zu vertices, %zu triangles -> %s (%.3g m voxels)\n",
                    mesh.vertices.size(), mesh.triangles.size(), args.out.c_str(),
                    map->config().voxel_size_m);
    }
    return kExitOk;
}

}  // namespace

void AddMeshCommand(CLI::App& app, CommandList* commands) {
    auto args = std::make_shared<MeshArgs>();
    CLI::App* sub = app.add_subcommand(
        "mesh", "Mesh a saved map (map.vdb) again: into .ply, .obj or .stl, with chosen gates");
    sub->add_option("map", args->map, "The map: a .vdb written by map, integrate or listen")
        ->required();
    sub->add_option("--out", args->out, "Mesh file; the format by its extension (.ply, .obj, .stl)")
        ->required();
    sub->add_option("--min-weight", args->min_weight,
                    "TSDF weight every corner of a meshed cell needs (higher: only well-observed "
                    "surface)")
        ->capture_default_str();
    sub->add_option("--min-log-odds", args->min_log_odds,
                    "Occupancy log-odds one corner of a meshed cell needs (-1.0: drop only what "
                    "later views saw through)")
        ->capture_default_str();
    sub->add_flag("--no-occupancy-gate", args->no_occupancy_gate,
                  "Mesh the TSDF's zero crossing whatever the occupancy says (ghosts included)");
    sub->add_flag("--quiet", args->quiet, "No summary line");
    AddGeoOriginOptions(sub, &args->origin, &args->heading_deg);
    commands->emplace_back(sub, [args] { return RunMesh(*args); });
}

}  // namespace sonarmap::cli
