// The error of docs/design.md#error: reduction, prefilter, and e's analytic values.
#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include "../fixture.hpp"
#include "evaluate/error.hpp"

using namespace pp;

namespace {

std::vector<float> randomMap(std::mt19937_64& rng) {
    std::uniform_real_distribution<float> u(0, 1);
    std::vector<float> m(EvalFloats);
    for (float& v : m)
        v = u(rng) * u(rng) * 4;
    return m;
}

} // namespace

TEST_CASE("e is 0 for equal maps, 1/3 against twice the map, 1 against black, and symmetric", "[evaluate]") {
    std::mt19937_64 rng(test::freshSeed());
    INFO("seed " << test::freshSeed());
    const std::vector<float> a = randomMap(rng), b = randomMap(rng);
    std::vector<float> twice = a, black(EvalFloats, 0.0f);
    for (float& v : twice)
        v *= 2;
    CHECK(mapError(a.data(), a.data()) == 0.0);
    CHECK(mapError(a.data(), twice.data()) == Approx(1.0 / 3.0).epsilon(1e-6));
    CHECK(mapError(a.data(), black.data()) == Approx(1.0));
    CHECK(mapError(black.data(), black.data()) == 0.0);
    CHECK(mapError(a.data(), b.data()) == Approx(mapError(b.data(), a.data())));
    // Exposure does not change it.
    std::vector<float> a8 = a, b8 = b;
    for (float& v : a8)
        v *= 8;
    for (float& v : b8)
        v *= 8;
    CHECK(mapError(a8.data(), b8.data()) == Approx(mapError(a.data(), b.data())).epsilon(1e-6));
}

TEST_CASE("the stored-norm error equals the direct one, raw and prefiltered", "[evaluate]") {
    std::mt19937_64 rng(test::freshSeed());
    const int w = 64, h = 32;
    std::vector<float> images(2 * 3 * w * h);
    std::uniform_real_distribution<float> u(0, 2);
    for (float& v : images)
        v = u(rng);
    EvalMaps m;
    m.resize(2);
    m.add(images.data(), 2, w, h, 0);
    CHECK(mapError(m, 0, m, 1) == Approx(mapError(m.filteredOf(0), m.filteredOf(1))).epsilon(1e-9));
    CHECK(mapError(m, 0, m, 1, true) == Approx(mapError(m.rawOf(0), m.rawOf(1))).epsilon(1e-9));
    EvalMaps copy;
    copy.resize(1);
    copy.copyFrom(0, m, 1);
    CHECK(mapError(m, 1, copy, 0) == 0.0);
}

TEST_CASE("the error with a known norm is the direct error to the bit", "[evaluate]") {
    // mapError(a, ‖a‖, b) sums Σ ΔΩ (a − b)² and ‖b‖² in one pass; each sum must keep the
    // arithmetic of the two-pass form, so the box lookup's errors equal the plain ones' bits.
    const uint64_t seed = test::freshSeed();
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    for (int trial = 0; trial < 20; ++trial) {
        const std::vector<float> a = randomMap(rng), b = randomMap(rng);
        CHECK(mapError(a.data(), mapNorm(a.data()), b.data()) == mapError(a.data(), b.data()));
    }
}

TEST_CASE("a constant probe reduces and prefilters to the same constant", "[evaluate]") {
    for (auto [w, h] : {std::pair{128, 64}, {64, 32}, {40, 20}, {8, 4}}) {
        std::vector<float> img(size_t(3) * w * h);
        for (int c = 0; c < 3; ++c)
            std::fill_n(img.begin() + size_t(c) * w * h, size_t(w) * h, 0.5f + c);
        std::vector<float> reduced(EvalFloats), filtered(EvalFloats);
        reduceProbe(img.data(), w, h, reduced.data());
        prefilterMap(reduced.data(), filtered.data());
        for (int c = 0; c < 3; ++c)
            for (int p = 0; p < EvalPixels; ++p) {
                CHECK(reduced[c * EvalPixels + p] == Approx(0.5 + c).epsilon(1e-6));
                CHECK(filtered[c * EvalPixels + p] == Approx(0.5 + c).epsilon(1e-5));
            }
    }
}

TEST_CASE("the cos^8 lobe spreads a bright pixel around its direction only", "[evaluate]") {
    std::vector<float> m(EvalFloats, 0.0f), f(EvalFloats);
    const int j = 8, i = 5;
    for (int c = 0; c < 3; ++c)
        m[c * EvalPixels + j * EvalWidth + i] = 100.0f;
    prefilterMap(m.data(), f.data());
    const float peak = f[j * EvalWidth + i];
    CHECK(peak > 0);
    for (int p = 0; p < EvalPixels; ++p)
        CHECK(f[p] <= peak);
    // The opposite direction (row 15 - j, column i + 16) receives nothing.
    CHECK(f[(EvalHeight - 1 - j) * EvalWidth + (i + EvalWidth / 2) % EvalWidth] == 0.0f);
}

TEST_CASE("the medoid of a set is its most typical member and ignores the numbering", "[evaluate]") {
    // Ten maps: nine alike (scaled by 1 + k/100) and one far off; the medoid is one of the nine.
    std::mt19937_64 rng(test::freshSeed());
    const std::vector<float> base = randomMap(rng), odd = randomMap(rng);
    EvalMaps m;
    m.resize(10);
    std::vector<float> images;
    for (int k = 0; k < 10; ++k) {
        for (int p = 0; p < EvalFloats; ++p)
            m.filtered[k * EvalFloats + p] = k == 3 ? odd[p] : base[p] * (1 + k / 100.0f);
        m.filteredNorm[k] = mapNorm(m.filteredOf(k));
    }
    std::vector<uint32_t> members{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, key{9, 8, 7, 6, 5, 4, 3, 2, 1, 0};
    const uint32_t a = medoid(m, members, key);
    CHECK(a != 3);
    std::vector<uint32_t> shuffled{7, 3, 9, 0, 5, 1, 8, 2, 6, 4};
    CHECK(medoid(m, shuffled, key) == a);
}

namespace {

// e in float64, straight from docs/design.md#error: ΔΩ-weighted norms over RGB of the 32×16 maps.
double referenceError(const float* a, const float* b) {
    double dd = 0, na = 0, nb = 0;
    for (int c = 0; c < 3; ++c)
        for (int j = 0; j < EvalHeight; ++j) {
            const double t0 = M_PI * j / EvalHeight, t1 = M_PI * (j + 1) / EvalHeight;
            const double w = 2 * M_PI / EvalWidth * (std::cos(t0) - std::cos(t1));
            for (int i = 0; i < EvalWidth; ++i) {
                const double x = a[c * EvalPixels + j * EvalWidth + i],
                             y = b[c * EvalPixels + j * EvalWidth + i];
                dd += w * (x - y) * (x - y);
                na += w * x * x;
                nb += w * y * y;
            }
        }
    return na + nb > 0 ? std::sqrt(dd) / (std::sqrt(na) + std::sqrt(nb)) : 0.0;
}

} // namespace

TEST_CASE("e and the tiled medoid agree with a float64 reference", "[evaluate]") {
    std::mt19937_64 rng(test::freshSeed());
    INFO("seed " << test::freshSeed());
    // Sets of sizes that leave 1, 2 and 3 candidates over the blocks of four, all below the
    // 48-candidate sample, so the medoid must be the exact argmin of the summed errors.
    for (size_t n : {5u, 13u, 31u, 45u}) {
        EvalMaps m;
        m.resize(n);
        const std::vector<float> base = randomMap(rng);
        for (size_t k = 0; k < n; ++k) {
            const std::vector<float> noise = randomMap(rng);
            for (int p = 0; p < EvalFloats; ++p)
                m.filtered[k * EvalFloats + p] = base[p] + 0.3f * noise[p];
        }
        m.refreshNorms();
        std::vector<uint32_t> members(n), key(n);
        for (size_t k = 0; k < n; ++k)
            members[k] = uint32_t(k), key[k] = uint32_t(k);
        std::vector<double> cost(n, 0.0);
        for (size_t a = 0; a < n; ++a)
            for (size_t b = 0; b < n; ++b) {
                const double ref = referenceError(m.filteredOf(a), m.filteredOf(b));
                CHECK(mapError(m, a, m, b) == Approx(ref).epsilon(1e-5).margin(1e-7));
                cost[a] += ref;
            }
        const uint32_t med = medoid(m, members, key);
        const double best = *std::min_element(cost.begin(), cost.end());
        INFO("n " << n << " medoid " << med);
        CHECK(cost[med] <= best * (1 + 1e-6));
    }
}

TEST_CASE("reduction and prefilter agree with float64 references of docs/design.md#error", "[evaluate]") {
    std::mt19937_64 rng(test::freshSeed());
    INFO("seed " << test::freshSeed());
    std::uniform_real_distribution<double> u(0, 3);
    auto solidAngle = [](int j, int w, int h) {
        return 2 * M_PI / w * (std::cos(M_PI * j / h) - std::cos(M_PI * (j + 1) / h));
    };
    auto dir = [](int j, int i, int w, int h) {
        const double th = M_PI * (j + 0.5) / h, ph = 2 * M_PI * (i + 0.5) / w;
        return std::array<double, 3>{std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph)};
    };
    // Widths that take each path of the reduction: pairs (64), multiples of 32 (96), any (50).
    for (auto [w, h] : {std::pair{64, 32}, {96, 48}, {50, 24}}) {
        std::vector<float> img(size_t(3) * w * h);
        for (float& v : img)
            v = float(u(rng) * u(rng));
        // The ΔΩ-weighted box filter: each source pixel into the target its centre falls in.
        std::vector<double> sum(EvalFloats, 0.0), weight(EvalPixels, 0.0);
        for (int j = 0; j < h; ++j)
            for (int i = 0; i < w; ++i) {
                const int o = std::min(EvalHeight - 1, int((j + 0.5) * EvalHeight / h)) * EvalWidth +
                              std::min(EvalWidth - 1, int((i + 0.5) * EvalWidth / w));
                weight[o] += solidAngle(j, w, h);
                for (int c = 0; c < 3; ++c)
                    sum[c * EvalPixels + o] += solidAngle(j, w, h) * img[size_t(c) * w * h + j * w + i];
            }
        std::vector<float> reduced(EvalFloats), filtered(EvalFloats);
        reduceProbe(img.data(), w, h, reduced.data());
        for (int k = 0; k < EvalFloats; ++k)
            CHECK(reduced[k] == Approx(sum[k] / weight[k % EvalPixels]).epsilon(1e-6));
        // The lobe: weights cos^8 ΔΩ over the half space, cut below 1e-4 of the peak, normalised.
        prefilterMap(reduced.data(), filtered.data());
        for (int o = 0; o < EvalPixels; o += 7) {
            const auto d = dir(o / EvalWidth, o % EvalWidth, EvalWidth, EvalHeight);
            double total = 0, acc[3] = {0, 0, 0};
            for (int p = 0; p < EvalPixels; ++p) {
                const auto e = dir(p / EvalWidth, p % EvalWidth, EvalWidth, EvalHeight);
                const double c = d[0] * e[0] + d[1] * e[1] + d[2] * e[2];
                if (c <= 0 || std::pow(c, 8.0) < 1e-4) continue;
                const double wgt = std::pow(c, 8.0) * solidAngle(p / EvalWidth, EvalWidth, EvalHeight);
                total += wgt;
                for (int ch = 0; ch < 3; ++ch)
                    acc[ch] += wgt * reduced[ch * EvalPixels + p];
            }
            for (int ch = 0; ch < 3; ++ch)
                CHECK(filtered[ch * EvalPixels + o] == Approx(acc[ch] / total).epsilon(1e-5));
        }
    }
}
