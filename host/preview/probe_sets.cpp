// The probe sets of the preview; see probe_sets.hpp.
#include "preview/probe_sets.hpp"

#include <cmath>
#include <optional>

#include "core/errors.hpp"
#include "evaluate/baselines.hpp"
#include "evaluate/box_fit.hpp"
#include "grid/validity.hpp"
#include "output/bake.hpp"
#include "output/export.hpp"
#include "place/probe_data.hpp"
#include "preview/ggx.hpp"
#include "render/embree_scene.hpp"

namespace pp {

ProbeSetSpec placementSet(const ProbesFile& file) {
    ProbeSetSpec s;
    s.name = "auto";
    for (const ProbeRecord& p : file.probes) {
        s.positions.push_back(p.position);
        s.boxes.push_back({p.projection.min, p.projection.max});
        s.blendDistances.push_back(engineBox(p, file.spacing, nullptr).blendDistance);
        s.baked.push_back(p.baked.empty() ? std::filesystem::path() : file.folder() / p.baked);
    }
    return s;
}

ProbeSetSpec baselineSet(const Scene& scene, const EmbreeScene& embree, const ProbeRenderer& renderer,
                         const std::string& baseline, size_t count) {
    const Grid grid = buildGrid(scene, embree);
    std::vector<glm::vec3> points;
    std::vector<uint32_t> key; // grid indices
    for (size_t i = 0; i < grid.size(); ++i)
        if (grid.valid(i)) points.push_back(grid.position(i)), key.push_back(uint32_t(i));
    if (points.empty())
        throw InputError(scene.name + ": grid: no valid grid point for the " + baseline + " baseline");
    // Only greedy reads maps: every valid point's probe at the scene's render settings (the maps
    // the placement judges by), searched under the box error.
    EvalMaps maps;
    std::optional<BoxFitter> greedyBoxes;
    if (baseline == "greedy") {
        const std::vector<uint64_t> ids(key.begin(), key.end());
        renderMaps(renderer, renderOptionsFrom(scene.render), points, ids, 256, maps, nullptr);
        greedyBoxes.emplace(points, &embree).lookup = LookupModel::Box;
    }
    const std::vector<uint32_t> pick =
        runBaseline(baseline, points, grid.spacing, maps, key, count, greedyBoxes ? &*greedyBoxes : nullptr);
    // Each valid point to its nearest probe, then the boxes around what each serves.
    std::vector<std::vector<uint32_t>> served(pick.size());
    for (uint32_t q = 0; q < points.size(); ++q) {
        size_t best = 0;
        float bestD = INFINITY;
        for (size_t k = 0; k < pick.size(); ++k) {
            const float d = glm::length(points[pick[k]] - points[q]);
            if (d < bestD) bestD = d, best = k;
        }
        served[best].push_back(q);
    }
    const BoxFitter fitter(points, &embree);
    ProbeSetSpec s;
    s.name = baseline;
    for (size_t k = 0; k < pick.size(); ++k) {
        ProbeRecord r;
        r.position = points[pick[k]];
        const ProjectionBox b = fitter.fit(served[k], r.position);
        r.projection = {b.min, b.max};
        s.positions.push_back(r.position);
        s.boxes.push_back(b);
        s.blendDistances.push_back(engineBox(r, grid.spacing, nullptr).blendDistance);
        s.baked.emplace_back();
    }
    return s;
}

EngineLookup buildLookup(const ProbeSetSpec& set, const ProbeRenderer& renderer, const EmbreeScene& embree,
                         const MapSettings& settings, size_t* rendered) {
    std::vector<EngineProbe> probes(set.positions.size());
    size_t fresh = 0;
    for (size_t k = 0; k < probes.size(); ++k) {
        EngineProbe& p = probes[k];
        p.position = set.positions[k];
        p.box = set.boxes[k];
        p.blendDistance = set.blendDistances[k];
        PlanarImage image;
        if (!set.baked[k].empty() && std::filesystem::exists(set.baked[k])) {
            image = readImage(set.baked[k]);
        } else {
            RenderOptions o = settings.bake;
            o.threads = settings.threads;
            image = bakeOne(renderer, o, settings.denoiser, p.position);
            ++fresh;
        }
        p.map = EnvMap(image);
        for (float r : settings.roughness) {
            const float alpha = alphaOf(r);
            const glm::ivec2 res = prefilterResolution(alpha, p.map.width(), p.map.height());
            p.prefiltered.push_back(
                prefilterGgx(p.map, alpha, res.x, res.y, settings.prefilterSamples, settings.threads));
        }
    }
    if (rendered) *rendered = fresh;
    return EngineLookup(std::move(probes), &embree);
}

} // namespace pp
