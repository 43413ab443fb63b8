// The subcommands of the `sonarmap` command line. Each Add*Command registers its options on
// the app and appends (its subcommand, the function that runs it and returns the exit code).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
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
void AddMapCommand(CLI::App& app, CommandList* commands);

}  // namespace sonarmap::cli
