#include "evaluate/evaluate.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/parallel.hpp"
#include "evaluate/box_fit.hpp"
#include "evaluate/lookup_map.hpp"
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

namespace {

bool sees(const EmbreeScene* embree, const glm::vec3& x, const glm::vec3& P) {
    return !embree || embree->sees(x, P);
}

} // namespace

std::vector<uint32_t> nearestInSight(const std::vector<glm::vec3>& points,
                                     const std::vector<glm::vec3>& probes, const EmbreeScene* embree,
                                     int threads) {
    std::vector<uint32_t> out(points.size(), 0);
    if (probes.empty()) return out;
    parallelFor(points.size(), threads, [&](size_t begin, size_t end) {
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
            // The nearest probe that the point sees; the nearest when none of the closest 8 is seen.
            uint32_t pick = order[0];
            if (embree)
                for (size_t r = 0; r < near; ++r)
                    if (sees(embree, points[p], probes[order[r]])) {
                        pick = order[r];
                        break;
                    }
            out[p] = pick;
        }
    });
    return out;
}

int64_t boxOwner(const glm::vec3& x, const std::vector<glm::vec3>& probes,
                 const std::vector<ProjectionBox>& boxes, uint32_t plainOwner, const EmbreeScene* embree,
                 const std::vector<uint8_t>& active) {
    float smallest = std::numeric_limits<float>::infinity();
    for (size_t k = 0; k < boxes.size(); ++k)
        if ((active.empty() || active[k]) && boxes[k].contains(x))
            smallest = std::min(smallest, boxes[k].volume());
    if (!std::isfinite(smallest)) return -1;
    const float tie = smallest * 1.01f;
    // The tied probes (the first 16 by index; more boxes of one size around one point do not
    // occur in practice), then the nearest one x sees.
    uint32_t ties[16];
    size_t n = 0;
    for (size_t k = 0; k < boxes.size() && n < 16; ++k) {
        if ((!active.empty() && !active[k]) || !boxes[k].contains(x) || boxes[k].volume() > tie) continue;
        if (k == plainOwner) return int64_t(k);
        ties[n++] = uint32_t(k);
    }
    std::sort(ties, ties + n, [&](uint32_t a, uint32_t b) {
        const float da = glm::distance(x, probes[a]), db = glm::distance(x, probes[b]);
        return da != db ? da < db : a < b;
    });
    for (size_t r = 0; r < n; ++r)
        if (sees(embree, x, probes[ties[r]])) return ties[r];
    return ties[0];
}

double boxError(const EvalMaps& pointMaps, size_t p, const glm::vec3& x, const ProbeLookup& probe,
                const glm::vec3& P, const ProjectionBox& b) {
    return probe.raw ? boxLookupError(pointMaps.rawOf(p), pointMaps.rawNorm[p], probe, P, b, x)
                     : boxLookupError(pointMaps.filteredOf(p), pointMaps.filteredNorm[p], probe, P, b, x);
}

double boxError(const EvalMaps& pointMaps, size_t p, const glm::vec3& x, const EvalMaps& probeMaps, size_t k,
                const glm::vec3& P, const ProjectionBox& b, LookupModel model, bool raw) {
    return boxError(pointMaps, p, x, prepareLookup(probeMaps, k, model, raw), P, b);
}

std::vector<ProbeLookup> lookupMaps(const EvalMaps& probeMaps, LookupModel model, bool raw) {
    std::vector<ProbeLookup> out;
    out.reserve(probeMaps.count);
    for (size_t k = 0; k < probeMaps.count; ++k)
        out.push_back(prepareLookup(probeMaps, k, model, raw));
    return out;
}

double pointError(const Evaluation& ev, const std::vector<glm::vec3>& points, const EvalMaps& pointMaps,
                  const std::vector<glm::vec3>& probes, const EvalMaps& probeMaps,
                  const std::vector<ProbeLookup>& prepared, size_t p, bool raw) {
    const uint32_t k = ev.assigned[p];
    if (ev.lookup != LookupModel::Plain && ev.covered[p])
        return boxError(pointMaps, p, points[p], prepared[k], probes[k], ev.boxes[k]);
    return mapError(pointMaps, p, probeMaps, k, raw);
}

void assignProbes(Evaluation& ev, const std::vector<glm::vec3>& points, const std::vector<glm::vec3>& probes,
                  const EmbreeScene* embree, const BoxFitter* fitter, int threads) {
    const size_t n = points.size();
    ev.assigned = nearestInSight(points, probes, embree, threads);
    if (!fitter) return;
    std::vector<std::vector<uint32_t>> served(probes.size());
    for (size_t p = 0; p < n; ++p)
        served[ev.assigned[p]].push_back(uint32_t(p));
    ev.boxes.resize(probes.size());
    parallelFor(probes.size(), threads, [&](size_t b, size_t e) {
        for (size_t k = b; k < e; ++k)
            ev.boxes[k] = fitter->fit(served[k], probes[k]);
    });
    ev.covered.assign(n, 0);
    parallelFor(n, threads, [&](size_t b, size_t e) {
        for (size_t p = b; p < e; ++p) {
            const int64_t k = boxOwner(points[p], probes, ev.boxes, ev.assigned[p], embree);
            if (k >= 0) ev.assigned[p] = uint32_t(k), ev.covered[p] = 1;
        }
    });
    size_t uncovered = 0;
    for (uint8_t c : ev.covered)
        uncovered += !c;
    ev.uncoveredFraction = n ? double(uncovered) / n : 0.0;
}

Evaluation evaluatePlacement(const std::vector<glm::vec3>& points, const EvalMaps& pointMaps,
                             const std::vector<glm::vec3>& probes, const EvalMaps& probeMaps,
                             const EmbreeScene* embree, int threads, RawErrors raw, const BoxFitter* fitter) {
    Evaluation ev;
    const size_t n = points.size();
    ev.lookup = fitter ? fitter->lookup : LookupModel::Plain;
    ev.assigned.assign(n, 0);
    ev.error.assign(n, 0.0);
    if (raw == RawErrors::Yes) ev.errorRaw.assign(n, 0.0);
    if (probes.empty()) return ev;
    assignProbes(ev, points, probes, embree, fitter, threads); // steps 1–2
    // Step 3: the errors.
    const bool box = ev.lookup != LookupModel::Plain;
    const std::vector<ProbeLookup> filtered =
        box ? lookupMaps(probeMaps, ev.lookup, false) : std::vector<ProbeLookup>{};
    const std::vector<ProbeLookup> rawMaps =
        box && raw == RawErrors::Yes ? lookupMaps(probeMaps, ev.lookup, true) : std::vector<ProbeLookup>{};
    parallelFor(n, threads, [&](size_t begin, size_t end) {
        for (size_t p = begin; p < end; ++p) {
            ev.error[p] = pointError(ev, points, pointMaps, probes, probeMaps, filtered, p, false);
            if (raw == RawErrors::Yes)
                ev.errorRaw[p] = pointError(ev, points, pointMaps, probes, probeMaps, rawMaps, p, true);
        }
    });
    ev.stats = summarize(ev.error, pointMaps.weight);
    if (raw == RawErrors::Yes) ev.statsRaw = summarize(ev.errorRaw, pointMaps.weight);
    return ev;
}

void addRawErrors(Evaluation& ev, const std::vector<glm::vec3>& points, const EvalMaps& pointMaps,
                  const std::vector<glm::vec3>& probes, const EvalMaps& probeMaps, int threads) {
    ev.errorRaw.assign(ev.assigned.size(), 0.0);
    if (probeMaps.count == 0) return;
    const std::vector<ProbeLookup> rawMaps =
        ev.lookup != LookupModel::Plain ? lookupMaps(probeMaps, ev.lookup, true) : std::vector<ProbeLookup>{};
    parallelFor(ev.assigned.size(), threads, [&](size_t begin, size_t end) {
        for (size_t p = begin; p < end; ++p)
            ev.errorRaw[p] = pointError(ev, points, pointMaps, probes, probeMaps, rawMaps, p, true);
    });
    ev.statsRaw = summarize(ev.errorRaw, pointMaps.weight);
}

uint32_t boxMedoid(const EvalMaps& maps, const std::vector<uint32_t>& members,
                   const std::vector<uint32_t>& key, const std::vector<glm::vec3>& positions,
                   const ProjectionBox& box, LookupModel model, size_t candidates, size_t reference) {
    if (members.size() <= 1) return members.empty() ? 0 : members[0];
    const auto [tried, against] = medoidSamples(maps, members, key, candidates, reference);
    std::vector<double> cost(tried.size(), 0.0);
    for (size_t t = 0; t < tried.size(); ++t) {
        const uint32_t c = tried[t];
        const ProbeLookup candidate = prepareLookup(maps, c, model, false);
        for (uint32_t m : against)
            cost[t] += boxError(maps, m, positions[m], candidate, positions[c], box);
    }
    return pickMedoid(maps, tried, cost);
}

} // namespace pp
