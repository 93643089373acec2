// The paper's known failure, closed (issue 6): where the error of docs/design.md#error
// stays high after placement — a dark area behind a pillar whose particles
// all ran to the light — add probes one at a time, each where it lowers the
// error most, while enough points stay above a threshold and each addition
// lowers the mean error by a set amount.
#pragma once
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "evaluate/evaluate.hpp"

namespace pp {

struct RefineSettings {
    double threshold = 0.75; ///< e(x) above this counts as badly served
    double minShare = 0.02;  ///< at least this share of the valid points (and 8) must be above it
    int maxAdded = 8;        ///< probes refinement may add at most
    double minGain = 0.01;   ///< an addition must lower the mean error by at least this much
    size_t candidates = 48;  ///< badly served points tried as the new probe (stride sample)
    size_t reference = 4096; ///< points the gain is estimated on (stride sample)
};

struct RefineResult {
    std::vector<uint32_t> added;       ///< valid indices of the new probes, in the order added
    Evaluation evaluation;             ///< of all probes after refinement
    std::vector<double> meanAfterEach; ///< the mean error after each accepted addition
};

/// probes/probeMaps are the current probes (positions and maps); ev is their evaluation. New
/// probes sit on valid points and take those points' maps. budget: how many may be added at most
/// (max_probes). key orders points for the samples (their grid index).
RefineResult refine(const std::vector<glm::vec3>& points, const EvalMaps& maps,
                    std::vector<glm::vec3>& probes, EvalMaps& probeMaps, Evaluation ev,
                    const EmbreeScene* embree, const std::vector<uint32_t>& key,
                    const RefineSettings& settings, size_t budget);

} // namespace pp
