// sonarmap convert INPUT --out DATASET [--quiet]
// Converts a recording into a dataset folder (docs/dataset.md) that `map` reads. The input's
// kind picks the converter, one function each (KindOf below):
//   FILE.sonar  Water Linked Range Image Protocol recording (io/sonar_dataset.hpp,
//               docs/sonar_files.md): range images, strength images, the sensor geometry.
//   FILE.bag    ROS 1 bag: --cloud-topic T [--prior-topic T] [--depth-topic T] [--imu-topic T]
//               (engine/cli/convert_clouds.hpp, docs/converters.md).
//   DIRECTORY   a folder of PCD / PLY / XYZ scans with a stamps file (the same files).
// Warnings about skipped input (each naming a byte offset) go to stderr, one a line; bad input
// is one line on stderr and exit code 1.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <system_error>

#include "engine/cli/commands.hpp"
#include "engine/cli/convert_clouds.hpp"
#include "engine/cli/sonar_input.hpp"

namespace sonarmap::cli {
namespace {

struct ConvertArgs {
    std::string input;
    std::string out_dir;
    bool quiet = false;
    CloudConvertArgs clouds;  // bags and point-cloud folders
};

enum class InputKind { kSonar, kBag, kScanFolder, kUnknown };

InputKind KindOf(const std::string& input) {
    std::error_code ec;
    if (std::filesystem::is_directory(input, ec)) return InputKind::kScanFolder;
    const std::string ext = std::filesystem::path(input).extension().string();
    if (ext == ".sonar") return InputKind::kSonar;
    if (ext == ".bag") return InputKind::kBag;
    return InputKind::kUnknown;
}

int Fail(const std::string& message) {
    std::fprintf(stderr, "sonarmap convert: %s\n", message.c_str());
    return kExitBadInput;
}

int ConvertSonar(const ConvertArgs& args) {
    const Result<SonarConversion> converted =
        ConvertSonarRecording("convert", args.input, args.out_dir, args.quiet);
    if (!converted.ok()) return Fail(converted.status().ToString());
    if (!args.quiet) {
        std::printf("converted %zu scans (%zu with strength) from %s into %s\n",
                    converted->summary.scans, converted->summary.strength_images,
                    args.input.c_str(), args.out_dir.c_str());
    }
    return kExitOk;
}

int ConvertBag(const ConvertArgs& args) {
    return ConvertBagInput(args.input, args.out_dir, args.quiet, args.clouds);
}

int ConvertScanFolder(const ConvertArgs& args) {
    return ConvertCloudFolderInput(args.input, args.out_dir, args.quiet, args.clouds);
}

int RunConvert(const ConvertArgs& args) {
    switch (KindOf(args.input)) {
        case InputKind::kSonar:
            return ConvertSonar(args);
        case InputKind::kBag:
            return ConvertBag(args);
        case InputKind::kScanFolder:
            return ConvertScanFolder(args);
        case InputKind::kUnknown:
            break;
    }
    return Fail(args.input + ": unknown input kind (expected FILE.sonar, FILE.bag or a folder)");
}

}  // namespace

void AddConvertCommand(CLI::App& app, CommandList* commands) {
    auto args = std::make_shared<ConvertArgs>();
    CLI::App* sub = app.add_subcommand(
        "convert", "A recording (FILE.sonar, FILE.bag or a folder of scans) to a dataset folder");
    sub->add_option("input", args->input, "FILE.sonar, FILE.bag or a folder of scans")->required();
    sub->add_option("--out", args->out_dir, "Dataset folder to write")->required();
    sub->add_flag("--quiet", args->quiet, "No progress or summary");
    AddCloudConvertOptions(sub, &args->clouds);
    commands->emplace_back(sub, [args] { return RunConvert(*args); });
}

}  // namespace sonarmap::cli
