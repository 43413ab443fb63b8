// sonarmap render OUT_DIR [--truth DATASET] [--color height|confidence] [--size WxH] [--quiet]
// The pictures of a mapped dive (render/dive.hpp): render_top.png, render_perspective.png and,
// with --truth, render_error.png, written into OUT_DIR. `sonarmap map` calls the same at its end
// unless --no-render.
#include <cstdio>
#include <memory>
#include <string>

#include "engine/cli/commands.hpp"
#include "render/dive.hpp"

namespace sonarmap::cli {

int RenderPictures(const char* command, const RenderRequest& request) {
    auto fail = [command](const Status& status) {
        std::fprintf(stderr, "sonarmap %s: %s\n", command, status.ToString().c_str());
        return kExitBadInput;
    };
    render::DiveRenderOptions options;
    if (request.color == "height") {
        options.color_by = render::ColorBy::kHeight;
    } else if (request.color == "confidence") {
        options.color_by = render::ColorBy::kConfidence;
    } else {
        return fail(InvalidArgument("--color '" + request.color + "': height or confidence"));
    }
    const Result<render::ImageSize> size = render::ParseImageSize(request.size);
    if (!size.ok()) return fail(size.status());
    options.size = *size;

    const Result<render::DiveInputs> inputs = render::LoadDive(request.out_dir, request.truth);
    if (!inputs.ok()) return fail(inputs.status());
    const Result<render::DiveRenderSummary> summary =
        render::RenderDive(*inputs, options, request.out_dir);
    if (!summary.ok()) return fail(summary.status());
    if (!request.quiet) {
        for (const std::string& note : inputs->notes) std::printf("  render: %s\n", note.c_str());
        std::printf("  pictures:");
        for (const std::string& file : summary->files) std::printf(" %s", file.c_str());
        std::printf("\n");
    }
    return kExitOk;
}

void AddRenderCommand(CLI::App& app, CommandList* commands) {
    auto request = std::make_shared<RenderRequest>();
    CLI::App* sub = app.add_subcommand(
        "render", "PNG pictures of a mapped dive: top and perspective views, error plot");
    sub->add_option("out_dir", request->out_dir, "Output folder of `sonarmap map`")->required();
    sub->add_option("--truth", request->truth,
                    "Dataset whose groundtruth.tum is drawn and compared (render_error.png)");
    sub->add_option("--color", request->color, "Mesh colour: height or confidence")
        ->check(CLI::IsMember({"height", "confidence"}))
        ->capture_default_str();
    sub->add_option("--size", request->size, "Picture size WxH in pixels")->capture_default_str();
    sub->add_flag("--quiet", request->quiet, "Print nothing but errors");
    commands->emplace_back(sub, [request] { return RenderPictures("render", *request); });
}

}  // namespace sonarmap::cli
