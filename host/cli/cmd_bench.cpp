// `probeplace bench [SCENE.json ...]`: the paper's Table 1. Every scene is
// placed at density scales 1 and 2, on the chosen device and again on the
// float64 reference, and the counts, times and peak memory are tabulated.
// Each placement runs as its own `probeplace place` process, so its peak
// resident memory (getrusage, which only grows) is its own and not that of
// the largest scene before it; the numbers come from its probes.json.
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <spawn.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "core/data_dir.hpp"
#include "core/errors.hpp"
#include "place/result.hpp"

extern char** environ;

namespace pp::cli {
namespace fs = std::filesystem;
namespace {

struct BenchCommand {
    std::vector<std::string> scenes;
    bool json = false, noReference = false, noFull = false;
    std::string densities = "1,2";
    DeviceGroup device;
    std::string resolution = "32x16";
    int spp = 1;
};

struct Placement {
    std::string device;
    size_t gridPoints = 0, valid = 0, candidates = 0, finalProbes = 0, peakRss = 0;
    size_t probePoints = 0; ///< valid points with a probe of their own (the adaptive grid's rendered)
    double tracingClustering = 0, render = 0, total = 0, method = 0, meanError = 0;
};

// Runs a probeplace subcommand in a child process, stdout to `out` (stderr shared); throws with
// the exit code's meaning.
void spawnOnce(const fs::path& exe, std::vector<std::string> args, const fs::path& out,
               const std::string& what) {
    args.insert(args.begin(), exe.string());
    std::vector<char*> argv;
    for (auto& a : args)
        argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    pid_t pid = 0;
    const int err = posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (err != 0) throw std::runtime_error("bench: cannot start " + exe.string() + ": " + std::strerror(err));
    int status = 0;
    while (waitpid(pid, &status, 0) < 0)
        if (errno != EINTR) throw std::runtime_error(std::string("bench: waitpid: ") + std::strerror(errno));
    const int rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    if (rc == 2) throw InputError(what + ": probeplace exited 2 (its message is above)");
    if (rc == 3) throw DeviceError(what + ": probeplace exited 3 (its message is above)");
    if (rc != 0) throw std::runtime_error(what + ": probeplace exited with status " + std::to_string(rc));
}

// The list of --density: positive numbers separated by commas.
std::vector<float> parseDensities(const std::string& text) {
    std::vector<float> out;
    size_t at = 0;
    while (at <= text.size()) {
        const size_t comma = std::min(text.find(',', at), text.size());
        const std::string item = text.substr(at, comma - at);
        char* end = nullptr;
        const float v = std::strtof(item.c_str(), &end);
        if (item.empty() || *end != 0 || !(v > 0) || v > 64)
            throw InputError("--density '" + text +
                             "': expected density scales in (0, 64] separated by commas, "
                             "e.g. 1,2,4");
        out.push_back(v);
        at = comma + 1;
    }
    return out;
}

fs::path selfExe() {
    std::error_code ec;
    const fs::path p = fs::read_symlink("/proc/self/exe", ec);
    if (ec)
        throw std::runtime_error("bench: cannot find its own binary (/proc/self/exe: " + ec.message() + ")");
    return p;
}

// Runs `probeplace place` in a child process (stdout to /dev/null, stderr shared) and reads its probes.json.
Placement placeOnce(const fs::path& exe, const std::string& scene, float density, const BenchCommand& c,
                    const std::string& device, const fs::path& dir, bool adaptive = true) {
    char densityText[32];
    std::snprintf(densityText, sizeof densityText, "%g", density);
    std::vector<std::string> args{
        "place",        scene,        "-o",    dir.string(),          "--density-scale",   densityText,
        "--resolution", c.resolution, "--spp", std::to_string(c.spp), "--bake-resolution", "0x0",
        "--no-cache"};
    if (!adaptive) args.push_back("--no-adaptive");
    if (!device.empty()) args.insert(args.end(), {"--device", device});
    const std::string what = scene + " at density scale " + densityText +
                             (device.empty() ? "" : " on " + device) + (adaptive ? "" : " (--no-adaptive)");
    spawnOnce(exe, args, "/dev/null", what);

    std::ifstream f(dir / "probes.json");
    const nlohmann::json j = nlohmann::json::parse(f);
    Placement p;
    p.device = j.at("device").get<std::string>();
    const StageCounts n = stageCountsFrom(j.at("counts"), (dir / "probes.json").string());
    p.gridPoints = n.gridPoints;
    p.valid = n.valid;
    p.candidates = n.candidates;
    p.finalProbes = n.finalProbes;
    p.probePoints = n.probePoints ? n.probePoints : n.valid;
    p.meanError = j.at("error").at("mean").get<double>();
    const auto& s = j.at("seconds");
    p.tracingClustering = s.at("tracing_and_clustering").get<double>();
    p.render = s.value("render", 0.0);
    p.total = s.value("total", 0.0);
    p.method = p.total - p.render - s.value("features", 0.0) - s.value("evaluation maps", 0.0) -
               s.value("grid", 0.0) - s.value("adaptive", 0.0) - s.value("adaptive (tracing)", 0.0);
    p.peakRss = j.at("memory").at("peak_rss_bytes").get<size_t>();
    return p;
}

// The mean error of a probes.json on the full grid: `probeplace evaluate --no-adaptive --json`.
double evaluateFull(const fs::path& exe, const std::string& scene, float density, const BenchCommand& c,
                    const fs::path& dir) {
    char densityText[32];
    std::snprintf(densityText, sizeof densityText, "%g", density);
    const fs::path out = dir / "evaluate.json";
    spawnOnce(exe,
              {"evaluate", scene, "--probes", (dir / "probes.json").string(), "--density-scale", densityText,
               "--resolution", c.resolution, "--spp", std::to_string(c.spp), "--no-adaptive", "--json"},
              out, scene + " at density scale " + densityText + ": evaluate --no-adaptive");
    std::ifstream f(out);
    return nlohmann::json::parse(f).at("error").at("mean").get<double>();
}

struct Row {
    std::string scene;
    float density = 1;
    Placement main;
    std::optional<Placement> reference;
    std::optional<Placement> full;             ///< the same placement with --no-adaptive
    std::optional<double> errorAdaptiveOnFull; ///< the adaptive probes' mean error on the full grid
    std::optional<double> errorVsFull() const {
        if (!full || !errorAdaptiveOnFull || full->meanError <= 0) return std::nullopt;
        return *errorAdaptiveOnFull / full->meanError - 1.0;
    }
    double ratio = 0;      ///< tracing+clustering against the scene's first density
    double totalRatio = 0; ///< place's wall time against the scene's first density
};

// The scenes of the bench: those given, or the shipped multi-room ones; `notes` gains why any
// default was skipped, so both the stderr log and the table can say so.
std::vector<std::string> benchScenes(const BenchCommand& c, std::vector<std::string>& notes) {
    std::vector<std::string> scenes = c.scenes;
    if (scenes.empty()) {
        const fs::path dir = shippedScenesDir();
        for (const char* name : {"two_rooms", "wall_two_lights_door_open", "station"})
            scenes.push_back((dir / (std::string(name) + ".json")).string());
        // The real levels' wrappers name their meshes relative to themselves, in ../../shared/scenes.
        const fs::path shared = dir / ".." / ".." / "shared" / "scenes";
        if (fs::is_directory(shared)) {
            for (const char* name : {"pandora", "dutility"})
                scenes.push_back((dir / (std::string(name) + ".json")).string());
        } else {
            notes.push_back("pandora and dutility skipped: " + shared.string() + " is not there");
        }
    }
    for (const auto& s : scenes)
        if (!fs::exists(s)) throw InputError(s + ": scene file not found");
    for (const auto& n : notes)
        std::fprintf(stderr, "probeplace bench: %s\n", n.c_str());
    return scenes;
}

// One scene at one density: the main placement, its reference twin and its full-grid twin, each
// in a fresh directory under `tmp` numbered by `serial`. The ratios are left to the caller, which
// knows the scene's first density.
Row benchRow(const fs::path& exe, const std::string& scene, float k, const BenchCommand& c,
             const std::string& device, const fs::path& tmp, size_t& serial) {
    Row row;
    row.scene = fs::path(scene).stem().string();
    row.density = k;
    std::fprintf(stderr, "probeplace bench: %s at %gx\n", row.scene.c_str(), k);
    const fs::path mainDir = tmp / std::to_string(serial++);
    row.main = placeOnce(exe, scene, k, c, device, mainDir);
    if (!c.noReference)
        row.reference = placeOnce(exe, scene, k, c, "reference", tmp / std::to_string(serial++));
    if (!c.noFull) {
        // The adaptive probes judged on every valid point, against the full grid's placement.
        const fs::path dir = tmp / std::to_string(serial++);
        row.full = placeOnce(exe, scene, k, c, device, dir, false);
        row.errorAdaptiveOnFull = evaluateFull(exe, scene, k, c, mainDir);
    }
    return row;
}

// Every scene at each density, each placement in a fresh process; the scratch directory is
// removed whether or not a placement fails.
std::vector<Row> benchRows(const std::vector<std::string>& scenes, const std::vector<float>& densities,
                           const BenchCommand& c, const std::string& device) {
    const fs::path exe = selfExe();
    const fs::path tmp = fs::temp_directory_path() / ("probeplace_bench_" + std::to_string(::getpid()));
    std::vector<Row> rows;
    size_t serial = 0;
    try {
        for (const auto& scene : scenes) {
            double base = 0, baseTotal = 0;
            for (float k : densities) {
                Row row = benchRow(exe, scene, k, c, device, tmp, serial);
                if (k == densities.front()) base = row.main.tracingClustering, baseTotal = row.main.total;
                row.ratio = base > 0 ? row.main.tracingClustering / base : 0;
                row.totalRatio = baseTotal > 0 ? row.main.total / baseTotal : 0;
                rows.push_back(row);
            }
        }
    } catch (...) {
        std::error_code ec;
        fs::remove_all(tmp, ec);
        throw;
    }
    std::error_code ec;
    fs::remove_all(tmp, ec);
    return rows;
}

// One row as JSON. Every key is present in every row (null where a twin was skipped), so the
// key order is the same whatever the options.
nlohmann::json rowJson(const Row& r) {
    nlohmann::json j = {
        {"scene", r.scene},
        {"density_scale", r.density},
        {"grid_points", r.main.gridPoints},
        {"valid", r.main.valid},
        {"candidates", r.main.candidates},
        {"candidates_percent_of_grid", 100.0 * r.main.candidates / std::max<size_t>(1, r.main.gridPoints)},
        {"final_probes", r.main.finalProbes},
        {"tracing_clustering_s", r.main.tracingClustering},
        {"tracing_clustering_ratio_to_1x", r.ratio},
        {"render_s", r.main.render},
        {"total_s", r.main.total},
        {"peak_rss_bytes", r.main.peakRss},
        {"reference_tracing_clustering_s", nullptr},
        {"reference_final_probes", nullptr},
        {"reference_same_probe_count", nullptr},
        {"rendered", r.main.probePoints},
        {"rendered_fraction", double(r.main.probePoints) / std::max<size_t>(1, r.main.valid)},
        {"method_s", r.main.method},
        {"total_ratio_to_first", r.totalRatio},
        {"full_render_s", nullptr},
        {"full_total_s", nullptr},
        {"full_final_probes", nullptr},
        {"full_mean_error", nullptr},
        {"mean_error_on_full_grid", nullptr},
        {"error_vs_full", nullptr}};
    if (r.full) {
        j["full_render_s"] = r.full->render;
        j["full_total_s"] = r.full->total;
        j["full_final_probes"] = r.full->finalProbes;
        j["full_mean_error"] = r.full->meanError;
        j["mean_error_on_full_grid"] = *r.errorAdaptiveOnFull;
        j["error_vs_full"] = *r.errorVsFull();
    }
    if (r.reference) {
        j["reference_tracing_clustering_s"] = r.reference->tracingClustering;
        j["reference_final_probes"] = r.reference->finalProbes;
        j["reference_same_probe_count"] = r.reference->finalProbes == r.main.finalProbes;
    }
    return j;
}

// --json: {rows, conditions} on stdout.
void printJson(const BenchCommand& c, const std::vector<Row>& rows, const std::string& dev, unsigned cores,
               const std::vector<float>& densities, const std::vector<std::string>& notes) {
    nlohmann::json out = nlohmann::json::array();
    for (const Row& r : rows)
        out.push_back(rowJson(r));
    nlohmann::json cond = {
        {"device", dev},
        {"reference", c.noReference ? "skipped (--no-reference)" : "reference (float64 twins)"},
        {"resolution", c.resolution},
        {"spp", c.spp},
        {"bake", "off"},
        {"cores", cores},
        {"density_scales", densities},
        {"full", c.noFull ? "skipped (--no-full)"
                          : "each density again with --no-adaptive; error_vs_full is the "
                            "adaptive probes' mean error on the full grid (evaluate "
                            "--no-adaptive) over the full placement's, minus 1"},
        {"process", "each placement is its own probeplace place process"},
        {"notes", notes}};
    std::cout << nlohmann::json{{"rows", out}, {"conditions", cond}}.dump(2) << "\n";
}

// The paper's Table 1: counts, tracing+clustering time and its growth with density, memory, and
// the reference twin's time and probe count.
void printCountsTable(const std::vector<Row>& rows) {
    std::printf(
        "| scene | K | grid points | valid | candidates (%% of grid) | final probes | tracing+clustering s | "
        "2×/1× | render s | peak RSS MiB | reference t+c s | reference probes |\n");
    std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (const Row& r : rows) {
        char ref[64] = "–", refN[64] = "–", ratio[32] = "";
        if (r.reference) {
            std::snprintf(ref, sizeof ref, "%.3f", r.reference->tracingClustering);
            std::snprintf(refN, sizeof refN, "%zu (%s)", r.reference->finalProbes,
                          r.reference->finalProbes == r.main.finalProbes ? "same" : "differs");
        }
        if (r.density != 1.0f) std::snprintf(ratio, sizeof ratio, "%.2f", r.ratio);
        std::printf("| %s | %g | %zu | %zu | %zu (%.2f %%) | %zu | %.3f | %s | %.2f | %.0f | %s | %s |\n",
                    r.scene.c_str(), r.density, r.main.gridPoints, r.main.valid, r.main.candidates,
                    100.0 * r.main.candidates / std::max<size_t>(1, r.main.gridPoints), r.main.finalProbes,
                    r.main.tracingClustering, ratio, r.main.render, r.main.peakRss / 1048576.0, ref, refN);
    }
}

// The adaptive grid (issue 13): what it rendered, and what that cost in error.
void printAdaptiveTable(const std::vector<Row>& rows) {
    std::printf(
        "\n| scene | K | valid | rendered (share) | render s | method s | place s | place / first K | "
        "full render s | full place s | probes (full) | mean e on the full grid | full's mean e | "
        "error vs full |\n");
    std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (const Row& r : rows) {
        char fr[32] = "–", ft[32] = "–", fp[32] = "–", ea[32] = "–", ef[32] = "–", ev[32] = "–";
        if (r.full) {
            std::snprintf(fr, sizeof fr, "%.2f", r.full->render);
            std::snprintf(ft, sizeof ft, "%.2f", r.full->total);
            std::snprintf(fp, sizeof fp, "%zu", r.full->finalProbes);
            std::snprintf(ea, sizeof ea, "%.4f", *r.errorAdaptiveOnFull);
            std::snprintf(ef, sizeof ef, "%.4f", r.full->meanError);
            std::snprintf(ev, sizeof ev, "%+.1f %%", 100.0 * *r.errorVsFull());
        }
        std::printf("| %s | %g | %zu | %zu (%.1f %%) | %.2f | %.2f | %.2f | %.2f | %s | %s | %zu (%s) | %s | "
                    "%s | %s |\n",
                    r.scene.c_str(), r.density, r.main.valid, r.main.probePoints,
                    100.0 * r.main.probePoints / std::max<size_t>(1, r.main.valid), r.main.render,
                    r.main.method, r.main.total, r.totalRatio, fr, ft, r.main.finalProbes, fp, ea, ef, ev);
    }
}

// The Markdown output: the conditions line, both tables, then the notes.
void printTables(const BenchCommand& c, const std::vector<Row>& rows, const std::string& dev, unsigned cores,
                 const std::vector<std::string>& notes) {
    std::printf(
        "Conditions: device %s; probes %s, %d spp (bench's reduced probe size unless given), bake off; "
        "%u cores; each placement its own process%s\n\n",
        dev.c_str(), c.resolution.c_str(), c.spp, cores,
        c.noReference ? "; reference skipped" : "; reference = float64 twins, no OpenCL");
    printCountsTable(rows);
    printAdaptiveTable(rows);
    for (const auto& n : notes)
        std::printf("\nNote: %s\n", n.c_str());
}

void run(const BenchCommand& c) {
    parseResolution(c.resolution, "--resolution");
    const std::vector<float> densities = parseDensities(c.densities);
    checkOption("--spp", c.spp, ranges::spp);
    const std::string device = c.device.selector();

    std::vector<std::string> notes;
    const std::vector<std::string> scenes = benchScenes(c, notes);
    const std::vector<Row> rows = benchRows(scenes, densities, c, device);

    const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    // The device as the placements reported it, not as the selector asked for it.
    const std::string dev = rows.empty() ? device : rows[0].main.device;
    if (c.json)
        printJson(c, rows, dev, cores, densities, notes);
    else
        printTables(c, rows, dev, cores, notes);
}

} // namespace

void addBenchCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "bench",
        "The paper's Table 1 and the adaptive grid's study: scenes at each --density, counts, times, "
        "memory, rendered share, error against the full grid");
    auto c = std::make_shared<BenchCommand>();
    cmd->add_option("SCENES", c->scenes,
                    "scene files; default two_rooms, wall_two_lights_door_open, station (+ pandora, dutility "
                    "when ../shared/scenes exists)");
    c->device.add(*cmd);
    cmd->add_option("--resolution", c->resolution, "probe resolution WxH (reduced for the bench)")
        ->capture_default_str();
    cmd->add_option("--spp", c->spp, "samples per pixel (reduced for the bench)")->capture_default_str();
    cmd->add_flag("--no-reference", c->noReference, "skip the float64 reference placements");
    cmd->add_option("--density", c->densities, "density scales, comma-separated (e.g. 1,2,4)")
        ->capture_default_str();
    cmd->add_flag("--no-full", c->noFull,
                  "skip the --no-adaptive placements and the full-grid evaluation (error_vs_full)");
    cmd->add_flag("--json", c->json, "print {rows, conditions} as JSON");
    cmd->callback([c] { run(*c); });
}

} // namespace pp::cli
