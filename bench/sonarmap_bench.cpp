// sonarmap_bench: the benchmark harness behind `sonarmap bench` (issue 8).
//   sonarmap_bench --suite quick|full --out DIR [--data-dir DIR] [--scenes A,B] [--seeds 1,2]
//                  [--modes vio,sonar_odom,...] [--groups accuracy,ablation,scaling,peers]
//                  [--runs SUBSTRING,...] [--jobs N] [--peer-scans N] [--icp-scans N] [--rerun]
//                  [--update-docs FILE] [--quiet]
//   sonarmap_bench check DIR [--suite quick|full] [selection options]
//   sonarmap_bench run-one --spec FILE --dataset DIR --run-dir DIR --result FILE
//                          [--parent-pid PID]   (internal: ends when PID does)
// Simulates the suite's datasets into the data dir (default DIR/data; cached between runs),
// runs each selected run in a child process (peak RSS from wait4; --jobs at a time, the peer
// runs one at a time after the others), merges the figures into
// DIR/results.json (runs already there and ok are kept unless --rerun, so a long suite can be
// run in pieces), and writes DIR/report.md and the PNG plots. --update-docs replaces the part
// of FILE between the markers "<!-- sonarmap bench: begin -->" and "<!-- sonarmap bench: end
// -->" with the report. A separate executable so that the peers (OctoMap, Open3D, PCL) never
// link into the `sonarmap` command line.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bench/harness/check.hpp"
#include "bench/harness/children.hpp"
#include "bench/harness/datasets.hpp"
#include "bench/harness/machine.hpp"
#include "bench/harness/report.hpp"
#include "bench/harness/run_one.hpp"
#include "bench/harness/suite.hpp"
#include "bench/peers/peers.hpp"
#include "engine/cli/progress.hpp"
#include "engine/cli/usage_error.hpp"
#include "io/atomic_file.hpp"

namespace {

using namespace sonarmap;
using namespace sonarmap::bench;
using nlohmann::json;
namespace fs = std::filesystem;

constexpr const char* kBegin = "<!-- sonarmap bench: begin -->";
constexpr const char* kEnd = "<!-- sonarmap bench: end -->";

struct Args {
    std::string suite = "quick";
    std::string out_dir, data_dir, update_docs;
    RunFilter filter;
    int jobs = 1;
    long peer_scans = -1, icp_scans = -1;  // >= 0: override the suite's peer scan counts
    bool rerun = false, quiet = false;
    std::string command_line;
};

int Fail(const std::string& message) {
    std::fprintf(stderr, "sonarmap bench: %s\n", message.c_str());
    return 1;
}

std::string ReadText(const std::string& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

std::string RunFolder(const std::string& id) {
    std::string name = id;
    for (char& c : name) {
        if (c == '/') c = '.';
    }
    return name;
}

// The report inside a document: headings one level down, plot links relative to the document.
std::string ForDocs(const std::string& report, const std::string& docs_file,
                    const std::string& out_dir) {
    const std::string rel =
        fs::relative(fs::absolute(out_dir), fs::absolute(docs_file).parent_path()).string();
    std::stringstream in(report), out;
    std::string line;
    while (std::getline(in, line)) {
        if (!line.empty() && line[0] == '#') line = "#" + line;
        const size_t link = line.find("](");
        if (line.rfind("![", 0) == 0 && link != std::string::npos)
            line = line.substr(0, link + 2) + rel + "/" + line.substr(link + 2);
        out << line << "\n";
    }
    return out.str();
}

Status UpdateDocs(const std::string& docs_file, const std::string& report,
                  const std::string& out_dir) {
    const std::string text = ReadText(docs_file);
    const size_t begin = text.find(kBegin), end = text.find(kEnd);
    if (begin == std::string::npos || end == std::string::npos || end < begin) {
        return InvalidArgument(docs_file + ": no \"" + kBegin + "\" ... \"" + kEnd +
                               "\" section to replace");
    }
    const std::string updated = text.substr(0, begin + std::string(kBegin).size()) + "\n" +
                                ForDocs(report, docs_file, out_dir) + text.substr(end);
    return io::WriteFileAtomically(docs_file, updated);
}

// PGO runs kept from before the harness scored loops against the truth get their loop_truth
// from their own loops.csv, where the run folder and the dataset are still there (marked
// "loop_truth_scored_later"); the others stay without it and the report says so.
void BackfillLoopTruth(const std::string& out_dir, const std::string& data_dir,
                       std::map<std::string, json>* runs) {
    for (auto& [id, r] : *runs) {
        const json& spec = r["spec"];
        const std::string mode = spec.value("mode", std::string());
        if (!r.value("ok", false) || spec.value("peer", std::string()) != "" ||
            (mode != "sonar_pgo" && mode != "fusion_pgo") || r["result"].contains("loop_truth"))
            continue;
        const std::string dir = out_dir + "/runs/" + RunFolder(id);
        const std::string dataset = data_dir + "/" + spec.value("dataset", std::string());
        if (!fs::exists(dir + "/loops.csv") || !fs::exists(dataset)) continue;
        const Result<json> loops = ScoreLoops(dir, dataset);
        if (!loops.ok()) {
            std::fprintf(stderr, "sonarmap bench: %s: loops not scored: %s\n", id.c_str(),
                         loops.status().ToString().c_str());
            continue;
        }
        r["result"]["loop_truth"] = *loops;
        r["result"]["loop_truth_scored_later"] = true;
    }
}

int RunSuite(const Args& args) {
    const auto start = std::chrono::steady_clock::now();
    Suite full;
    if (!MakeSuite(args.suite, &full)) return Fail("unknown suite '" + args.suite + "'");
    Suite suite = Select(full, args.filter);
    for (RunSpec& r : suite.runs) {
        if (r.peer.empty()) continue;
        const long n = IsVolumePeer(r.peer) ? args.peer_scans : args.icp_scans;
        if (n >= 0) r.max_scans = static_cast<size_t>(n);
    }
    const std::vector<std::string> compiled = CompiledPeers();
    const std::string data_dir = args.data_dir.empty() ? args.out_dir + "/data" : args.data_dir;
    std::error_code ec;
    fs::create_directories(args.out_dir + "/runs", ec);
    if (ec) return Fail(args.out_dir + ": " + ec.message());

    json results = json::object();
    if (fs::exists(args.out_dir + "/results.json")) {
        try {
            results = json::parse(ReadText(args.out_dir + "/results.json"));
        } catch (const json::exception& e) {
            return Fail(args.out_dir + "/results.json: " + e.what());
        }
    }
    std::map<std::string, json> previous;
    for (const json& r : results.value("runs", json::array())) previous[r["spec"]["id"]] = r;
    BackfillLoopTruth(args.out_dir, data_dir, &previous);

    // The runs to make: selected, their peer compiled, not already done (unless --rerun).
    std::vector<RunSpec> todo;
    for (const RunSpec& r : suite.runs) {
        const bool peer_missing =
            !r.peer.empty() && r.peer != "sonarmap_volume" && r.peer != "thin_ray" &&
            r.peer != "sonarmap_odometry" &&
            std::find(compiled.begin(), compiled.end(), r.peer) == compiled.end();
        if (peer_missing) continue;
        const auto it = previous.find(r.id);
        if (!args.rerun && it != previous.end() && it->second.value("ok", false)) continue;
        todo.push_back(r);
    }
    for (const DatasetSpec& d : suite.datasets) {
        const bool needed = std::any_of(todo.begin(), todo.end(),
                                        [&](const RunSpec& r) { return r.dataset_key == d.key; });
        if (!needed || DatasetCached(data_dir, d)) continue;
        if (!args.quiet)
            std::printf("simulating %s (%s, seed %llu)\n", d.key.c_str(), d.scene.c_str(),
                        static_cast<unsigned long long>(d.seed));
        std::fflush(stdout);
        cli::Progress progress("scans", cli::ProgressWanted(args.quiet));
        const Status made = EnsureDataset(
            data_dir, d, [&](size_t done, size_t total) { progress.Update(done, total); });
        progress.Finish();
        if (!made.ok()) return Fail(d.key + ": " + made.ToString());
    }

    const std::string self = SelfExecutable();
    std::vector<ChildJob> jobs;
    for (const RunSpec& r : todo) {
        const std::string dir = args.out_dir + "/runs/" + RunFolder(r.id);
        fs::create_directories(dir, ec);
        const Status written =
            io::WriteFileAtomically(dir + "/spec.json", RunSpecJson(r).dump(2) + "\n");
        if (!written.ok()) return Fail(written.ToString());
        fs::remove(dir + "/result.json", ec);
        jobs.push_back({{self, "run-one", "--spec", dir + "/spec.json", "--dataset",
                         data_dir + "/" + r.dataset_key, "--run-dir", dir, "--result",
                         dir + "/result.json", "--parent-pid", std::to_string(getpid())},
                        dir + "/log.txt"});
    }
    // Pipeline runs `--jobs` at a time; then the peer runs one at a time, so that sonarmap and
    // each peer get the machine alike (their ratios are the headline).
    std::vector<ChildJob> first, peers;
    std::vector<size_t> first_index, peer_index;
    for (size_t i = 0; i < todo.size(); ++i) {
        (todo[i].peer.empty() ? first : peers).push_back(jobs[i]);
        (todo[i].peer.empty() ? first_index : peer_index).push_back(i);
    }
    const double load_start = LoadAverage1();
    bool dirty = false;
    const std::string commit = GitCommit(SONARMAP_SOURCE_DIR, &dirty);
    // results.json with every run held so far: those of the suite in suite order, then any
    // others kept from earlier invocations. Written after each run ends (atomically), so a
    // suite stopped part-way keeps what it finished and the next invocation resumes there.
    const auto results_json = [&]() {
        json runs = json::array();
        std::map<std::string, json> rest = previous;
        for (const RunSpec& r : full.runs) {
            const auto it = rest.find(r.id);
            if (it != rest.end()) runs.push_back(it->second), rest.erase(it);
        }
        for (auto& [id, r] : rest) runs.push_back(r);
        results["format"] = "sonarmap-bench";
        results["version"] = 1;
        results["suite"] = args.suite;
        results["command"] = args.command_line;
        results["machine"] = MachineJson();
        results["date_utc"] = UtcNow();
        results["git_commit"] = commit;
        results["git_dirty"] = dirty;
        results["sonarmap_version"] = SONARMAP_VERSION;
        results["peers_compiled"] = compiled;
        results["jobs"] = args.jobs;
        results["load_average_start"] = load_start;
        results["wall_s"] =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        results["runs"] = runs;
        return results;
    };
    size_t failed = 0;
    Status saved;
    // One finished run: its outcome, its result (or why it failed) and the code that made it.
    const auto finish = [&](size_t i, const ChildOutcome& o) {
        const std::string dir = args.out_dir + "/runs/" + RunFolder(todo[i].id);
        json run;
        run["spec"] = RunSpecJson(todo[i]);
        run["process"] = {{"exit_code", o.exit_code},
                          {"signal", o.signal},
                          {"peak_rss_kb", o.peak_rss_kb},
                          {"wall_s", o.wall_s},
                          {"user_s", o.user_s},
                          {"system_s", o.system_s},
                          {"load_average_start", o.load_average_start}};
        run["code"] = {{"git_commit", commit}, {"git_dirty", dirty}};
        run["finished_utc"] = UtcNow();
        run["ok"] = false;
        try {
            if (o.exit_code == 0) {
                run["result"] = json::parse(ReadText(dir + "/result.json"));
                run["ok"] = true;
            } else {
                std::string log = ReadText(dir + "/log.txt");
                while (!log.empty() && log.back() == '\n') log.pop_back();
                std::string error = log.empty() ? DescribeEnd(o) : log.substr(log.rfind('\n') + 1);
                if (o.signal != 0 && !log.empty()) error = DescribeEnd(o) + "; " + error;
                run["error"] = error;
            }
        } catch (const json::exception& e) {
            run["error"] = std::string("result.json: ") + e.what();
        }
        if (!run["ok"].get<bool>()) {
            ++failed;
            std::fprintf(stderr, "sonarmap bench: %s failed: %s\n", todo[i].id.c_str(),
                         run["error"].get<std::string>().c_str());
        }
        previous[todo[i].id] = run;
        const Status written =
            io::WriteFileAtomically(args.out_dir + "/results.json", results_json().dump(1) + "\n");
        if (saved.ok() && !written.ok()) saved = written;
    };
    cli::Progress progress("runs", cli::ProgressWanted(args.quiet));
    size_t finished = 0;
    RunChildren(first, args.jobs, [&](size_t k, const ChildOutcome& o) {
        finish(first_index[k], o);
        progress.Update(++finished, jobs.size());
    });
    RunChildren(peers, 1, [&](size_t k, const ChildOutcome& o) {
        finish(peer_index[k], o);
        progress.Update(++finished, jobs.size());
    });
    progress.Finish();
    if (!saved.ok()) return Fail(saved.ToString());

    results = results_json();
    const Result<std::vector<std::string>> plots = WritePlots(results, args.out_dir);
    if (!plots.ok()) return Fail(plots.status().ToString());
    results["plots"] = *plots;
    Status written =
        io::WriteFileAtomically(args.out_dir + "/results.json", results.dump(1) + "\n");
    const std::string report = ReportMarkdown(results);
    if (written.ok()) written = io::WriteFileAtomically(args.out_dir + "/report.md", report);
    if (written.ok() && !args.update_docs.empty())
        written = UpdateDocs(args.update_docs, report, args.out_dir);
    if (!written.ok()) return Fail(written.ToString());
    std::printf("%zu runs (%zu failed) in %.1f s; %s/results.json, report.md, %zu plots\n",
                todo.size(), failed, results["wall_s"].get<double>(), args.out_dir.c_str(),
                plots->size());
    return failed > 0 ? 1 : 0;
}

int RunOneCommand(const std::string& spec_file, const std::string& dataset,
                  const std::string& run_dir, const std::string& result_file, long parent_pid) {
    if (!EndWithParent(parent_pid)) return Fail("run-one: the harness has already ended");
    RunSpec spec;
    try {
        if (!RunSpecFromJson(json::parse(ReadText(spec_file)), &spec))
            return Fail(spec_file + ": not a run spec");
    } catch (const json::exception& e) {
        return Fail(spec_file + ": " + e.what());
    }
    const Result<json> result = RunOne(spec, dataset, run_dir);
    if (!result.ok()) return Fail(spec.id + ": " + result.status().ToString());
    const Status written = io::WriteFileAtomically(result_file, result->dump(1) + "\n");
    return written.ok() ? 0 : Fail(written.ToString());
}

std::vector<std::string> Split(const std::string& text) {
    std::vector<std::string> parts;
    std::stringstream in(text);
    std::string part;
    while (std::getline(in, part, ',')) {
        if (!part.empty()) parts.push_back(part);
    }
    return parts;
}

void AddSelection(CLI::App* app, Args* args, std::string* scenes, std::string* seeds,
                  std::string* modes, std::string* groups, std::string* runs) {
    app->add_option("--suite", args->suite, "quick (minutes, CI) or full (hours)")
        ->check(CLI::IsMember({"quick", "full"}))
        ->capture_default_str();
    app->add_option("--scenes", *scenes, "Scenes or dataset keys, comma-separated");
    app->add_option("--seeds", *seeds, "Seeds, comma-separated");
    app->add_option("--modes", *modes,
                    "Pipeline modes: vio,sonar_odom,sonar_pgo,fusion_odom,fusion_pgo");
    app->add_option("--groups", *groups, "Run groups: accuracy,ablation,scaling,peers");
    app->add_option("--runs", *runs, "Only runs whose id contains one of these substrings");
}

bool ApplySelection(const std::string& scenes, const std::string& seeds, const std::string& modes,
                    const std::string& groups, const std::string& runs, RunFilter* f) {
    f->scenes = Split(scenes);
    f->modes = Split(modes);
    f->groups = Split(groups);
    f->runs = Split(runs);
    for (const std::string& s : Split(seeds)) {
        try {
            f->seeds.push_back(std::stoull(s));
        } catch (const std::exception&) {
            return false;
        }
    }
    return true;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{
        "sonarmap bench: the benchmark suites (accuracy, ablations, speed, scaling, peers)"};
    Args args;
    for (int i = 0; i < argc; ++i) args.command_line += (i ? " " : "") + std::string(argv[i]);
    std::string scenes, seeds, modes, groups, runs;
    AddSelection(&app, &args, &scenes, &seeds, &modes, &groups, &runs);
    app.add_option("--out", args.out_dir, "Output folder (results.json, report.md, plots, runs/)");
    app.add_option("--data-dir", args.data_dir, "Simulated datasets, cached (default OUT/data)");
    app.add_option("--jobs", args.jobs, "Runs at a time (each a child process)")
        ->check(CLI::Range(1, 64))
        ->capture_default_str();
    app.add_option("--peer-scans", args.peer_scans,
                   "Volume peers (and ours beside them) on the first N scans (0: all; default: "
                   "the suite's)");
    app.add_option("--icp-scans", args.icp_scans,
                   "Registration peers (and our odometry beside them) on the first N scans");
    app.add_flag("--rerun", args.rerun, "Run again the runs results.json already holds");
    app.add_option("--update-docs", args.update_docs,
                   "Replace the marked bench section of this Markdown file with the report");
    app.add_flag("--quiet", args.quiet, "No progress lines");

    CLI::App* check = app.add_subcommand("check", "Check a suite's outputs (the CI assertion)");
    std::string check_dir;
    check->add_option("dir", check_dir, "The --out folder of a suite run")->required();
    check->fallthrough();  // the selection options after `check` too
    CLI::App* one = app.add_subcommand("run-one", "One run (internal: the harness's children)");
    one->group("");
    std::string spec_file, dataset, run_dir, result_file;
    one->add_option("--spec", spec_file)->required();
    one->add_option("--dataset", dataset)->required();
    one->add_option("--run-dir", run_dir)->required();
    one->add_option("--result", result_file)->required();
    long parent_pid = 0;
    one->add_option("--parent-pid", parent_pid, "End with this process (0: no check)");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return sonarmap::cli::ExitOnParseError(app, e, "sonarmap bench");
    }
    if (!ApplySelection(scenes, seeds, modes, groups, runs, &args.filter))
        return Fail("--seeds: not a list of numbers");
    try {
        if (one->parsed())
            return RunOneCommand(spec_file, dataset, run_dir, result_file, parent_pid);
        if (check->parsed()) {
            Suite suite;
            MakeSuite(args.suite, &suite);
            const std::vector<std::string> problems =
                CheckOutputs(check_dir, Select(suite, args.filter).runs);
            for (const std::string& p : problems) std::fprintf(stderr, "check: %s\n", p.c_str());
            if (problems.empty()) std::printf("check: %s is complete\n", check_dir.c_str());
            return problems.empty() ? 0 : 1;
        }
        if (args.out_dir.empty()) return Fail("--out is required");
        return RunSuite(args);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "sonarmap bench: internal error: %s\n", e.what());
        return 3;
    }
}
