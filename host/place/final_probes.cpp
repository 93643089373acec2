// See final_probes.hpp.
#include "place/final_probes.hpp"

#include <algorithm>

#include "grid/rooms.hpp"
#include "place/probe_data.hpp"
#include "render/embree_scene.hpp"

namespace pp {

// Basins and influence boxes follow the evaluation's assignment (nearest probe in sight).
// basinSize counts valid points: each point with a probe by the volume it stands for.
void assignBasins(std::vector<PlacedProbe>& probes, const Evaluation& ev,
                  const std::vector<glm::vec3>& points, const std::vector<float>& weight) {
    for (auto& p : probes)
        p.influenceMin = glm::vec3(std::numeric_limits<float>::infinity()), p.influenceMax = -p.influenceMin;
    std::vector<double> basin(probes.size(), 0.0);
    for (size_t v = 0; v < points.size(); ++v) {
        PlacedProbe& p = probes[ev.assigned[v]];
        basin[ev.assigned[v]] += weight.empty() ? 1.0 : weight[v];
        p.influenceMin = glm::min(p.influenceMin, points[v]);
        p.influenceMax = glm::max(p.influenceMax, points[v]);
    }
    for (size_t k = 0; k < probes.size(); ++k) {
        probes[k].basinSize = size_t(std::llround(basin[k]));
        if (probes[k].basinSize == 0) probes[k].influenceMin = probes[k].influenceMax = probes[k].position;
    }
}

// The existing probes whose projection box the scene file gives keep it (BoxFitter::fix).
BoxFitter& fixExistingBoxes(const Scene& scene, BoxFitter& fitter) {
    for (size_t e = 0; e < scene.existingProbes.size() && e < scene.existingProjections.size(); ++e)
        if (const auto& b = scene.existingProjections[e])
            fitter.fix(scene.existingProbes[e], {b->min, b->max});
    return fitter;
}

// The projection boxes: the evaluation's, or with the plain lookup fitted the same way around
// the points each probe serves.
void fitProjections(std::vector<PlacedProbe>& probes, const Evaluation& ev,
                    const std::vector<glm::vec3>& points, const EmbreeScene& embree, const Scene& scene) {
    if (ev.boxes.size() == probes.size()) {
        for (size_t k = 0; k < probes.size(); ++k)
            probes[k].projection = ev.boxes[k];
        return;
    }
    BoxFitter fit(points, &embree);
    fixExistingBoxes(scene, fit);
    std::vector<std::vector<uint32_t>> served(probes.size());
    for (size_t v = 0; v < points.size(); ++v)
        served[ev.assigned[v]].push_back(uint32_t(v));
    for (size_t k = 0; k < probes.size(); ++k)
        probes[k].projection = fit.fit(served[k], probes[k].position);
}

// The evaluation of the final probes as `evaluate` reports it: under the box lookup the exact order,
// from each probe's map at the rendered resolution (rendered again, under the id it was rendered
// with where it stands at a grid point, so the same map), with the raw-map error; otherwise ev
// with its raw-map error added.
Evaluation finalEvaluation(const ProbeRenderer& renderer, const RenderOptions& ro, const PlaceOptions& o,
                           const ValidPoints& at, const EmbreeScene& embree, const BoxFitter* boxes,
                           const ProbeList& list, size_t gridSize, Evaluation ev) {
    if (!boxes || boxes->lookup != LookupModel::Box || list.positions.empty()) {
        addRawErrors(ev, at.points, at.maps, list.positions, list.maps);
        return ev;
    }
    std::vector<uint64_t> ids;
    for (size_t k = 0; k < list.probes.size(); ++k) {
        const int32_t p = list.probes[k].point;
        ids.push_back(p >= 0 ? uint64_t(at.validGrid[p]) : uint64_t(gridSize) + k);
    }
    EvalMaps maps;
    maps.keepFine = true, maps.fineWidth = ro.width, maps.fineHeight = ro.height;
    renderMaps(renderer, ro, list.positions, ids, o.batchProbes, maps, nullptr);
    for (size_t k = 0; k < list.probes.size(); ++k) // the maps the placement chose by
        maps.copyFrom(k, list.maps, k);
    return evaluatePlacement(at.points, at.maps, list.positions, maps, &embree, 0, RawErrors::Yes, boxes);
}

Rooms levelRooms(const Grid& grid, const EmbreeScene& embree) {
    return findRooms(grid,
                     [&](uint32_t g) { return !embree.surfaceWithin(grid.position(g), RoomClearance); });
}

// Each final probe's room and its distance to the nearest surface: what the report marks and what
// the stability across seeds is counted by.
void locateProbes(PlacementResult& r, const EmbreeScene& embree, float clearance) {
    r.probeClearance = clearance;
    for (PlacedProbe& p : r.probes) {
        p.room = r.rooms.at(r.grid, p.position);
        p.clearance = std::min(4.0f, embree.closestSurfaceDistance(p.position, 4.0f));
    }
}

// The final cluster of each candidate: the cluster of the automatic probe that kept it, else -1.
std::vector<int> candidateClusters(const std::vector<PlacedProbe>& probes, const ClusterResult& clusters,
                                   size_t candidates) {
    std::vector<int> of(candidates, -1);
    for (const auto& p : probes)
        if (p.source == ProbeSource::Auto && p.cluster >= 0 && size_t(p.cluster) < clusters.clusters.size())
            for (uint32_t c : clusters.clusters[p.cluster].candidates)
                of[c] = p.cluster;
    return of;
}

// The luminance distance around the probe with the largest basin (the paper's figure 11).
void lumDistancePicture(const DistanceEngine& engine, PlacementResult& r) {
    size_t best = SIZE_MAX;
    for (size_t k = 0; k < r.probes.size(); ++k)
        if (r.probes[k].point >= 0 && (best == SIZE_MAX || r.probes[k].basinSize > r.probes[best].basinSize))
            best = k;
    if (best == SIZE_MAX) return;
    r.lumDistanceProbe = int(best);
    std::vector<IndexPair> pairs;
    const uint32_t a = uint32_t(r.probes[best].point);
    for (uint32_t v = 0; v < r.validGrid.size(); ++v)
        pairs.push_back({std::min(a, v), std::max(a, v)});
    r.lumDistance = engine.compute(pairs, false).lum;
}

} // namespace pp
