// `probeplace evaluate SCENE.json --probes probes.json [--baseline NAME]`:
// the error of DESIGN.md §8 of a placement, or of a baseline at the same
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
#include "features/features.hpp"
#include "grid/adaptive.hpp"
#include "grid/validity.hpp"
#include "render/embree_scene.hpp"
#include "render/path_tracer.hpp"
#include "scene/scene_loader.hpp"

namespace pp::cli {
namespace {

using Clock = std::chrono::steady_clock;

struct EvaluateCommand {
    std::string scene, probes, baseline, resolution;
    bool json = false, noAdaptive = false;
    float coarseSpacing = AdaptiveSettings{}.coarseSpacing, turnDegrees = AdaptiveSettings{}.turnDegrees;
    DeviceOption device;
    std::optional<float> spacing;
    float densityScale = 1.0f;
    std::optional<int> spp, bounces;
    std::optional<uint64_t> seed;
    size_t batch = 256;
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

// A position on a grid point renders as that point's probe (its id is the grid index, as in the
// pipeline), so a probe of a placement gets the very map the placement evaluated.
std::optional<size_t> gridPointAt(const Grid& g, const glm::vec3& p) {
    const glm::vec3 c = (p - g.min) / g.spacing;
    const glm::ivec3 r(glm::round(c));
    if (glm::all(glm::lessThan(glm::abs(c - glm::vec3(r)), glm::vec3(1e-3f))) &&
        glm::all(glm::greaterThanEqual(r, glm::ivec3(0))) && glm::all(glm::lessThan(r, g.dims)))
        return g.index(r.x, r.y, r.z);
    return std::nullopt;
}

// Renders probes in batches and keeps only their evaluation maps.
void renderMaps(const ProbeRenderer& renderer, const RenderOptions& ro,
                const std::vector<glm::vec3>& positions, const std::vector<uint64_t>& ids, size_t batch,
                EvalMaps& maps, Progress* progress) {
    const size_t stride = size_t(3) * ro.width * ro.height;
    maps.resize(positions.size());
    std::vector<float> pixels(std::min(batch, positions.size()) * stride);
    for (size_t start = 0; start < positions.size(); start += batch) {
        const size_t m = std::min(batch, positions.size() - start);
        renderer.render(std::span(positions).subspan(start, m), std::span(ids).subspan(start, m), ro,
                        pixels.data());
        parallelFor(m, 0, [&](size_t b, size_t e) {
            maps.add(pixels.data() + b * stride, e - b, ro.width, ro.height, start + b);
        });
        if (progress) progress->advance(m);
    }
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
// for, or every valid point. Fills points, their grid indices and maps.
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
        std::vector<float> pixels(std::min(c.batch, pts.size()) * stride);
        for (size_t start = 0; start < pts.size(); start += c.batch) {
            const size_t m = std::min(c.batch, pts.size() - start);
            std::vector<glm::vec3> pos(m);
            std::vector<uint64_t> ids(m);
            for (size_t k = 0; k < m; ++k)
                pos[k] = grid.position(pts[start + k]), ids[k] = pts[start + k];
            renderer.render(pos, ids, ro, pixels.data());
            parallelFor(m, 0, [&](size_t b, size_t e) {
                maps.add(pixels.data() + b * stride, e - b, ro.width, ro.height, first + start + b);
                for (size_t k = b; k < e; ++k) {
                    const auto f = lightVector(pixels.data() + k * stride, ro.width, ro.height);
                    std::copy(f.begin(), f.end(), &light[4 * (first + start + k)]);
                }
            });
            bar.advance(m);
        }
    };
    h.light = [&](uint32_t s) { return &light[4 * size_t(s)]; };
    AdaptiveGrid ag;
    if (c.noAdaptive) {
        ag = fullGrid(grid, h);
    } else {
        h.blocked = [&](glm::vec3 a, glm::vec3 b) {
            const glm::vec3 d = b - a;
            const float len = glm::length(d);
            return len > 1e-6f &&
                   embree.occluded(a, d / len, embree.epsilon(), len - embree.epsilon(), MaskSurfaces);
        };
        AdaptiveSettings s;
        s.coarseSpacing = c.coarseSpacing;
        s.turnDegrees = c.turnDegrees;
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
    if (c.densityScale <= 0) throw InputError("--density-scale: expected a positive number");
    if (c.spp && *c.spp <= 0) throw InputError("--spp " + std::to_string(*c.spp) + ": expected at least 1");
    if (c.bounces && *c.bounces < 0)
        throw InputError("--bounces " + std::to_string(*c.bounces) + ": expected 0 or more");
    if (c.batch == 0) throw InputError("--batch: expected at least 1");
    const ProbeFile file = readProbeFile(c.probes);
    Scene scene = loadScene(c.scene);
    if (!c.resolution.empty()) {
        const glm::ivec2 r = parseResolution(c.resolution, "--resolution");
        scene.render.width = r.x, scene.render.height = r.y;
    }
    if (c.spp) scene.render.spp = *c.spp;
    if (c.bounces) scene.render.bounces = *c.bounces;
    if (c.seed) scene.render.seed = *c.seed;
    if (!file.sceneName.empty() && file.sceneName != scene.name)
        std::fprintf(stderr, "probeplace: warning: %s was placed in scene '%s'; evaluating it in '%s'\n",
                     c.probes.c_str(), file.sceneName.c_str(), scene.name.c_str());
    const bool progress = ::isatty(2);

    // Step 2: the grid and its valid points.
    auto t = Clock::now();
    const EmbreeScene embree(scene);
    GridOptions go;
    go.spacing = c.spacing;
    go.densityScale = c.densityScale;
    go.progress = progress;
    const Grid grid = buildGrid(scene, embree, go);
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

    // Step 4: the probes: the file's, each rendered at its position, or the baseline's at the same count.
    t = Clock::now();
    std::vector<glm::vec3> probes;
    EvalMaps probeMaps;
    if (c.baseline.empty()) {
        probes = file.positions;
        std::vector<uint64_t> ids(probes.size());
        for (size_t k = 0; k < probes.size(); ++k)
            ids[k] = gridPointAt(grid, probes[k]).value_or(uint64_t(grid.size()) + k);
        renderMaps(renderer, ro, probes, ids, c.batch, probeMaps, nullptr);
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

    // Step 5: the error of §8, with line of sight.
    t = Clock::now();
    const Evaluation ev = evaluatePlacement(points, pointMaps, probes, probeMaps, &embree);
    const double evalSeconds = since(t);
    const double total = since(t0);

    if (c.json) {
        nlohmann::json j = {
            {"probes", probes.size()},   {"valid", grid.validCount()},   {"rendered", points.size()},
            {"adaptive", !c.noAdaptive}, {"error", statsJson(ev.stats)}, {"raw", statsJson(ev.statsRaw)},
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
    if (!c.noAdaptive)
        std::printf(
            "  adaptive grid: %zu of the valid points rendered (%.1f %%), each weighted by the volume it "
            "stands for; --no-adaptive renders every one\n",
            points.size(), 100.0 * points.size() / std::max<size_t>(1, grid.validCount()));
    if (c.baseline.empty())
        std::printf("  %zu probes from %s\n", probes.size(), c.probes.c_str());
    else
        std::printf("  baseline %s: %zu probes (the count of %s)\n", c.baseline.c_str(), probes.size(),
                    c.probes.c_str());
    std::printf("  error (DESIGN.md §8)     mean     p95      max\n");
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
        "evaluate", "The error of DESIGN.md §8 of a placement, or of a baseline at its probe count");
    auto c = std::make_shared<EvaluateCommand>();
    cmd->add_option("SCENE", c->scene, "scene file (DESIGN.md §10)")->required();
    cmd->add_option("--probes", c->probes, "probes.json of probeplace place (probes[].position)")->required();
    cmd->add_option("--baseline", c->baseline,
                    "evaluate uniform, kmeans or greedy at the same probe count instead");
    c->device.add(*cmd);
    cmd->add_option("--spacing", c->spacing, "grid spacing in metres (overrides the scene)");
    cmd->add_option("--density-scale", c->densityScale, "K times the grid points per axis")
        ->capture_default_str();
    cmd->add_option("--resolution", c->resolution, "probe resolution WxH (overrides the scene)");
    cmd->add_option("--spp", c->spp, "samples per pixel (overrides the scene)");
    cmd->add_option("--bounces", c->bounces, "diffuse bounces after the first hit (overrides the scene)");
    cmd->add_option("--seed", c->seed, "render seed (overrides the scene)");
    cmd->add_flag("--no-adaptive", c->noAdaptive, "render every valid point (default: the adaptive grid)");
    cmd->add_option("--coarse-spacing", c->coarseSpacing, "metres between the adaptive grid's coarse points")
        ->capture_default_str();
    cmd->add_option("--refine-turn", c->turnDegrees, "degrees the light vector may turn across a coarse cell")
        ->capture_default_str();
    cmd->add_option("--batch", c->batch, "probes rendered at once (bounds memory)")->capture_default_str();
    cmd->add_flag("--json", c->json, "print {probes, error, raw, seconds[, baseline]} as JSON");
    cmd->callback([c] { run(*c); });
}

} // namespace pp::cli
