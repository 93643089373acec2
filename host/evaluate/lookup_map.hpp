// The box lookup for loops over many points of one probe (the evaluation's hot loop): the
// probe's map laid out once for the lookup, and the error against a point's map summed as the
// taps come instead of writing the looked-up map out. evaluate/lookup.hpp has the model.
#pragma once
#include <vector>

#include <glm/glm.hpp>

#include "evaluate/error.hpp"
#include "evaluate/lookup.hpp"

namespace pp {

/// A probe's 32×16 map laid out for the box lookup: each texel's RGB side by side (the 4th float
/// unused), a 33rd column repeating the first (the azimuth wraps) and a 17th row repeating the
/// last (v is clamped there), so that a bilinear tap is four 16-byte loads at fixed offsets. Make
/// one per probe when many points read the same probe (9 KB).
struct LookupMap {
    static constexpr int Width = EvalWidth + 1, Rows = EvalHeight + 1;
    explicit LookupMap(const float* map); ///< planar RGB, 32×16
    alignas(16) float texel[Rows * Width][4];
};

/// A probe's map at its rendered resolution (W×H), laid out as LookupMap is (RGB side by side,
/// a repeated first column and last row): what the exact `box` order reads (DESIGN.md §8).
struct FineLookupMap {
    int width = 0, height = 0; ///< of the map; 0: none
    std::vector<float> texel;  ///< 4 floats per texel, (width + 1) × (height + 1) texels
    FineLookupMap() = default;
    FineLookupMap(const float* map, int width, int height); ///< planar RGB
    bool empty() const { return width == 0; }
};

/// One probe's map prepared for a lookup model through its box: what every loop over the points a
/// probe serves reads. box-fixed: the prefiltered 32×16 map. box: the unfiltered map at its
/// rendered resolution where the probe has one (`fine`, the exact order), else the unfiltered
/// 32×16 map (the loops' order; docs/evaluation.md says where each is used). For the raw-map error
/// both read unfiltered maps and nothing is prefiltered.
struct ProbeLookup {
    LookupModel model = LookupModel::BoxFixed;
    bool raw = false;
    LookupMap map;
    FineLookupMap fine;
};

/// Probe k of maps prepared for model (Box or BoxFixed), for the prefiltered error or the raw one.
ProbeLookup prepareLookup(const EvalMaps& maps, size_t k, LookupModel model, bool raw);

/// e(pointMap, Ĩ_P) with Ĩ_P what the probe shows at x under its model, on prefiltered maps
/// (pointMap prefiltered) or raw ones (probe.raw, pointMap raw). pointNorm = ‖pointMap‖.
double boxLookupError(const float* pointMap, double pointNorm, const ProbeLookup& probe, const glm::vec3& P,
                      const ProjectionBox& box, const glm::vec3& x);

/// The 32×16 map the exact `box` order gives at x from a fine map: looked up at the fine map's
/// W×H directions, reduced to 32×16 and, with prefilter, prefiltered (planar RGB into out).
void boxExactLookup(const FineLookupMap& probeMap, const glm::vec3& probe, const ProjectionBox& box,
                    const glm::vec3& x, bool prefilter, float* out);

/// boxLookup from a prepared map: the same bits as from the planar map it was made of.
void boxLookup(const LookupMap& probeMap, const glm::vec3& probe, const ProjectionBox& box,
               const glm::vec3& x, float* out);

/// e(pointMap, Ĩ_P) (docs/design.md#error) with Ĩ_P the box lookup of evaluate/lookup.hpp, summed
/// as the taps come. pointNorm = ‖pointMap‖ (mapNorm). Equal to mapError(pointMap, pointNorm, Ĩ_P)
/// up to float rounding (the sums run in another order).
double boxLookupError(const float* pointMap, double pointNorm, const LookupMap& probeMap,
                      const glm::vec3& probe, const ProjectionBox& box, const glm::vec3& x);

} // namespace pp
