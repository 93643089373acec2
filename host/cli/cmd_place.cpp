// `probeplace place [SCENE.json] [-o DIR] [options]`: the main job.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>
#include <sstream>
#include <unistd.h>

#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "core/data_dir.hpp"
#include "core/denoiser.hpp"
#include "core/embedded.hpp"
#include "features/cache_key.hpp"
#include "output/bake.hpp"
#include "output/export.hpp"
#include "output/output_set.hpp"
#include "output/outputs.hpp"
#include "place/pipeline.hpp"
#include "place/resources.hpp"
#include "scene/scene_loader.hpp"

namespace pp::cli {
namespace {

struct PlaceCommand {
    std::string scene, out, bake = "512x256", representative = "medoid", edits, probesDir, lookup = "box",
                            mergeError, maxMemory, exports, denoise = "auto";
    bool json = false, noLloyd = false, noRefine = false;
    std::optional<int64_t> bakeSpp, bakeBounces; ///< override render.bake_spp, render.bake_bounces
    DeviceGroup device;
    RenderGroup render;
    GridGroup grid;
    MatchGroup match;
    CacheGroup cache;
    AdaptiveGroup adaptive;
    std::optional<int64_t> maxProbes;
    PlaceOptions options; ///< the place-only settings the flags write directly
};

// --merge-error: "" (the default), "off", or a number >= 0.
std::optional<double> mergeErrorOf(const std::string& s) {
    if (s.empty() || s == "off") return std::nullopt;
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (end == s.c_str() || *end || !(v >= 0) || !std::isfinite(v))
        throw InputError("--merge-error '" + s + "': expected a number >= 0 or off");
    return v;
}

// Everything the flags say, checked before any file is read.
void validate(const PlaceCommand& c) {
    c.render.validate();
    c.grid.validate();
    c.match.validate();
    c.adaptive.validate();
    if (c.maxProbes) checkOption("--max-probes", *c.maxProbes, ranges::maxProbes);
    if (!c.exports.empty()) parseExportFormats(c.exports, "--export");
    const PlaceOptions& o = c.options;
    checkOption("--step", o.advect.step, ranges::step);
    checkOption("--min-particles", o.cluster.minParticles, ranges::minParticles);
    checkOption("--merge-radius", o.cluster.mergeRadius, ranges::mergeRadius);
    checkOption("--refine-threshold", o.refineSettings.threshold, ranges::refineThreshold);
    checkOption("--probe-clearance", o.probeClearance, ranges::probeClearance);
    checkOption("--room-gain", o.roomSettings.gain, ranges::roomGain);
    parseResolution(c.bake, "--bake-resolution", true);
    if (c.bakeSpp) checkOption("--bake-spp", *c.bakeSpp, ranges::spp);
    if (c.bakeBounces) checkOption("--bake-bounces", *c.bakeBounces, ranges::bounces);
    if (!denoiseModeFrom(c.denoise))
        throw InputError("--denoise '" + c.denoise + "': expected auto, on or off");
    if (c.representative != "medoid" && c.representative != "mean")
        throw InputError("--representative '" + c.representative + "': expected medoid or mean");
    if (!parseLookup(c.lookup))
        throw InputError("--lookup '" + c.lookup + "': expected box, box-fixed or plain");
    mergeErrorOf(c.mergeError);
}

// The scene: a file, the embedded station, or none with an engine's probes (no geometry, so no
// line-of-sight tests and no bake). text is the file's bytes ("" without one).
struct LoadedScene {
    Scene scene;
    std::string text, label;
};
LoadedScene loadPlaceScene(PlaceCommand& c) {
    LoadedScene l;
    if (c.scene.empty() && !c.probesDir.empty()) {
        l.label = c.probesDir + " (no scene)";
        l.scene.name = std::filesystem::path(c.probesDir).lexically_normal().filename().string();
        if (l.scene.name.empty()) l.scene.name = "probes";
        c.bake = "0x0";
    } else if (c.scene.empty()) {
        l.label = "station.json (embedded)";
        l.text = embeddedScenes().at("station.json");
        l.scene = loadEmbeddedScene("station");
    } else {
        l.scene = loadScene(c.scene);
        if (c.render.strictTextures) requireTextures(l.scene);
        std::ifstream f(c.scene, std::ios::binary);
        std::stringstream ss;
        ss << f.rdbuf();
        l.text = ss.str();
        l.label = c.scene;
    }
    return l;
}

// The flags over the scene's settings, as the pipeline takes them.
PlaceOptions placeOptions(const PlaceCommand& c, const LoadedScene& l) {
    PlaceOptions o = c.options;
    const Scene& scene = l.scene;
    const std::string& text = l.text;
    o.device = c.device.selector();
    RenderSettings rs = scene.render;
    c.render.apply(rs);
    o.resolution = glm::ivec2(rs.width, rs.height);
    o.spp = rs.spp;
    o.bounces = rs.bounces;
    o.seed = rs.seed;
    o.batchProbes = c.render.batchProbes();
    const GridOptions go = c.grid.options(false);
    o.spacing = go.spacing;
    o.densityScale = go.densityScale;
    o.features = c.match.features;
    o.match = c.match.settings();
    if (c.match.aggressiveness) o.aggressiveness = float(*c.match.aggressiveness);
    if (c.maxProbes) o.maxProbes = int(*c.maxProbes);
    o.representative = *representativeFrom(c.representative);
    o.lloyd = !c.noLloyd;
    o.lookup = *parseLookup(c.lookup);
    o.decimate = c.mergeError != "off";
    if (const auto m = mergeErrorOf(c.mergeError)) o.decimateSettings.mergeError = *m;
    o.refine = !c.noRefine;
    o.adaptive = !c.adaptive.noAdaptive;
    o.adaptiveSettings.coarseSpacing = float(c.adaptive.coarseSpacing);
    o.adaptiveSettings.turnDegrees = float(c.adaptive.turnDegrees);
    if (c.adaptive.maxAboveFloor) o.maxAboveFloor = float(*c.adaptive.maxAboveFloor);
    o.probesDir = c.probesDir;
    o.cacheDir = c.cache.folder();
    if (!o.cacheDir.empty())
        o.sceneKey = sceneRenderKey(text, c.scene.empty() ? shippedScenesDir()
                                                          : std::filesystem::path(c.scene).parent_path());
    if (!c.maxMemory.empty()) o.maxMemory = parseMemorySize(c.maxMemory, "--max-memory");
    o.progress = true; // a bar on a terminal, else a line every 10 s (core/progress.hpp)
    return o;
}

// The bake's settings: the scene's (after --bounces and --seed), then the bake's own flags.
BakeSettings bakeSettings(const PlaceCommand& c, const LoadedScene& l) {
    RenderSettings rs = l.scene.render;
    c.render.apply(rs);
    BakeSettings b = bakeSettingsFrom(rs);
    b.resolution = parseResolution(c.bake, "--bake-resolution", true);
    if (c.bakeSpp) b.spp = int(*c.bakeSpp);
    if (c.bakeBounces) b.bounces = int(*c.bakeBounces);
    b.denoise = *denoiseModeFrom(c.denoise);
    b.progress = true;
    return b;
}

void printSummary(const std::string& label, const PlacementResult& r, const std::filesystem::path& dir,
                  double writeSeconds) {
    const StageCounts& n = r.counts;
    std::printf("probeplace place %s  (device: %s)\n", label.c_str(), r.device.c_str());
    std::printf(
        "  grid %dx%dx%d at %.3g m: %zu points, %zu valid, %zu with a probe (%.1f %%), %zu rendered\n",
        r.grid.dims.x, r.grid.dims.y, r.grid.dims.z, r.grid.spacing, n.gridPoints, n.valid, n.probePoints,
        100.0 * n.probePoints / std::max<size_t>(1, n.valid), n.rendered);
    std::printf("  particles: %zu stagnated, %zu trapped, %zu blocked, %zu unterminated\n",
                n.particles[size_t(Termination::Stagnated)], n.particles[size_t(Termination::Trapped)],
                n.particles[size_t(Termination::Blocked)], n.particles[size_t(Termination::Unterminated)]);
    std::printf(
        "  candidates %zu (%.1f %% of the grid), initial clusters %zu, after split %zu, after merge %zu\n",
        n.candidates, 100.0 * n.candidates / std::max<size_t>(1, n.gridPoints), n.initialClusters,
        n.splitClusters, n.mergedClusters);
    std::printf("  final probes %zu (%zu existing, %zu from refinement), Lloyd rounds %zu\n", n.finalProbes,
                n.existingProbes, n.refineProbes, n.lloydRounds);
    if (const auto it = r.parameters.find("bake_spp"); it != r.parameters.end() && !r.baked.empty()) {
        std::string denoiser = r.parameters.at("denoiser"); // probes.json: the name; here also the file
        if (const Denoiser* d = denoiser == "none" ? nullptr : Denoiser::get(nullptr))
            denoiser = d->description();
        std::printf("  bake: %zu probes at %s, %s spp, %s bounces, denoiser: %s\n", r.baked.size(),
                    r.parameters.at("bake_resolution").c_str(), it->second.c_str(),
                    r.parameters.at("bake_bounces").c_str(), denoiser.c_str());
    }
    std::printf("  error (docs/design.md): mean %.4f, p95 %.4f, max %.4f", r.evaluation.stats.mean,
                r.evaluation.stats.p95, r.evaluation.stats.max);
    if (r.errorBeforeLloyd >= 0) std::printf(" (mean %.4f before Lloyd)", r.errorBeforeLloyd);
    if (r.errorBeforeRefine >= 0) std::printf(" (mean %.4f before refinement)", r.errorBeforeRefine);
    std::printf("\n  seconds:");
    for (const auto& t : r.times)
        std::printf(" %s %.2f,", t.stage.c_str(), t.seconds);
    std::printf(" writing outputs %.2f, tracing+clustering %.3f\n", writeSeconds,
                r.seconds("tracing") + r.seconds("clustering"));
    std::printf("  peak memory %.0f MiB (probe pixels %.0f MiB; estimated before rendering %.0f MiB)\n",
                r.peakRssBytes / 1048576.0, r.peakPixelBytes / 1048576.0, r.estimatedMemoryBytes / 1048576.0);
    for (const auto& s : r.skipped)
        std::printf("  skipped: %s: %s\n", s.what.c_str(), s.why.c_str());
    if (!r.cacheFolder.empty() && !r.fromCache)
        std::printf("  feature cache written: %s\n", r.cacheFolder.c_str());
    std::printf("report: %s\nprobes: %s\n", (dir / "report.html").string().c_str(),
                (dir / "probes.json").string().c_str());
}

void run(PlaceCommand& c) {
    validate(c);
    std::optional<Edits> edits;
    if (!c.edits.empty()) edits = loadEdits(c.edits); // checked before any work
    const LoadedScene l = loadPlaceScene(c);
    PlaceOptions o = placeOptions(c, l);
    o.edits = std::move(edits);

    // The output folder is checked (and its staging sibling made) before any work; the scene's
    // name cannot choose a folder outside out/.
    OutputSet out(c.out.empty() ? std::filesystem::path("out") / safeFolderName(l.scene.name)
                                : std::filesystem::path(c.out));
    const std::filesystem::path& dir = out.target();
    const std::vector<ExportFormat> formats =
        c.exports.empty() ? std::vector<ExportFormat>{} : parseExportFormats(c.exports, "--export");
    const BakeSettings bake = bakeSettings(c, l);
    if (bake.denoise == DenoiseMode::On && bake.resolution.x > 0) {
        std::vector<Skipped> unused;
        bakeDenoiser(bake.denoise, unused); // a missing library is refused before any work
    }
    PlacementResult r = place(l.scene, o);
    bakeStage(l.scene, bake, r); // the bake is an output stage: place() hands over its probes
    const std::string hash = textHash(l.text);
    const auto written0 = std::chrono::steady_clock::now();
    writeOutputs(out.staging(), r, hash, &l.scene);
    // Exports read probes.json back, so they are exactly what `probeplace export` writes from it.
    std::vector<std::filesystem::path> exported;
    if (!formats.empty()) {
        const ProbesFile written = readProbesFile(out.staging() / "probes.json");
        for (ExportFormat f : formats)
            exported.push_back(
                dir /
                exportProbes(f, written, &l.scene, out.staging() / exportFileName(f)).front().filename());
    }
    out.commit();
    const double writeSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - written0).count();
    if (c.json) {
        std::cout << probesJson(r, hash).dump(2) << "\n";
        return;
    }
    printSummary(l.label, r, dir, writeSeconds);
    for (const auto& p : exported)
        std::printf("export: %s%s\n", p.string().c_str(),
                    p.extension() == ".prefab" ? " (and a .meta beside each baked EXR)" : "");
}

} // namespace

void addPlaceCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("place", "Place probes in a scene (default: the embedded station level)");
    auto c = std::make_shared<PlaceCommand>();
    PlaceOptions& o = c->options;
    cmd->add_option("SCENE", c->scene, "scene file (docs/scene-format.md); default the embedded station");
    cmd->add_option("-o,--output", c->out, "output folder, default out/<scene name>/");
    c->device.add(*cmd);
    c->grid.add(*cmd);
    c->render.add(*cmd);
    c->match.add(*cmd);
    c->cache.add(*cmd);
    c->adaptive.add(*cmd);
    cmd->add_option("--max-probes", c->maxProbes, "probe budget (overrides the scene)");
    cmd->add_option("--representative", c->representative, "medoid (region medoid) or mean (the paper's)")
        ->capture_default_str();
    cmd->add_flag("--no-lloyd", c->noLloyd, "skip the Lloyd refinement");
    cmd->add_option(
           "--lookup", c->lookup,
           "the lookup the placement optimises: box (parallax-corrected, lobe at the shading point), "
           "box-fixed (lobe at the probe: Godot, Unity, EEVEE) or plain")
        ->capture_default_str();
    cmd->add_option("--merge-error", c->mergeError,
                    "remove probes while the mean error rises by less than this in all (default " +
                        std::to_string(c->options.decimateSettings.mergeError) +
                        "; off: keep every cluster)");
    cmd->add_option("--room-gain", o.roomSettings.gain,
                    "a room gets a second or later probe only where it lowers the room's own mean error "
                    "by at least this")
        ->capture_default_str();
    cmd->add_option(
        "--probes-dir", c->probesDir,
        "probes rendered by an engine: DIR/grid.json and DIR/<grid index>.exr (skips the renderer)");
    cmd->add_option("--edits", c->edits, "an artist's edits file (docs/edits.md), honoured on every run");
    cmd->add_flag("--no-refine", c->noRefine, "do not add probes where the error stays high");
    cmd->add_option("--refine-threshold", o.refineSettings.threshold,
                    "error e(x) that counts as badly served")
        ->capture_default_str();
    cmd->add_option(
           "--probe-clearance", o.probeClearance,
           "metres: automatic probes stand no nearer a surface where their points allow (0: anywhere)")
        ->capture_default_str();
    cmd->add_option("--bake-resolution", c->bake, "WxH of the baked probes, 0x0 for none")
        ->capture_default_str();
    cmd->add_option("--bake-spp", c->bakeSpp,
                    "samples per pixel of the baked probes (overrides render.bake_spp, default " +
                        std::to_string(RenderSettings::kDefaultBakeSpp) + ")");
    cmd->add_option("--bake-bounces", c->bakeBounces,
                    "diffuse bounces of the baked probes (overrides render.bake_bounces, default "
                    "render.bounces)");
    cmd->add_option("--denoise", c->denoise,
                    "denoise the baked probes with Intel Open Image Denoise: auto (where it loads), on "
                    "(required) or off")
        ->capture_default_str();
    cmd->add_option("--step", o.advect.step, "RK2 step h in grid cells")->capture_default_str();
    cmd->add_option("--min-particles", o.cluster.minParticles, "particles that make an end cell a candidate")
        ->capture_default_str();
    cmd->add_option("--merge-radius", o.cluster.mergeRadius, "cells between medoids that may merge")
        ->capture_default_str();
    cmd->add_option("--max-memory", c->maxMemory,
                    "refuse a run estimated to need more memory, e.g. 8G (default: what the machine has "
                    "available)");
    cmd->add_option(
        "--export", c->exports,
        "also write godot, unity, gltf and/or blender files into the output folder (docs/export.md)");
    cmd->add_flag("--json", c->json, "print probes.json to stdout");
    cmd->callback([c] { run(*c); });
}

} // namespace pp::cli
