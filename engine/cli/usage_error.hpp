// A command line that does not parse (a missing argument, an unknown option, a value its check
// refuses) as the project's other bad input: one line on stderr naming the command, exit code 1.
// CLI11 itself prints two lines and exits 105-109; --help and --version still print and exit 0.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>

namespace sonarmap::cli {

// `name` is how the user called the program ("sonarmap"); the parsed subcommands follow it.
inline int ExitOnParseError(const CLI::App& app, const CLI::ParseError& error, std::string name) {
    if (error.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) {
        return app.exit(error);  // --help, --help-all, --version
    }
    for (const CLI::App* sub = &app; sub != nullptr;) {
        const auto parsed = sub->get_subcommands();
        sub = parsed.empty() ? nullptr : parsed.front();
        if (sub != nullptr) name += " " + sub->get_name();
    }
    std::fprintf(stderr, "%s: %s (%s --help lists the options)\n", name.c_str(), error.what(),
                 name.c_str());
    return 1;  // kExitBadInput (engine/cli/commands.hpp)
}

}  // namespace sonarmap::cli
