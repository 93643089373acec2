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
    bool json = false, noReference = false;
    DeviceGroup device;
    std::string resolution = "32x16";
    int spp = 1;
};

struct Placement {
    std::string device;
    size_t gridPoints = 0, valid = 0, candidates = 0, finalProbes = 0, peakRss = 0;
    double tracingClustering = 0, render = 0, total = 0;
};

fs::path selfExe() {
    std::error_code ec;
    const fs::path p = fs::read_symlink("/proc/self/exe", ec);
    if (ec)
        throw std::runtime_error("bench: cannot find its own binary (/proc/self/exe: " + ec.message() + ")");
    return p;
}

// Runs `probeplace place` in a child process (stdout to /dev/null, stderr shared) and reads its probes.json.
Placement placeOnce(const fs::path& exe, const std::string& scene, float density, const BenchCommand& c,
                    const std::string& device, const fs::path& dir) {
    char densityText[32];
    std::snprintf(densityText, sizeof densityText, "%g", density);
    std::vector<std::string> args{
        exe.string(), "place",        scene,        "-o",    dir.string(),          "--density-scale",
        densityText,  "--resolution", c.resolution, "--spp", std::to_string(c.spp), "--bake-resolution",
        "0x0"};
    if (!device.empty()) args.insert(args.end(), {"--device", device});
    std::vector<char*> argv;
    for (auto& a : args)
        argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    pid_t pid = 0;
    const int err = posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (err != 0) throw std::runtime_error("bench: cannot start " + exe.string() + ": " + std::strerror(err));
    int status = 0;
    while (waitpid(pid, &status, 0) < 0)
        if (errno != EINTR) throw std::runtime_error(std::string("bench: waitpid: ") + std::strerror(errno));
    const int rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    const std::string what =
        scene + " at density scale " + densityText + (device.empty() ? "" : " on " + device);
    if (rc == 2) throw InputError(what + ": probeplace place exited 2 (its message is above)");
    if (rc == 3) throw DeviceError(what + ": probeplace place exited 3 (its message is above)");
    if (rc != 0)
        throw std::runtime_error(what + ": probeplace place exited with status " + std::to_string(rc));

    std::ifstream f(dir / "probes.json");
    const nlohmann::json j = nlohmann::json::parse(f);
    Placement p;
    p.device = j.at("device").get<std::string>();
    const StageCounts n = stageCountsFrom(j.at("counts"), (dir / "probes.json").string());
    p.gridPoints = n.gridPoints;
    p.valid = n.valid;
    p.candidates = n.candidates;
    p.finalProbes = n.finalProbes;
    const auto& s = j.at("seconds");
    p.tracingClustering = s.at("tracing_and_clustering").get<double>();
    p.render = s.value("render", 0.0);
    p.total = s.value("total", 0.0);
    p.peakRss = j.at("memory").at("peak_rss_bytes").get<size_t>();
    return p;
}

struct Row {
    std::string scene;
    float density = 1;
    Placement main;
    std::optional<Placement> reference;
    double ratio = 0; ///< tracing+clustering against the 1x row of the scene
};

void run(const BenchCommand& c) {
    parseResolution(c.resolution, "--resolution");
    checkOption("--spp", c.spp, ranges::spp);
    const std::string device = c.device.selector();

    // Step 1: the scenes, the shipped multi-room ones by default.
    std::vector<std::string> scenes = c.scenes;
    std::vector<std::string> notes;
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

    // Step 2: every scene at 1x and 2x, each placement in a fresh process.
    const fs::path exe = selfExe();
    const fs::path tmp = fs::temp_directory_path() / ("probeplace_bench_" + std::to_string(::getpid()));
    std::vector<Row> rows;
    size_t serial = 0;
    try {
        for (const auto& scene : scenes) {
            double base = 0;
            for (float k : {1.0f, 2.0f}) {
                Row row;
                row.scene = fs::path(scene).stem().string();
                row.density = k;
                std::fprintf(stderr, "probeplace bench: %s at %gx\n", row.scene.c_str(), k);
                row.main = placeOnce(exe, scene, k, c, device, tmp / std::to_string(serial++));
                if (!c.noReference)
                    row.reference = placeOnce(exe, scene, k, c, "reference", tmp / std::to_string(serial++));
                if (k == 1.0f) base = row.main.tracingClustering;
                row.ratio = base > 0 ? row.main.tracingClustering / base : 0;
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

    // Step 3: the table.
    const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    const std::string dev = rows.empty() ? device : rows[0].main.device;
    if (c.json) {
        nlohmann::json out = nlohmann::json::array();
        for (const Row& r : rows) {
            nlohmann::json j = {{"scene", r.scene},
                                {"density_scale", r.density},
                                {"grid_points", r.main.gridPoints},
                                {"valid", r.main.valid},
                                {"candidates", r.main.candidates},
                                {"candidates_percent_of_grid",
                                 100.0 * r.main.candidates / std::max<size_t>(1, r.main.gridPoints)},
                                {"final_probes", r.main.finalProbes},
                                {"tracing_clustering_s", r.main.tracingClustering},
                                {"tracing_clustering_ratio_to_1x", r.ratio},
                                {"render_s", r.main.render},
                                {"total_s", r.main.total},
                                {"peak_rss_bytes", r.main.peakRss},
                                {"reference_tracing_clustering_s", nullptr},
                                {"reference_final_probes", nullptr},
                                {"reference_same_probe_count", nullptr}};
            if (r.reference) {
                j["reference_tracing_clustering_s"] = r.reference->tracingClustering;
                j["reference_final_probes"] = r.reference->finalProbes;
                j["reference_same_probe_count"] = r.reference->finalProbes == r.main.finalProbes;
            }
            out.push_back(j);
        }
        nlohmann::json cond = {
            {"device", dev},
            {"reference", c.noReference ? "skipped (--no-reference)" : "reference (float64 twins)"},
            {"resolution", c.resolution},
            {"spp", c.spp},
            {"bake", "off"},
            {"cores", cores},
            {"density_scales", {1, 2}},
            {"process", "each placement is its own probeplace place process"},
            {"notes", notes}};
        std::cout << nlohmann::json{{"rows", out}, {"conditions", cond}}.dump(2) << "\n";
        return;
    }
    std::printf(
        "Conditions: device %s; probes %s, %d spp (bench's reduced probe size unless given), bake off; "
        "%u cores; each placement its own process%s\n\n",
        dev.c_str(), c.resolution.c_str(), c.spp, cores,
        c.noReference ? "; reference skipped" : "; reference = float64 twins, no OpenCL");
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
    for (const auto& n : notes)
        std::printf("\nNote: %s\n", n.c_str());
}

} // namespace

void addBenchCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("bench",
                                   "The paper's Table 1: scenes at 1x and 2x density, counts, times, memory");
    auto c = std::make_shared<BenchCommand>();
    cmd->add_option("SCENES", c->scenes,
                    "scene files; default two_rooms, wall_two_lights_door_open, station (+ pandora, dutility "
                    "when ../shared/scenes exists)");
    c->device.add(*cmd);
    cmd->add_option("--resolution", c->resolution, "probe resolution WxH (reduced for the bench)")
        ->capture_default_str();
    cmd->add_option("--spp", c->spp, "samples per pixel (reduced for the bench)")->capture_default_str();
    cmd->add_flag("--no-reference", c->noReference, "skip the float64 reference placements");
    cmd->add_flag("--json", c->json, "print {rows, conditions} as JSON");
    cmd->callback([c] { run(*c); });
}

} // namespace pp::cli
