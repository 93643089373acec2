// What the preview says about two images of one view: the relative L2 of the reflections, the
// per-pixel difference as a heat map with its mean, and the tone mapping of the PNGs.
#pragma once
#include <cstdint>
#include <vector>

namespace pp {

/// ‖a − ref‖ / ‖ref‖ over all values (planar RGB); 0 when both are zero.
double relativeL2(const std::vector<float>& a, const std::vector<float>& ref);

/// The means of block×block pixel blocks of a planar RGB image ((W / block) × (H / block); the
/// pixels of partial blocks at the right and bottom edges are left out). The preview compares
/// block means, so that per-pixel path noise does not swamp the reflection's error.
std::vector<float> blockMean(const std::vector<float>& planar, int width, int height, int block);

/// One exposure for every image of a view: 0.18 / the mean luminance of ref (1 for a black one).
float viewExposure(const std::vector<float>& ref, int width, int height);

/// 8-bit sRGB (rows from the top, RGB side by side) of a planar linear image times exposure,
/// through a Reinhard curve on luminance, so that lamps do not clip to flat white.
std::vector<unsigned char> toneMap(const std::vector<float>& planar, int width, int height, float exposure);

/// The heat map of |Y(a) − Y(ref)| / mean Y(ref) per block of block×block pixels, 0 (dark blue)
/// to `scale` (white) through red and yellow, as a width×height 8-bit RGB picture (each block one
/// flat square); *mean gets the mean of that ratio over the blocks.
std::vector<unsigned char> heatMap(const std::vector<float>& a, const std::vector<float>& ref, int width,
                                   int height, int block, float scale, double* mean);

} // namespace pp
