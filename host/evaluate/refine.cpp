#include "evaluate/refine.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/parallel.hpp"
#include "evaluate/reevaluate.hpp"

namespace pp {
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
        // sight, and the first that pays for itself is taken.
        const std::vector<uint32_t> tried = strideSample(bad, key, s.candidates);
        std::vector<double> gain(tried.size(), 0.0);
        parallelFor(tried.size(), 0, [&](size_t b, size_t e) {
            for (size_t t = b; t < e; ++t) {
                const uint32_t c = tried[t];
                double g = 0;
                for (uint32_t p : reference) {
                    const float dc = glm::distance(points[p], points[c]);
                    if (dc >= glm::distance(points[p], probes[ev.assigned[p]])) continue;
                    g += weightOf(p) * std::max(0.0, ev.error[p] - mapError(maps, p, maps, c));
                }
                gain[t] = g;
            }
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
