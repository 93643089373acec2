// See lloyd.hpp. A round that raises the error is not taken, so the error never rises.
#include "place/lloyd.hpp"

#include "core/parallel.hpp"

namespace pp {

int lloyd(const std::vector<glm::vec3>& points, const EvalMaps& maps, const std::vector<uint32_t>& validGrid,
          const EmbreeScene& embree, size_t movable, int maxRounds, ProbeList& list, Evaluation& ev) {
    int rounds = 0;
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
                    served[k].empty() ? list.probes[k].point : int32_t(medoid(maps, served[k], validGrid));
        });
        for (size_t k = 0; k < movable; ++k)
            if (nextPoint[k] != list.probes[k].point) {
                nextPos[k] = points[nextPoint[k]];
                moved = true;
            }
        if (!moved) break;
        EvalMaps nextMaps = list.maps;
        for (size_t k = 0; k < movable; ++k)
            if (nextPoint[k] >= 0) nextMaps.copyFrom(k, maps, nextPoint[k]);
        Evaluation next = evaluatePlacement(points, maps, nextPos, nextMaps, &embree, 0, RawErrors::No);
        if (next.stats.mean > ev.stats.mean) break;
        ++rounds;
        for (size_t k = 0; k < movable; ++k)
            if (nextPoint[k] != list.probes[k].point) {
                list.probes[k].point = nextPoint[k];
                list.probes[k].position = nextPos[k];
                list.probes[k].representative = Representative::Lloyd;
            }
        list.positions = std::move(nextPos);
        list.maps = std::move(nextMaps);
        ev = std::move(next);
    }
    return rounds;
}

} // namespace pp
