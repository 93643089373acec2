// Every kernel on small inputs, meant to run under Oclgrind (tests/oclgrind/run.sh runs each case
// with its memory, race, uninitialised-value and API checks, and fails on any report). Hidden
// ([.]): the ordinary suite runs the same kernels at full size in their own tests; here the inputs
// are a few hundred pixels, particles or pairs, so that the simulator finishes all of them in
// well under two minutes. Each case also checks the values against the float64 twins, as the
// full-size tests do, so that a simulator that computes wrong values fails too.
//
// Each case opens its own device and lets it go before it returns, rather than the suite's
// device that lives until exit (tests/fixture.hpp): Oclgrind 21.10 keeps its API-call records in
// thread-local storage that the C library frees before static objects are destroyed, so an
// OpenCL release from a static destructor writes to freed memory and the process aborts
// ("corrupted double-linked list") after every case has passed. Valgrind shows it:
// clReleaseCommandQueue writing into a std::stack freed by __call_tls_dtors.
#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>

#include "../fixture.hpp"
#include "core/errors.hpp"
#include "features/features.hpp"
#include "match/distances.hpp"
#include "trace/advect.hpp"

using namespace pp;

namespace {

std::vector<float> randomProbes(std::mt19937_64& rng, int n, int w, int h) {
    std::vector<float> px(size_t(n) * 3 * w * h);
    std::uniform_real_distribution<float> u(0.0f, 1.0f), stops(-12.0f, 12.0f);
    for (int k = 0; k < n; ++k) {
        const float exposure = std::exp2(stops(rng));
        for (size_t q = 0; q < size_t(w) * h; ++q) {
            const float y = exposure * std::exp2(4.0f * u(rng) - 2.0f);
            for (int c = 0; c < 3; ++c)
                px[(size_t(k) * 3 + c) * w * h + q] = y * u(rng) * (u(rng) < 0.05f ? 0.0f : 1.0f);
        }
    }
    return px;
}

// Both paths of the features kernel against the twin: rows that are not a multiple of the
// vector width (the per-item kernel's tail) and rows longer than a work-group, then NaN counting.
// The device under test (Oclgrind's, under tests/oclgrind/run.sh), for this case only.
DevicePtr openDevice() {
    DevicePtr dev = Device::open(test::deviceSelector());
    REQUIRE_FALSE(dev->isReference());
    return dev;
}

void featuresAgainstTwin(const char* path) {
    const DevicePtr dev = openDevice();
    ::setenv("PROBEPLACE_FEATURES_KERNEL", path, 1);
    const uint64_t seed = test::freshSeed();
    INFO("seed " << seed << ", path " << path);
    std::mt19937_64 rng(seed);
    const FeatureSettings s;
    for (auto [w, h] : {std::pair{13, 5}, {70, 3}, {16, 8}}) {
        const int n = 2;
        const std::vector<float> px = randomProbes(rng, n, w, h);
        FeatureSet f;
        f.settings = s;
        f.resize(n);
        computeFeatures(*dev, px.data(), n, w, h, f);
        // The tolerance of the full-size test: 1e-3 plus one pixel of the largest size.
        const double pixel = (2 * M_PI / w) * 2 * std::sin(M_PI / h / 2) / (4 * M_PI);
        for (int k = 0; k < n; ++k) {
            const FeatureTwin t = featuresTwin(px.data() + size_t(k) * 3 * w * h, w, h, s);
            for (int c = 0; c < 4; ++c)
                CHECK(std::fabs(f.light[4 * k + c] - t.light[c]) / t.light[3] < 2e-5);
            for (int b = 0; b < s.lumBins; ++b)
                CHECK(std::fabs(f.lumOf(k)[b] - t.lum[b]) < 1e-3 + pixel);
            for (int b = 0; b < s.hueBins; ++b)
                CHECK(std::fabs(f.hueOf(k)[b] - t.hue[b]) < 1e-3 + pixel);
            for (int c = 0; c < s.fftCount(); ++c)
                CHECK(std::fabs(f.fftOf(k)[c] - t.fft[c]) < 2e-5);
        }
    }
    std::vector<float> bad = randomProbes(rng, 1, 13, 5);
    bad[7] = std::numeric_limits<float>::quiet_NaN();
    bad[13 * 5 + 64] = INFINITY; // the last pixel's green
    FeatureSet f;
    f.resize(1);
    CHECK_THROWS_WITH(computeFeatures(*dev, bad.data(), 1, 13, 5, f), Catch::Contains("2 pixel(s)"));
    ::unsetenv("PROBEPLACE_FEATURES_KERNEL");
}

} // namespace

TEST_CASE("oclgrind: features per-item path", "[.][oclgrind]") {
    featuresAgainstTwin("item");
}

TEST_CASE("oclgrind: features work-group path", "[.][oclgrind]") {
    featuresAgainstTwin("workgroup");
}

TEST_CASE("oclgrind: advection", "[.][oclgrind]") {
    const DevicePtr dev = openDevice();
    // Two sinks in a 6x3x5 grid with a wall that has a door: particles stagnate, get blocked
    // and cross the door, in both kernels of advect.cl (field_prepare, advect).
    FieldGrid g;
    g.nx = 6, g.ny = 3, g.nz = 5;
    g.valid.assign(g.size(), 1);
    std::vector<float> light(4 * g.size());
    for (size_t k = 0; k < g.size(); ++k) {
        const int x = int(k % g.nx), y = int((k / g.nx) % g.ny), z = int(k / (g.nx * g.ny));
        if (x == 3 && !(z == 2 && y == 0)) g.valid[k] = 0;
        const double sx = z < 3 ? 0.5 : 5.0, sz = z < 3 ? 1.0 : 4.0;
        const double d[3] = {sx - x, 1.0 - y, sz - z};
        for (int c = 0; c < 3; ++c)
            light[4 * k + c] = float(d[c]);
        light[4 * k + 3] = float(4 * std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) + 1);
    }
    std::vector<uint32_t> starts;
    for (size_t k = 0; k < g.size(); ++k)
        if (g.valid[k]) starts.push_back(uint32_t(k));
    const AdvectResult got = advect(*dev, g, light, starts);
    const AdvectResult ref = advect(*Device::open("reference"), g, light, starts);
    size_t same = 0;
    for (size_t k = 0; k < starts.size(); ++k)
        same += got.endCell[k] == ref.endCell[k];
    INFO(same << " of " << starts.size() << " particles end where the float64 twin's do");
    CHECK(same == starts.size());
    CHECK(got.counts[size_t(Termination::Unterminated)] == 0);
}

TEST_CASE("oclgrind: the three distances", "[.][oclgrind]") {
    const DevicePtr dev = openDevice();
    std::mt19937_64 rng(test::freshSeed());
    std::uniform_real_distribution<float> u(0, 1);
    const size_t n = 6;
    FeatureSet f;
    f.resize(n);
    auto fill = [&](float* h, int bins) {
        double s = 0;
        for (int b = 0; b < bins; ++b)
            s += h[b] = u(rng) < 0.4f ? u(rng) : 0.0f;
        for (int b = 0; b < bins; ++b)
            h[b] = s > 0 ? float(h[b] / s) : b == 0;
    };
    for (size_t k = 0; k < n; ++k) {
        fill(f.lum.data() + k * f.settings.lumBins, f.settings.lumBins);
        fill(f.hue.data() + k * f.settings.hueBins, f.settings.hueBins);
        for (int c = 0; c < f.settings.fftCount(); ++c)
            f.fft[k * f.settings.fftCount() + c] = c == 0 ? 1 : 0.3f * u(rng);
    }
    std::vector<IndexPair> pairs;
    for (uint32_t a = 0; a < n; ++a)
        for (uint32_t b = 0; b < n; ++b)
            pairs.push_back({a, b});
    MatchSettings ms;
    DistanceEngine e(dev, f, ms);
    const PairDistances d = e.compute(pairs, true);
    const auto w = fftWeights(f.settings.fftOrder, ms.fftWeightBase);
    for (size_t k = 0; k < pairs.size(); ++k) {
        const auto [a, b] = pairs[k];
        CHECK(std::fabs(d.lum[k] - emdLinearTwin(f.lumOf(a), f.lumOf(b), f.settings.lumBins,
                                                 f.settings.lumBinWidth())) < 1e-4);
        CHECK(std::fabs(d.hue[k] - emdCircularTwin(f.hueOf(a), f.hueOf(b), f.settings.hueBins,
                                                   f.settings.hueBinWidth())) < 2e-3);
        CHECK(std::fabs(d.fft[k] - fftDistanceTwin(f.fftOf(a), f.fftOf(b), w)) < 1e-6);
    }
}
