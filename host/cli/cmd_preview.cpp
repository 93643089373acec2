// `probeplace preview SCENE.json --probes probes.json [-o DIR]`: camera views of the level with
// a glossy coat on every surface, its reflection path traced (the truth) and read from the
// probes under the engine's lookup (box and box-fixed), with the difference as a heat map
// (docs/preview.md). Writes DIR/preview/*.png, DIR/preview.json and DIR/preview.html, and
// puts the "What a player sees" section into DIR/report.html when that exists.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "core/atomic_file.hpp"
#include "core/errors.hpp"
#include "evaluate/baselines.hpp"
#include "output/bake.hpp"
#include "output/probes_file.hpp"
#include "output/report_preview.hpp"
#include "preview/preview.hpp"
#include "render/embree_scene.hpp"
#include "scene/scene_loader.hpp"

namespace pp::cli {
namespace {

struct PreviewCommand {
    std::string scene, probes, out, resolution = "480x270", roughness = "0.2,0.5", baseline, bake = "512x256";
    std::string seed; ///< "" = the scene's
    std::vector<std::string> cameras;
    int64_t views = 0, spp = 4;
    double coat = 0.5, fov = 75.0;
    bool json = false;
};

std::vector<float> parseRoughness(const std::string& list) {
    std::vector<float> out;
    std::stringstream in(list);
    std::string item;
    while (std::getline(in, item, ',')) {
        size_t used = 0;
        float r = NAN;
        try {
            r = std::stof(item, &used);
        } catch (const std::exception&) {
        }
        if (used != item.size() || !(r >= 0.0f && r <= 1.0f))
            throw InputError("--roughness '" + list +
                             "': expected a comma-separated list of numbers in [0, 1]");
        out.push_back(r);
    }
    if (out.empty()) throw InputError("--roughness '" + list + "': expected at least one roughness");
    return out;
}

nlohmann::json reportJson(const PreviewReport& r) {
    nlohmann::json views = nlohmann::json::array();
    for (const PreviewView& v : r.views) {
        nlohmann::json images = nlohmann::json::array();
        for (const PreviewImages& im : v.images) {
            nlohmann::json sets = nlohmann::json::object();
            for (size_t k = 0; k < r.sets.size(); ++k)
                for (LobeModel m : AllLobeModels) {
                    const ImageError& e = im.error[k][size_t(m)];
                    sets[r.sets[k]][lobeModelName(m)] = {{"reflection_rel_l2", e.reflectionL2},
                                                         {"heat_mean", e.heatMean},
                                                         {"image", im.probes[k][size_t(m)]},
                                                         {"heat", im.heat[k][size_t(m)]}};
                }
            images.push_back({{"roughness", im.roughness},
                              {"truth", im.truth},
                              {"noise_floor", im.noiseFloor},
                              {"sets", sets}});
        }
        const auto& c = v.camera;
        views.push_back({{"label", c.label},
                         {"position", {c.position.x, c.position.y, c.position.z}},
                         {"target", {c.target.x, c.target.y, c.target.z}},
                         {"surface_share", v.surfaceShare},
                         {"seconds", v.seconds},
                         {"images", images}});
    }
    return {{"scene", r.sceneName},
            {"resolution", {r.view.width, r.view.height}},
            {"spp", r.view.spp},
            {"coat", r.coat},
            {"roughness", r.view.roughness},
            {"sets", r.sets},
            {"set_sizes", r.setSizes},
            {"rendered_maps", r.renderedMaps},
            {"seconds", {{"maps", r.mapSeconds}, {"views", r.viewSeconds}}},
            {"views", views}};
}

void run(const PreviewCommand& c) {
    using Clock = std::chrono::steady_clock;
    const auto t0 = Clock::now();
    // Step 1: everything that can be wrong with the options and the files, before any ray.
    const glm::ivec2 res = parseResolution(c.resolution, "--resolution");
    const glm::ivec2 bake = parseResolution(c.bake, "--bake-resolution");
    checkOption("--spp", c.spp, ranges::spp);
    const uint64_t seed = c.seed.empty() ? 0 : parseSeed(c.seed, "--seed");
    if (!(c.coat >= 0.0 && c.coat <= 1.0))
        throw InputError("--coat " + std::to_string(c.coat) + ": expected 0 to 1");
    if (!(c.fov > 1.0 && c.fov < 179.0))
        throw InputError("--fov " + std::to_string(c.fov) + ": expected 1 to 179 degrees");
    if (c.views < 0) throw InputError("--views " + std::to_string(c.views) + ": expected 0 (all) or more");
    std::vector<std::string> baselines;
    {
        std::stringstream in(c.baseline);
        std::string item;
        const std::vector<std::string>& known = baselineNames();
        while (std::getline(in, item, ',')) {
            if (std::find(known.begin(), known.end(), item) == known.end())
                throw InputError("--baseline '" + c.baseline +
                                 "': expected uniform, kmeans or greedy, comma-separated (uniform,kmeans)");
            baselines.push_back(item);
        }
    }
    const std::vector<float> roughness = parseRoughness(c.roughness);
    std::vector<Camera> cameras;
    for (size_t k = 0; k < c.cameras.size(); ++k)
        cameras.push_back(parseCamera(c.cameras[k], "--camera " + std::to_string(k + 1)));
    const ProbesFile probes = readProbesFile(c.probes);
    if (probes.probes.empty()) throw InputError(c.probes + ": probes: expected at least one probe");
    Scene scene = loadScene(c.scene);
    if (!c.seed.empty()) scene.render.seed = seed;
    const EmbreeScene embree(scene);
    for (const Camera& cam : cameras)
        checkCamera(cam, scene, embree);
    if (cameras.empty()) cameras = defaultViews(sceneRooms(scene), scene, embree, size_t(c.views));
    if (cameras.empty()) {
        // A level without room shapes: the placement's projection boxes stand for its rooms.
        std::vector<Box> boxes;
        for (const ProbeRecord& p : probes.probes)
            boxes.push_back(p.projection);
        cameras = defaultViews(roomsFromBoxes(boxes), scene, embree, size_t(c.views));
    }
    if (cameras.empty()) {
        // A mesh-only level: the valid grid's bounding box stands for its one room.
        Box box{glm::vec3(INFINITY), glm::vec3(-INFINITY)};
        const Grid grid = buildGrid(scene, embree);
        for (size_t i = 0; i < grid.size(); ++i)
            if (grid.valid(i))
                box.min = glm::min(box.min, grid.position(i)), box.max = glm::max(box.max, grid.position(i));
        if (box.min.x <= box.max.x) cameras = defaultViews({box}, scene, embree, size_t(c.views));
    }
    if (cameras.empty())
        throw InputError(c.scene + ": no room to stand a default camera in; give --camera X,Y,Z:TX,TY,TZ");
    if (c.views > 0 && cameras.size() > size_t(c.views)) cameras.resize(size_t(c.views));

    // Step 2: the probe sets, the views and the files.
    const ProbeRenderer renderer(scene, embree);
    std::vector<ProbeSetSpec> sets{placementSet(probes)};
    for (const std::string& b : baselines)
        sets.push_back(baselineSet(scene, embree, renderer, b, probes.probes.size()));
    PreviewSettings s;
    s.view.width = res.x;
    s.view.height = res.y;
    s.view.spp = int(c.spp);
    s.view.fovDeg = float(c.fov);
    s.view.roughness = roughness;
    s.view.trace = renderOptionsFrom(scene.render);
    s.view.seed = scene.render.seed;
    s.coat = float(c.coat);
    // A probe without its EXR (every baseline's) is baked as place bakes: the same samples, the same
    // denoiser, so that no set's reflections are noisier than another's.
    BakeSettings baking = bakeSettingsFrom(scene.render);
    baking.resolution = bake;
    std::vector<Skipped> notDenoised;
    s.maps.bake = bakeRenderOptions(baking);
    s.maps.denoiser = bakeDenoiser(DenoiseMode::Auto, notDenoised);
    const std::filesystem::path out = c.out.empty() ? probes.folder() : std::filesystem::path(c.out);
    const PreviewReport rep = runPreview(scene, embree, renderer, sets, cameras, s, out);
    nlohmann::json report = reportJson(rep);
    // How the probes without an EXR were baked (every baseline's): as place bakes.
    report["baked_here"] = {{"spp", baking.spp},
                            {"bounces", baking.bounces},
                            {"denoiser", s.maps.denoiser ? s.maps.denoiser->name() : "none"}};
    writeFileAtomic(out / "preview.json", report.dump(2) + "\n");
    writeFileAtomic(out / "preview.html", previewPage(rep));
    const bool spliced = addPreviewToReport(out / "report.html", rep);
    const double total = std::chrono::duration<double>(Clock::now() - t0).count();

    if (c.json) {
        report["seconds"]["total"] = total;
        std::cout << report.dump(2) << "\n";
        return;
    }
    std::printf("probeplace preview %s  (probes: %s)\n", c.scene.c_str(), c.probes.c_str());
    std::printf(
        "  %zu views at %dx%d, %d spp, coat %.2f; maps %.1f s (%zu rendered), views %.1f s, total %.1f s\n",
        rep.views.size(), res.x, res.y, int(c.spp), c.coat, rep.mapSeconds, rep.renderedMaps, rep.viewSeconds,
        total);
    for (const Skipped& why : notDenoised)
        std::printf("  probes rendered here are not denoised: %s: %s\n", why.what.c_str(), why.why.c_str());
    std::printf("  relative L2 of the reflection (heat-map mean)\n");
    for (const PreviewView& v : rep.views)
        for (const PreviewImages& im : v.images) {
            std::printf("    %-10s r %.2f  noise %.3f", v.camera.label.c_str(), double(im.roughness),
                        im.noiseFloor);
            for (size_t k = 0; k < rep.sets.size(); ++k)
                for (LobeModel m : AllLobeModels)
                    std::printf("  %s/%s %.3f (%.3f)", rep.sets[k].c_str(), lobeModelName(m),
                                im.error[k][size_t(m)].reflectionL2, im.error[k][size_t(m)].heatMean);
            std::printf("\n");
        }
    std::printf("  written: %s (preview.json, preview.html, preview/*.png)%s\n", out.string().c_str(),
                spliced ? "; report.html gained \"What a player sees\"" : "");
}

} // namespace

void addPreviewCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("preview",
                                   "Camera views with the probes' reflections beside the path-traced truth");
    auto c = std::make_shared<PreviewCommand>();
    cmd->add_option("SCENE", c->scene, "scene file (docs/scene-format.md)")->required();
    cmd->add_option("--probes", c->probes, "probes.json of probeplace place")->required();
    cmd->add_option("-o,--out", c->out, "output folder (default: the folder of probes.json)");
    cmd->add_option("--camera", c->cameras,
                    "X,Y,Z:TX,TY,TZ: a camera and the point it looks at (repeatable)");
    cmd->add_option("--views", c->views, "at most N views (0: one per room)")->capture_default_str();
    cmd->add_option("--resolution", c->resolution, "WxH of each view")->capture_default_str();
    cmd->add_option("--spp", c->spp, "camera samples per pixel")->capture_default_str();
    cmd->add_option("--roughness", c->roughness, "the coat's roughness, a comma-separated list")
        ->capture_default_str();
    cmd->add_option("--coat", c->coat, "weight of the glossy coat over the diffuse material")
        ->capture_default_str();
    cmd->add_option("--fov", c->fov, "horizontal field of view, degrees")->capture_default_str();
    cmd->add_option("--baseline", c->baseline,
                    "uniform, kmeans, greedy, comma-separated: also these placements of the same count");
    cmd->add_option(
        "--seed", c->seed,
        "render seed of the truth, the baselines' maps and the probes baked here (overrides the scene)");
    cmd->add_option("--bake-resolution", c->bake, "WxH of probes rendered for want of a baked EXR")
        ->capture_default_str();
    cmd->add_flag("--json", c->json, "print preview.json (with the total seconds) on stdout");
    cmd->callback([c] { run(*c); });
}

} // namespace pp::cli
