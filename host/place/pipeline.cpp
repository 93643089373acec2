// The pipeline: place() orders the stages and times them; each stage lives in its own file
// (grid/, place/grid_probes, place/probe_data, trace/, cluster/, place/representatives,
// cluster/control, evaluate/decimate, place/lloyd, evaluate/refine, place/edits,
// place/final_probes). The bake is an output stage that runs after place() returns
// (output/bake.hpp). The helpers here
// are the bookkeeping between stages: index lists, counts, weights and what is skipped.
#include "place/pipeline.hpp"

#include <algorithm>
#include <limits>
#include <numeric>
#include <random>
#include <sys/resource.h>

#include "cluster/control.hpp"
#include "core/errors.hpp"
#include "device/device.hpp"
#include "evaluate/box_fit.hpp"
#include "features/cache_key.hpp"
#include "grid/validity.hpp"
#include "place/engine_probes.hpp"
#include "place/final_probes.hpp"
#include "place/grid_probes.hpp"
#include "place/lloyd.hpp"
#include "place/probe_data.hpp"
#include "place/representatives.hpp"
#include "place/resources.hpp"
#include "place/room_probes.hpp"
#include "render/embree_scene.hpp"
#include "render/path_tracer.hpp"

namespace pp {
namespace {

size_t peakRss() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return size_t(u.ru_maxrss) * 1024;
}

Scene withOverrides(const Scene& in, const PlaceOptions& o) {
    Scene scene = in;
    if (o.resolution) scene.render.width = o.resolution->x, scene.render.height = o.resolution->y;
    if (o.spp) scene.render.spp = *o.spp;
    if (o.bounces) scene.render.bounces = *o.bounces;
    if (o.seed) scene.render.seed = *o.seed;
    if (o.aggressiveness) scene.placement.aggressiveness = *o.aggressiveness;
    if (o.maxProbes) scene.placement.maxProbes = *o.maxProbes;
    if (o.maxAboveFloor) scene.grid.maxAboveFloor = *o.maxAboveFloor;
    return scene;
}

// The hue distance only where there is colour to tell apart.
MatchSettings matchSettingsFor(const Scene& s, MatchSettings m, std::vector<Skipped>& skipped) {
    auto grey = [](glm::vec3 c) { return c.x == c.y && c.y == c.z; };
    bool colour = !grey(s.sky);
    for (const auto& mat : s.materials)
        colour = colour || !grey(mat.albedo) || !grey(mat.emission);
    for (const auto& l : s.lights)
        colour = colour || !grey(l.intensity) || !grey(l.radiance);
    m.aggressiveness = s.placement.aggressiveness;
    m.useHue = colour;
    if (!colour) skipped.push_back({"hue histogram distance", "the scene has no colour"});
    return m;
}

std::vector<uint32_t> validIndices(const Grid& grid) {
    std::vector<uint32_t> v;
    for (size_t k = 0; k < grid.size(); ++k)
        if (grid.valid(k)) v.push_back(uint32_t(k));
    return v;
}

// The sizes the resource estimate of place/resources.hpp is made from.
ResourceInputs resourceInputs(const Scene& scene, const PlaceOptions& o, const EmbreeScene& embree,
                              size_t gridPoints, size_t validPoints, bool cache = false) {
    ResourceInputs in = sceneResources(scene, embree, o.batchProbes, o.features);
    in.gridPoints = gridPoints;
    in.validPoints = validPoints;
    in.cache = cache;
    return in;
}

// The grid's counts and why points were left out; no valid point is the scene's fault.
void countGrid(PlacementResult& r) {
    const GridCounts gc = countStates(r.grid);
    r.counts.gridPoints = gc.total;
    r.counts.valid = gc.valid;
    const std::pair<const char*, size_t> invalid[] = {
        {"inside geometry", gc.insideGeometry},
        {"closer than min_clearance", gc.tooClose},
        {"in an exclude volume", gc.excluded},
        {"outside importance volumes (only_importance)", gc.outsideImportance},
        {"not reachable from a player start", gc.unreachable},
        {"higher than max_above_floor over the surface below", gc.aboveFloor},
        {"outside the level (every ray of the inside test escapes)", gc.outsideLevel}};
    for (auto [why, n] : invalid)
        if (n) r.skipped.push_back({std::to_string(n) + " grid points not rendered", why});
    if (r.validGrid.empty())
        throw InputError(
            r.sceneName + ": grid: no valid grid point (" + std::to_string(gc.total) +
            " points, all inside geometry, outside the level, excluded or unreachable); expected a grid box "
            "inside the level");
}

// Stage 1's grid: the feature cache's on a hit (keyed by what was rendered, so that other
// placement parameters or edits reuse the probes; not with the shuffle test hook, which changes
// the order), else built from the scene or read from the engine's folder. Returns the cache in use.
std::optional<FeatureCache> gridOrCache(const Scene& scene, const EmbreeScene& embree, const PlaceOptions& o,
                                        PlacementResult& r, ProbeData& data, StageTimer& timer) {
    std::optional<FeatureCache> cache;
    if (!o.cacheDir.empty() && !o.shuffle && o.probesDir.empty()) {
        cache.emplace(o.cacheDir, featureCacheKey(o.sceneKey, scene, o.spacing, o.densityScale, o.features));
        r.cacheFolder = cache->folder().string();
        CachedProbes cp;
        CacheScan scan;
        if ((r.fromCache = cache->load(cp, o.features, &scan))) {
            r.grid = std::move(cp.grid);
            r.validGrid = std::move(cp.validGrid);
            data.features = std::move(cp.features);
            data.maps = std::move(cp.maps);
        }
        // Damaged or stray files are passed over (a miss renders again); shards that render-cache
        // was to write and did not are the user's to run.
        for (const std::string& note : scan.notes)
            r.skipped.push_back({"feature cache file", note});
        if (!r.fromCache)
            if (auto missing = missingShards(scan, cache->folder())) throw InputError(*missing);
        timer.lap("feature cache");
    }
    if (!r.fromCache) {
        GridOptions go;
        go.spacing = o.spacing;
        go.densityScale = o.densityScale;
        go.progress = o.progress;
        if (o.probesDir.empty()) { // the lattice must fit before the validity rays run
            ResourceInputs lattice = resourceInputs(scene, o, embree, 0, 0);
            if (o.adaptive) lattice.renderedPoints = 0; // checked round by round (below)
            checkGridBox(scene, embree, go, lattice, o.maxMemory);
        }
        r.grid = o.probesDir.empty() ? buildGrid(scene, embree, go) : loadProbeGrid(o.probesDir);
        r.validGrid = validIndices(r.grid);
    }
    return cache;
}

// Bounded resources: a run that would not fit is refused before any rendering; a cache that
// would not fit the disk is not written (reset, with a note). The adaptive grid renders a share of
// the valid points that it finds as it refines: up front only what every valid point costs is
// checked, then each round's probes before they are rendered (checkRound).
class ResourceGuard {
  public:
    ResourceGuard(const Scene& scene, const PlaceOptions& o, const EmbreeScene& embree,
                  std::optional<FeatureCache>& cache, PlacementResult& r)
        : where_(scene.name), maxMemory_(o.maxMemory), adaptive_(o.adaptive && o.probesDir.empty()),
          inputs_(
              resourceInputs(scene, o, embree, r.grid.size(), r.validGrid.size(), cache && !r.fromCache)) {
        if (adaptive_) inputs_.renderedPoints = 0;
        const ResourceEstimate estimate = estimateResources(inputs_);
        checkMemory(estimate, maxMemory_, where_ + ": grid");
        r.estimatedMemoryBytes = estimate.memoryBytes;
        // The cache's disk check still counts every valid point rendered: the adaptive grid's
        // share is not known yet, and a cache that runs out of disk half-way is worth less than none.
        ResourceInputs allRendered = inputs_;
        allRendered.renderedPoints = SIZE_MAX;
        if (std::string why;
            cache && !r.fromCache && !cacheFits(estimateResources(allRendered), o.cacheDir, &why)) {
            cache.reset();
            r.cacheFolder.clear();
            r.skipped.push_back({"feature cache", "not written: " + why});
        }
    }
    void checkRound(size_t probes, PlacementResult& r) const {
        if (!adaptive_) return;
        ResourceInputs in = inputs_;
        in.renderedPoints = probes;
        const ResourceEstimate e = estimateResources(in);
        checkMemory(e, maxMemory_, where_ + ": adaptive grid");
        r.estimatedMemoryBytes = std::max(r.estimatedMemoryBytes, e.memoryBytes);
    }

  private:
    std::string where_;
    size_t maxMemory_;
    bool adaptive_;
    ResourceInputs inputs_;
};

// The light field the report draws: per valid point the flux and the unit direction g.
void lightField(const FeatureSet& f, float fieldEpsilon, PlacementResult& r) {
    const size_t n = r.validGrid.size();
    r.flux.resize(n);
    r.field.resize(3 * n);
    for (size_t v = 0; v < n; ++v) {
        r.flux[v] = f.light[4 * v + 3];
        const auto g = fieldTwin(&f.light[4 * v], true, fieldEpsilon);
        for (int c = 0; c < 3; ++c)
            r.field[3 * v + c] = float(g[c]);
    }
}

// Stage 4: every valid point carries light (its own or its cell's, adaptive) and sends a
// particle, as on the full grid: the points with a probe first (their basins), then the coarse
// ones, which only count towards the candidates. One that ends at a coarse point ends at the
// probe standing for it, so candidates are points with a probe.
AdvectResult traceParticles(Device& device, const Grid& grid, const std::vector<uint32_t>& validGrid,
                            const AdaptiveGrid& ag, const AdvectSettings& settings) {
    FieldGrid fg;
    fg.nx = grid.dims.x, fg.ny = grid.dims.y, fg.nz = grid.dims.z;
    fg.valid.assign(grid.size(), 0);
    for (size_t k = 0; k < grid.size(); ++k)
        fg.valid[k] = grid.valid(k);
    std::vector<uint32_t> starts = validGrid;
    for (size_t k = 0; k < grid.size(); ++k)
        if (grid.valid(k) && ag.slotOf[k] < 0) starts.push_back(uint32_t(k));
    AdvectResult a = advect(device, fg, ag.light, starts, settings);
    for (uint32_t& e : a.endCell)
        e = ag.representative(grid, e);
    return a;
}

ClusterGrid clusterGrid(const Grid& grid, const std::vector<uint32_t>& validGrid) {
    ClusterGrid cg;
    cg.dims = grid.dims;
    cg.gridIndex = validGrid;
    cg.validIndex.assign(grid.size(), -1);
    for (size_t v = 0; v < validGrid.size(); ++v)
        cg.validIndex[validGrid[v]] = int32_t(v);
    return cg;
}

// Importance volumes raise a point's weight (stricter thresholds); cluster-scale volumes over
// that weight scale its merge radius.
struct PointWeights {
    std::vector<float> weight, radiusScale;
};
PointWeights pointWeights(const Scene& scene, const std::vector<glm::vec3>& points) {
    PointWeights w{std::vector<float>(points.size(), 1.0f), std::vector<float>(points.size(), 1.0f)};
    for (size_t v = 0; v < points.size(); ++v) {
        for (const auto& iv : scene.importance)
            if (iv.box.contains(points[v])) w.weight[v] = std::max(w.weight[v], iv.weight);
        for (const auto& cs : scene.clusterScale)
            if (cs.box.contains(points[v])) w.radiusScale[v] *= cs.scale;
        w.radiusScale[v] /= w.weight[v];
    }
    return w;
}

// Stages 5–6's split and merge under D (thresholds raised by the importance weight of the pair),
// with line of sight between the points that may join.
ClusterResult clusterCandidates(const ClusterGrid& cg, const Candidates& candidates,
                                const DistanceEngine& engine, const MatchSettings& match,
                                const PointWeights& w, const std::vector<glm::vec3>& points,
                                const EmbreeScene& embree, const ClusterSettings& settings) {
    const PairMetric metric = [&](const std::vector<IndexPair>& pairs) {
        const PairDistances d = engine.compute(pairs, match.useHue);
        std::vector<float> D(pairs.size());
        for (size_t k = 0; k < pairs.size(); ++k)
            D[k] = d.normalized(k, match, std::max(w.weight[pairs[k][0]], w.weight[pairs[k][1]]));
        return D;
    };
    const Visibility visible = [&](uint32_t a, uint32_t b) { return embree.sees(points[a], points[b]); };
    return splitAndMerge(
        cg, candidates, metric, settings, [&](uint32_t v) { return w.radiusScale[v]; }, visible);
}

// Stage 7's probes off the grid, rendered like any other: the mean positions, then the existing
// probes (from firstExisting), then those the artist adds or moves (editOff: per edit).
std::vector<glm::vec3> offGridPositions(const std::vector<ClusterProbe>& reps, const Scene& scene,
                                        const std::optional<Edits>& edits, size_t& firstExisting,
                                        std::vector<size_t>& editOff) {
    std::vector<glm::vec3> offGrid;
    for (const auto& p : reps)
        if (p.atMean) offGrid.push_back(p.position);
    firstExisting = offGrid.size();
    offGrid.insert(offGrid.end(), scene.existingProbes.begin(), scene.existingProbes.end());
    if (edits) editOff = editProbePositions(*edits, offGrid);
    return offGrid;
}

// Stage 7's off-grid probes, their ids after the grid's; returns the pixel buffer's bytes.
size_t renderOffGrid(const ProbeRenderer& renderer, const RenderOptions& ro,
                     const std::vector<glm::vec3>& offGrid, size_t gridSize, size_t batch, Device& device,
                     ProbeData& off, StageTimer& timer) {
    if (offGrid.empty()) return 0;
    std::vector<uint64_t> ids(offGrid.size());
    std::iota(ids.begin(), ids.end(), uint64_t(gridSize));
    return renderInBatches(renderer, ro, offGrid, ids, batch,
                           featuresAndMaps(device, ro.width, ro.height, off, timer, "render", nullptr));
}

// D between probes: feature index v < nValid is valid point v, nValid + k is off-grid probe k.
struct ProbeComparisons {
    const DistanceEngine& engine;
    const MatchSettings& match;
    size_t nValid;
    float D(uint32_t a, uint32_t b, float weight) const {
        return engine.compute({{std::min(a, b), std::max(a, b)}}, match.useHue).normalized(0, match, weight);
    }
    uint32_t indexOf(const ClusterProbe& p) const {
        return p.point >= 0 ? uint32_t(p.point) : uint32_t(nValid + p.cluster);
    }
    /// D between the probes of each pair (weight 1), for the budget.
    std::vector<float> pairs(const std::vector<ClusterProbe>& ps, const std::vector<IndexPair>& which) const {
        std::vector<IndexPair> pairs;
        for (const auto& [i, j] : which) {
            const uint32_t a = indexOf(ps[i]), b = indexOf(ps[j]);
            pairs.push_back({std::min(a, b), std::max(a, b)});
        }
        const PairDistances d = engine.compute(pairs, match.useHue);
        std::vector<float> out(pairs.size());
        for (size_t k = 0; k < pairs.size(); ++k)
            out[k] = d.normalized(k, match);
        return out;
    }
};

// Stage 8: an existing probe suppresses the cluster probe within the merge radius (radius, metres,
// scaled per point) that it matches under D. The budget is decimation's (stage 8b).
void controlClusters(std::vector<ClusterProbe>& reps, const Scene& scene, size_t firstExisting, float radius,
                     const PointWeights& w, const ProbeComparisons& compare, const ValidPoints& at,
                     PlacementResult& r) {
    const std::vector<glm::vec3>& existing = scene.existingProbes;
    if (!existing.empty())
        r.counts.droppedForExisting =
            suppressByExisting(reps, existing.size(), [&](const ClusterProbe& p, size_t e) {
                const bool onGrid = p.point >= 0;
                return glm::distance(p.position, existing[e]) <=
                           radius * (onGrid ? w.radiusScale[p.point] : 1.0f) &&
                       compare.D(compare.indexOf(p), uint32_t(compare.nValid + firstExisting + e),
                                 onGrid ? w.weight[p.point] : 1.0f) <= 1.0f;
            });
    else
        r.skipped.push_back({"existing probes", "the scene lists none"});
    (void)at;
    if (!scene.placement.maxProbes) r.skipped.push_back({"max_probes", "no budget set"});
}

// The clusters' own probes: the first of reps (place/room_probes.hpp puts them before the rooms').
size_t clusterProbeCount(const std::vector<ClusterProbe>& reps) {
    return size_t(std::count_if(reps.begin(), reps.end(), [](const ClusterProbe& p) { return !p.byRoom; }));
}

// Whether the rooms choose their probes (stage 8b): not with --merge-error off (every cluster kept)
// nor with the paper's mean positions (the level-wide decimation).
bool roomsChoose(const PlaceOptions& o) {
    return o.decimate && o.representative == Representative::Medoid;
}

// Stage 8b (place/room_probes.hpp): each room's probes chosen on its own, in place of the
// clusters' probes in it, unless --merge-error is off (every cluster kept) or the paper's mean
// positions are asked for (they keep the level-wide decimation).
void selectByRoom(const PlaceOptions& o, PlacementResult& r, const ValidPoints& at, const BoxFitter* boxes,
                  const std::vector<float>& weight, const FixedProbes& fixed,
                  std::vector<ClusterProbe>& reps) {
    if (!roomsChoose(o) || r.rooms.rooms.empty()) return;
    const size_t before = reps.size();
    reps = roomProbes(reps, at, r.grid, r.rooms, r.roomLattice, boxes, weight, fixed, o.roomSettings);
    r.counts.decimated = before > reps.size() ? before - reps.size() : 0;
    // Lloyd would move the rooms' probes by the level's mean, across doorways and by the noise of
    // one site against its neighbour, which the selection's tie-break is there to ignore.
    if (o.lloyd && clusterProbeCount(reps) == 0)
        r.skipped.push_back({"Lloyd refinement", "the rooms' selection placed the probes"});
}

// One decimation pass (evaluate/decimate.hpp) over the first `removable` automatic probes: they are
// removed while the box-projected mean error rises less than ds.mergeError, then down to the budget.
void decimatePass(const ValidPoints& at, const EmbreeScene& embree, const BoxFitter* boxes,
                  const DecimateSettings& ds, size_t removable, size_t budget,
                  const std::vector<float>& weight, std::vector<ClusterProbe>& reps, ProbeList& list,
                  PlacementResult& r) {
    const DecimateResult dr = decimate(at.points, at.maps, list.positions, list.maps, removable, &embree,
                                       boxes, at.validGrid, ds, budget, weight);
    std::vector<uint32_t> gone = dr.removed;
    std::sort(gone.rbegin(), gone.rend());
    for (uint32_t k : gone) {
        reps.erase(reps.begin() + k);
        list.erase(k);
    }
    r.counts.decimated = r.counts.decimated.value_or(0) + dr.removed.size();
}

// The threshold removes the clusters' own probes (all of them unless the rooms chose some); a
// budget then takes the same order over every automatic probe.
void decimateProbes(const ValidPoints& at, const EmbreeScene& embree, const BoxFitter* boxes,
                    const PlaceOptions& o, std::optional<int> maxProbes, const std::vector<float>& weight,
                    std::vector<ClusterProbe>& reps, ProbeList& list, PlacementResult& r) {
    const size_t budget = maxProbes ? size_t(std::max(0, *maxProbes)) : SIZE_MAX;
    if (!o.decimate) r.skipped.push_back({"decimation", "--merge-error off"});
    if (const size_t free = clusterProbeCount(reps); o.decimate && free > 0)
        decimatePass(at, embree, boxes, o.decimateSettings, free, SIZE_MAX, weight, reps, list, r);
    if (list.probes.size() > budget)
        decimatePass(at, embree, boxes, {-1.0, o.decimateSettings.sample}, reps.size(), budget, weight, reps,
                     list, r);
    if (list.probes.size() > budget)
        r.skipped.push_back({"max_probes " + std::to_string(budget), "the existing probes alone exceed it"});
}

// The probe list after cluster control: automatic probes, then the existing ones (kept, marked,
// never moved), each with its map (grid maps on a grid point, else the off-grid maps).
ProbeList probeList(const std::vector<ClusterProbe>& reps, const std::vector<glm::vec3>& existing,
                    size_t firstExisting, const EvalMaps& gridMaps, const EvalMaps& offMaps) {
    ProbeList list;
    list.maps.resize(reps.size() + existing.size());
    for (size_t k = 0; k < reps.size(); ++k) {
        PlacedProbe p;
        p.position = reps[k].position;
        p.representative = reps[k].byRoom   ? Representative::Room
                           : reps[k].atMean ? Representative::Mean
                                            : Representative::Medoid;
        p.cluster = reps[k].cluster;
        p.point = reps[k].point;
        p.members = reps[k].members;
        list.probes.push_back(p);
        list.positions.push_back(p.position);
        if (p.point >= 0)
            list.maps.copyFrom(k, gridMaps, p.point);
        else
            list.maps.copyFrom(k, offMaps, p.cluster);
    }
    for (size_t e = 0; e < existing.size(); ++e) {
        PlacedProbe p;
        p.position = existing[e];
        p.source = ProbeSource::Existing;
        p.representative = Representative::Existing;
        list.probes.push_back(p);
        list.positions.push_back(p.position);
        list.maps.copyFrom(reps.size() + e, offMaps, firstExisting + e);
    }
    return list;
}

// Stage 10: probes added where the error stays high (the paper's dark areas), within the budget.
size_t addRefinementProbes(const ValidPoints& at, const EmbreeScene& embree, std::optional<int> maxProbes,
                           const RefineSettings& settings, ProbeList& list, Evaluation& ev,
                           std::vector<Skipped>& skipped, const BoxFitter* boxes) {
    const size_t budget =
        maxProbes ? size_t(std::max<ptrdiff_t>(0, ptrdiff_t(*maxProbes) - ptrdiff_t(list.probes.size())))
                  : SIZE_MAX;
    RefineResult rr = refine(at.points, at.maps, list.positions, list.maps, std::move(ev), &embree,
                             at.validGrid, settings, budget, boxes);
    for (uint32_t v : rr.added) {
        PlacedProbe p;
        p.position = at.points[v];
        p.point = int32_t(v);
        p.source = ProbeSource::Refine;
        p.representative = Representative::Refine;
        list.probes.push_back(p);
    }
    ev = std::move(rr.evaluation);
    if (rr.added.empty())
        skipped.push_back({"refinement", "no area above e = " + std::to_string(settings.threshold) +
                                             " that an added probe would improve"});
    return rr.added.size();
}

// What stages 9–11 need of the probes rendered off the grid: their maps and each edit's probe.
struct OffGridProbes {
    const EvalMaps& maps;
    const std::vector<size_t>& editOff;
};

// Stages 9–11 on the probe list after decimation: Lloyd moves the automatic probes (the first
// `movable`), refinement adds probes where the error stays high, and the artist's edits apply
// last, so that the probes they name are the ones the artist saw and nothing moves after them.
// Returns the evaluation of the probes as they end (loops' order, no raw-map error).
Evaluation improveProbes(const ValidPoints& at, const EmbreeScene& embree, const BoxFitter* boxes,
                         const PlaceOptions& o, const Scene& scene, size_t movable, const OffGridProbes& off,
                         ProbeList& list, PlacementResult& r, StageTimer& timer) {
    auto evaluate = [&] {
        return evaluatePlacement(at.points, at.maps, list.positions, list.maps, &embree, 0, RawErrors::No,
                                 boxes);
    };
    Evaluation ev = evaluate();
    if (o.lloyd && movable) {
        r.errorBeforeLloyd = ev.stats.mean;
        r.lloydRounds =
            lloyd(at.points, at.maps, at.validGrid, embree, movable, o.lloydRounds, list, ev, boxes);
    } else if (!o.lloyd) {
        r.skipped.push_back({"Lloyd refinement", "--no-lloyd"});
    }
    timer.lap("lloyd");
    r.counts.lloydRounds = size_t(r.lloydRounds);
    if (o.refine) {
        r.errorBeforeRefine = ev.stats.mean;
        r.counts.refineProbes = addRefinementProbes(at, embree, scene.placement.maxProbes, o.refineSettings,
                                                    list, ev, r.skipped, boxes);
    } else {
        r.skipped.push_back({"refinement", "--no-refine"});
    }
    timer.lap("refine");
    if (o.edits) {
        r.counts.editsIgnored = applyEdits(
            *o.edits, {at.points, at.maps, at.validGrid, r.grid.spacing, off.maps, off.editOff}, list);
        r.counts.edits = o.edits->edits.size();
        r.counts.existingProbes =
            size_t(std::count_if(list.probes.begin(), list.probes.end(),
                                 [](const PlacedProbe& p) { return p.source == ProbeSource::Existing; }));
        ev = evaluate();
        timer.lap("edits");
    }
    return ev;
}

// The parameters as used, for probes.json.
std::map<std::string, std::string> parameterEcho(const Scene& scene, float spacing, const PlaceOptions& o,
                                                 const MatchSettings& match) {
    const auto& rs = scene.render;
    return {{"resolution", std::to_string(rs.width) + "x" + std::to_string(rs.height)},
            {"spp", std::to_string(rs.spp)},
            {"bounces", std::to_string(rs.bounces)},
            {"seed", std::to_string(rs.seed)},
            {"spacing", std::to_string(spacing)},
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
            {"representative", toString(o.representative)},
            {"lloyd", o.lloyd ? "on" : "off"},
            {"refine", o.refine ? "on" : "off"},
            {"adaptive", o.adaptive && o.probesDir.empty() ? "on" : "off"},
            {"coarse_spacing", std::to_string(o.adaptiveSettings.coarseSpacing)},
            {"refine_turn_deg", std::to_string(o.adaptiveSettings.turnDegrees)},
            {"refine_threshold", std::to_string(o.refineSettings.threshold)},
            {"probe_clearance", std::to_string(o.probeClearance)},
            {"lookup", lookupName(o.lookup)},
            {"merge_error", o.decimate ? std::to_string(o.decimateSettings.mergeError) : "off"},
            {"room_gain", std::to_string(o.roomSettings.gain)},
            {"max_probes", scene.placement.maxProbes ? std::to_string(*scene.placement.maxProbes) : "none"}};
}

} // namespace

PlacementResult place(const Scene& sceneIn, const PlaceOptions& o) {
    PlacementResult r;
    StageTimer timer(r.times);
    const Scene scene = withOverrides(sceneIn, o);
    r.sceneName = scene.name;
    const MatchSettings match = matchSettingsFor(scene, o.match, r.skipped);

    // Stage 1: the device, the scene's rays, the grid and its validity, or the feature cache's
    // grid (keyed by what was rendered, so that other placement parameters or edits reuse the
    // probes; not with the shuffle test hook, which changes the order).
    auto device = Device::open(o.device);
    r.device = device->description();
    timer.lap("device");
    EmbreeScene embree(scene);
    timer.lap("scene BVH");
    ProbeData data(o.features);
    std::optional<FeatureCache> cache = gridOrCache(scene, embree, o, r, data, timer);
    BackgroundTask cacheWriter; // after what it reads: destroyed (joined) before it
    timer.lap("grid");
    countGrid(r);
    if (o.edits) checkEdits(*o.edits, r.grid, scene.name); // before any rendering
    const ResourceGuard guard(scene, o, embree, cache, r);
    auto checkMemoryFor = [&](size_t probes) { guard.checkRound(probes, r); };

    // Stages 2–3: which points get a probe (the adaptive grid), their probes, features and
    // evaluation maps, batch by batch.
    const ProbeRenderer renderer(scene, embree, o.renderMemo);
    const RenderOptions ro = renderOptionsFrom(scene.render);
    r.rooms = levelRooms(r.grid, embree); // before rendering: the rooms' sites are rendered
    if (roomsChoose(o))
        r.roomLattice = roomLattice(r.grid, r.rooms, o.roomSettings, [&](uint32_t g) {
            return !embree.surfaceWithin(r.grid.position(g), o.probeClearance);
        });
    timer.lap("grid");
    size_t pixelBytes = 0;
    const AdaptiveGrid ag =
        gridProbes(o, device, renderer, ro, match.useHue, embree, r, data, timer, pixelBytes, checkMemoryFor);
    if (cache && !r.fromCache) writeCacheInBackground(cacheWriter, *cache, r.grid, r.validGrid, data);
    if (o.shuffle) shuffleProbes(r.validGrid, data, o.shuffleSeed); // never with a cache
    const size_t nValid = r.validGrid.size();                       // the points with a probe of their own
    std::vector<glm::vec3> points(nValid);
    for (size_t v = 0; v < nValid; ++v)
        points[v] = r.grid.position(r.validGrid[v]);
    lightField(data.features, o.advect.fieldEpsilon, r);
    data.maps.site = clearSites(embree, points, o.probeClearance); // where automatic probes may stand
    data.maps.clearance = surfaceDistances(embree, points, 4.0f);  // the medoids' tie-break

    // Stage 4: tracing.
    r.advect = traceParticles(*device, r.grid, r.validGrid, ag, o.advect);
    timer.lap("tracing");
    r.counts.particles = r.advect.counts;

    // Stages 5–6: candidates, basins, initial clusters, split and merge.
    const ClusterGrid cg = clusterGrid(r.grid, r.validGrid);
    r.candidates = findCandidates(cg, r.advect.endCell, o.cluster.minParticles);
    r.counts.candidates = r.candidates.point.size();
    const PointWeights w = pointWeights(scene, points);
    const DistanceEngine engine(device, data.features, match);
    const ClusterResult clusters =
        clusterCandidates(cg, r.candidates, engine, match, w, points, embree, o.cluster);
    r.counts.initialClusters = size_t(clusters.initialCount);
    r.counts.splitClusters = size_t(clusters.splitCount);
    r.counts.mergedClusters = clusters.clusters.size();
    timer.lap("clustering");

    // Stage 7: representatives, and the probes rendered off the grid.
    std::vector<int32_t> pointRooms(nValid);
    for (size_t v = 0; v < nValid; ++v)
        pointRooms[v] = r.rooms.of[r.validGrid[v]];
    const ValidPoints at{points, data.maps, r.validGrid, pointRooms};
    std::vector<ClusterProbe> reps =
        clusterProbes(clusters, r.candidates, at, o.representative == Representative::Mean);
    size_t firstExisting = 0;
    std::vector<size_t> editOff; // per edit: its probe's index in offGrid
    const std::vector<glm::vec3> offGrid = offGridPositions(reps, scene, o.edits, firstExisting, editOff);
    ProbeData off(o.features, offGrid.size());
    pixelBytes = std::max(
        pixelBytes, renderOffGrid(renderer, ro, offGrid, r.grid.size(), o.batchProbes, *device, off, timer));
    timer.lap("representatives");
    // One feature set over the grid points and the off-grid probes, for probe-level comparisons.
    // Without off-grid probes that is the grid's own engine: copying and uploading the features
    // again cost 0.3 s at 72,000 points.
    std::optional<FeatureSet> all;
    std::optional<DistanceEngine> offEngine;
    if (!offGrid.empty())
        offEngine.emplace(device, all.emplace(concatenated(data.features, off.features)), match);
    const ProbeComparisons compare{offEngine ? *offEngine : engine, match, nValid};
    if (o.representative == Representative::Mean)
        checkMeans(reps, clusters, at, [&](size_t c, uint32_t med) {
            return compare.D(uint32_t(nValid + c), med, w.weight[med]);
        });

    // Stage 8: cluster control: existing probes suppress the clusters they match, the budget
    // merges the closest pairs.
    controlClusters(reps, scene, firstExisting, o.cluster.mergeRadius * r.grid.spacing, w, compare, at, r);
    timer.lap("cluster control");
    std::optional<BoxFitter> fitter;
    if (o.lookup != LookupModel::Plain) {
        fixExistingBoxes(scene, fitter.emplace(points, &embree));
        fitter->lookup = o.lookup;
    }
    const BoxFitter* boxes = fitter ? &*fitter : nullptr;
    timer.lap("box fit rays");

    // Stage 8b: the fewest probes under the error's lookup, room by room, then the budget.
    selectByRoom(o, r, at, boxes, w.weight, {scene.existingProbes, off.maps, firstExisting}, reps);
    ProbeList list = probeList(reps, scene.existingProbes, firstExisting, data.maps, off.maps);
    r.counts.existingProbes = scene.existingProbes.size();
    decimateProbes(at, embree, boxes, o, scene.placement.maxProbes, w.weight, reps, list, r);
    timer.lap("decimation");

    // Stages 9–11: Lloyd (the clusters' own probes), refinement where the error stays high, the
    // artist's edits.
    Evaluation ev = improveProbes(at, embree, boxes, o, scene, clusterProbeCount(reps), {off.maps, editOff},
                                  list, r, timer);

    // Evaluation: the exact order of the box lookup, and the raw-map error, which is reported, not
    // optimised, so both are computed once here.
    ev = finalEvaluation(renderer, ro, o, at, embree, boxes, list, r.grid.size(), std::move(ev));
    timer.lap("evaluation");
    r.probes = std::move(list.probes);
    assignBasins(r.probes, ev, points, data.maps.weight);
    fitProjections(r.probes, ev, points, embree, scene);
    locateProbes(r, embree, o.probeClearance);
    r.evaluation = std::move(ev);
    r.counts.finalProbes = r.probes.size();
    r.candidateCluster = candidateClusters(r.probes, clusters, r.candidates.point.size());
    timer.lap("evaluation");
    lumDistancePicture(engine, r);

    if (cacheWriter.wait()) timer.lap("feature cache (writing)");
    if (!cacheWriter.error.empty())
        r.skipped.push_back({"feature cache", "not written: " + cacheWriter.error});
    r.peakPixelBytes = pixelBytes;
    r.peakRssBytes = peakRss();
    r.parameters = parameterEcho(scene, r.grid.spacing, o, match);
    return r;
}

} // namespace pp
