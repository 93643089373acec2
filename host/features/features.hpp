// Stage 3 of docs/design.md#data-flow: each probe image becomes a few hundred bytes of
// features (docs/design.md#features) — light vector, luminance and hue histograms, low-order DFT
// magnitudes. Runs kernels/features.cl, or featuresTwin() on the reference.
#pragma once
#include <cstddef>
#include <vector>

#include "device/device.hpp"

namespace pp {

struct FeatureSettings {
    int lumBins = 64;
    float lumMinLog2 = -24.0f, lumMaxLog2 = 24.0f; ///< stops; values outside go to the end bins
    int hueBins = 36;
    int fftOrder = 6; ///< K: keep |kx| + |ky| <= K

    float lumBinWidth() const { return (lumMaxLog2 - lumMinLog2) / lumBins; } ///< stops
    float hueBinWidth() const { return 360.0f / hueBins; }                    ///< degrees
    int fftCount() const { return fftOrder * fftOrder + fftOrder + 1; }
};

/// One kept DFT coefficient: kx along the columns (φ), ky along the rows (θ).
struct FftCoefficient {
    int kx, ky;
    int order() const { return (kx < 0 ? -kx : kx) + ky; } ///< Manhattan order M
};

/// The half plane that real input makes sufficient: ky = 0 with kx = 0..K, then for
/// ky = 1..K every kx with |kx| <= K - ky. The order of FeatureSet::fft.
std::vector<FftCoefficient> fftCoefficients(int order);

/// Features of many probes, structure of arrays, probe k at k * (entries per probe).
struct FeatureSet {
    FeatureSettings settings;
    size_t count = 0;
    std::vector<float> light; ///< 4 per probe: f = Σ d Y ΔΩ (x, y, z) and the flux Σ Y ΔΩ
    std::vector<float> lum;   ///< lumBins per probe, mass 1
    std::vector<float> hue;   ///< hueBins per probe, mass 1
    std::vector<float> fft;   ///< fftCount per probe, |F| of Y/mean(Y), DC = 1 unless black

    void resize(size_t n);
    const float* lumOf(size_t k) const { return lum.data() + k * settings.lumBins; }
    const float* hueOf(size_t k) const { return hue.data() + k * settings.hueBins; }
    const float* fftOf(size_t k) const { return fft.data() + k * settings.fftCount(); }
};

/// Computes the features of n probes of W×H (planar RGB, probe k at images + k*3*W*H) into
/// out[first .. first+n). out must already hold at least first+n probes with out.settings.
/// Throws InputError on NaN/Inf pixels (naming how many) and on sizes it cannot handle.
void computeFeatures(Device& device, const float* images, size_t n, int width, int height, FeatureSet& out,
                     size_t first = 0);

/// The float64 twin of kernels/features.cl for one probe: same definitions, per item.
struct FeatureTwin {
    double light[4];
    std::vector<double> lum, hue, fft;
};
FeatureTwin featuresTwin(const float* image, int width, int height, const FeatureSettings& s);

/// Solid angle of the pixels of row j: (2π/W)(cos θ0 − cos θ1).
double pixelSolidAngle(int j, int width, int height);

} // namespace pp
