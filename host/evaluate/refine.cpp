#include "evaluate/refine.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/parallel.hpp"
#include "evaluate/box_fit.hpp"
#include "evaluate/reevaluate.hpp"

namespace pp {
namespace {

// What a probe at point c would gain on the reference sample: Σ w (e − e from c) over the points
// it would take. Plainly: those nearer to c than to their probe. Under the box lookup the box rule
// decides, as the evaluation's would: c's box is fitted around the points nearer to it and takes
// the points it holds whose box is larger (or as large, and whose probe is farther) or who have
// none, each read through it; the points nearer to c that no box holds take c plainly. Ranked by
// the plain error instead, the three candidates tried on the station at density 2 under the
// adaptive grid all missed the corridor that the full grid's refinement serves.
template <class WeightOf>
double estimatedGain(uint32_t c, const std::vector<glm::vec3>& points, const EvalMaps& maps,
                     const std::vector<glm::vec3>& probes, const Evaluation& ev,
                     const std::vector<uint32_t>& reference, const WeightOf& weightOf,
                     const BoxFitter* boxes) {
    auto nearer = [&](uint32_t p) {
        return glm::distance(points[p], points[c]) < glm::distance(points[p], probes[ev.assigned[p]]);
    };
    auto gainAt = [&](uint32_t p, double now) { return weightOf(p) * std::max(0.0, ev.error[p] - now); };
    double g = 0;
    if (!boxes) {
        for (uint32_t p : reference)
            if (nearer(p)) g += gainAt(p, mapError(maps, p, maps, c));
        return g;
    }
    std::vector<uint32_t> served;
    for (uint32_t p : reference)
        if (nearer(p)) served.push_back(p);
    const ProjectionBox box = boxes->fit(served, points[c]);
    const ProbeLookup lookup = prepareLookup(maps, c, boxes->lookup, false);
    const float volume = box.volume();
    for (uint32_t p : reference) {
        const bool covered = ev.covered[p] != 0;
        // boxOwner's rule: the smallest box, boxes within 1 % tie and the nearer probe wins.
        const float held = covered ? ev.boxes[ev.assigned[p]].volume() : 0.0f;
        const bool takes = !covered || volume * 1.01f < held || (volume <= held * 1.01f && nearer(p));
        if (box.contains(points[p]) && takes)
            g += gainAt(p, boxError(maps, p, points[p], lookup, points[c], box));
        else if (!covered && !box.contains(points[p]) && nearer(p))
            g += gainAt(p, mapError(maps, p, maps, c));
    }
    return g;
}

} // namespace

RefineResult refine(const std::vector<glm::vec3>& points, const EvalMaps& maps,
                    std::vector<glm::vec3>& probes, EvalMaps& probeMaps, Evaluation ev,
                    const EmbreeScene* embree, const std::vector<uint32_t>& key, const RefineSettings& s,
                    size_t budget, const BoxFitter* boxes) {
    RefineResult out;
    const size_t n = points.size();
    std::vector<uint32_t> all(n);
    std::iota(all.begin(), all.end(), 0u);
    const std::vector<uint32_t> reference = strideSample(all, key, s.reference);
    // Shares count points by the volume they stand for (EvalMaps::weight, the adaptive grid).
    auto weightOf = [&](uint32_t p) { return maps.weight.empty() ? 1.0 : double(maps.weight[p]); };
    double total = 0;
    for (uint32_t p = 0; p < n; ++p)
        total += weightOf(p);
    const double minPoints = std::max(8.0, std::ceil(s.minShare * total));
    while (out.added.size() < size_t(std::max(0, s.maxAdded)) && out.added.size() < budget) {
        std::vector<uint32_t> bad;
        for (uint32_t p = 0; p < n; ++p)
            if (ev.error[p] > s.threshold) bad.push_back(p);
        double badWeight = 0;
        for (uint32_t p : bad)
            badWeight += weightOf(p);
        if (badWeight < minPoints) break;
        // The badly served point whose probe would lower the error most, estimated on the
        // reference sample with nearest-probe switching; the best few are checked with line of
        // sight, and the first that pays for itself is taken. Only sites are tried where any
        // badly served point is one (EvalMaps::site).
        const std::vector<uint32_t> tried = strideSample(sitesOf(maps, bad), key, s.candidates);
        std::vector<double> gain(tried.size(), 0.0);
        parallelFor(tried.size(), 0, [&](size_t b, size_t e) {
            for (size_t t = b; t < e; ++t)
                gain[t] = estimatedGain(tried[t], points, maps, probes, ev, reference, weightOf, boxes);
        });
        std::vector<size_t> order(tried.size());
        std::iota(order.begin(), order.end(), size_t(0));
        std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return gain[a] > gain[b]; });
        bool taken = false;
        uint32_t c = 0;
        for (size_t r = 0; r < std::min<size_t>(3, order.size()) && !taken; ++r) {
            if (gain[order[r]] <= 0) break;
            c = tried[order[r]];
            std::vector<glm::vec3> nextProbes = probes;
            nextProbes.push_back(points[c]);
            EvalMaps nextMaps;
            nextMaps.resize(probeMaps.count + 1);
            for (size_t k = 0; k < probeMaps.count; ++k)
                nextMaps.copyFrom(k, probeMaps, k);
            nextMaps.copyFrom(probeMaps.count, maps, c);
            // Only the points the new probe takes, and those of the boxes it changes, are read again.
            std::vector<uint8_t> changed(nextProbes.size(), 0);
            changed.back() = 1;
            Evaluation next = *reevaluate(ev, points, maps, nextProbes, nextMaps, changed, embree, boxes);
            if (ev.stats.mean - next.stats.mean < s.minGain) continue; // it does not pay for itself
            probes = std::move(nextProbes);
            probeMaps = std::move(nextMaps);
            ev = std::move(next);
            taken = true;
        }
        if (!taken) break;
        out.added.push_back(c);
        out.meanAfterEach.push_back(ev.stats.mean);
    }
    out.evaluation = std::move(ev);
    return out;
}

} // namespace pp
