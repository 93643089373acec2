// The parts of the error of docs/design.md#error (evaluate/error.hpp), for code that sums it
// itself: the box lookup's fused error (evaluate/lookup_map.hpp).
#pragma once

namespace pp {

/// e from its parts: √(Σ ΔΩ (a − b)²) / (‖a‖ + ‖b‖), 0 when both norms are 0.
double errorOfSums(double squaredDistance, double normA, double normB);

/// ΔΩ of a pixel in each of the 16 rows of the 32×16 map (float, as the error sums use it).
const float* evalRowSolidAngles();

} // namespace pp
