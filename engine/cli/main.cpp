// sonarmap: volumetric mapping for compact 3D sonar. `sonarmap --help` lists the subcommands.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <new>
#include <string>

#include "engine/cli/commands.hpp"
#include "engine/cli/usage_error.hpp"

int main(int argc, char** argv) {
    using namespace sonarmap::cli;
    CLI::App app{"sonarmap: volumetric mapping for compact 3D sonar (Water Linked Sonar 3D-15)"};
    app.require_subcommand(1);
    app.set_version_flag("--version", std::string("sonarmap ") + SONARMAP_VERSION);

    CommandList commands;
    AddSimulateCommand(app, &commands);
    AddOdometryCommand(app, &commands);
    AddIntegrateCommand(app, &commands);
    AddMeshCommand(app, &commands);
    AddMapCommand(app, &commands);
    AddEvalCommand(app, &commands);
    AddRenderCommand(app, &commands);
    AddBenchCommand(app, &commands);
    AddConvertCommand(app, &commands);
    AddListenCommand(app, &commands);
    AddReplayCommand(app, &commands);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return ExitOnParseError(app, e, "sonarmap");
    }
    try {
        for (const auto& [sub, run] : commands) {
            if (sub->parsed()) return run();
        }
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "sonarmap: out of memory\n");
        return kExitInternal;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "sonarmap: internal error: %s\n", e.what());
        return kExitInternal;
    }
    return kExitOk;
}
