// The baselines of docs/design.md#error, each at a given probe count N: a uniform
// sub-grid of the valid points, k-means on their positions, and greedy
// error-driven insertion. They choose among the valid points (whose maps are
// already rendered), so they take positions and maps and render nothing.
// docs/evaluation.md gives their exact definitions.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "evaluate/error.hpp"

namespace pp {

class BoxFitter;

/// Uniform sub-grid: the valid points whose grid coordinates, counted from the lowest valid
/// point in `spacing` steps, are offset + stride * k on every axis (the sub-grid centred in the
/// valid points' bounding box), for the integer stride whose count is closest to n (ties: the
/// larger count, then the smaller stride). Trimmed to n by an even stride over that set in
/// point order, or padded by farthest-point insertion (ties: the lowest index). Returns
/// min(n, points.size()) distinct indices into points, in ascending order.
std::vector<uint32_t> uniformBaseline(const std::vector<glm::vec3>& points, float spacing, size_t n);

/// k-means on positions: k-means++ seeding from a splitmix64 stream of `seed`, at most
/// `iterations` Lloyd rounds (until no assignment changes; an empty cluster is re-seeded at the
/// point farthest from its centre), then each centre, in order, snapped to the nearest valid point
/// not yet taken (ties: the lowest index). Returns min(n, points.size()) distinct indices, in
/// centre order.
std::vector<uint32_t> kmeansBaseline(const std::vector<glm::vec3>& points, size_t n, uint64_t seed = 1,
                                     int iterations = 50);

/// Greedy error-driven insertion: starts from the medoid of all points under e (pp::medoid with
/// `key`, the points' grid indices) and adds, one at a time, the candidate whose addition lowers
/// the mean error most, each point using its nearest probe (no line of sight) and the error on
/// prefiltered maps. Candidates per step: every unchosen point when at most candidatesPerStep
/// remain, else half drawn uniformly and half in proportion to the points' current error
/// (splitmix64 stream of seed and the step), distinct. Ties: the lowest index. The first n
/// probes of a run with a larger n are the probes of a run with n. Returns min(n, points.size())
/// distinct indices, in insertion order.
/// boxes (the box lookup; null: plain, as above): the search uses the box-projected error. The
/// start is the box medoid (pp::boxMedoid, through the box fitted around all points); a probe
/// reads the points it takes through the box fitted around them (BoxFitter::fit), falling back to
/// the plain error for a point outside that box; gains are measured on a stride sample of at most
/// `reference` points in key order, and the boxes of the probes that lose points are not refitted.
std::vector<uint32_t> greedyBaseline(const std::vector<glm::vec3>& points, const EvalMaps& maps, size_t n,
                                     const std::vector<uint32_t>& key, size_t candidatesPerStep = 64,
                                     uint64_t seed = 1, int threads = 0, const BoxFitter* boxes = nullptr,
                                     size_t reference = 4096);

/// The names --baseline accepts: uniform, kmeans, greedy.
const std::vector<std::string>& baselineNames();

/// One of the baselines by name with the defaults above; InputError for another name. boxes: the
/// lookup greedy searches with (null: plain).
std::vector<uint32_t> runBaseline(const std::string& name, const std::vector<glm::vec3>& points,
                                  float spacing, const EvalMaps& maps, const std::vector<uint32_t>& key,
                                  size_t n, const BoxFitter* boxes = nullptr);

} // namespace pp
