// The pipeline of DESIGN.md §1. Each stage is a call into its own folder of
// host/; this file only orders them, times them and keeps the bookkeeping.
#include "place/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <optional>
#include <random>
#include <sys/resource.h>
#include <thread>

#include "core/errors.hpp"
#include "core/hash.hpp"
#include "core/parallel.hpp"
#include "core/progress.hpp"
#include "device/device.hpp"
#include "features/feature_cache.hpp"
#include "grid/validity.hpp"
#include "place/engine_probes.hpp"
#include "place/resources.hpp"
#include "render/embree_scene.hpp"
#include "render/path_tracer.hpp"

namespace pp {

double PlacementResult::seconds(const std::string& stage) const {
    double s = 0;
    for (const auto& t : times)
        if (t.stage == stage) s += t.seconds;
    return s;
}

namespace {

using Clock = std::chrono::steady_clock;

struct Timer {
    PlacementResult& r;
    Clock::time_point t0 = Clock::now();
    void lap(const std::string& stage) {
        const auto t1 = Clock::now();
        const double s = std::chrono::duration<double>(t1 - t0).count();
        auto it = std::find_if(r.times.begin(), r.times.end(),
                               [&](const StageTime& t) { return t.stage == stage; });
        if (it == r.times.end())
            r.times.push_back({stage, s});
        else
            it->seconds += s;
        t0 = t1;
    }
};

// One job on a thread of its own, joined by wait() or, if an exception leaves place() first,
// by the destructor (a joinable std::thread would end the program).
struct BackgroundTask {
    std::thread thread;
    std::string error;
    void start(std::function<void()> job) { thread = std::thread(std::move(job)); }
    /// Joins; false when nothing was running.
    bool wait() {
        if (!thread.joinable()) return false;
        thread.join();
        return true;
    }
    ~BackgroundTask() { wait(); }
};

size_t peakRss() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return size_t(u.ru_maxrss) * 1024;
}

bool hasColour(const Scene& s) {
    auto grey = [](glm::vec3 c) { return c.x == c.y && c.y == c.z; };
    for (const auto& m : s.materials)
        if (!grey(m.albedo) || !grey(m.emission)) return true;
    for (const auto& l : s.lights)
        if (!grey(l.intensity) || !grey(l.radiance)) return true;
    return !grey(s.sky);
}

// Turns probes into features and evaluation maps batch by batch while their pixels are fresh;
// the pixels of one batch are all that is ever held. The pixels come from the renderer, or from
// an engine's folder (--probes-dir).
struct ProbeFactory {
    const ProbeRenderer& renderer;
    Device& device;
    RenderOptions options;
    size_t batch; ///< probes at once; 0: as many as 64 MiB of pixels hold, at most 1,024
    size_t pixelBytes = 0;

    /// fill(start, m, pixels) writes probes [start, start+m) of n, each W×H; stage names its lap.
    void process(size_t n, int W, int H, const std::string& stage,
                 const std::function<void(size_t, size_t, float*)>& fill, FeatureSet& features,
                 EvalMaps& maps, Timer& timer, Progress* progress) {
        const size_t stride = size_t(3) * W * H;
        // Every batch pays a features launch and its transfers (about 1 ms): 256 probes of 32×16
        // a batch spent more on that than on the kernel.
        const size_t batch = this->batch
                                 ? this->batch
                                 : std::clamp<size_t>((size_t(64) << 20) / (stride * sizeof(float)), 1, 1024);
        std::vector<float> pixels(std::min(batch, n) * stride);
        pixelBytes = std::max(pixelBytes, pixels.size() * sizeof(float));
        for (size_t start = 0; start < n; start += batch) {
            const size_t m = std::min(batch, n - start);
            fill(start, m, pixels.data());
            timer.lap(stage);
            computeFeatures(device, pixels.data(), m, W, H, features, start);
            timer.lap("features");
            parallelFor(m, 0, [&](size_t b, size_t e) {
                maps.add(pixels.data() + b * stride, e - b, W, H, start + b);
            });
            timer.lap("evaluation maps");
            if (progress) progress->advance(m);
        }
    }

    /// Renders probes at positions (their seeds from ids).
    void run(const std::vector<glm::vec3>& positions, const std::vector<uint64_t>& ids, FeatureSet& features,
             EvalMaps& maps, Timer& timer, Progress* progress) {
        process(
            positions.size(), options.width, options.height, "render",
            [&](size_t start, size_t m, float* out) {
                renderer.render(std::span(positions).subspan(start, m), std::span(ids).subspan(start, m),
                                options, out);
            },
            features, maps, timer, progress);
    }
};

ResourceInputs resourceInputs(const Scene& scene, const PlaceOptions& o, const EmbreeScene& embree,
                              size_t gridPoints, size_t validPoints, bool cache = false) {
    ResourceInputs in;
    in.gridPoints = gridPoints;
    in.validPoints = validPoints;
    in.triangles = embree.triangleCount();
    in.width = scene.render.width;
    in.height = scene.render.height;
    in.batch = o.batchProbes;
    in.features = o.features;
    in.cache = cache;
    return in;
}

} // namespace

PlacementResult place(const Scene& sceneIn, const PlaceOptions& o) {
    PlacementResult r;
    Timer timer{r};
    Scene scene = sceneIn;
    if (o.resolution) scene.render.width = o.resolution->x, scene.render.height = o.resolution->y;
    if (o.spp) scene.render.spp = *o.spp;
    if (o.bounces) scene.render.bounces = *o.bounces;
    if (o.seed) scene.render.seed = *o.seed;
    if (o.aggressiveness) scene.placement.aggressiveness = *o.aggressiveness;
    if (o.maxProbes) scene.placement.maxProbes = *o.maxProbes;
    r.sceneName = scene.name;
    MatchSettings match = o.match;
    match.aggressiveness = scene.placement.aggressiveness;
    match.useHue = hasColour(scene);
    if (!match.useHue) r.skipped.push_back({"hue histogram distance", "the scene has no colour"});

    // Stage 1: the device, the scene's rays, the grid and its validity.
    auto device = Device::open(o.device);
    r.device = device->description();
    timer.lap("device");
    EmbreeScene embree(scene);
    timer.lap("scene BVH");
    GridOptions go;
    go.spacing = o.spacing;
    go.densityScale = o.densityScale;
    go.progress = o.progress;

    // The feature cache: keyed by what was rendered, so that other placement parameters or
    // artist edits reuse the probes. Not with the shuffle test hook (it changes the order).
    FeatureSet features;
    features.settings = o.features;
    EvalMaps maps;
    std::optional<FeatureCache> cache;
    BackgroundTask cacheWriter; // after what it reads: destroyed (joined) before it
    if (!o.cacheDir.empty() && !o.shuffle && o.probesDir.empty()) {
        const auto& rs = scene.render;
        const FeatureSettings& fs = o.features;
        const std::string what =
            o.sceneKey + "|" + std::to_string(rs.width) + "x" + std::to_string(rs.height) + "|" +
            std::to_string(rs.spp) + "|" + std::to_string(rs.bounces) + "|" + std::to_string(rs.seed) + "|" +
            (o.spacing ? std::to_string(*o.spacing) : "scene") + "|" + std::to_string(o.densityScale) + "|" +
            std::to_string(fs.lumBins) + "," + std::to_string(fs.hueBins) + "," +
            std::to_string(fs.fftOrder) + "," + std::to_string(fs.lumMinLog2) + "," +
            std::to_string(fs.lumMaxLog2) + "|maps " + std::to_string(EvalMapsRevision) + "|renderer " +
            std::to_string(RendererRevision) + "|validity " + std::to_string(ValidityRevision) +
            "|" PROBEPLACE_VERSION;
        cache.emplace(o.cacheDir, hex16(fnv1a(what)));
        r.cacheFolder = cache->folder().string();
        CachedProbes cp;
        if (cache->load(cp, o.features)) {
            r.grid = std::move(cp.grid);
            r.validGrid = std::move(cp.validGrid);
            features = std::move(cp.features);
            maps = std::move(cp.maps);
            r.fromCache = true;
        }
        timer.lap("feature cache");
    }
    if (!o.probesDir.empty()) {
        r.grid = loadProbeGrid(o.probesDir);
        for (size_t k = 0; k < r.grid.size(); ++k)
            if (r.grid.valid(k)) r.validGrid.push_back(uint32_t(k));
    } else if (!r.fromCache) {
        checkMemory(estimateResources(resourceInputs(scene, o, embree, gridLayout(scene, go).size(), 0)),
                    o.maxMemory, scene.name + ": grid");
        r.grid = buildGrid(scene, embree, go);
        for (size_t k = 0; k < r.grid.size(); ++k)
            if (r.grid.valid(k)) r.validGrid.push_back(uint32_t(k));
    }
    timer.lap("grid");
    const Grid& grid = r.grid;
    const GridCounts gc = countStates(grid);
    r.counts["grid_points"] = gc.total;
    r.counts["valid"] = gc.valid;
    const std::pair<const char*, size_t> invalid[] = {
        {"inside geometry", gc.insideGeometry},
        {"closer than min_clearance", gc.tooClose},
        {"in an exclude volume", gc.excluded},
        {"outside importance volumes (only_importance)", gc.outsideImportance},
        {"not reachable from a player start", gc.unreachable},
        {"outside the level (every ray of the inside test escapes)", gc.outsideLevel}};
    for (auto [why, n] : invalid)
        if (n) r.skipped.push_back({std::to_string(n) + " grid points not rendered", why});
    if (r.validGrid.empty())
        throw InputError(
            scene.name + ": grid: no valid grid point (" + std::to_string(gc.total) +
            " points, all inside geometry, outside the level, excluded or unreachable); expected a grid box "
            "inside the level");
    if (o.shuffle) std::shuffle(r.validGrid.begin(), r.validGrid.end(), std::mt19937_64(o.shuffleSeed));
    const size_t nValid = r.validGrid.size();
    std::vector<glm::vec3> points(nValid);
    for (size_t v = 0; v < nValid; ++v)
        points[v] = grid.position(r.validGrid[v]);
    // Edits that place a probe must place it where a probe can be: checked before any rendering.
    auto admissible = [&](glm::vec3 p) {
        const glm::vec3 g = (p - grid.min) / grid.spacing;
        const glm::ivec3 n = glm::ivec3(glm::floor(g + 0.5f));
        if (glm::any(glm::lessThan(g, glm::vec3(-0.5f))) || glm::any(glm::greaterThanEqual(n, grid.dims)) ||
            glm::any(glm::lessThan(n, glm::ivec3(0))))
            return false;
        return grid.valid(grid.index(n.x, n.y, n.z));
    };
    if (o.edits) {
        for (size_t k = 0; k < o.edits->edits.size(); ++k) {
            const Edit& e = o.edits->edits[k];
            const bool places = e.op == Edit::Op::Add || e.op == Edit::Op::Move || e.op == Edit::Op::Lock;
            const glm::vec3 p = e.op == Edit::Op::Move ? e.b : e.a;
            if (places && !admissible(p))
                throw InputError(o.edits->file + ": edits[" + std::to_string(k) + "]." +
                                 (e.op == Edit::Op::Move ? "to" : "position") +
                                 ": expected a position inside the grid whose nearest grid point is valid");
        }
        if (o.edits->scene != scene.name)
            std::fprintf(stderr, "probeplace: warning: %s was made against scene '%s', not '%s'\n",
                         o.edits->file.c_str(), o.edits->scene.c_str(), scene.name.c_str());
    }

    // Bounded resources: a run that would not fit is refused before any rendering; a cache that
    // would not fit the disk is not written.
    const ResourceEstimate estimate =
        estimateResources(resourceInputs(scene, o, embree, grid.size(), nValid, cache && !r.fromCache));
    checkMemory(estimate, o.maxMemory, scene.name + ": grid");
    r.estimatedMemoryBytes = estimate.memoryBytes;
    if (std::string why; cache && !r.fromCache && !cacheFits(estimate, o.cacheDir, &why)) {
        cache.reset();
        r.cacheFolder.clear();
        r.skipped.push_back({"feature cache", "not written: " + why});
    }

    // Stage 2–3: probes, features and evaluation maps, batch by batch.
    ProbeRenderer renderer(scene, embree);
    ProbeFactory factory{renderer, *device, renderOptionsFrom(scene.render), o.batchProbes};
    timer.lap("grid");
    if (r.fromCache) {
        r.skipped.push_back(
            {"rendering " + std::to_string(nValid) + " probes", "feature cache hit: " + r.cacheFolder});
    } else if (!o.probesDir.empty()) {
        // The engine's probes, read in batches like rendered ones; the first fixes the size.
        int W = 0, H = 0;
        probeSize(o.probesDir, r.validGrid[0], W, H);
        features.resize(nValid);
        maps.resize(nValid);
        Progress progress("probes", nValid, o.progress);
        factory.process(
            nValid, W, H, "read probes",
            [&](size_t start, size_t m, float* out) {
                readProbes(o.probesDir, r.validGrid.data() + start, m, W, H, out);
            },
            features, maps, timer, &progress);
        r.skipped.push_back({"rendering", "probes read from " + o.probesDir});
    } else {
        features.resize(nValid);
        maps.resize(nValid);
        {
            Progress progress("probes", nValid, o.progress);
            std::vector<uint64_t> ids(r.validGrid.begin(), r.validGrid.end());
            factory.run(points, ids, features, maps, timer, &progress);
        }
        if (cache) {
            // Shards of 4,096 points: the unit a distributed render would hand out. Written on a
            // thread of their own while the stages go on (the grid, features and maps are only
            // read from here on): the kernel's page cache takes 126 MB of the station in 0.5 s and
            // 885 MB at 72,000 points in 3.7 s. A cache that cannot be written only warns.
            cacheWriter.start([&cache, &grid, &r, &features, &maps, nValid, &cacheError = cacheWriter.error] {
                try {
                    cache->writeGrid(grid, r.validGrid);
                    for (size_t b = 0; b < nValid; b += 4096)
                        cache->writeShard(b, std::min(nValid, b + 4096), features, maps);
                } catch (const std::exception& e) {
                    cacheError = e.what();
                }
            });
        }
    }
    r.counts["rendered"] = r.fromCache || !o.probesDir.empty() ? 0 : nValid;
    r.flux.resize(nValid);
    r.field.resize(3 * nValid);
    for (size_t v = 0; v < nValid; ++v) {
        r.flux[v] = features.light[4 * v + 3];
        const auto g = fieldTwin(&features.light[4 * v], true, o.advect.fieldEpsilon);
        for (int c = 0; c < 3; ++c)
            r.field[3 * v + c] = float(g[c]);
    }

    // Stage 4: tracing.
    FieldGrid fg;
    fg.nx = grid.dims.x, fg.ny = grid.dims.y, fg.nz = grid.dims.z;
    fg.valid.assign(grid.size(), 0);
    std::vector<float> light(4 * grid.size(), 0.0f);
    for (size_t v = 0; v < nValid; ++v) {
        fg.valid[r.validGrid[v]] = 1;
        std::copy_n(&features.light[4 * v], 4, &light[4 * size_t(r.validGrid[v])]);
    }
    r.advect = advect(*device, fg, light, r.validGrid, o.advect);
    timer.lap("tracing");
    for (int t = 0; t < 4; ++t)
        r.counts[std::string("particles_") + terminationName(Termination(t))] = r.advect.counts[t];

    // Stage 5–6: candidates, basins, initial clusters, split and merge.
    ClusterGrid cg;
    cg.dims = grid.dims;
    cg.gridIndex = r.validGrid;
    cg.validIndex.assign(grid.size(), -1);
    for (size_t v = 0; v < nValid; ++v)
        cg.validIndex[r.validGrid[v]] = int32_t(v);
    r.candidates = findCandidates(cg, r.advect.endCell, o.cluster.minParticles);
    r.counts["candidates"] = r.candidates.point.size();

    std::vector<float> weight(nValid, 1.0f), radiusScale(nValid, 1.0f);
    for (size_t v = 0; v < nValid; ++v) {
        for (const auto& iv : scene.importance)
            if (iv.box.contains(points[v])) weight[v] = std::max(weight[v], iv.weight);
        for (const auto& cs : scene.clusterScale)
            if (cs.box.contains(points[v])) radiusScale[v] *= cs.scale;
        radiusScale[v] /= weight[v];
    }
    DistanceEngine engine(device, features, match);
    const PairMetric metric = [&](const std::vector<std::array<uint32_t, 2>>& pairs) {
        const PairDistances d = engine.compute(pairs, match.useHue);
        std::vector<float> D(pairs.size());
        for (size_t k = 0; k < pairs.size(); ++k)
            D[k] = d.normalized(k, match, std::max(weight[pairs[k][0]], weight[pairs[k][1]]));
        return D;
    };
    const auto visible = [&](uint32_t a, uint32_t b) {
        const glm::vec3 d = points[b] - points[a];
        const float len = glm::length(d);
        return len < 1e-6f ||
               !embree.occluded(points[a], d / len, embree.epsilon(), len - embree.epsilon(), MaskSurfaces);
    };
    ClusterResult clusters = splitAndMerge(
        cg, r.candidates, metric, o.cluster, [&](uint32_t v) { return radiusScale[v]; }, visible);
    r.counts["initial_clusters"] = size_t(clusters.initialCount);
    r.counts["split_clusters"] = size_t(clusters.splitCount);
    r.counts["merged_clusters"] = clusters.clusters.size();
    timer.lap("clustering");

    // Stage 7: representatives. The region medoid, or the paper's mean position checked
    // against the candidates' medoid.
    struct Rep {
        PlacedProbe probe;
        std::vector<uint32_t> region;
    };
    std::vector<Rep> reps;
    std::vector<glm::vec3> offGrid; // positions that need their own probe rendered
    for (size_t c = 0; c < clusters.clusters.size(); ++c) {
        const Cluster& cl = clusters.clusters[c];
        Rep rep;
        rep.probe.cluster = int(c);
        for (uint32_t k : cl.candidates)
            rep.probe.members.push_back(r.validGrid[r.candidates.point[k]]);
        rep.region = cl.region;
        const uint32_t m =
            medoid(maps, cl.region.empty() ? std::vector<uint32_t>{cl.medoid} : cl.region, r.validGrid);
        rep.probe.point = int32_t(m);
        rep.probe.position = points[m];
        rep.probe.representative = "medoid";
        if (o.representative == Representative::Mean) {
            glm::vec3 mean(0.0f);
            for (uint32_t k : cl.candidates)
                mean += points[r.candidates.point[k]];
            mean /= float(cl.candidates.size());
            rep.probe.position = mean;
            rep.probe.point = -1;
            rep.probe.representative = "mean";
            offGrid.push_back(mean);
        }
        reps.push_back(rep);
    }
    // Existing probes, and probes the artist adds or moves, are rendered like any other probe.
    const size_t firstExisting = offGrid.size();
    for (const auto& e : scene.existingProbes)
        offGrid.push_back(e);
    std::vector<size_t> editOff; // per edit: its probe's index in offGrid (add, move)
    if (o.edits)
        for (const Edit& e : o.edits->edits) {
            editOff.push_back(offGrid.size());
            if (e.op == Edit::Op::Add || e.op == Edit::Op::Lock)
                offGrid.push_back(e.a);
            else if (e.op == Edit::Op::Move)
                offGrid.push_back(e.b);
        }
    FeatureSet offFeatures;
    offFeatures.settings = o.features;
    offFeatures.resize(offGrid.size());
    EvalMaps offMaps;
    offMaps.resize(offGrid.size());
    if (!offGrid.empty()) {
        std::vector<uint64_t> ids(offGrid.size());
        std::iota(ids.begin(), ids.end(), uint64_t(grid.size()));
        factory.run(offGrid, ids, offFeatures, offMaps, timer, nullptr);
    }
    timer.lap("representatives");
    // One feature set over the grid points and the off-grid probes, for probe-level comparisons.
    // Without off-grid probes that is the grid's own engine: copying and uploading the features
    // again cost 0.3 s at 72,000 points.
    std::optional<FeatureSet> all;
    std::optional<DistanceEngine> offEngine;
    if (!offGrid.empty()) {
        all.emplace(features);
        all->resize(nValid + offGrid.size());
        std::copy(offFeatures.light.begin(), offFeatures.light.end(), all->light.begin() + 4 * nValid);
        std::copy(offFeatures.lum.begin(), offFeatures.lum.end(),
                  all->lum.begin() + nValid * o.features.lumBins);
        std::copy(offFeatures.hue.begin(), offFeatures.hue.end(),
                  all->hue.begin() + nValid * o.features.hueBins);
        std::copy(offFeatures.fft.begin(), offFeatures.fft.end(),
                  all->fft.begin() + nValid * o.features.fftCount());
        offEngine.emplace(device, *all, match);
    }
    const DistanceEngine& allEngine = offEngine ? *offEngine : engine;
    auto D = [&](uint32_t a, uint32_t b, float w) {
        const PairDistances d = allEngine.compute({{std::min(a, b), std::max(a, b)}}, match.useHue);
        return d.normalized(0, match, w);
    };
    if (o.representative == Representative::Mean) {
        for (size_t c = 0; c < reps.size(); ++c) {
            const uint32_t med = clusters.clusters[c].medoid;
            if (D(uint32_t(nValid + c), med, weight[med]) > 1.0f) {
                // The mean position does not look like the cluster: fall back to the region medoid.
                const auto& region = reps[c].region;
                const uint32_t m =
                    medoid(maps, region.empty() ? std::vector<uint32_t>{med} : region, r.validGrid);
                reps[c].probe.point = int32_t(m);
                reps[c].probe.position = points[m];
                reps[c].probe.representative = "medoid";
            }
        }
    }
    auto featureIndexOf = [&](const Rep& rep) {
        return rep.probe.point >= 0 ? uint32_t(rep.probe.point) : uint32_t(nValid + rep.probe.cluster);
    };

    // Stage 8: cluster control. Existing probes suppress the automatic cluster that matches them.
    size_t dropped = 0;
    if (!scene.existingProbes.empty()) {
        std::vector<Rep> kept;
        for (const Rep& rep : reps) {
            bool suppressed = false;
            const uint32_t a = featureIndexOf(rep);
            const float w = rep.probe.point >= 0 ? weight[rep.probe.point] : 1.0f;
            const float radius = o.cluster.mergeRadius * grid.spacing *
                                 (rep.probe.point >= 0 ? radiusScale[rep.probe.point] : 1.0f);
            for (size_t e = 0; e < scene.existingProbes.size() && !suppressed; ++e)
                suppressed = glm::distance(rep.probe.position, scene.existingProbes[e]) <= radius &&
                             D(a, uint32_t(nValid + firstExisting + e), w) <= 1.0f;
            if (suppressed)
                ++dropped;
            else
                kept.push_back(rep);
        }
        reps = std::move(kept);
    } else {
        r.skipped.push_back({"existing probes", "the scene lists none"});
    }
    r.counts["dropped_for_existing"] = dropped;

    // Probes that stay where they are: the scene's existing probes, then the artist's.
    struct Fixed {
        glm::vec3 position;
        size_t off; // index into offGrid / offMaps
        std::string representative;
    };
    std::vector<Fixed> fixedProbes;
    for (size_t e = 0; e < scene.existingProbes.size(); ++e)
        fixedProbes.push_back({scene.existingProbes[e], firstExisting + e, "existing"});
    // The budget: merge the closest pair by D (regions united, medoid anew) until it fits.
    size_t budgetMerges = 0;
    const size_t existing = fixedProbes.size();
    if (scene.placement.maxProbes) {
        const size_t budget = size_t(std::max(0, *scene.placement.maxProbes));
        while (reps.size() + existing > budget && reps.size() >= 2) {
            std::vector<std::array<uint32_t, 2>> pairs;
            std::vector<std::pair<size_t, size_t>> which;
            for (size_t i = 0; i < reps.size(); ++i)
                for (size_t j = i + 1; j < reps.size(); ++j) {
                    const uint32_t a = featureIndexOf(reps[i]), b = featureIndexOf(reps[j]);
                    pairs.push_back({std::min(a, b), std::max(a, b)});
                    which.push_back({i, j});
                }
            const PairDistances d = allEngine.compute(pairs, match.useHue);
            size_t best = 0;
            for (size_t k = 1; k < pairs.size(); ++k)
                if (d.normalized(k, match) < d.normalized(best, match)) best = k;
            auto [i, j] = which[best];
            Rep& a = reps[i];
            const Rep& b = reps[j];
            a.region.insert(a.region.end(), b.region.begin(), b.region.end());
            std::sort(a.region.begin(), a.region.end());
            a.probe.members.insert(a.probe.members.end(), b.probe.members.begin(), b.probe.members.end());
            std::sort(a.probe.members.begin(), a.probe.members.end());
            const uint32_t m = medoid(maps, a.region, r.validGrid);
            a.probe.point = int32_t(m);
            a.probe.position = points[m];
            a.probe.representative = "medoid";
            reps.erase(reps.begin() + j);
            ++budgetMerges;
        }
        if (reps.size() + existing > budget)
            r.skipped.push_back(
                {"max_probes " + std::to_string(budget), "the existing probes alone exceed it"});
    } else {
        r.skipped.push_back({"max_probes", "no budget set"});
    }
    r.counts["merged_for_budget"] = budgetMerges;

    // The probe list: automatic probes, then the existing ones (kept, marked, never moved).
    std::vector<glm::vec3> probePos;
    EvalMaps finalMaps;
    finalMaps.resize(reps.size() + existing);

    for (size_t k = 0; k < reps.size(); ++k) {
        r.probes.push_back(reps[k].probe);
        probePos.push_back(reps[k].probe.position);
        if (reps[k].probe.point >= 0)
            finalMaps.copyFrom(k, maps, reps[k].probe.point);
        else
            finalMaps.copyFrom(k, offMaps, reps[k].probe.cluster);
    }
    for (size_t e = 0; e < existing; ++e) {
        PlacedProbe p;
        p.position = fixedProbes[e].position;
        p.source = "existing";
        p.representative = fixedProbes[e].representative;
        r.probes.push_back(p);
        probePos.push_back(p.position);
        finalMaps.copyFrom(reps.size() + e, offMaps, fixedProbes[e].off);
    }
    r.counts["existing_probes"] = existing;
    timer.lap("cluster control");

    // Stage 9: Lloyd refinement: every point to its nearest probe, each automatic probe to the
    // medoid of the points it serves, while nothing moves and the error does not rise.
    Evaluation ev = evaluatePlacement(points, maps, probePos, finalMaps, &embree, 0, RawErrors::No);
    if (o.lloyd && !reps.empty()) {
        r.errorBeforeLloyd = ev.stats.mean;
        for (int round = 0; round < o.lloydRounds; ++round) {
            const std::vector<uint32_t> owner = nearestProbe(points, probePos);
            std::vector<std::vector<uint32_t>> served(probePos.size());
            for (size_t v = 0; v < nValid; ++v)
                served[owner[v]].push_back(uint32_t(v));
            std::vector<glm::vec3> nextPos = probePos;
            std::vector<int32_t> nextPoint(reps.size());
            bool moved = false;
            parallelFor(reps.size(), 0, [&](size_t begin, size_t end) {
                for (size_t k = begin; k < end; ++k)
                    nextPoint[k] =
                        served[k].empty() ? r.probes[k].point : int32_t(medoid(maps, served[k], r.validGrid));
            });
            for (size_t k = 0; k < reps.size(); ++k)
                if (nextPoint[k] != r.probes[k].point) {
                    nextPos[k] = points[nextPoint[k]];
                    moved = true;
                }
            if (!moved) break;
            EvalMaps nextMaps = finalMaps;
            for (size_t k = 0; k < reps.size(); ++k)
                if (nextPoint[k] >= 0) nextMaps.copyFrom(k, maps, nextPoint[k]);
            Evaluation next = evaluatePlacement(points, maps, nextPos, nextMaps, &embree, 0, RawErrors::No);
            if (next.stats.mean > ev.stats.mean) break; // a round that raises the error is not taken
            ++r.lloydRounds;
            for (size_t k = 0; k < reps.size(); ++k)
                if (nextPoint[k] != r.probes[k].point) {
                    r.probes[k].point = nextPoint[k];
                    r.probes[k].position = nextPos[k];
                    r.probes[k].representative = "lloyd";
                }
            probePos = nextPos;
            finalMaps = std::move(nextMaps);
            ev = std::move(next);
        }
    } else if (!o.lloyd) {
        r.skipped.push_back({"Lloyd refinement", "--no-lloyd"});
    }
    timer.lap("lloyd");
    r.counts["lloyd_rounds"] = size_t(r.lloydRounds);

    // Stage 10: refinement where the error stays high (the paper's dark areas).
    size_t refined = 0;
    if (o.refine) {
        r.errorBeforeRefine = ev.stats.mean;
        const size_t budget = scene.placement.maxProbes
                                  ? size_t(std::max<ptrdiff_t>(0, ptrdiff_t(*scene.placement.maxProbes) -
                                                                      ptrdiff_t(r.probes.size())))
                                  : SIZE_MAX;
        RefineResult rr = refine(points, maps, probePos, finalMaps, std::move(ev), &embree, r.validGrid,
                                 o.refineSettings, budget);
        for (uint32_t v : rr.added) {
            PlacedProbe p;
            p.position = points[v];
            p.point = int32_t(v);
            p.source = "refine";
            p.representative = "refine";
            r.probes.push_back(p);
        }
        refined = rr.added.size();
        ev = std::move(rr.evaluation);
        if (!refined)
            r.skipped.push_back(
                {"refinement", "no area above e = " + std::to_string(o.refineSettings.threshold) +
                                   " that an added probe would improve"});
    } else {
        r.skipped.push_back({"refinement", "--no-refine"});
    }
    r.counts["refine_probes"] = refined;
    timer.lap("refine");

    // Stage 11: the artist's edits (docs/edits.md), applied in order to the final probes. They
    // come last, so that the probes they name are the ones the artist saw, and nothing moves
    // after them: a re-run with the same inputs gives the same probes, the edits included.
    if (o.edits) {
        size_t ignored = 0;
        auto note = [&](size_t k, const std::string& why) {
            ++ignored;
            std::fprintf(stderr, "probeplace: warning: %s: edits[%zu]: %s; edit ignored\n",
                         o.edits->file.c_str(), k, why.c_str());
        };
        // The probe an edit names: the nearest within one grid spacing, ties to the lowest index.
        auto named = [&](glm::vec3 p) -> size_t {
            size_t which = SIZE_MAX;
            float best = grid.spacing * 1.0001f;
            for (size_t i = 0; i < r.probes.size(); ++i)
                if (float d = glm::distance(r.probes[i].position, p);
                    d <= best && (which == SIZE_MAX || d < best))
                    best = d, which = i;
            return which;
        };
        auto erase = [&](size_t i) {
            r.probes.erase(r.probes.begin() + i);
            probePos.erase(probePos.begin() + i);
            EvalMaps m;
            m.resize(finalMaps.count - 1);
            for (size_t k = 0, j = 0; k < finalMaps.count; ++k)
                if (k != i) m.copyFrom(j++, finalMaps, k);
            finalMaps = std::move(m);
        };
        auto append = [&](const PlacedProbe& p, const EvalMaps& from, size_t index) {
            r.probes.push_back(p);
            probePos.push_back(p.position);
            EvalMaps m;
            m.resize(finalMaps.count + 1);
            for (size_t k = 0; k < finalMaps.count; ++k)
                m.copyFrom(k, finalMaps, k);
            m.copyFrom(finalMaps.count, from, index);
            finalMaps = std::move(m);
        };
        auto artist = [](glm::vec3 p, int32_t point) {
            PlacedProbe a;
            a.position = p;
            a.point = point;
            a.source = "existing";
            a.representative = "artist";
            return a;
        };
        const std::string none = "no probe within one grid spacing of the position";
        for (size_t k = 0; k < o.edits->edits.size(); ++k) {
            const Edit& e = o.edits->edits[k];
            switch (e.op) {
            case Edit::Op::Delete: {
                const size_t i = named(e.a);
                if (i == SIZE_MAX)
                    note(k, none);
                else
                    erase(i);
                break;
            }
            case Edit::Op::DeleteCluster: {
                const size_t i = named(e.a);
                if (i == SIZE_MAX)
                    note(k, none);
                else if (r.probes[i].source == "existing")
                    note(k, "it names an existing or added probe, which has no cluster");
                else
                    erase(i);
                break;
            }
            case Edit::Op::Add:
                append(artist(e.a, -1), offMaps, editOff[k]);
                break;
            case Edit::Op::Move: {
                const size_t i = named(e.a);
                if (i == SIZE_MAX)
                    note(k, none);
                else
                    erase(i);
                append(artist(e.b, -1), offMaps, editOff[k]);
                break;
            }
            case Edit::Op::Lock: {
                // Keep a probe exactly here: the one named takes the position, or one is added.
                const size_t i = named(e.a);
                if (i != SIZE_MAX) erase(i);
                append(artist(e.a, -1), offMaps, editOff[k]);
                break;
            }
            case Edit::Op::AddCluster: {
                // The valid points in the box get a probe of their own, at their medoid; automatic
                // probes inside the box give way to it.
                const Box box{e.a, e.b};
                std::vector<uint32_t> inside;
                for (uint32_t v = 0; v < nValid; ++v)
                    if (box.contains(points[v])) inside.push_back(v);
                if (inside.empty()) {
                    note(k, "the box holds no valid grid point");
                    break;
                }
                for (size_t i = r.probes.size(); i-- > 0;)
                    if (r.probes[i].source != "existing" && box.contains(r.probes[i].position)) erase(i);
                const uint32_t m = medoid(maps, inside, r.validGrid);
                append(artist(points[m], int32_t(m)), maps, m);
                break;
            }
            }
        }
        r.counts["edits"] = o.edits->edits.size();
        r.counts["edits_ignored"] = ignored;
        r.counts["existing_probes"] = size_t(std::count_if(
            r.probes.begin(), r.probes.end(), [](const PlacedProbe& p) { return p.source == "existing"; }));
        ev = evaluatePlacement(points, maps, probePos, finalMaps, &embree, 0, RawErrors::No);
        timer.lap("edits");
    }

    // The raw-map error is reported, not optimised: computed once, for the final probes.
    addRawErrors(ev, maps, finalMaps);
    timer.lap("evaluation");

    // Basins and influence boxes follow the evaluation's assignment (nearest probe in sight).
    for (auto& p : r.probes)
        p.influenceMin = glm::vec3(std::numeric_limits<float>::infinity()), p.influenceMax = -p.influenceMin;
    for (size_t v = 0; v < nValid; ++v) {
        PlacedProbe& p = r.probes[ev.assigned[v]];
        ++p.basinSize;
        p.influenceMin = glm::min(p.influenceMin, points[v]);
        p.influenceMax = glm::max(p.influenceMax, points[v]);
    }
    for (auto& p : r.probes)
        if (p.basinSize == 0) p.influenceMin = p.influenceMax = p.position;
    r.evaluation = std::move(ev);
    r.counts["final_probes"] = r.probes.size();
    r.candidateCluster.assign(r.candidates.point.size(), -1);
    for (const auto& p : r.probes)
        if (p.source == "auto" && p.cluster >= 0 && size_t(p.cluster) < clusters.clusters.size())
            for (size_t k = 0; k < clusters.clusters[p.cluster].candidates.size(); ++k)
                r.candidateCluster[clusters.clusters[p.cluster].candidates[k]] = p.cluster;
    timer.lap("evaluation");

    // The luminance distance around the probe with the largest basin (the paper's figure 11).
    size_t bestProbe = SIZE_MAX;
    for (size_t k = 0; k < r.probes.size(); ++k)
        if (r.probes[k].point >= 0 &&
            (bestProbe == SIZE_MAX || r.probes[k].basinSize > r.probes[bestProbe].basinSize))
            bestProbe = k;
    if (bestProbe != SIZE_MAX) {
        r.lumDistanceProbe = int(bestProbe);
        std::vector<std::array<uint32_t, 2>> pairs;
        const uint32_t a = uint32_t(r.probes[bestProbe].point);
        for (uint32_t v = 0; v < nValid; ++v)
            pairs.push_back({std::min(a, v), std::max(a, v)});
        r.lumDistance = engine.compute(pairs, false).lum;
    }

    // The bake: every final probe at the engine's resolution.
    if (o.bakeResolution.x > 0 && o.bakeResolution.y > 0) {
        RenderOptions bake = renderOptionsFrom(scene.render);
        bake.width = o.bakeResolution.x;
        bake.height = o.bakeResolution.y;
        // The seed and the cache entry follow the position, not the probe's index: a probe that
        // stays where it was bakes to the same bits and, with the cache, is not rendered again.
        size_t fromCache = 0;
        for (size_t k = 0; k < r.probes.size(); ++k) {
            const glm::vec3 p = r.probes[k].position;
            const uint64_t h = fnv1a(std::string_view(reinterpret_cast<const char*>(&p), sizeof p));
            PlacementResult::Baked b;
            if (cache) {
                const uint64_t named = fnv1a(
                    scene.name + "|renderer " + std::to_string(RendererRevision) + "|" PROBEPLACE_VERSION, h);
                b.cached = (cache->folder() / "bake" /
                            (std::to_string(bake.width) + "x" + std::to_string(bake.height) + "-" +
                             hex16(named) + ".exr"))
                               .string();
                // A hit is a whole file (written atomically; an empty one is left by a crash at worst).
                std::error_code ec;
                if (std::filesystem::is_regular_file(b.cached, ec) &&
                    std::filesystem::file_size(b.cached, ec) > 0 && !ec) {
                    ++fromCache;
                    r.baked.push_back(std::move(b));
                    continue;
                }
            }
            b.image = renderer.renderOne(p, uint64_t(1) << 40 | (h & ((uint64_t(1) << 40) - 1)), bake);
            r.baked.push_back(std::move(b));
        }
        r.counts["baked_from_cache"] = fromCache;
        r.counts["baked_rendered"] = r.probes.size() - fromCache;
        timer.lap("bake");
    } else {
        r.skipped.push_back({"bake", "--bake-resolution 0"});
    }
    if (cacheWriter.wait()) timer.lap("feature cache (writing)");
    if (!cacheWriter.error.empty())
        r.skipped.push_back({"feature cache", "not written: " + cacheWriter.error});
    r.peakPixelBytes = factory.pixelBytes;
    r.peakRssBytes = peakRss();

    const auto& rs = scene.render;
    r.parameters = {
        {"resolution", std::to_string(rs.width) + "x" + std::to_string(rs.height)},
        {"spp", std::to_string(rs.spp)},
        {"bounces", std::to_string(rs.bounces)},
        {"seed", std::to_string(rs.seed)},
        {"spacing", std::to_string(grid.spacing)},
        {"density_scale", std::to_string(o.densityScale)},
        {"aggressiveness", std::to_string(match.aggressiveness)},
        {"tau_lum", std::to_string(match.tauLum)},
        {"tau_hue", std::to_string(match.tauHue)},
        {"tau_fft", std::to_string(match.tauFft)},
        {"fft_weight_base", std::to_string(match.fftWeightBase)},
        {"fft_order", std::to_string(o.features.fftOrder)},
        {"lum_bins", std::to_string(o.features.lumBins)},
        {"hue_bins", std::to_string(o.features.hueBins)},
        {"step", std::to_string(o.advect.step)},
        {"min_particles", std::to_string(o.cluster.minParticles)},
        {"merge_radius", std::to_string(o.cluster.mergeRadius)},
        {"representative", o.representative == Representative::Mean ? "mean" : "medoid"},
        {"lloyd", o.lloyd ? "on" : "off"},
        {"refine", o.refine ? "on" : "off"},
        {"refine_threshold", std::to_string(o.refineSettings.threshold)},
        {"max_probes", scene.placement.maxProbes ? std::to_string(*scene.placement.maxProbes) : "none"}};
    return r;
}

} // namespace pp
