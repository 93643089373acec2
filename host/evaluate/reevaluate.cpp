// See reevaluate.hpp. The steps are evaluatePlacement's (evaluate.cpp): the plain assignment,
// the boxes around what each probe would serve, the box rule, the errors; only the last is
// incremental.
#include "evaluate/reevaluate.hpp"

#include <algorithm>
#include <numeric>

#include "core/parallel.hpp"
#include "evaluate/box_fit.hpp"

namespace pp {
std::optional<Evaluation> reevaluate(const Evaluation& before, const std::vector<glm::vec3>& points,
                                     const EvalMaps& pointMaps, const std::vector<glm::vec3>& probes,
                                     const EvalMaps& probeMaps, const std::vector<uint8_t>& changed,
                                     const EmbreeScene* embree, const BoxFitter* fitter, const Screen* screen,
                                     int threads) {
    Evaluation ev;
    const size_t n = points.size();
    ev.lookup = fitter ? fitter->lookup : LookupModel::Plain;
    ev.assigned.assign(n, 0);
    ev.error.assign(n, 0.0);
    if (probes.empty()) return ev;
    assignProbes(ev, points, probes, embree, fitter, threads);
    // A point keeps its error when it is read from the same unchanged probe the same way.
    auto probeChanged = [&](uint32_t k) { return k >= changed.size() || changed[k]; };
    // An evaluation of other points or of the other lookup is no help: every point is read.
    const bool comparable = before.error.size() == n && before.assigned.size() == n &&
                            before.lookup == ev.lookup && (!fitter || before.covered.size() == n);
    auto keeps = [&](size_t p) {
        if (!comparable) return false;
        const uint32_t k = ev.assigned[p];
        if (k != before.assigned[p] || probeChanged(k)) return false;
        if (!fitter) return true;
        if (ev.covered[p] != before.covered[p]) return false;
        return !ev.covered[p] || (k < before.boxes.size() && ev.boxes[k] == before.boxes[k]);
    };
    const std::vector<ProbeLookup> lookup =
        fitter ? lookupMaps(probeMaps, fitter->lookup) : std::vector<ProbeLookup>{};
    std::vector<uint8_t> done(n, 0);
    auto read = [&](const std::vector<uint32_t>& which) {
        parallelFor(which.size(), threads, [&](size_t b, size_t e) {
            for (size_t i = b; i < e; ++i) {
                const uint32_t p = which[i];
                if (done[p]) continue;
                ev.error[p] = keeps(p)
                                  ? before.error[p]
                                  : pointError(ev, points, pointMaps, probes, probeMaps, lookup, p, false);
                done[p] = 1;
            }
        });
    };
    if (screen && comparable && screen->sample.size() < n) {
        read(screen->sample);
        double was = 0, now = 0;
        for (uint32_t p : screen->sample) {
            const double w = pointMaps.weight.empty() ? 1.0 : pointMaps.weight[p];
            was += w * before.error[p];
            now += w * ev.error[p];
        }
        if (now > was) return std::nullopt;
    }
    std::vector<uint32_t> all(n);
    std::iota(all.begin(), all.end(), 0u);
    read(all);
    ev.stats = summarize(ev.error, pointMaps.weight);
    return ev;
}

} // namespace pp
