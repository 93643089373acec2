// Features (docs/design.md#features): kernel against float64 twin, analytic cases, extremes.
#include <cmath>
#include <complex>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <random>
#include <tuple>

#include "../fixture.hpp"
#include "core/errors.hpp"
#include "core/page_aligned.hpp"
#include "features/features.hpp"
#include "match/distances.hpp"

using namespace pp;

namespace {

struct Probe {
    int w, h;
    std::vector<float> px; // planar RGB
    float& at(int c, int j, int i) { return px[size_t(c) * w * h + size_t(j) * w + i]; }
};

Probe randomProbe(std::mt19937_64& rng, int w, int h) {
    Probe p{w, h, std::vector<float>(size_t(3) * w * h)};
    std::uniform_real_distribution<float> u(0.0f, 1.0f), stops(-12.0f, 12.0f);
    const float exposure = std::exp2(stops(rng));
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
            const float y = exposure * std::exp2(4.0f * u(rng) - 2.0f);
            for (int c = 0; c < 3; ++c)
                p.at(c, j, i) = y * u(rng) * (u(rng) < 0.05f ? 0.0f : 1.0f);
        }
    return p;
}

FeatureSet featuresOf(const std::vector<const Probe*>& probes, FeatureSettings s = {}) {
    FeatureSet f;
    f.settings = s;
    f.resize(probes.size());
    for (size_t k = 0; k < probes.size(); ++k)
        computeFeatures(test::device(), probes[k]->px.data(), 1, probes[k]->w, probes[k]->h, f, k);
    return f;
}

double sum(const float* v, int n) {
    double s = 0;
    for (int k = 0; k < n; ++k)
        s += v[k];
    return s;
}

} // namespace

TEST_CASE("features kernel agrees with its float64 twin on random probes", "[kernel][features][device]") {
    PP_REQUIRE_OPENCL();
    const uint64_t seed = test::freshSeed();
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    const FeatureSettings s;
    double worstLight = 0, worstHist = 0, worstEmd = 0, worstFft = 0;
    for (auto [w, h] : {std::pair{128, 64}, {37, 19}, {8, 4}, {1, 1}, {256, 128}}) {
        const int n = w * h > 10000 ? 3 : 12;
        std::vector<Probe> probes;
        for (int k = 0; k < n; ++k)
            probes.push_back(randomProbe(rng, w, h));
        std::vector<float> batch;
        for (auto& p : probes)
            batch.insert(batch.end(), p.px.begin(), p.px.end());
        FeatureSet f;
        f.settings = s;
        f.resize(n);
        computeFeatures(test::device(), batch.data(), n, w, h, f);
        // A pixel whose float32 log2 or hue lands on the other side of a bin edge moves its solid
        // angle by one bin: on small images that is more than 1e-3 of the mass (1/32 at 8x4), so
        // the histogram tolerances allow one such pixel of the largest size (the equator's row).
        const double dTheta = M_PI / h, pixel = (2 * M_PI / w) * 2 * std::sin(dTheta / 2) / (4 * M_PI);
        const double histTol = 1e-3 + pixel, lumEmdTol = 1e-3 + pixel * s.lumBinWidth(),
                     hueEmdTol = 1e-3 + pixel * s.hueBinWidth() / 360.0;
        for (int k = 0; k < n; ++k) {
            const FeatureTwin t = featuresTwin(probes[k].px.data(), w, h, s);
            for (int c = 0; c < 3; ++c)
                worstLight = std::max(worstLight, std::fabs(f.light[4 * k + c] - t.light[c]) / t.light[3]);
            worstLight = std::max(worstLight, std::fabs(f.light[4 * k + 3] - t.light[3]) / t.light[3]);
            std::vector<float> tl(t.lum.begin(), t.lum.end()), th(t.hue.begin(), t.hue.end());
            for (int b = 0; b < s.lumBins; ++b)
                worstHist = std::max(worstHist, std::fabs(f.lumOf(k)[b] - t.lum[b]) / histTol);
            for (int b = 0; b < s.hueBins; ++b)
                worstHist = std::max(worstHist, std::fabs(f.hueOf(k)[b] - t.hue[b]) / histTol);
            worstEmd = std::max(worstEmd,
                                emdLinearTwin(f.lumOf(k), tl.data(), s.lumBins, s.lumBinWidth()) / lumEmdTol);
            worstEmd = std::max(worstEmd, emdCircularTwin(f.hueOf(k), th.data(), s.hueBins, s.hueBinWidth()) /
                                              360.0 / hueEmdTol);
            for (int c = 0; c < s.fftCount(); ++c)
                worstFft = std::max(worstFft, std::fabs(f.fftOf(k)[c] - t.fft[c]));
        }
    }
    // float32 sums over up to 32k pixels: about 1e-6 relative. Histogram and EMD errors are in
    // units of their tolerance (1e-3 plus one flipped pixel of the image's largest size).
    WARN("features worst errors: light/flux " << worstLight << ", histogram bin " << worstHist
                                              << " (of tolerance), EMD(device, twin) " << worstEmd
                                              << " (of tolerance), FFT |F| " << worstFft);
    CHECK(worstLight < 2e-5);
    CHECK(worstHist < 1);
    CHECK(worstEmd < 1);
    CHECK(worstFft < 2e-5);
}

TEST_CASE("the features are the same bits from pixels read in place and from a copy of them",
          "[features][device]") {
    // A CPU device reads a PixelBuffer's batches in place (Device::wrap: aligned to its
    // CL_DEVICE_MEM_BASE_ADDR_ALIGN) and a copy of pixels one float past an aligned address.
    const uint64_t seed = test::freshSeed();
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    const int w = 40, h = 20, n = 6;
    const size_t stride = size_t(3) * w * h;
    PixelBuffer aligned(n * stride);
    std::vector<float> shifted(n * stride + 1);
    for (int k = 0; k < n; ++k) {
        const Probe p = randomProbe(rng, w, h);
        std::copy(p.px.begin(), p.px.end(), aligned.begin() + k * stride);
        std::copy(p.px.begin(), p.px.end(), shifted.begin() + 1 + k * stride);
    }
    FeatureSet a, b;
    a.resize(n);
    b.resize(n);
    computeFeatures(test::device(), aligned.data(), n, w, h, a);
    computeFeatures(test::device(), shifted.data() + 1, n, w, h, b);
    CHECK(a.light == b.light);
    CHECK(a.lum == b.lum);
    CHECK(a.hue == b.hue);
    CHECK(a.fft == b.fft);
}

TEST_CASE("solid angles of an equirect probe sum to 4 pi", "[features]") {
    for (auto [w, h] : {std::pair{128, 64}, {32, 16}, {7, 3}, {1, 1}}) {
        double total = 0;
        for (int j = 0; j < h; ++j)
            total += w * pixelSolidAngle(j, w, h);
        CHECK(std::fabs(total - 4 * std::numbers::pi) < 1e-6);
    }
}

TEST_CASE("a uniform map has no light vector, one DC coefficient, and unit-mass histograms",
          "[features][device]") {
    Probe p{128, 64, std::vector<float>(3 * 128 * 64, 0.0f)};
    for (size_t k = 0; k < p.px.size(); ++k)
        p.px[k] = k < 128 * 64 ? 2.0f : (k < 2 * 128 * 64 ? 1.0f : 0.5f);
    FeatureSet f = featuresOf({&p});
    const double flux = f.light[3];
    CHECK(std::fabs(flux - 4 * std::numbers::pi * (0.2126 * 2 + 0.7152 + 0.0722 * 0.5)) < 1e-4 * flux);
    CHECK(std::hypot(f.light[0], f.light[1], f.light[2]) < 1e-6 * flux);
    const auto coefs = fftCoefficients(f.settings.fftOrder);
    for (size_t c = 0; c < coefs.size(); ++c) {
        INFO("kx " << coefs[c].kx << " ky " << coefs[c].ky);
        CHECK(std::fabs(f.fft[c] - (c == 0 ? 1.0 : 0.0)) < 1e-5);
    }
    CHECK(std::fabs(sum(f.lumOf(0), f.settings.lumBins) - 1) < 1e-5);
    CHECK(std::fabs(sum(f.hueOf(0), f.settings.hueBins) - 1) < 1e-5);
    // Y = 1.1765: log2 Y = 0.234 stops, in bin floor((0.234 + 24) / 0.75) = 32.
    CHECK(f.lumOf(0)[32] == Approx(1.0).margin(1e-5));
    // Orange-ish (R > G > B): hue = 60° (G−B)/(R−B) = 20°: bin 2 holds chroma 1.5 of max 2.
    const float grey = 0.5f / 2.0f / f.settings.hueBins;
    CHECK(f.hueOf(0)[2] == Approx(1.5 / 2.0 + grey).margin(1e-5));
    CHECK(f.hueOf(0)[20] == Approx(grey).margin(1e-6));
}

TEST_CASE("one bright pixel gives a light vector along its direction", "[features][device]") {
    const int w = 64, h = 32;
    for (auto [j, i] : {std::pair{3, 5}, {16, 40}, {31, 63}, {10, 0}}) {
        Probe p{w, h, std::vector<float>(3 * w * h, 0.0f)};
        for (int c = 0; c < 3; ++c)
            p.at(c, j, i) = 100.0f;
        FeatureSet f = featuresOf({&p});
        const double th = std::numbers::pi * (j + 0.5) / h, ph = 2 * std::numbers::pi * (i + 0.5) / w;
        const double d[3] = {std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph)};
        const double len = std::hypot(f.light[0], f.light[1], f.light[2]);
        CHECK(len == Approx(100.0 * pixelSolidAngle(j, w, h)).epsilon(1e-5));
        for (int c = 0; c < 3; ++c)
            CHECK(f.light[c] / len == Approx(d[c]).margin(1e-5));
    }
}

TEST_CASE("the low-order DFT agrees with a direct float64 DFT over all pixels", "[features][device]") {
    std::mt19937_64 rng(test::freshSeed());
    INFO("seed " << test::freshSeed());
    const int w = 48, h = 24;
    Probe p = randomProbe(rng, w, h);
    FeatureSet f = featuresOf({&p});
    const auto coefs = fftCoefficients(f.settings.fftOrder);
    double sumY = 0;
    std::vector<double> y(w * h);
    for (int k = 0; k < w * h; ++k)
        sumY += y[k] = 0.2126 * p.px[k] + 0.7152 * p.px[w * h + k] + 0.0722 * p.px[2 * w * h + k];
    const double mean = sumY / (w * h);
    for (size_t c = 0; c < coefs.size(); ++c) {
        std::complex<double> F = 0;
        for (int j = 0; j < h; ++j)
            for (int i = 0; i < w; ++i)
                F += y[j * w + i] / mean *
                     std::exp(std::complex<double>(
                         0, -2 * std::numbers::pi *
                                (double(coefs[c].kx) * i / w + double(coefs[c].ky) * j / h)));
        F /= double(w * h);
        INFO("kx " << coefs[c].kx << " ky " << coefs[c].ky);
        CHECK(f.fft[c] == Approx(std::abs(F)).margin(2e-6));
    }
}

TEST_CASE("a black probe: all luminance in the first bin, flat hue, zero FFT, zero f", "[features][device]") {
    Probe p{32, 16, std::vector<float>(3 * 32 * 16, 0.0f)};
    FeatureSet f = featuresOf({&p});
    CHECK(f.lumOf(0)[0] == Approx(1.0));
    for (int b = 0; b < f.settings.hueBins; ++b)
        CHECK(f.hueOf(0)[b] == Approx(1.0 / f.settings.hueBins));
    for (int c = 0; c < f.settings.fftCount(); ++c)
        CHECK(f.fft[c] == 0.0f);
    for (int c = 0; c < 4; ++c)
        CHECK(f.light[c] == 0.0f);
}

TEST_CASE("radiance 1e-12 and 1e12: features stay finite and scale as they should",
          "[features][extreme][device]") {
    std::mt19937_64 rng(test::freshSeed());
    INFO("seed " << test::freshSeed());
    Probe base = randomProbe(rng, 64, 32);
    // Normalise the base to a mean of about 1 so the scaled copies land near 1e-12 and 1e12.
    double mean = 0;
    for (float v : base.px)
        mean += v;
    mean /= base.px.size();
    for (float& v : base.px)
        v = float(v / mean);
    for (double scale : {1e-12, 1e12}) {
        Probe p = base;
        for (float& v : p.px)
            v = float(v * scale);
        FeatureSet f = featuresOf({&base, &p});
        for (float v : f.light)
            CHECK(std::isfinite(v));
        for (int c = 0; c < 3; ++c)
            CHECK(f.light[4 + c] / scale == Approx(f.light[c]).margin(1e-5 * f.light[3]));
        // Structure and colour do not depend on exposure; the luminance histogram moves by log2(scale).
        for (int c = 0; c < f.settings.fftCount(); ++c)
            CHECK(f.fftOf(1)[c] == Approx(f.fftOf(0)[c]).margin(1e-5));
        CHECK(emdCircularTwin(f.hueOf(0), f.hueOf(1), f.settings.hueBins, 10.0) < 0.05);
        // The luminance histogram moves towards the clamped end of the range: as far as the
        // float64 twin says on the same pixels, which is at least 10 stops here.
        const FeatureTwin t0 = featuresTwin(base.px.data(), 64, 32, f.settings);
        const FeatureTwin t1 = featuresTwin(p.px.data(), 64, 32, f.settings);
        std::vector<float> h0(t0.lum.begin(), t0.lum.end()), h1(t1.lum.begin(), t1.lum.end());
        const double expected =
            emdLinearTwin(h0.data(), h1.data(), f.settings.lumBins, f.settings.lumBinWidth());
        const double shift =
            emdLinearTwin(f.lumOf(0), f.lumOf(1), f.settings.lumBins, f.settings.lumBinWidth());
        CHECK(expected > 10.0);
        CHECK(shift == Approx(expected).margin(1e-3));
        CHECK(sum(f.lumOf(1), f.settings.lumBins) == Approx(1.0).margin(1e-5));
    }
}

TEST_CASE("NaN or Inf pixels are an input error that counts them", "[features][extreme][device]") {
    Probe p{16, 8, std::vector<float>(3 * 16 * 8, 1.0f)};
    p.px[5] = std::nanf("");
    p.px[200] = INFINITY;
    p.px[201] = -INFINITY;
    FeatureSet f;
    f.resize(1);
    REQUIRE_THROWS_AS(computeFeatures(test::device(), p.px.data(), 1, 16, 8, f), InputError);
    REQUIRE_THROWS_WITH(computeFeatures(test::device(), p.px.data(), 1, 16, 8, f),
                        Catch::Contains("3 pixel(s) hold NaN or Inf"));
}

TEST_CASE("the work-group (GPU) path of the features kernel agrees with the twin, run after run",
          "[kernel][features][device]") {
    PP_REQUIRE_OPENCL();
    const uint64_t seed = test::freshSeed();
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    ::setenv("PROBEPLACE_FEATURES_KERNEL", "workgroup", 1);
    CHECK(featurePath(test::device().info()) == FeaturePath::WorkGroup);
    FeatureSettings s;
    double worstLight = 0, worstHist = 0, worstFft = 0;
    // Rows shorter than, equal to and longer than a work-group, and more bins than work-items; every
    // image but 1x1 has pixels of under 1e-3 of the mass, so that a pixel that float32 puts across a
    // bin edge from float64 stays within the tolerance.
    for (auto [w, h, lumBins] :
         {std::tuple{128, 64, 64}, {50, 40, 64}, {64, 32, 100}, {1, 1, 64}, {200, 16, 64}}) {
        s.lumBins = lumBins;
        const int n = 5;
        std::vector<Probe> probes;
        std::vector<float> batch;
        for (int k = 0; k < n; ++k) {
            probes.push_back(randomProbe(rng, w, h));
            batch.insert(batch.end(), probes.back().px.begin(), probes.back().px.end());
        }
        FeatureSet f, again;
        f.settings = again.settings = s;
        f.resize(n);
        again.resize(n);
        computeFeatures(test::device(), batch.data(), n, w, h, f);
        computeFeatures(test::device(), batch.data(), n, w, h, again);
        // No atomics: the same bits every run.
        CHECK(f.light == again.light);
        CHECK(f.lum == again.lum);
        CHECK(f.hue == again.hue);
        CHECK(f.fft == again.fft);
        for (int k = 0; k < n; ++k) {
            const FeatureTwin t = featuresTwin(probes[k].px.data(), w, h, s);
            for (int c = 0; c < 4; ++c)
                worstLight = std::max(worstLight, std::fabs(f.light[4 * k + c] - t.light[c]) / t.light[3]);
            for (int b = 0; b < s.lumBins; ++b)
                worstHist = std::max(worstHist, std::fabs(f.lumOf(k)[b] - t.lum[b]));
            for (int b = 0; b < s.hueBins; ++b)
                worstHist = std::max(worstHist, std::fabs(f.hueOf(k)[b] - t.hue[b]));
            for (int c = 0; c < s.fftCount(); ++c)
                worstFft = std::max(worstFft, std::fabs(f.fftOf(k)[c] - t.fft[c]));
        }
    }
    // NaN is still counted per pixel.
    Probe nan = randomProbe(rng, 70, 3);
    nan.at(1, 2, 69) = std::numeric_limits<float>::quiet_NaN();
    FeatureSet f;
    f.settings = s;
    f.resize(1);
    CHECK_THROWS_WITH(computeFeatures(test::device(), nan.px.data(), 1, 70, 3, f),
                      Catch::Contains("1 pixel(s)"));
    ::unsetenv("PROBEPLACE_FEATURES_KERNEL");
    WARN("work-group path worst errors: light/flux " << worstLight << ", histogram bin " << worstHist
                                                     << ", FFT |F| " << worstFft);
    // The tolerances of the per-item kernel's test above.
    CHECK(worstLight < 2e-5);
    CHECK(worstHist < 1e-3);
    CHECK(worstFft < 2e-5);
}
