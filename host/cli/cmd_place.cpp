// `probeplace place [SCENE.json] [-o DIR] [options]`: the main job.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>
#include <sstream>
#include <unistd.h>

#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "core/embedded.hpp"
#include "output/export.hpp"
#include "output/outputs.hpp"
#include "place/pipeline.hpp"
#include "scene/scene_loader.hpp"

namespace pp::cli {
namespace {

struct PlaceCommand {
    std::string scene, out, resolution, bake = "512x256", representative = "medoid", cache = "out/.cache",
                                        edits, probesDir, exports;
    bool json = false, noLloyd = false, noRefine = false, noCache = false;
    DeviceOption device;
    PlaceOptions options;
    std::optional<float> spacing, aggressiveness;
    std::optional<int> spp, bounces, maxProbes;
    std::optional<uint64_t> seed;
};

// What in a scene changes its probes: everything but its name, notes, placement settings,
// cluster scales and existing probes, plus the bytes of its mesh files.
std::string renderKey(const std::string& text, const std::filesystem::path& baseDir) {
    nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
    if (j.is_discarded() || !j.is_object()) return textHash(text);
    for (const char* k : {"name", "notes", "placement", "cluster_scale", "existing_probes"})
        j.erase(k);
    std::string all = j.dump();
    if (j.contains("shapes") && j["shapes"].is_array())
        for (const auto& s : j["shapes"])
            if (s.is_object() && s.value("type", "") == "mesh" && s.contains("file") &&
                s["file"].is_string()) {
                std::ifstream f(baseDir / s["file"].get<std::string>(), std::ios::binary);
                all.append(std::istreambuf_iterator<char>(f), {});
            }
    return textHash(all);
}

void run(PlaceCommand& c) {
    PlaceOptions o = c.options;
    if (!c.edits.empty()) o.edits = loadEdits(c.edits); // checked before any work
    std::string text, label;
    Scene scene;
    if (c.scene.empty() && !c.probesDir.empty()) {
        // Probes from an engine and no scene: no geometry (no line-of-sight tests), no bake.
        label = c.probesDir + " (no scene)";
        scene.name = std::filesystem::path(c.probesDir).lexically_normal().filename().string();
        if (scene.name.empty()) scene.name = "probes";
        c.bake = "0x0";
    } else if (c.scene.empty()) {
        label = "station.json (embedded)";
        text = embeddedScenes().at("station.json");
        scene = loadEmbeddedScene("station");
    } else {
        scene = loadScene(c.scene);
        std::ifstream f(c.scene, std::ios::binary);
        std::stringstream ss;
        ss << f.rdbuf();
        text = ss.str();
        label = c.scene;
    }
    o.device = c.device.selector();
    o.spacing = c.spacing;
    o.aggressiveness = c.aggressiveness;
    o.spp = c.spp;
    o.bounces = c.bounces;
    o.maxProbes = c.maxProbes;
    o.seed = c.seed;
    if (!c.resolution.empty()) o.resolution = parseResolution(c.resolution, "--resolution");
    o.bakeResolution = parseResolution(c.bake, "--bake-resolution", true);
    if (c.representative != "medoid" && c.representative != "mean")
        throw InputError("--representative '" + c.representative + "': expected medoid or mean");
    o.representative = c.representative == "mean" ? Representative::Mean : Representative::Medoid;
    o.lloyd = !c.noLloyd;
    o.probesDir = c.probesDir;
    if (!c.noCache) {
        o.cacheDir = c.cache;
        o.sceneKey = renderKey(text, c.scene.empty() ? std::filesystem::path(PROBEPLACE_SOURCE_DIR) / "scenes"
                                                     : std::filesystem::path(c.scene).parent_path());
    }
    o.refine = !c.noRefine;
    if (o.densityScale <= 0) throw InputError("--density-scale: expected a positive number");
    if (o.match.aggressiveness <= 0 || (o.aggressiveness && *o.aggressiveness <= 0))
        throw InputError("--aggressiveness: expected a positive number");
    o.progress = ::isatty(2);
    const std::vector<ExportFormat> exports =
        c.exports.empty() ? std::vector<ExportFormat>{} : parseExportFormats(c.exports, "--export");

    const PlacementResult r = place(scene, o);
    const std::string hash = textHash(text);
    const std::filesystem::path dir =
        c.out.empty() ? std::filesystem::path("out") / scene.name : std::filesystem::path(c.out);
    const auto written0 = std::chrono::steady_clock::now();
    writeOutputs(dir, r, hash, &scene);
    // Exports read probes.json back, so they are exactly what `probeplace export` writes from it.
    std::vector<std::filesystem::path> exported;
    if (!exports.empty()) {
        const ProbesFile written = readProbesFile(dir / "probes.json");
        for (ExportFormat f : exports)
            exported.push_back(exportProbes(f, written, &scene, dir / exportFileName(f)).front());
    }
    const double writeSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - written0).count();

    if (c.json) {
        std::cout << probesJson(r, hash).dump(2) << "\n";
        return;
    }
    auto count = [&](const char* k) {
        auto it = r.counts.find(k);
        return it == r.counts.end() ? size_t(0) : it->second;
    };
    std::printf("probeplace place %s  (device: %s)\n", label.c_str(), r.device.c_str());
    std::printf("  grid %dx%dx%d at %.3g m: %zu points, %zu valid, %zu rendered\n", r.grid.dims.x,
                r.grid.dims.y, r.grid.dims.z, r.grid.spacing, count("grid_points"), count("valid"),
                count("rendered"));
    std::printf("  particles: %zu stagnated, %zu trapped, %zu blocked, %zu unterminated\n",
                count("particles_stagnated"), count("particles_trapped"), count("particles_blocked"),
                count("particles_unterminated"));
    std::printf(
        "  candidates %zu (%.1f %% of the grid), initial clusters %zu, after split %zu, after merge %zu\n",
        count("candidates"), 100.0 * count("candidates") / std::max<size_t>(1, count("grid_points")),
        count("initial_clusters"), count("split_clusters"), count("merged_clusters"));
    std::printf("  final probes %zu (%zu existing, %zu from refinement), Lloyd rounds %zu\n",
                count("final_probes"), count("existing_probes"), count("refine_probes"),
                count("lloyd_rounds"));
    std::printf("  error (DESIGN.md §8): mean %.4f, p95 %.4f, max %.4f", r.evaluation.stats.mean,
                r.evaluation.stats.p95, r.evaluation.stats.max);
    if (r.errorBeforeLloyd >= 0) std::printf(" (mean %.4f before Lloyd)", r.errorBeforeLloyd);
    if (r.errorBeforeRefine >= 0) std::printf(" (mean %.4f before refinement)", r.errorBeforeRefine);
    std::printf("\n  seconds:");
    for (const auto& t : r.times)
        std::printf(" %s %.2f,", t.stage.c_str(), t.seconds);
    std::printf(" writing outputs %.2f, tracing+clustering %.3f\n", writeSeconds,
                r.seconds("tracing") + r.seconds("clustering"));
    std::printf("  peak memory %.0f MiB (probe pixels %.0f MiB)\n", r.peakRssBytes / 1048576.0,
                r.peakPixelBytes / 1048576.0);
    for (const auto& s : r.skipped)
        std::printf("  skipped: %s: %s\n", s.what.c_str(), s.why.c_str());
    if (!r.cacheFolder.empty() && !r.fromCache)
        std::printf("  feature cache written: %s\n", r.cacheFolder.c_str());
    std::printf("report: %s\nprobes: %s\n", (dir / "report.html").string().c_str(),
                (dir / "probes.json").string().c_str());
    for (const auto& p : exported)
        std::printf("export: %s%s\n", p.string().c_str(),
                    p.extension() == ".prefab" ? " (and a .meta beside each baked EXR)" : "");
}

} // namespace

void addPlaceCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("place", "Place probes in a scene (default: the embedded station level)");
    auto c = std::make_shared<PlaceCommand>();
    PlaceOptions& o = c->options;
    cmd->add_option("SCENE", c->scene,
                    "scene file (DESIGN.md §10); default the embedded scenes/station.json");
    cmd->add_option("-o,--output", c->out, "output folder, default out/<scene name>/");
    c->device.add(*cmd);
    cmd->add_option("--spacing", c->spacing, "grid spacing in metres (overrides the scene)");
    cmd->add_option("--density-scale", o.densityScale, "K times the grid points per axis")
        ->capture_default_str();
    cmd->add_option("--resolution", c->resolution, "probe resolution WxH (overrides the scene)");
    cmd->add_option("--spp", c->spp, "samples per pixel (overrides the scene)");
    cmd->add_option("--bounces", c->bounces, "diffuse bounces after the first hit (overrides the scene)");
    cmd->add_option("--seed", c->seed, "render seed (overrides the scene)");
    cmd->add_option("--aggressiveness", c->aggressiveness,
                    "multiplies all matching thresholds (overrides the scene)");
    cmd->add_option("--max-probes", c->maxProbes, "probe budget (overrides the scene)");
    cmd->add_option("--representative", c->representative, "medoid (region medoid) or mean (the paper's)")
        ->capture_default_str();
    cmd->add_flag("--no-lloyd", c->noLloyd, "skip the Lloyd refinement");
    cmd->add_option(
        "--probes-dir", c->probesDir,
        "probes rendered by an engine: DIR/grid.json and DIR/<grid index>.exr (skips the renderer)");
    cmd->add_option("--edits", c->edits, "an artist's edits file (docs/edits.md), honoured on every run");
    cmd->add_flag("--no-refine", c->noRefine, "do not add probes where the error stays high");
    cmd->add_option("--refine-threshold", o.refineSettings.threshold,
                    "error e(x) that counts as badly served")
        ->capture_default_str();
    cmd->add_option("--bake-resolution", c->bake, "WxH of the baked probes, 0x0 for none")
        ->capture_default_str();
    cmd->add_option("--tau-lum", o.match.tauLum, "luminance threshold, stops")->capture_default_str();
    cmd->add_option("--tau-hue", o.match.tauHue, "hue threshold, degrees")->capture_default_str();
    cmd->add_option("--tau-fft", o.match.tauFft, "FFT threshold")->capture_default_str();
    cmd->add_option("--fft-weight-base", o.match.fftWeightBase, "c of the c^M weights")
        ->capture_default_str();
    cmd->add_option("--fft-order", o.features.fftOrder, "K: keep |kx|+|ky| <= K")->capture_default_str();
    cmd->add_option("--step", o.advect.step, "RK2 step h in grid cells")->capture_default_str();
    cmd->add_option("--min-particles", o.cluster.minParticles, "particles that make an end cell a candidate")
        ->capture_default_str();
    cmd->add_option("--merge-radius", o.cluster.mergeRadius, "cells between medoids that may merge")
        ->capture_default_str();
    cmd->add_option(
           "--batch", o.batchProbes,
           "probes rendered at once (bounds memory); 0: as many as 64 MiB of pixels hold, at most 1,024")
        ->capture_default_str();
    cmd->add_option("--cache", c->cache, "feature cache folder (features and maps of rendered probes)")
        ->capture_default_str();
    cmd->add_flag("--no-cache", c->noCache, "neither read nor write the feature cache");
    cmd->add_option(
        "--export", c->exports,
        "also write godot, unity, gltf and/or blender files into the output folder (docs/export.md)");
    cmd->add_flag("--json", c->json, "print probes.json to stdout");
    cmd->callback([c] { run(*c); });
}

} // namespace pp::cli
