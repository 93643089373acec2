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
#include "evaluate/evaluate.hpp"
#include "grid/validity.hpp"
#include "render/embree_scene.hpp"
#include "render/path_tracer.hpp"
#include "render/probe_batches.hpp"
#include "scene/scene_loader.hpp"

namespace pp::cli {
namespace {

using Clock = std::chrono::steady_clock;

struct EvaluateCommand {
    std::string scene, probes, baseline;
    bool json = false;
    RenderGroup render;
    GridGroup grid;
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

// Renders probes in batches and keeps only their evaluation maps.
void renderMaps(const ProbeRenderer& renderer, const RenderOptions& ro,
                const std::vector<glm::vec3>& positions, const std::vector<uint64_t>& ids, size_t batch,
                EvalMaps& maps, Progress* progress) {
    maps.resize(positions.size());
    renderInBatches(renderer, ro, positions, ids, batch, [&](size_t start, size_t m, const float* pixels) {
        const size_t stride = size_t(3) * ro.width * ro.height;
        parallelFor(m, 0, [&](size_t b, size_t e) {
            maps.add(pixels + b * stride, e - b, ro.width, ro.height, start + b);
        });
        if (progress) progress->advance(m);
    });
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
    c.render.validate();
    c.grid.validate();
    const ProbeFile file = readProbeFile(c.probes);
    Scene scene = loadScene(c.scene);
    c.render.apply(scene.render);
    if (!file.sceneName.empty() && file.sceneName != scene.name)
        std::fprintf(stderr, "probeplace: warning: %s was placed in scene '%s'; evaluating it in '%s'\n",
                     c.probes.c_str(), file.sceneName.c_str(), scene.name.c_str());
    const bool progress = ::isatty(2);

    // Step 2: the grid and its valid points.
    auto t = Clock::now();
    const EmbreeScene embree(scene);
    const Grid grid = buildGrid(scene, embree, c.grid.options(progress));
    std::vector<uint32_t> validGrid;
    for (size_t k = 0; k < grid.size(); ++k)
        if (grid.valid(k)) validGrid.push_back(uint32_t(k));
    if (validGrid.empty())
        throw InputError(scene.name + ": grid: no valid grid point (" + std::to_string(grid.size()) +
                         " points); expected a grid box inside the level");
    std::vector<glm::vec3> points(validGrid.size());
    for (size_t v = 0; v < points.size(); ++v)
        points[v] = grid.position(validGrid[v]);
    const double gridSeconds = since(t);

    // Step 3: every valid point's probe, batch by batch.
    t = Clock::now();
    const ProbeRenderer renderer(scene, embree);
    const RenderOptions ro = renderOptionsFrom(scene.render);
    EvalMaps pointMaps;
    {
        Progress bar("probes", points.size(), progress);
        renderMaps(renderer, ro, points, std::vector<uint64_t>(validGrid.begin(), validGrid.end()),
                   c.render.batchProbes(), pointMaps, &bar);
    }
    const double renderSeconds = since(t);

    // Step 4: the probes: the file's, each rendered at its position, or the baseline's at the same count.
    t = Clock::now();
    std::vector<glm::vec3> probes;
    EvalMaps probeMaps;
    if (c.baseline.empty()) {
        probes = file.positions;
        std::vector<uint64_t> ids(probes.size());
        for (size_t k = 0; k < probes.size(); ++k)
            ids[k] = grid.pointAt(probes[k]).value_or(uint64_t(grid.size()) + k);
        renderMaps(renderer, ro, probes, ids, c.render.batchProbes(), probeMaps, nullptr);
    } else {
        const std::vector<uint32_t> pick =
            runBaseline(c.baseline, points, grid.spacing, pointMaps, validGrid, file.positions.size());
        probeMaps.resize(pick.size());
        for (size_t k = 0; k < pick.size(); ++k) {
            probes.push_back(points[pick[k]]);
            probeMaps.copyFrom(k, pointMaps, pick[k]); // maps and their norms
        }
        if (pick.size() < file.positions.size())
            std::fprintf(stderr,
                         "probeplace: warning: %zu probes asked, the scene has only %zu valid points\n",
                         file.positions.size(), pick.size());
    }
    const double probeSeconds = since(t);

    // Step 5: the error, with line of sight.
    t = Clock::now();
    const Evaluation ev = evaluatePlacement(points, pointMaps, probes, probeMaps, &embree);
    const double evalSeconds = since(t);
    const double total = since(t0);

    if (c.json) {
        nlohmann::json j = {{"probes", probes.size()},
                            {"error", statsJson(ev.stats)},
                            {"raw", statsJson(ev.statsRaw)},
                            {"seconds", total}};
        if (!c.baseline.empty()) j["baseline"] = c.baseline;
        std::cout << j.dump(2) << "\n";
        return;
    }
    std::printf("probeplace evaluate %s  (probes: %s)\n", c.scene.c_str(), c.probes.c_str());
    std::printf(
        "  grid %dx%dx%d at %.3g m: %zu points, %zu valid; probes rendered at %dx%d, %d spp, %d bounces\n",
        grid.dims.x, grid.dims.y, grid.dims.z, grid.spacing, grid.size(), points.size(), ro.width, ro.height,
        ro.spp, ro.bounces);
    if (c.baseline.empty())
        std::printf("  %zu probes from %s\n", probes.size(), c.probes.c_str());
    else
        std::printf("  baseline %s: %zu probes (the count of %s)\n", c.baseline.c_str(), probes.size(),
                    c.probes.c_str());
    std::printf("  error                    mean     p95      max\n");
    std::printf("    prefiltered (cos^8)  %7.4f  %7.4f  %7.4f\n", ev.stats.mean, ev.stats.p95, ev.stats.max);
    std::printf("    raw maps             %7.4f  %7.4f  %7.4f\n", ev.statsRaw.mean, ev.statsRaw.p95,
                ev.statsRaw.max);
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
    c->grid.add(*cmd);
    c->render.add(*cmd);
    cmd->add_flag("--json", c->json, "print {probes, error, raw, seconds[, baseline]} as JSON");
    cmd->callback([c] { run(*c); });
}

} // namespace pp::cli
