// `probeplace evaluate SCENE.json --probes probes.json [--baseline NAME]`:
// the error (docs/design.md) of a placement, or of a baseline at the same
// probe count. Every valid grid point's probe is rendered (in batches, only
// the evaluation maps are kept), then each point uses its nearest probe in
// line of sight. docs/evaluation.md describes the baselines.
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <span>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "core/errors.hpp"
#include "core/json_file.hpp"
#include "core/parallel.hpp"
#include "core/progress.hpp"
#include "evaluate/baselines.hpp"
#include "evaluate/box_fit.hpp"
#include "evaluate/evaluate.hpp"
#include "features/features.hpp"
#include "grid/adaptive.hpp"
#include "grid/validity.hpp"
#include "place/probe_data.hpp"
#include "place/resources.hpp"
#include "render/embree_scene.hpp"
#include "render/path_tracer.hpp"
#include "render/probe_batches.hpp"
#include "scene/scene_loader.hpp"

namespace pp::cli {
namespace {

using Clock = std::chrono::steady_clock;

struct EvaluateCommand {
    std::string scene, probes, baseline, lookup = "box";
    bool json = false;
    RenderGroup render;
    GridGroup grid;
    AdaptiveGroup adaptive;
};

struct ProbeFile {
    std::string sceneName; ///< "" when the file does not say
    std::vector<glm::vec3> positions;
};

// probes[].position of a probes.json; every problem names the file and the field.
ProbeFile readProbeFile(const std::string& file) {
    const nlohmann::json j = readJsonFile(file, "a probes.json of probeplace place");
    ProbeFile out;
    if (j.is_object() && j.contains("scene") && j["scene"].is_object() && j["scene"].contains("name") &&
        j["scene"]["name"].is_string())
        out.sceneName = j["scene"]["name"].get<std::string>();
    if (!j.is_object() || !j.contains("probes") || !j["probes"].is_array())
        throw InputError(file + ": probes: expected an array of probes, each with a position");
    const auto& probes = j["probes"];
    if (probes.empty()) throw InputError(file + ": probes: expected at least one probe");
    for (size_t k = 0; k < probes.size(); ++k) {
        const std::string field = "probes[" + std::to_string(k) + "].position";
        const auto& p = probes[k];
        if (!p.is_object() || !p.contains("position"))
            throw InputError(file + ": " + field + ": missing; expected an array of three numbers (metres)");
        const auto& pos = p["position"];
        bool ok = pos.is_array() && pos.size() == 3;
        for (size_t a = 0; ok && a < 3; ++a)
            ok = pos[a].is_number() && std::isfinite(pos[a].get<double>());
        if (!ok)
            throw InputError(file + ": " + field + ": expected an array of three finite numbers (metres)");
        out.positions.push_back({pos[0].get<float>(), pos[1].get<float>(), pos[2].get<float>()});
    }
    return out;
}

// What evaluate holds, for the check before the grid's validity rays (place/resources.hpp): the
// evaluation maps of every point it renders (the adaptive grid: 0 up front, as place). The
// estimate counts place's features too, about 5 % of a point's bytes, which evaluate does not keep.
ResourceInputs evaluateResources(const Scene& scene, const EmbreeScene& embree, const EvaluateCommand& c) {
    ResourceInputs in = sceneResources(scene, embree, c.render.batchProbes(), FeatureSettings{});
    if (!c.adaptive.noAdaptive) in.renderedPoints = 0;
    return in;
}

// The light vector f = Σ d Y ΔΩ and the flux Σ Y ΔΩ of a planar equirect probe (DESIGN.md §2-3).
std::array<float, 4> lightVector(const float* image, int W, int H) {
    double f[4] = {0, 0, 0, 0};
    const size_t plane = size_t(W) * H;
    for (int j = 0; j < H; ++j) {
        const double dOmega = pixelSolidAngle(j, W, H), theta = M_PI * (j + 0.5) / H;
        for (int i = 0; i < W; ++i) {
            const size_t k = size_t(j) * W + i;
            const double Y = 0.2126 * image[k] + 0.7152 * image[plane + k] + 0.0722 * image[2 * plane + k];
            const double phi = 2 * M_PI * (i + 0.5) / W;
            f[0] += std::sin(theta) * std::cos(phi) * Y * dOmega;
            f[1] += std::cos(theta) * Y * dOmega;
            f[2] += std::sin(theta) * std::sin(phi) * Y * dOmega;
            f[3] += Y * dOmega;
        }
    }
    return {float(f[0]), float(f[1]), float(f[2]), float(f[3])};
}

// The points the error is computed on: adaptive (coarse to fine on geometry and turning light;
// evaluate has no features, so no D and no particles), each weighted by the volume it stands
// for, or every valid point (--no-adaptive). Fills points, their grid indices and maps.
void renderPoints(const Grid& grid, const ProbeRenderer& renderer, const RenderOptions& ro,
                  const EmbreeScene& embree, const EvaluateCommand& c, std::vector<glm::vec3>& points,
                  std::vector<uint32_t>& validGrid, EvalMaps& maps, bool progress) {
    Progress bar("probes", grid.validCount(), progress);
    std::vector<float> light;
    AdaptiveHooks h;
    h.render = [&](const std::vector<uint32_t>& pts) {
        const size_t first = maps.count, stride = size_t(3) * ro.width * ro.height;
        maps.resize(first + pts.size());
        light.resize(4 * (first + pts.size()));
        std::vector<glm::vec3> pos(pts.size());
        std::vector<uint64_t> ids(pts.begin(), pts.end());
        for (size_t k = 0; k < pts.size(); ++k)
            pos[k] = grid.position(pts[k]);
        renderInBatches(renderer, ro, pos, ids, c.render.batchProbes(),
                        [&](size_t start, size_t m, const float* pixels) {
                            parallelFor(m, 0, [&](size_t b, size_t e) {
                                maps.add(pixels + b * stride, e - b, ro.width, ro.height, first + start + b);
                                for (size_t k = b; k < e; ++k) {
                                    const auto f = lightVector(pixels + k * stride, ro.width, ro.height);
                                    std::copy(f.begin(), f.end(), &light[4 * (first + start + k)]);
                                }
                            });
                            bar.advance(m);
                        });
    };
    h.light = [&](uint32_t s) { return &light[4 * size_t(s)]; };
    AdaptiveGrid ag;
    if (c.adaptive.noAdaptive) {
        ag = fullGrid(grid, h);
    } else {
        h.blocked = [&](glm::vec3 a, glm::vec3 b) { return !embree.sees(a, b); };
        AdaptiveSettings s;
        s.coarseSpacing = float(c.adaptive.coarseSpacing);
        s.turnDegrees = float(c.adaptive.turnDegrees);
        ag = refineAdaptive(grid, s, h);
        maps.weight = ag.weight;
    }
    validGrid = ag.rendered;
    points.resize(validGrid.size());
    for (size_t v = 0; v < points.size(); ++v)
        points[v] = grid.position(validGrid[v]);
}

nlohmann::json statsJson(const ErrorStats& s) {
    return {{"mean", s.mean}, {"p95", s.p95}, {"max", s.max}};
}

void run(const EvaluateCommand& c) {
    const auto t0 = Clock::now();
    auto since = [](Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); };
    // Step 1: everything that can be wrong with the input, before any ray.
    bool known = c.baseline.empty();
    for (const auto& n : baselineNames())
        known = known || n == c.baseline;
    if (!known) throw InputError("--baseline '" + c.baseline + "': expected uniform, kmeans or greedy");
    const auto lookup = parseLookup(c.lookup);
    if (!lookup) throw InputError("--lookup '" + c.lookup + "': expected box, box-fixed or plain");
    c.render.validate();
    c.grid.validate();
    c.adaptive.validate();
    const ProbeFile file = readProbeFile(c.probes);
    Scene scene = loadScene(c.scene);
    if (c.render.strictTextures) requireTextures(scene);
    c.render.apply(scene.render);
    if (c.adaptive.maxAboveFloor) scene.grid.maxAboveFloor = float(*c.adaptive.maxAboveFloor);
    if (!file.sceneName.empty() && file.sceneName != scene.name)
        std::fprintf(stderr, "probeplace: warning: %s was placed in scene '%s'; evaluating it in '%s'\n",
                     c.probes.c_str(), file.sceneName.c_str(), scene.name.c_str());
    const bool progress = true; // a bar on a terminal, else a line every 10 s (core/progress.hpp)

    // Step 2: the grid and its valid points.
    auto t = Clock::now();
    const EmbreeScene embree(scene);
    checkGridBox(scene, embree, c.grid.options(progress), evaluateResources(scene, embree, c), 0);
    const Grid grid = buildGrid(scene, embree, c.grid.options(progress));
    if (grid.validCount() == 0)
        throw InputError(scene.name + ": grid: no valid grid point (" + std::to_string(grid.size()) +
                         " points); expected a grid box inside the level");
    const double gridSeconds = since(t);

    // Step 3: every valid point's probe, batch by batch.
    t = Clock::now();
    const ProbeRenderer renderer(scene, embree);
    const RenderOptions ro = renderOptionsFrom(scene.render);
    EvalMaps pointMaps;
    std::vector<glm::vec3> points;
    std::vector<uint32_t> validGrid;
    renderPoints(grid, renderer, ro, embree, c, points, validGrid, pointMaps, progress);
    const double renderSeconds = since(t);

    // Step 4: the probes: the file's, or the baseline's at the same count (greedy searches with the
    // lookup it is judged by), each rendered at its position with its map at the rendered
    // resolution kept, which the exact box order reads.
    t = Clock::now();
    BoxFitter fitter(points, &embree);
    fitter.lookup = *lookup == LookupModel::Plain ? LookupModel::Box : *lookup;
    // An existing probe whose projection box the scene gives is read through it, as in place.
    for (size_t e = 0; e < scene.existingProjections.size(); ++e)
        if (const auto& b = scene.existingProjections[e])
            fitter.fix(scene.existingProbes[e], {b->min, b->max});
    std::vector<glm::vec3> probes;
    std::vector<uint64_t> ids;
    if (c.baseline.empty()) {
        probes = file.positions;
        for (size_t k = 0; k < probes.size(); ++k)
            ids.push_back(grid.pointAt(probes[k]).value_or(uint64_t(grid.size()) + k));
    } else {
        const std::vector<uint32_t> pick =
            runBaseline(c.baseline, points, grid.spacing, pointMaps, validGrid, file.positions.size(),
                        *lookup == LookupModel::Plain ? nullptr : &fitter);
        for (uint32_t p : pick)
            probes.push_back(points[p]), ids.push_back(validGrid[p]);
        if (pick.size() < file.positions.size())
            std::fprintf(stderr,
                         "probeplace: warning: %zu probes asked, the scene has only %zu valid points\n",
                         file.positions.size(), pick.size());
    }
    EvalMaps probeMaps;
    probeMaps.keepFine = true, probeMaps.fineWidth = ro.width, probeMaps.fineHeight = ro.height;
    renderMaps(renderer, ro, probes, ids, c.render.batchProbes(), probeMaps, nullptr);
    const double probeSeconds = since(t);

    // Step 5: the error under every lookup model (line of sight, boxes fitted to the geometry), so
    // that an artist sees what Godot or Unity show (box-fixed) beside what the placement optimises.
    t = Clock::now();
    std::map<LookupModel, Evaluation> evs;
    for (LookupModel m : {LookupModel::Box, LookupModel::BoxFixed, LookupModel::Plain}) {
        if (m != LookupModel::Plain) fitter.lookup = m;
        evs[m] = evaluatePlacement(points, pointMaps, probes, probeMaps, &embree, 0, RawErrors::Yes,
                                   m == LookupModel::Plain ? nullptr : &fitter);
    }
    const Evaluation& ev = evs[*lookup];
    const double evalSeconds = since(t);
    const double total = since(t0);

    if (c.json) {
        nlohmann::json models = nlohmann::json::object();
        for (const auto& [m, e] : evs)
            models[lookupName(m)] = {{"error", statsJson(e.stats)},
                                     {"raw", statsJson(e.statsRaw)},
                                     {"uncovered_fraction", e.uncoveredFraction}};
        nlohmann::json j = {{"probes", probes.size()},
                            {"valid", grid.validCount()},
                            {"rendered", points.size()},
                            {"adaptive", !c.adaptive.noAdaptive},
                            {"error", statsJson(ev.stats)},
                            {"raw", statsJson(ev.statsRaw)},
                            {"lookup", lookupName(*lookup)},
                            {"lookups", models},
                            {"uncovered_fraction", ev.uncoveredFraction},
                            {"seconds", total}};
        if (!c.baseline.empty()) j["baseline"] = c.baseline;
        std::cout << j.dump(2) << "\n";
        return;
    }
    std::printf("probeplace evaluate %s  (probes: %s)\n", c.scene.c_str(), c.probes.c_str());
    std::printf(
        "  grid %dx%dx%d at %.3g m: %zu points, %zu valid; probes rendered at %dx%d, %d spp, %d bounces\n",
        grid.dims.x, grid.dims.y, grid.dims.z, grid.spacing, grid.size(), grid.validCount(), ro.width,
        ro.height, ro.spp, ro.bounces);
    if (!c.adaptive.noAdaptive)
        std::printf(
            "  adaptive grid: %zu of the valid points rendered (%.1f %%), each weighted by the volume it "
            "stands for; --no-adaptive renders every one\n",
            points.size(), 100.0 * points.size() / std::max<size_t>(1, grid.validCount()));
    if (c.baseline.empty())
        std::printf("  %zu probes from %s\n", probes.size(), c.probes.c_str());
    else
        std::printf("  baseline %s: %zu probes (the count of %s)\n", c.baseline.c_str(), probes.size(),
                    c.probes.c_str());
    std::printf("  error (%.1f %% of points in no box)              mean     p95      max\n",
                100.0 * ev.uncoveredFraction);
    for (const auto& [m, e] : evs)
        std::printf("    %-9s prefiltered (cos^8)  %7.4f  %7.4f  %7.4f%s\n", lookupName(m), e.stats.mean,
                    e.stats.p95, e.stats.max, m == *lookup ? "   <- --lookup" : "");
    std::printf("    %-9s raw maps             %7.4f  %7.4f  %7.4f\n", lookupName(*lookup), ev.statsRaw.mean,
                ev.statsRaw.p95, ev.statsRaw.max);
    std::printf("  seconds: grid %.2f, render %.2f, %s %.2f, evaluation %.2f, total %.2f (CPU; no OpenCL "
                "device used)\n",
                gridSeconds, renderSeconds, c.baseline.empty() ? "probes" : "baseline", probeSeconds,
                evalSeconds, total);
}

} // namespace

void addEvaluateCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "evaluate", "The error of a placement (docs/design.md), or of a baseline at its probe count");
    auto c = std::make_shared<EvaluateCommand>();
    cmd->add_option("SCENE", c->scene, "scene file (docs/scene-format.md)")->required();
    cmd->add_option("--probes", c->probes, "probes.json of probeplace place (probes[].position)")->required();
    cmd->add_option("--baseline", c->baseline,
                    "evaluate uniform, kmeans or greedy at the same probe count instead");
    cmd->add_option(
           "--lookup", c->lookup,
           "the lookup reported first and that greedy searches with: box (parallax-corrected, lobe at "
           "the shading point), box-fixed (lobe at the probe: Godot, Unity, EEVEE) or plain; all three "
           "are reported")
        ->capture_default_str();
    c->grid.add(*cmd);
    c->render.add(*cmd);
    c->adaptive.add(*cmd);
    cmd->add_flag("--json", c->json,
                  "print {probes, valid, rendered, adaptive, error, raw, lookup, lookups: {box, box-fixed, "
                  "plain}, uncovered_fraction, seconds[, baseline]} as JSON");
    cmd->callback([c] { run(*c); });
}

} // namespace pp::cli
