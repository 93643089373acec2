// The error of DESIGN.md §8: how wrong a point's reflections are when it uses
// a given probe. Maps are reduced to 32×16 (ΔΩ-weighted box filter) and
// prefiltered with a normalised cos^8 lobe; e = ‖I_x − I_P‖ / (‖I_x‖ + ‖I_P‖)
// with ΔΩ-weighted norms over RGB: 0 for identical maps, 1 at worst, and
// independent of exposure.
#pragma once
#include <cstddef>
#include <functional>
#include <vector>

#include <glm/glm.hpp>

namespace pp {

constexpr int EvalWidth = 32, EvalHeight = 16;
constexpr int EvalPixels = EvalWidth * EvalHeight;
constexpr int EvalFloats = 3 * EvalPixels; ///< planar RGB

/// ΔΩ-weighted box filter of a planar W×H equirect probe to 32×16 (planar RGB). Each source
/// pixel goes to the target pixel its centre falls in, so W and H need not be multiples.
void reduceProbe(const float* image, int width, int height, float* out);

/// Applies the normalised cos^8 lobe to a reduced map (a sparse 512×512 operator, built once).
void prefilterMap(const float* in, float* out);

/// e(a, b) of two reduced maps.
double mapError(const float* a, const float* b);

/// Reduced maps of many points: raw (for the raw-map error) and prefiltered.
struct EvalMaps {
    size_t count = 0;
    std::vector<float> raw, filtered; ///< EvalFloats per map

    void resize(size_t n) {
        count = n;
        raw.resize(n * EvalFloats);
        filtered.resize(n * EvalFloats);
    }
    const float* rawOf(size_t k) const { return raw.data() + k * EvalFloats; }
    const float* filteredOf(size_t k) const { return filtered.data() + k * EvalFloats; }
    /// Reduces and prefilters n probes (planar, probe k at images + k*3*W*H) into maps [first, first+n).
    void add(const float* images, size_t n, int width, int height, size_t first);
};

/// Summary statistics of an error field.
struct ErrorStats {
    double mean = 0, p95 = 0, max = 0;
};
ErrorStats summarize(std::vector<double> errors);

/// The medoid of a set of maps under e: the member whose mean error to the members is least.
/// Members are ordered by key (their grid index, so that the answer does not depend on how
/// points are numbered); sets of more than `sample` members are judged on a stride sample of
/// that order (as candidates and as the reference set), so the cost stays bounded. Ties: the
/// lowest key.
uint32_t medoid(const EvalMaps& maps, const std::vector<uint32_t>& members, const std::vector<uint32_t>& key,
                size_t sample = 160);

} // namespace pp
