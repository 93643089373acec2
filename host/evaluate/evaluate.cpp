#include "evaluate/evaluate.hpp"

#include <algorithm>
#include <numeric>

#include "core/parallel.hpp"
#include "render/embree_scene.hpp"

namespace pp {

std::vector<uint32_t> nearestProbe(const std::vector<glm::vec3>& points,
                                   const std::vector<glm::vec3>& probes) {
    std::vector<uint32_t> out(points.size(), 0);
    for (size_t p = 0; p < points.size(); ++p) {
        float best = std::numeric_limits<float>::infinity();
        for (size_t k = 0; k < probes.size(); ++k) {
            const glm::vec3 d = probes[k] - points[p];
            const float d2 = glm::dot(d, d);
            if (d2 < best) best = d2, out[p] = uint32_t(k);
        }
    }
    return out;
}

Evaluation evaluatePlacement(const std::vector<glm::vec3>& points, const EvalMaps& pointMaps,
                             const std::vector<glm::vec3>& probes, const EvalMaps& probeMaps,
                             const EmbreeScene* embree, int threads, RawErrors raw) {
    Evaluation ev;
    const size_t n = points.size();
    ev.assigned.assign(n, 0);
    ev.error.assign(n, 0.0);
    if (raw == RawErrors::Yes) ev.errorRaw.assign(n, 0.0);
    if (probes.empty()) return ev;
    parallelFor(n, threads, [&](size_t begin, size_t end) {
        std::vector<float> dist(probes.size());
        const size_t near = std::min<size_t>(8, probes.size());
        uint32_t order[8];
        for (size_t p = begin; p < end; ++p) {
            for (size_t k = 0; k < probes.size(); ++k)
                dist[k] = glm::length(probes[k] - points[p]);
            // The nearest `near` probes by (distance, index), kept sorted by insertion: with
            // hundreds of probes a full partial sort per point was most of the evaluation.
            auto before = [&](uint32_t a, uint32_t b) {
                return dist[a] != dist[b] ? dist[a] < dist[b] : a < b;
            };
            size_t filled = 0;
            for (uint32_t k = 0; k < uint32_t(probes.size()); ++k) {
                if (filled == near && !before(k, order[near - 1])) continue;
                size_t at = filled < near ? filled++ : near - 1;
                while (at > 0 && before(k, order[at - 1])) {
                    order[at] = order[at - 1];
                    --at;
                }
                order[at] = k;
            }
            uint32_t pick = order[0];
            if (embree) {
                // (order holds the nearest `near` probes in its first slots.)
                // The nearest probe that the point sees; the nearest when none of the closest 8 is seen.
                for (size_t r = 0; r < near; ++r) {
                    const uint32_t k = order[r];
                    if (dist[k] < 1e-6f) {
                        pick = k;
                        break;
                    }
                    const glm::vec3 d = (probes[k] - points[p]) / dist[k];
                    if (!embree->occluded(points[p], d, embree->epsilon(), dist[k] - embree->epsilon(),
                                          MaskSurfaces)) {
                        pick = k;
                        break;
                    }
                }
            }
            ev.assigned[p] = pick;
            ev.error[p] = mapError(pointMaps, p, probeMaps, pick);
            if (raw == RawErrors::Yes) ev.errorRaw[p] = mapError(pointMaps, p, probeMaps, pick, true);
        }
    });
    ev.stats = summarize(ev.error, pointMaps.weight);
    if (raw == RawErrors::Yes) ev.statsRaw = summarize(ev.errorRaw, pointMaps.weight);
    return ev;
}

void addRawErrors(Evaluation& ev, const EvalMaps& pointMaps, const EvalMaps& probeMaps, int threads) {
    ev.errorRaw.assign(ev.assigned.size(), 0.0);
    if (probeMaps.count == 0) return;
    parallelFor(ev.assigned.size(), threads, [&](size_t begin, size_t end) {
        for (size_t p = begin; p < end; ++p)
            ev.errorRaw[p] = mapError(pointMaps, p, probeMaps, ev.assigned[p], true);
    });
    ev.statsRaw = summarize(ev.errorRaw, pointMaps.weight);
}

} // namespace pp
