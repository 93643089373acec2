// See grid_probes.hpp.
#include "place/grid_probes.hpp"

#include <algorithm>
#include <numeric>
#include <random>

#include "core/progress.hpp"
#include "place/engine_probes.hpp"
#include "render/embree_scene.hpp"
#include "trace/advect.hpp"

namespace pp {

// Probe j of src into slot k of dst (the cache and the shuffle hook reorder probes).
void copyProbe(ProbeData& dst, size_t k, const ProbeData& src, size_t j) {
    const FeatureSettings& f = src.features.settings;
    std::copy_n(&src.features.light[4 * j], 4, &dst.features.light[4 * k]);
    std::copy_n(src.features.lumOf(j), f.lumBins, &dst.features.lum[k * f.lumBins]);
    std::copy_n(src.features.hueOf(j), f.hueBins, &dst.features.hue[k * f.hueBins]);
    std::copy_n(src.features.fftOf(j), f.fftCount(), &dst.features.fft[k * f.fftCount()]);
    dst.maps.copyFrom(k, src.maps, j);
}

// The test hook's seeded reordering of the points with a probe (and of their probes).
void shuffleProbes(std::vector<uint32_t>& grid, ProbeData& data, uint64_t seed) {
    const size_t n = grid.size();
    std::vector<uint32_t> perm(n);
    std::iota(perm.begin(), perm.end(), 0u);
    std::shuffle(perm.begin(), perm.end(), std::mt19937_64(seed));
    ProbeData out(data.features.settings, n);
    std::vector<uint32_t> g(n);
    for (size_t k = 0; k < n; ++k) {
        copyProbe(out, k, data, perm[k]);
        if (!data.maps.weight.empty()) out.maps.weight.push_back(data.maps.weight[perm[k]]);
        g[k] = grid[perm[k]];
    }
    grid = std::move(g);
    data = std::move(out);
}

namespace {

// Which valid points get a probe of their own, and the light of the rest.
// Adaptive: coarse to fine (grid/adaptive.hpp); else every valid point. Probes come from the
// feature cache where it holds them (cached), else from the renderer; renderedNow counts the
// rendered ones. Corners are compared with the default thresholds: the rendered set depends on
// the render settings only, so a re-run with other thresholds finds every probe in the cache.
AdaptiveGrid renderProbes(const Grid& grid, const PlaceOptions& o, const DevicePtr& device,
                          const ProbeRenderer& renderer, const RenderOptions& ro, bool useHue,
                          const EmbreeScene& embree, const ProbeData* cached,
                          const std::vector<uint32_t>& cachedGrid, ProbeData& data, StageTimer& timer,
                          size_t& renderedNow, size_t& pixelBytes, const std::vector<uint32_t>& required,
                          const std::function<void(size_t probes)>& checkMemoryFor) {
    std::vector<int32_t> cachedSlot;
    if (cached) {
        cachedSlot.assign(grid.size(), -1);
        for (size_t v = 0; v < cachedGrid.size(); ++v)
            cachedSlot[cachedGrid[v]] = int32_t(v);
    }
    std::vector<uint32_t> order; // grid index per slot, as handed out
    Progress progress("probes", grid.validCount(), o.progress && !cached);
    AdaptiveHooks h;
    h.render = [&](const std::vector<uint32_t>& pts) {
        timer.lap("adaptive");
        const size_t first = data.features.count;
        checkMemoryFor(first + pts.size()); // before this round's probes are allocated
        data.resize(first + pts.size());
        std::vector<glm::vec3> pos;
        std::vector<uint64_t> ids;
        std::vector<size_t> to;
        for (size_t k = 0; k < pts.size(); ++k) {
            const int32_t c = cached ? cachedSlot[pts[k]] : -1;
            if (c >= 0) {
                copyProbe(data, first + k, *cached, size_t(c));
            } else {
                pos.push_back(grid.position(pts[k]));
                ids.push_back(pts[k]);
                to.push_back(first + k);
            }
        }
        order.insert(order.end(), pts.begin(), pts.end());
        if (cached) timer.lap("feature cache");
        if (pos.empty()) return;
        renderedNow += pos.size();
        ProbeData fresh(data.features.settings, pos.size());
        pixelBytes = std::max(pixelBytes, renderInBatches(renderer, ro, pos, ids, o.batchProbes,
                                                          featuresAndMaps(*device, ro.width, ro.height, fresh,
                                                                          timer, "render", &progress)));
        for (size_t k = 0; k < pos.size(); ++k)
            copyProbe(data, to[k], fresh, k);
    };
    h.light = [&](uint32_t s) { return &data.features.light[4 * size_t(s)]; };
    if (!o.adaptive) return fullGrid(grid, h);
    MatchSettings refineMatch;
    refineMatch.useHue = useHue;
    std::optional<DistanceEngine> engine;
    size_t engineCount = 0;
    h.distance = [&](const std::vector<IndexPair>& pairs) {
        if (!engine || engineCount != data.features.count) {
            engine.reset();
            engine.emplace(device, data.features, refineMatch);
            engineCount = data.features.count;
        }
        const PairDistances d = engine->compute(pairs, refineMatch.useHue);
        std::vector<float> D(pairs.size());
        for (size_t k = 0; k < pairs.size(); ++k)
            D[k] = d.normalized(k, refineMatch);
        return D;
    };
    h.blocked = [&](glm::vec3 a, glm::vec3 b) { return !embree.sees(a, b); };
    if (o.probeClearance > 0)
        h.site = [&](uint32_t g) { return !embree.surfaceWithin(grid.position(g), o.probeClearance); };
    h.required = required;
    FieldGrid fg;
    fg.nx = grid.dims.x, fg.ny = grid.dims.y, fg.nz = grid.dims.z;
    fg.valid.resize(grid.size());
    for (size_t k = 0; k < grid.size(); ++k)
        fg.valid[k] = grid.valid(k);
    h.trace = [&](const std::vector<float>& light) {
        timer.lap("adaptive");
        std::vector<uint32_t> ends = advect(*device, fg, light, order, o.advect).endCell;
        timer.lap("adaptive (tracing)");
        return ends;
    };
    AdaptiveGrid ag = refineAdaptive(grid, o.adaptiveSettings, h);
    timer.lap("adaptive");
    return ag;
}

} // namespace

// Stages 2–3 as the pipeline sees them: the engine's probes (--probes-dir: every valid point),
// else renderProbes from the renderer and the cache. Leaves r.validGrid the points with a probe,
// data their probes, and counts and skipped what was done; returns the adaptive grid.
AdaptiveGrid gridProbes(const PlaceOptions& o, const DevicePtr& device, const ProbeRenderer& renderer,
                        const RenderOptions& ro, bool useHue, const EmbreeScene& embree, PlacementResult& r,
                        ProbeData& data, StageTimer& timer, size_t& pixelBytes,
                        const std::function<void(size_t probes)>& checkMemoryFor) {
    AdaptiveGrid ag;
    AdaptiveHooks read;
    read.render = [](const std::vector<uint32_t>&) {}; // read below, in grid order
    read.light = [&](uint32_t s) { return &data.features.light[4 * size_t(s)]; };
    if (!o.probesDir.empty()) {
        const size_t n = r.validGrid.size();
        data.resize(n);
        Progress progress("probes", n, o.progress);
        int W = 0, H = 0;
        probeSize(o.probesDir, r.validGrid[0], W, H);
        pixelBytes = inBatches(
            n, W, H, o.batchProbes,
            [&](size_t start, size_t m, float* out) {
                readProbes(o.probesDir, r.validGrid.data() + start, m, W, H, out);
            },
            featuresAndMaps(*device, W, H, data, timer, "read probes", &progress));
        r.skipped.push_back({"rendering", "probes read from " + o.probesDir});
        ag = fullGrid(r.grid, read);
    } else {
        std::optional<ProbeData> cached;
        if (r.fromCache) cached.emplace(std::move(data));
        data = ProbeData(o.features);
        size_t renderedNow = 0;
        ag = renderProbes(r.grid, o, device, renderer, ro, useHue, embree, cached ? &*cached : nullptr,
                          r.validGrid, data, timer, renderedNow, pixelBytes, r.roomLattice.all(),
                          checkMemoryFor);
        r.counts.rendered = renderedNow;
        if (r.fromCache && renderedNow == 0)
            r.skipped.push_back({"rendering " + std::to_string(ag.rendered.size()) + " probes",
                                 "feature cache hit: " + r.cacheFolder});
        r.fromCache = r.fromCache && renderedNow == 0;
    }
    if (o.adaptive && o.probesDir.empty()) {
        data.maps.weight = ag.weight;
        r.counts.adaptiveLevels = size_t(ag.levels);
        r.counts.interpolated = ag.interpolated;
        r.counts.adaptiveParticleRounds = size_t(ag.particleRounds);
        r.counts.refinedParticle = ag.refined[int(RefineReason::Particle)];
        r.counts.refinedGeometry = ag.refined[int(RefineReason::Geometry)];
        r.counts.refinedTurn = ag.refined[int(RefineReason::Turn)];
        r.counts.refinedMismatch = ag.refined[int(RefineReason::Mismatch)];
        if (ag.interpolated)
            r.skipped.push_back({std::to_string(ag.interpolated) + " valid points not rendered",
                                 "adaptive grid: their cells' corners match (light vector interpolated)"});
    } else if (!o.adaptive) {
        r.skipped.push_back({"adaptive grid", "--no-adaptive"});
    }
    r.validGrid = ag.rendered;
    r.counts.probePoints = ag.rendered.size();
    return ag;
}

} // namespace pp
