// Probe matching distances of docs/design.md#distances, batched over lists of index pairs
// on the device: linear EMD of luminance histograms (stops), circular EMD of
// hue histograms (degrees), FFT magnitude distance with c^M weights.
#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "device/device.hpp"
#include "features/features.hpp"

namespace pp {

using IndexPair = std::array<uint32_t, 2>;

struct MatchSettings {
    // Defaults measured on the shipped scenes (docs/decisions.md): candidates of one room near a
    // visible lamp differ by up to ~3 in d_F and ~3 stops in d_L; rooms whose lights are 3 stops
    // apart differ by a median 3.3 stops.
    float tauLum = 3.0f;  ///< stops
    float tauHue = 60.0f; ///< degrees
    float tauFft = 4.0f;
    float fftWeightBase = 0.8f;  ///< c
    float aggressiveness = 1.0f; ///< multiplies all three thresholds
    bool useHue = true;          ///< false when the scene has no colour: d_H is not computed
};

struct PairDistances {
    std::vector<float> lum, hue, fft; ///< one per pair; hue empty when not computed
    /// D = max(d_L/τ_L, d_H/τ_H, d_F/τ_F) with thresholds scaled by aggressiveness and by weight.
    float normalized(size_t k, const MatchSettings& s, float weight = 1.0f) const;
};

/// Holds one FeatureSet on the device so that many pair lists can be compared against it.
class DistanceEngine {
  public:
    DistanceEngine(std::shared_ptr<Device> device, const FeatureSet& features, const MatchSettings& settings);
    PairDistances compute(const std::vector<IndexPair>& pairs, bool withHue) const;
    const FeatureSet& features() const { return features_; }

  private:
    std::shared_ptr<Device> device_;
    const FeatureSet& features_;
    std::vector<float> weights_; ///< c^M per coefficient
    Buffer<float> lum_, hue_, fft_, weight_;
};

/// The float64 twins, per pair as in the kernels.
double emdLinearTwin(const float* a, const float* b, int bins, double binWidth);
double emdCircularTwin(const float* a, const float* b, int bins, double binWidth);
double fftDistanceTwin(const float* a, const float* b, const std::vector<float>& weights);

/// c^M(i) for the coefficients of fftCoefficients(order).
std::vector<float> fftWeights(int order, float base);

} // namespace pp
