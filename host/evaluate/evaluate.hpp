// The evaluation of docs/design.md#error over a whole placement. With the plain lookup
// every valid point uses the nearest probe in line of sight (else the nearest)
// and compares its map with that probe's map. With the box lookup (the
// default) each probe's projection box is fitted around the points it would
// serve that way (evaluate/box_fit.hpp), a point is served by the smallest box
// that holds it, and the probe's map is read through that box
// (evaluate/lookup.hpp); points in no box keep the plain lookup.
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

#include <glm/glm.hpp>

#include "evaluate/error.hpp"
#include "evaluate/lookup.hpp"
#include "evaluate/lookup_map.hpp"

namespace pp {

class EmbreeScene;
class BoxFitter;

struct Evaluation {
    LookupModel lookup = LookupModel::Plain;
    std::vector<uint32_t> assigned;      ///< per point: the probe it uses
    std::vector<double> error, errorRaw; ///< per point: e on prefiltered and on raw maps
    ErrorStats stats, statsRaw;
    std::vector<ProjectionBox> boxes; ///< per probe (box lookup only): its fitted projection box
    std::vector<uint8_t> covered;     ///< per point (box lookup only): 1 when a box holds it
    double uncoveredFraction = 0;     ///< share of points in no box (0 with the plain lookup)
};

/// Whether an evaluation also computes the error on raw maps (errorRaw, statsRaw). Each error
/// streams the point's map from memory, so the loops that only compare means (Lloyd,
/// refinement) leave the raw half out and add it once at the end with addRawErrors.
enum class RawErrors { Yes, No };

/// points: positions of the valid points and their maps; probes: positions and maps (probe k at
/// probeMaps index k). embree may be null: then the nearest probe, with no occlusion test.
/// boxes: the box lookup (boxes->lookup) with boxes fitted by it; null: the plain lookup. Probes
/// whose maps hold their rendered resolution (EvalMaps::fine) are read by the exact box order.
Evaluation evaluatePlacement(const std::vector<glm::vec3>& points, const EvalMaps& pointMaps,
                             const std::vector<glm::vec3>& probes, const EvalMaps& probeMaps,
                             const EmbreeScene* embree, int threads = 0, RawErrors raw = RawErrors::Yes,
                             const BoxFitter* boxes = nullptr);

/// Steps 1–2 of evaluatePlacement: ev.assigned (the plain assignment, then with a fitter the box
/// rule), ev.boxes fitted around what each probe would serve, ev.covered and
/// ev.uncoveredFraction. Reevaluation (reevaluate.hpp) runs the same steps.
void assignProbes(Evaluation& ev, const std::vector<glm::vec3>& points, const std::vector<glm::vec3>& probes,
                  const EmbreeScene* embree, const BoxFitter* fitter, int threads);

/// Fills errorRaw and statsRaw of an evaluation made with RawErrors::No, for its assignment
/// (and its boxes, with the box lookup).
void addRawErrors(Evaluation& ev, const std::vector<glm::vec3>& points, const EvalMaps& pointMaps,
                  const std::vector<glm::vec3>& probes, const EvalMaps& probeMaps, int threads = 0);

/// Nearest probe by position for every point (ties: the lowest probe index); no occlusion.
std::vector<uint32_t> nearestProbe(const std::vector<glm::vec3>& points,
                                   const std::vector<glm::vec3>& probes);

/// The plain assignment: for every point the nearest probe it sees among the nearest eight
/// (ties by index), else the nearest. embree null: the nearest.
std::vector<uint32_t> nearestInSight(const std::vector<glm::vec3>& points,
                                     const std::vector<glm::vec3>& probes, const EmbreeScene* embree,
                                     int threads = 0);

/// The box rule of DESIGN.md §8 for one point: among the boxes that hold x, the smallest by
/// volume; boxes within 1% of that volume tie (boxes fitted to the same room differ in the last
/// bits), and among ties the plain owner wins if it is one, else the nearest probe x sees, else
/// the nearest. Returns -1 when no box holds x. `active` (may be empty) masks probes out.
int64_t boxOwner(const glm::vec3& x, const std::vector<glm::vec3>& probes,
                 const std::vector<ProjectionBox>& boxes, uint32_t plainOwner, const EmbreeScene* embree,
                 const std::vector<uint8_t>& active = {});

/// e of point p (at x, map p of pointMaps) read from probe k (at P, map k of probeMaps) through
/// box b under model (Box or BoxFixed); prefiltered maps, or raw ones.
double boxError(const EvalMaps& pointMaps, size_t p, const glm::vec3& x, const EvalMaps& probeMaps, size_t k,
                const glm::vec3& P, const ProjectionBox& b, LookupModel model, bool raw = false);

/// The same with probe k's map already prepared for its model: what a loop over many points of
/// one probe calls, with the maps of lookupMaps (raw or prefiltered as the probe was prepared).
double boxError(const EvalMaps& pointMaps, size_t p, const glm::vec3& x, const ProbeLookup& probe,
                const glm::vec3& P, const ProjectionBox& b);

/// Every probe's map prepared for the box lookup of that model, once (prefiltered, or raw).
std::vector<ProbeLookup> lookupMaps(const EvalMaps& probeMaps, LookupModel model, bool raw = false);

/// The error of point p under ev's assignment: through its probe's box when ev uses the box
/// lookup and a box holds p, else plainly. `prepared` holds the probes' lookup maps of the same
/// kind (lookupMaps with the same raw; may be empty with the plain lookup).
double pointError(const Evaluation& ev, const std::vector<glm::vec3>& points, const EvalMaps& pointMaps,
                  const std::vector<glm::vec3>& probes, const EvalMaps& probeMaps,
                  const std::vector<ProbeLookup>& prepared, size_t p, bool raw);

/// The medoid under the box lookup: the member whose map, read through `box` at each reference
/// member's position, is closest to that member's own map on average. Stride samples in key order
/// as pp::medoid, smaller by default (each pair costs a lookup). Ties: the lowest key.
uint32_t boxMedoid(const EvalMaps& maps, const std::vector<uint32_t>& members,
                   const std::vector<uint32_t>& key, const std::vector<glm::vec3>& positions,
                   const ProjectionBox& box, LookupModel model, size_t candidates = 16,
                   size_t reference = 64);

} // namespace pp
