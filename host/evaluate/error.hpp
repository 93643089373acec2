// The error of docs/design.md#error: how wrong a point's reflections are when it uses
// a given probe. Maps are reduced to 32×16 (ΔΩ-weighted box filter) and
// prefiltered with a normalised cos^8 lobe; e = ‖I_x − I_P‖ / (‖I_x‖ + ‖I_P‖)
// with ΔΩ-weighted norms over RGB: 0 for identical maps, 1 at worst, and
// independent of exposure.
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include <glm/glm.hpp>

#include "core/float_store.hpp"

namespace pp {

constexpr int EvalWidth = 32, EvalHeight = 16;
constexpr int EvalPixels = EvalWidth * EvalHeight;
constexpr int EvalFloats = 3 * EvalPixels; ///< planar RGB
/// Bumped whenever reduceProbe or prefilterMap change their results, even in the last bit: it
/// is part of the feature cache's key, so cached maps are always this code's maps.
constexpr int EvalMapsRevision = 2;

/// ΔΩ-weighted box filter of a planar W×H equirect probe to 32×16 (planar RGB). Each source
/// pixel goes to the target pixel its centre falls in, so W and H need not be multiples.
void reduceProbe(const float* image, int width, int height, float* out);

/// Applies the normalised cos^8 lobe to a reduced map (a sparse 512×512 operator, built once).
void prefilterMap(const float* in, float* out);

/// e(a, b) of two reduced maps.
double mapError(const float* a, const float* b);

/// e(a, b) when ‖a‖ is known (a point's map against a map looked up for it).
double mapError(const float* a, double normA, const float* b);

/// ‖a‖ of a reduced map, ΔΩ-weighted over RGB.
double mapNorm(const float* a);

/// Reduced maps of many points: raw (for the raw-map error) and prefiltered, with their norms
/// kept so that one error costs one pass over the difference. The maps are owned, or views of
/// the feature cache's mapped files (FloatStore).
struct EvalMaps {
    size_t count = 0;
    FloatStore raw, filtered;                  ///< EvalFloats per map
    std::vector<double> rawNorm, filteredNorm; ///< ‖·‖ per map
    /// Per map of a grid point: the volume it stands for, in grid cells (the adaptive grid,
    /// host/grid/adaptive.hpp). Empty: 1 each. Means over these points are weighted by it.
    std::vector<float> weight;
    /// Per map of a grid point: 1 where a probe may stand (place's --probe-clearance); empty: every
    /// point. The medoid searches try only such members where a set has any (medoidSamples), and
    /// refinement adds probes only there where any badly served point is one.
    std::vector<uint8_t> site;
    /// Per map of a grid point: metres to the nearest surface (capped); empty: unknown. Among
    /// medoid candidates whose cost is within MedoidTolerance of the best, the clearest wins, so
    /// that a room whose sites serve it alike gets its probe off the walls, whatever the noise.
    std::vector<float> clearance;
    /// Optional, per map: the probe's map at its rendered resolution (planar RGB, fineWidth ×
    /// fineHeight), which the exact `box` order reads (evaluate/lookup_map.hpp). add() keeps it
    /// where keepFine is set, with fineWidth × fineHeight the size rendered (set both before
    /// resize): for the final probes, never for every grid point (24 KB a map at 64×32).
    bool keepFine = false;
    int fineWidth = 0, fineHeight = 0;
    std::vector<float> fine;

    void resize(size_t n) {
        count = n;
        raw.resize(n * EvalFloats);
        filtered.resize(n * EvalFloats);
        rawNorm.resize(n);
        filteredNorm.resize(n);
        if (keepFine) fine.resize(n * fineFloats());
    }
    const float* rawOf(size_t k) const { return raw.data() + k * EvalFloats; }
    const float* filteredOf(size_t k) const { return filtered.data() + k * EvalFloats; }
    size_t fineFloats() const { return size_t(3) * fineWidth * fineHeight; }
    bool hasFine() const { return fineWidth > 0 && fine.size() == count * fineFloats(); }
    const float* fineOf(size_t k) const { return fine.data() + k * fineFloats(); }
    /// Reduces and prefilters n probes (planar, probe k at images + k*3*W*H) into maps [first, first+n).
    void add(const float* images, size_t n, int width, int height, size_t first);
    /// Copies map j of other into slot k.
    void copyFrom(size_t k, const EvalMaps& other, size_t j);
    /// Recomputes every norm, after raw/filtered were written directly (tests, synthetic maps).
    void refreshNorms();
};

/// e between map i of a and map j of b, prefiltered (or raw); the same as mapError on them.
double mapError(const EvalMaps& a, size_t i, const EvalMaps& b, size_t j, bool raw = false);

/// Summary statistics of an error field.
struct ErrorStats {
    double mean = 0, p95 = 0, max = 0;
};
ErrorStats summarize(std::vector<double> errors);
/// The same with a weight per error (the volume each point stands for; empty: unweighted): the
/// weighted mean, and the p95 and max of the weighted distribution.
ErrorStats summarize(const std::vector<double>& errors, const std::vector<float>& weights);

/// Relative: medoid candidates this close to the least cost count as equally good.
constexpr double MedoidTolerance = 0.05;
/// The clearest members every medoid search tries besides its stride sample.
constexpr size_t ClearestTried = 4;

/// The candidate a medoid search takes: the clearest (EvalMaps::clearance) of those within
/// MedoidTolerance of the least cost, ties to the lower cost, then the earlier candidate.
uint32_t pickMedoid(const EvalMaps& maps, const std::vector<uint32_t>& tried,
                    const std::vector<double>& cost);

/// The medoid of a set of maps under e: the member whose mean error to the members is least.
/// Members are ordered by key (their grid index, so that the answer does not depend on how
/// points are numbered); large sets are judged on stride samples of that order: at most
/// `candidates` members are tried against at most `reference` members, so the cost stays
/// bounded. Ties: the lowest key.
uint32_t medoid(const EvalMaps& maps, const std::vector<uint32_t>& members, const std::vector<uint32_t>& key,
                size_t candidates = 48, size_t reference = 160);

/// A stride sample of at most n of the items: in key order, and every (size/n)-th of them where
/// there are more than n. The second form samples the points 0..count-1.
std::vector<uint32_t> strideSample(std::vector<uint32_t> items, const std::vector<uint32_t>& key, size_t n);
std::vector<uint32_t> strideSample(size_t count, const std::vector<uint32_t>& key, size_t n);

/// A sample of at most n points for a weighted mean (the adaptive grid's volumes, EvalMaps::weight),
/// in key order: where there are more than n, drawn systematically with probability proportional
/// to weight, so that a point standing for many fine points is drawn as often as its share says
/// and every draw counts the same. (A stride sample of the rendered points gives a coarse corner
/// that stands for 4,096 points at density 4 a place in 1 of 13 samples and a weight of 4,096: the
/// sample's mean then hangs on a few corners.) Empty weights: the stride sample, equal shares.
struct WeightedSample {
    std::vector<uint32_t> items; ///< distinct points, in key order
    std::vector<double> share;   ///< per item: its part of the sample's mean (they sum to 1)
};
WeightedSample weightedSample(size_t count, const std::vector<uint32_t>& key,
                              const std::vector<float>& weight, size_t n);

/// The members a medoid search judges: in key order, and every (size/n)-th of them where there
/// are more than n (n = candidates for those tried, reference for those they are judged against).
/// Those tried are the members that are sites (EvalMaps::site) where any is; all are judged against.
struct MedoidSamples {
    std::vector<uint32_t> tried, against;
};
MedoidSamples medoidSamples(const EvalMaps& maps, const std::vector<uint32_t>& members,
                            const std::vector<uint32_t>& key, size_t candidates, size_t reference);

/// The items that are sites (EvalMaps::site), in their order; all of them when none is or every
/// point is a site.
std::vector<uint32_t> sitesOf(const EvalMaps& maps, const std::vector<uint32_t>& items);

} // namespace pp
