// The subcommands of the `sonarmap` command line. Each Add*Command registers its options on
// the app and appends (its subcommand, the function that runs it and returns the exit code).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace sonarmap::cli {

using Command = std::function<int()>;
using CommandList = std::vector<std::pair<CLI::App*, Command>>;

// Exit codes shared by all subcommands.
constexpr int kExitOk = 0;
constexpr int kExitBadInput = 1;  // the input or an option was unusable: one line says why
constexpr int kExitInternal = 3;  // a bug

void AddSimulateCommand(CLI::App& app, CommandList* commands);
void AddOdometryCommand(CLI::App& app, CommandList* commands);
void AddIntegrateCommand(CLI::App& app, CommandList* commands);
void AddMeshCommand(CLI::App& app, CommandList* commands);
void AddMapCommand(CLI::App& app, CommandList* commands);
void AddEvalCommand(CLI::App& app, CommandList* commands);
void AddRenderCommand(CLI::App& app, CommandList* commands);
void AddBenchCommand(CLI::App& app, CommandList* commands);
void AddConvertCommand(CLI::App& app, CommandList* commands);
void AddListenCommand(CLI::App& app, CommandList* commands);
void AddReplayCommand(CLI::App& app, CommandList* commands);

// --origin LAT,LON,ALT and --heading-deg H of `map` and `integrate`, as strings for
// engine::GeoOriginFromArgs (which checks them).
inline void AddGeoOriginOptions(CLI::App* sub, std::string* origin, std::string* heading_deg) {
    sub->add_option("--origin", *origin,
                    "LAT,LON,ALT (WGS84 degrees, metres) of the world origin: into report.json "
                    "and mesh.georef.json");
    sub->add_option("--heading-deg", *heading_deg,
                    "Heading of the world +x axis, degrees clockwise from true north (with "
                    "--origin)");
}

// What `sonarmap render` draws (engine/cli/render_command.cpp); `map` renders its output folder
// the same way at its end.
struct RenderRequest {
    std::string out_dir;
    std::string truth;  // a dataset with groundtruth.tum, or empty
    std::string color = "height";
    std::string size = "1024x768";
    bool quiet = false;
};
// Renders the pictures and lists them on stdout (unless quiet); on an error one line on stderr
// starting "sonarmap <command>: ". Returns the exit code.
int RenderPictures(const char* command, const RenderRequest& request);

}  // namespace sonarmap::cli
