// sonarmap listen --udp ADDR:PORT [--multicast] --out DIR [--max-scans N] [--idle-timeout-s S]
//                 [--voxel-m V] [--no-loops] [--no-render] [--quiet]
// Live mapping from a Sonar 3D-15 (or `sonarmap replay`): Range Image Protocol datagrams are
// received on ADDR:PORT (with --multicast, ADDR is a group joined on all interfaces; the
// sensor's default is 224.0.0.96:4747), every good packet is appended to DIR/recording.sonar
// (written as recording.sonar.part, renamed at the end), and each scan (a RangeImage and its
// strength image, io/sonar_file.hpp) is pushed into engine::Pipeline as it is complete, online
// (the volume is integrated as scans arrive). The pipeline takes its sensor model from the
// first scan; later scans of another geometry are skipped with a warning. Ctrl-C (SIGINT),
// SIGTERM, --max-scans or --idle-timeout-s (no datagram for that long, after the first) end
// it: the pipeline finishes and DIR gets what `map` writes (trajectory.tum, mesh.ply, map.vdb,
// report.json, render_*.png). Port 0 picks a free port; "listening on ADDR:PORT" on stdout
// says which. Warnings go to stderr, one a line.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include "engine/cli/commands.hpp"
#include "engine/cli/progress.hpp"
#include "engine/cli/sonar_input.hpp"
#include "engine/pipeline.hpp"
#include "io/rip_packet.hpp"
#include "io/sonar_file.hpp"
#include "io/sonar_recorder.hpp"
#include "io/udp.hpp"

namespace sonarmap::cli {
namespace {

struct ListenArgs {
    std::string udp;
    bool multicast = false;
    std::string out_dir;
    size_t max_scans = 0;       // 0: no limit
    double idle_timeout_s = 0;  // 0: wait for a signal
    double voxel_m = 0.10;
    bool no_loops = false;
    bool no_render = false;
    bool quiet = false;
};

volatile std::sig_atomic_t g_stop = 0;
extern "C" void OnStopSignal(int) { g_stop = 1; }

int Fail(const Status& status) {
    std::fprintf(stderr, "sonarmap listen: %s\n", status.ToString().c_str());
    return kExitBadInput;
}

void Warn(const std::string& message) {
    std::fprintf(stderr, "sonarmap listen: warning: %s\n", message.c_str());
}

constexpr size_t kListedBadDatagrams = 20;  // warned one by one; past it only counted

// The receive loop's state: the recorder, the assembler and the pipeline (made at the first
// scan, from its geometry).
class Listener {
  public:
    Listener(const ListenArgs& args, io::SonarRecorder recorder)
        : args_(args), recorder_(std::move(recorder)) {}

    // One datagram: recorded when it is a good packet, then decoded and its scans pushed.
    Status OnDatagram(const std::string& datagram) {
        ++datagrams_;
        Result<io::RipFrame> frame = io::ParseRipDatagram(datagram);
        if (!frame.ok()) {
            // A flood (another device on the port) would bury everything else: the first ones
            // are listed, the rest only counted (the summary gives the count).
            ++bad_datagrams_;
            if (bad_datagrams_ <= kListedBadDatagrams) {
                Warn("datagram " + std::to_string(datagrams_) +
                     " skipped: " + frame.status().message() +
                     (bad_datagrams_ == kListedBadDatagrams
                          ? " (further bad datagrams are counted, not listed)"
                          : ""));
            }
            return Status::Ok();
        }
        frame->offset = recorder_.bytes();  // diagnostics name the offset in the recording
        SONARMAP_RETURN_IF_ERROR(recorder_.Append(datagram));
        std::vector<io::SonarScan> scans;
        std::vector<io::RipDiagnostic> diagnostics;
        assembler_.AddFrame(*frame, &scans, &diagnostics);
        Report(diagnostics);
        return Push(std::move(scans));
    }

    Status Flush() {
        std::vector<io::SonarScan> scans;
        std::vector<io::RipDiagnostic> diagnostics;
        assembler_.Flush(&scans, &diagnostics);
        Report(diagnostics);
        return Push(std::move(scans));
    }

    Status Push(std::vector<io::SonarScan> scans) {
        for (io::SonarScan& s : scans) {
            if (!pipeline_) {
                engine::PipelineConfig config;
                const double rate_hz = s.geometry.fov_horizontal_deg > 60.0 ? 5.0 : 20.0;
                config.sensor = io::SonarSensorModel(s.geometry, rate_hz);
                config.loops = !args_.no_loops;
                config.volume_config.voxel_size_m = args_.voxel_m;
                Result<engine::Pipeline> made = engine::Pipeline::Create(config);
                if (!made.ok()) return made.status();
                pipeline_ = std::move(made).value();
                geometry_ = s.geometry;
            }
            if (!s.geometry.SameImaging(*geometry_)) {
                Warn(recorder_.path() + ": byte offset " + std::to_string(s.offset) + ": scan of " +
                     s.geometry.ToString() + " skipped; the map is " + geometry_->ToString());
                continue;
            }
            Result<engine::PipelineStep> step = pipeline_->PushScan(std::move(s.scan));
            if (!step.ok()) {
                Warn("scan skipped: " + step.status().message());
                continue;
            }
            ++scans_;
        }
        return Status::Ok();
    }

    size_t scans() const { return scans_; }
    size_t datagrams() const { return datagrams_; }
    size_t bad_datagrams() const { return bad_datagrams_; }
    engine::Pipeline* pipeline() { return pipeline_ ? &*pipeline_ : nullptr; }
    io::SonarRecorder& recorder() { return recorder_; }
    const io::SonarStats& stats() const { return assembler_.stats(); }

  private:
    void Report(const std::vector<io::RipDiagnostic>& diagnostics) {
        PrintSonarDiagnostics("listen", recorder_.path(), diagnostics);
    }

    const ListenArgs& args_;
    io::SonarRecorder recorder_;
    io::SonarScanAssembler assembler_;
    std::optional<engine::Pipeline> pipeline_;
    std::optional<io::SonarGeometry> geometry_;
    size_t scans_ = 0;
    size_t datagrams_ = 0;
    size_t bad_datagrams_ = 0;
};

int RunListen(const ListenArgs& args) {
    const Result<io::UdpEndpoint> endpoint = io::ParseUdpEndpoint(args.udp);
    if (!endpoint.ok()) return Fail(endpoint.status());
    std::error_code ec;
    std::filesystem::create_directories(args.out_dir, ec);
    if (ec) return Fail(IoError(args.out_dir + ": cannot create: " + ec.message()));
    Result<io::UdpSocket> socket = io::UdpSocket::Bind(*endpoint, args.multicast);
    if (!socket.ok()) return Fail(socket.status());
    Result<io::SonarRecorder> recorder =
        io::SonarRecorder::Create(args.out_dir + "/recording.sonar");
    if (!recorder.ok()) return Fail(recorder.status());
    Listener listener(args, std::move(recorder).value());

    g_stop = 0;
    std::signal(SIGINT, OnStopSignal);
    std::signal(SIGTERM, OnStopSignal);
    std::printf("listening on %s%s\n", socket->local().ToString().c_str(),
                args.multicast ? " (multicast)" : "");
    std::fflush(stdout);

    const auto start = std::chrono::steady_clock::now();
    auto last = start;
    Progress progress("scans", ProgressWanted(args.quiet));
    const char* why = "interrupted";
    while (!g_stop) {
        Result<std::optional<std::string>> datagram = socket->Receive(0.2);
        if (!datagram.ok()) return Fail(datagram.status());
        const auto now = std::chrono::steady_clock::now();
        if (!*datagram) {
            const double idle_s = std::chrono::duration<double>(now - last).count();
            if (args.idle_timeout_s > 0 && listener.datagrams() > 0 &&
                idle_s >= args.idle_timeout_s) {
                why = "idle";
                break;
            }
            continue;
        }
        last = now;
        const Status handled = listener.OnDatagram(**datagram);
        if (!handled.ok()) return Fail(handled);
        progress.Update(listener.scans(), std::max(listener.scans(), args.max_scans));
        if (args.max_scans > 0 && listener.scans() >= args.max_scans) {
            why = "max scans";
            break;
        }
    }
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    progress.Finish();
    // Finish and save everything, whatever ended the loop.
    Status flushed = listener.Flush();
    if (!flushed.ok()) Warn(flushed.message());
    const Status recorded = listener.recorder().Finish();
    if (!recorded.ok()) return Fail(recorded);
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("stopped (%s): %zu datagrams (%zu bad), %zu packets recorded in %s\n", why,
                listener.datagrams(), listener.bad_datagrams(), listener.recorder().packets(),
                listener.recorder().path().c_str());
    engine::Pipeline* pipeline = listener.pipeline();
    if (pipeline == nullptr || pipeline->ScanCount() == 0) {
        return Fail(InvalidArgument("no scan received on " + socket->local().ToString() +
                                    ": nothing to map (the recording is kept)"));
    }
    const Status finished = pipeline->Finish();
    if (!finished.ok()) return Fail(finished);
    engine::SaveOptions save;
    save.dataset = "udp://" + socket->local().ToString();
    save.wall_s = wall_s;
    const Status saved = pipeline->Save(args.out_dir, save);
    if (!saved.ok()) return Fail(saved);
    const engine::PipelineSummary s = pipeline->Summary();
    std::printf(
        "mapped %zu scans (%zu keyframes); outputs in %s (recording.sonar, "
        "trajectory.tum, mesh.ply, map.vdb, report.json)\n",
        s.odometry.scans, s.odometry.keyframes, args.out_dir.c_str());
    if (!args.no_render) {
        RenderRequest render;
        render.out_dir = args.out_dir;
        render.quiet = args.quiet;
        RenderPictures("listen: warning: no pictures", render);
    }
    return kExitOk;
}

}  // namespace

void AddListenCommand(CLI::App& app, CommandList* commands) {
    auto args = std::make_shared<ListenArgs>();
    CLI::App* sub = app.add_subcommand(
        "listen", "Live: map Range Image Protocol packets from UDP and record them (.sonar)");
    sub->add_option("--udp", args->udp, "ADDR:PORT to receive on (port 0: any free port)")
        ->required();
    sub->add_flag("--multicast", args->multicast, "ADDR is a multicast group to join");
    sub->add_option("--out", args->out_dir, "Output folder")->required();
    sub->add_option("--max-scans", args->max_scans, "Stop after this many scans (0: no limit)");
    sub->add_option("--idle-timeout-s", args->idle_timeout_s,
                    "Stop when no datagram came for this long, after the first (0: never)");
    sub->add_option("--voxel-m", args->voxel_m, "Voxel size in metres")->capture_default_str();
    sub->add_flag("--no-loops", args->no_loops, "No loop closure");
    sub->add_flag("--no-render", args->no_render, "No pictures");
    sub->add_flag("--quiet", args->quiet, "No progress line");
    commands->emplace_back(sub, [args] { return RunListen(*args); });
}

}  // namespace sonarmap::cli
