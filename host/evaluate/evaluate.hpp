// The evaluation of docs/design.md#error over a whole placement: every valid point
// uses the nearest probe in line of sight (else the nearest), and its error
// is e between its map and that probe's map.
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

#include <glm/glm.hpp>

#include "evaluate/error.hpp"

namespace pp {

class EmbreeScene;

struct Evaluation {
    std::vector<uint32_t> assigned;      ///< per point: the probe it uses
    std::vector<double> error, errorRaw; ///< per point: e on prefiltered and on raw maps
    ErrorStats stats, statsRaw;
};

/// Whether an evaluation also computes the error on raw maps (errorRaw, statsRaw). Each error
/// streams the point's map from memory, so the loops that only compare means (Lloyd,
/// refinement) leave the raw half out and add it once at the end with addRawErrors.
enum class RawErrors { Yes, No };

/// points: positions of the valid points and their maps; probes: positions and maps (probe k at
/// probeMaps index k). embree may be null: then the nearest probe, with no occlusion test.
Evaluation evaluatePlacement(const std::vector<glm::vec3>& points, const EvalMaps& pointMaps,
                             const std::vector<glm::vec3>& probes, const EvalMaps& probeMaps,
                             const EmbreeScene* embree, int threads = 0, RawErrors raw = RawErrors::Yes);

/// Fills errorRaw and statsRaw of an evaluation made with RawErrors::No, for its assignment.
void addRawErrors(Evaluation& ev, const EvalMaps& pointMaps, const EvalMaps& probeMaps, int threads = 0);

/// Nearest probe by position for every point (ties: the lowest probe index); no occlusion.
std::vector<uint32_t> nearestProbe(const std::vector<glm::vec3>& points,
                                   const std::vector<glm::vec3>& probes);

} // namespace pp
