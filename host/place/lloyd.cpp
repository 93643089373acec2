// See lloyd.hpp. A round that raises the error is not taken, so the error never rises.
#include "place/lloyd.hpp"

#include "core/parallel.hpp"
#include "evaluate/box_fit.hpp"
#include "evaluate/reevaluate.hpp"

namespace pp {
namespace {

// Points a round is first judged on; the decimation's sample size.
constexpr size_t ScreenSample = 4096;

} // namespace

int lloyd(const std::vector<glm::vec3>& points, const EvalMaps& maps, const std::vector<uint32_t>& validGrid,
          const EmbreeScene& embree, size_t movable, int maxRounds, ProbeList& list, Evaluation& ev,
          const BoxFitter* boxes) {
    int rounds = 0;
    const Screen screen{strideSample(points.size(), validGrid, ScreenSample)};
    for (int round = 0; round < maxRounds; ++round) {
        const std::vector<uint32_t> owner = nearestProbe(points, list.positions);
        std::vector<std::vector<uint32_t>> served(list.positions.size());
        for (size_t v = 0; v < points.size(); ++v)
            served[owner[v]].push_back(uint32_t(v));
        std::vector<glm::vec3> nextPos = list.positions;
        std::vector<int32_t> nextPoint(movable);
        bool moved = false;
        parallelFor(movable, 0, [&](size_t begin, size_t end) {
            for (size_t k = begin; k < end; ++k)
                nextPoint[k] =
                    served[k].empty() ? list.probes[k].point
                    : boxes
                        ? int32_t(boxMedoid(maps, served[k], validGrid, points, ev.boxes[k], boxes->lookup))
                        : int32_t(medoid(maps, served[k], validGrid));
        });
        for (size_t k = 0; k < movable; ++k)
            if (nextPoint[k] != list.probes[k].point) {
                nextPos[k] = points[nextPoint[k]];
                moved = true;
            }
        if (!moved) break;
        EvalMaps nextMaps = list.maps;
        std::vector<uint8_t> changed(list.positions.size(), 0);
        for (size_t k = 0; k < movable; ++k)
            if (nextPoint[k] != list.probes[k].point) {
                nextMaps.copyFrom(k, maps, nextPoint[k]);
                changed[k] = 1;
            }
        // Only the points whose probe or box changes are read again; a round whose sample says the
        // mean rises is not read in full.
        std::optional<Evaluation> next =
            reevaluate(ev, points, maps, nextPos, nextMaps, changed, &embree, boxes, &screen);
        if (!next || next->stats.mean > ev.stats.mean) break;
        ++rounds;
        for (size_t k = 0; k < movable; ++k)
            if (nextPoint[k] != list.probes[k].point) {
                list.probes[k].point = nextPoint[k];
                list.probes[k].position = nextPos[k];
                list.probes[k].representative = Representative::Lloyd;
            }
        list.positions = std::move(nextPos);
        list.maps = std::move(nextMaps);
        ev = std::move(*next);
    }
    return rounds;
}

} // namespace pp
