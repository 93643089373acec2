// Distances (docs/design.md#distances): analytic EMD cases and the kernels against their twins.
#include <cmath>
#include <random>

#include "../fixture.hpp"
#include "match/distances.hpp"

using namespace pp;

namespace {

FeatureSet histograms(size_t n) {
    FeatureSet f;
    f.resize(n);
    return f;
}

void delta(FeatureSet& f, size_t probe, int lumBin, int hueBin) {
    std::fill_n(f.lum.begin() + probe * f.settings.lumBins, f.settings.lumBins, 0.0f);
    std::fill_n(f.hue.begin() + probe * f.settings.hueBins, f.settings.hueBins, 0.0f);
    f.lum[probe * f.settings.lumBins + lumBin] = 1.0f;
    f.hue[probe * f.settings.hueBins + hueBin] = 1.0f;
}

} // namespace

TEST_CASE("a delta histogram shifted by k bins is k bin widths away", "[kernel][match][device]") {
    FeatureSet f = histograms(5);
    delta(f, 0, 10, 0);
    delta(f, 1, 13, 35); // hue: bin 0 against bin B-1 is one bin on the circle
    delta(f, 2, 10, 5);
    delta(f, 3, 63, 18); // opposite on the circle: 18 bins either way
    delta(f, 4, 0, 30);  // 6 bins the short way round
    DistanceEngine e(test::devicePtr(), f, {});
    PairDistances d = e.compute({{0, 1}, {0, 2}, {0, 3}, {0, 4}, {2, 2}}, true);
    const double w = f.settings.lumBinWidth(), hw = f.settings.hueBinWidth();
    CHECK(d.lum[0] == Approx(3 * w));
    CHECK(d.hue[0] == Approx(1 * hw));
    CHECK(d.lum[1] == Approx(0).margin(1e-6));
    CHECK(d.hue[1] == Approx(5 * hw));
    CHECK(d.lum[2] == Approx(53 * w));
    CHECK(d.hue[2] == Approx(18 * hw));
    CHECK(d.lum[3] == Approx(10 * w));
    CHECK(d.hue[3] == Approx(6 * hw));
    CHECK(d.lum[4] == 0.0f);
    CHECK(d.hue[4] == 0.0f);
    CHECK(d.fft[4] == 0.0f);
}

TEST_CASE("distance kernels agree with their float64 twins on random histograms", "[kernel][match][device]") {
    PP_REQUIRE_OPENCL();
    const uint64_t seed = test::freshSeed();
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> u(0, 1);
    const size_t n = 300;
    FeatureSet f = histograms(n);
    auto fill = [&](float* h, int bins) {
        double s = 0;
        for (int b = 0; b < bins; ++b)
            s += h[b] = u(rng) < 0.3f ? std::pow(u(rng), 4.0f) : 0.0f;
        if (s == 0) h[0] = 1, s = 1;
        for (int b = 0; b < bins; ++b)
            h[b] = float(h[b] / s);
    };
    for (size_t k = 0; k < n; ++k) {
        fill(f.lum.data() + k * f.settings.lumBins, f.settings.lumBins);
        fill(f.hue.data() + k * f.settings.hueBins, f.settings.hueBins);
        for (int c = 0; c < f.settings.fftCount(); ++c)
            f.fft[k * f.settings.fftCount() + c] = c == 0 ? 1 : 0.3f * u(rng);
    }
    std::vector<IndexPair> pairs;
    std::uniform_int_distribution<uint32_t> pick(0, n - 1);
    for (int k = 0; k < 5000; ++k)
        pairs.push_back({pick(rng), pick(rng)});
    MatchSettings ms;
    DistanceEngine e(test::devicePtr(), f, ms);
    PairDistances d = e.compute(pairs, true);
    const auto w = fftWeights(f.settings.fftOrder, ms.fftWeightBase);
    double worstL = 0, worstH = 0, worstF = 0;
    for (size_t k = 0; k < pairs.size(); ++k) {
        const auto [a, b] = pairs[k];
        worstL = std::max(worstL, std::fabs(d.lum[k] - emdLinearTwin(f.lumOf(a), f.lumOf(b), 64,
                                                                     f.settings.lumBinWidth())));
        worstH = std::max(worstH, std::fabs(d.hue[k] - emdCircularTwin(f.hueOf(a), f.hueOf(b), 36,
                                                                       f.settings.hueBinWidth())));
        worstF = std::max(worstF, std::fabs(d.fft[k] - fftDistanceTwin(f.fftOf(a), f.fftOf(b), w)));
    }
    WARN("distances worst absolute errors: linear EMD " << worstL << " stops, circular EMD " << worstH
                                                        << " degrees, FFT " << worstF);
    CHECK(worstL < 1e-4); // of distances up to 48 stops
    CHECK(worstH < 2e-3); // of distances up to 180 degrees
    CHECK(worstF < 1e-6);
}

TEST_CASE("the normalised distance scales with aggressiveness and weight", "[match]") {
    PairDistances d{{1.5f}, {30.0f}, {0.1f}};
    MatchSettings s;
    s.tauLum = 3.0f, s.tauHue = 60.0f, s.tauFft = 0.5f;
    CHECK(d.normalized(0, s) == Approx(0.5));
    s.aggressiveness = 0.25f;
    CHECK(d.normalized(0, s) == Approx(2.0));
    s.aggressiveness = 1.0f;
    CHECK(d.normalized(0, s, 4.0f) == Approx(2.0)); // importance weight 4 divides the thresholds
}
