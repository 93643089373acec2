// The box lookup for loops over many points of one probe (the evaluation's hot loop): the
// probe's map laid out once for the lookup, and the error against a point's map summed as the
// taps come instead of writing the looked-up map out. evaluate/lookup.hpp has the model.
#pragma once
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

/// boxLookup from a prepared map: the same bits as from the planar map it was made of.
void boxLookup(const LookupMap& probeMap, const glm::vec3& probe, const ProjectionBox& box,
               const glm::vec3& x, float* out);

/// e(pointMap, Ĩ_P) (docs/design.md#error) with Ĩ_P the box lookup of evaluate/lookup.hpp, summed
/// as the taps come. pointNorm = ‖pointMap‖ (mapNorm). Equal to mapError(pointMap, pointNorm, Ĩ_P)
/// up to float rounding (the sums run in another order).
double boxLookupError(const float* pointMap, double pointNorm, const LookupMap& probeMap,
                      const glm::vec3& probe, const ProjectionBox& box, const glm::vec3& x);

} // namespace pp
