// The evaluation of a placement that differs from an evaluated one in a few
// probes (Lloyd's moves, refinement's additions): the assignment and the boxes
// are found anew for every point (cheap), but a point's error is read again
// only where its probe, that probe's position and map, or its box changed.
// The result is evaluatePlacement's, bit for bit; most points keep their error.
#pragma once
#include <cstdint>
#include <optional>
#include <vector>

#include <glm/glm.hpp>

#include "evaluate/evaluate.hpp"

namespace pp {

/// An early way out for a trial that is only wanted if it lowers the mean: the changed points of
/// a stride sample (`sample`, point indices) are read first, and when the sample's weighted mean
/// rises above its mean before, the trial stops there.
struct Screen {
    std::vector<uint32_t> sample;
};

/// evaluatePlacement(points, pointMaps, probes, probeMaps, embree, threads, RawErrors::No, fitter)
/// given `before`, the evaluation (RawErrors::No or Yes, same lookup) of a placement whose probe k
/// sat at the same position with the same map unless changed[k]; probes past before's count (new
/// ones) count as changed. With `screen`, nullopt when the screen's sample says the mean rises.
std::optional<Evaluation> reevaluate(const Evaluation& before, const std::vector<glm::vec3>& points,
                                     const EvalMaps& pointMaps, const std::vector<glm::vec3>& probes,
                                     const EvalMaps& probeMaps, const std::vector<uint8_t>& changed,
                                     const EmbreeScene* embree, const BoxFitter* fitter,
                                     const Screen* screen = nullptr, int threads = 0);

} // namespace pp
