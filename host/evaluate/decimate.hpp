// The fewest probes that serve the level (issue 10, item 3). Clustering
// proposes probes; this stage removes them one at a time, each time the probe
// whose removal (its points reassigned, the neighbours' boxes refitted) raises
// the box-projected mean error least, while the total rise since the first
// removal stays below `mergeError` (a bound per step would let a level of many
// rooms lose them one at a time). A budget (max_probes) takes the same order
// past the threshold. The room guard: a probe whose box alone holds a group of
// points (a side room behind a doorway) is kept unless its removal raises the
// mean error of those points, on their own, by less than `mergeError`; a budget
// removes such probes last.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "evaluate/error.hpp"

namespace pp {

class EmbreeScene;
class BoxFitter;

struct DecimateSettings {
    double mergeError = 0.02; ///< decimation may raise the mean error by less than this in all
    size_t sample = 4096;     ///< points the rises are measured on (stride sample in key order)
};

struct DecimateResult {
    std::vector<uint32_t> removed; ///< probe indices, in the order removed
    std::vector<double> rise;      ///< the mean error's rise at each removal (on the sample)
    double meanBefore = 0, meanAfter = 0;
};

/// probes [0, removable) may be removed, the others (existing probes) stay. budget: at most this
/// many probes remain (SIZE_MAX: none), reached by the same order whatever the rise. At least
/// one probe always stays. fitter null: the plain lookup (no boxes). key orders the points for
/// the sample (their grid index). Each point counts for the volume it stands for
/// (pointMaps.weight, the adaptive grid; empty: 1 each), so that the mean is the full grid's.
/// weight (per point, may be empty: all 1): a point's error counts that many times more in the
/// mean, so an importance volume keeps more probes.
DecimateResult decimate(const std::vector<glm::vec3>& points, const EvalMaps& pointMaps,
                        const std::vector<glm::vec3>& probes, const EvalMaps& probeMaps, size_t removable,
                        const EmbreeScene* embree, const BoxFitter* fitter, const std::vector<uint32_t>& key,
                        const DecimateSettings& settings, size_t budget = SIZE_MAX,
                        const std::vector<float>& weight = {});

} // namespace pp
