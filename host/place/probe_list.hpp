// The final probes while the later stages (Lloyd, refinement, edits) work on them: each probe,
// its position and its evaluation map, kept in step.
#pragma once
#include <vector>

#include <glm/glm.hpp>

#include "evaluate/error.hpp"
#include "place/result.hpp"

namespace pp {

struct ProbeList {
    std::vector<PlacedProbe> probes;
    std::vector<glm::vec3> positions; ///< probes[k].position, as the evaluation takes them
    EvalMaps maps;                    ///< probe k's map in slot k

    /// Appends p with map `index` of from.
    void append(const PlacedProbe& p, const EvalMaps& from, size_t index) {
        probes.push_back(p);
        positions.push_back(p.position);
        EvalMaps m;
        m.resize(maps.count + 1);
        for (size_t k = 0; k < maps.count; ++k)
            m.copyFrom(k, maps, k);
        m.copyFrom(maps.count, from, index);
        maps = std::move(m);
    }

    void erase(size_t i) {
        probes.erase(probes.begin() + i);
        positions.erase(positions.begin() + i);
        EvalMaps m;
        m.resize(maps.count - 1);
        for (size_t k = 0, j = 0; k < maps.count; ++k)
            if (k != i) m.copyFrom(j++, maps, k);
        maps = std::move(m);
    }
};

} // namespace pp
