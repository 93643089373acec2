// The box lookup of DESIGN.md §8 (evaluate/lookup.hpp): the float version
// against its float64 twin on fresh random inputs, the analytic cases (a probe
// read at its own position is its own map; a far box is the plain lookup), and
// the degenerate cases of issue 10, which must stay finite.
#include <cmath>
#include <numbers>
#include <random>

#include <catch2/catch.hpp>

#include "../fixture.hpp"
#include "evaluate/error.hpp"
#include "evaluate/lookup.hpp"
#include "evaluate/lookup_map.hpp"

using namespace pp;

namespace {

std::vector<float> randomMap(std::mt19937_64& rng) {
    std::uniform_real_distribution<float> u(0.0f, 4.0f);
    std::vector<float> m(EvalFloats);
    for (float& v : m)
        v = u(rng);
    return m;
}

double maxRelativeDifference(const float* a, const double* b) {
    double worst = 0;
    for (int k = 0; k < EvalFloats; ++k)
        worst = std::max(worst, std::abs(double(a[k]) - b[k]) / std::max(1.0, std::abs(b[k])));
    return worst;
}

} // namespace

TEST_CASE("box lookup: the float version agrees with its float64 twin", "[evaluate][lookup]") {
    const uint64_t seed = test::freshSeed();
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (int trial = 0; trial < 200; ++trial) {
        const std::vector<float> map = randomMap(rng);
        ProjectionBox b;
        b.min = {-u(rng) * 5, -u(rng) * 2, -u(rng) * 5};
        b.max = {u(rng) * 5 + 0.1f, u(rng) * 2 + 0.1f, u(rng) * 5 + 0.1f};
        auto inside = [&] { return b.min + glm::vec3(u(rng), u(rng), u(rng)) * (b.max - b.min); };
        const glm::vec3 P = inside(), x = inside();
        std::vector<float> fast(EvalFloats);
        std::vector<double> ref(EvalFloats);
        boxLookup(map.data(), P, b, x, fast.data());
        boxLookupReference(map.data(), P, b.min, b.max, x, ref.data());
        // The float version's atan2 is good to about 1e-5 rad; a map value moves by at most its
        // neighbour difference (≤ 4) times the pixel fraction that angle is (5e-5), plus rounding.
        CHECK(maxRelativeDifference(fast.data(), ref.data()) < 2e-3);
    }
}

TEST_CASE("box lookup: the fused error agrees with e of the float64 twin's map", "[evaluate][lookup]") {
    // boxLookupError sums e as the taps come; here e is taken in double from the twin's map.
    const uint64_t seed = test::freshSeed();
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (int trial = 0; trial < 100; ++trial) {
        const std::vector<float> map = randomMap(rng), own = randomMap(rng);
        ProjectionBox b;
        b.min = {-u(rng) * 5, -u(rng) * 2, -u(rng) * 5};
        b.max = {u(rng) * 5 + 0.1f, u(rng) * 2 + 0.1f, u(rng) * 5 + 0.1f};
        auto inside = [&] { return b.min + glm::vec3(u(rng), u(rng), u(rng)) * (b.max - b.min); };
        const glm::vec3 P = inside(), x = inside();
        std::vector<double> ref(EvalFloats);
        boxLookupReference(map.data(), P, b.min, b.max, x, ref.data());
        double dd = 0, na = 0, nb = 0;
        for (int k = 0; k < EvalFloats; ++k) {
            const int j = (k % EvalPixels) / EvalWidth;
            const double w = 2 * std::numbers::pi / EvalWidth *
                             (std::cos(std::numbers::pi * j / EvalHeight) -
                              std::cos(std::numbers::pi * (j + 1) / EvalHeight));
            dd += w * (own[k] - ref[k]) * (own[k] - ref[k]);
            na += w * double(own[k]) * own[k];
            nb += w * ref[k] * ref[k];
        }
        const double want = std::sqrt(dd) / (std::sqrt(na) + std::sqrt(nb));
        const double got = boxLookupError(own.data(), mapNorm(own.data()), LookupMap(map.data()), P, b, x);
        CHECK(got == Approx(want).epsilon(1e-3));
    }
}

TEST_CASE("box lookup: a prepared map reads the same bits as the planar one", "[evaluate][lookup]") {
    std::mt19937_64 rng(11);
    const std::vector<float> map = randomMap(rng);
    const ProjectionBox b{{0, 0, 0}, {8, 3, 12}};
    std::vector<float> planar(EvalFloats), prepared(EvalFloats);
    boxLookup(map.data(), {4, 1.5f, 6}, b, {1, 0.5f, 10}, planar.data());
    boxLookup(LookupMap(map.data()), {4, 1.5f, 6}, b, {1, 0.5f, 10}, prepared.data());
    CHECK(planar == prepared);
}

TEST_CASE("box lookup: in a painted box room a probe read through the box is the view from x",
          "[evaluate][lookup]") {
    // The room's walls carry a smooth radiance L(h) of the point h on them (no light transport:
    // what each position sees is L where its ray meets a wall). P's map samples L at its pixel
    // centres; read through the room's box from x it must give x's own view, up to the bilinear
    // reading of P's 11.25° pixels (largest near x's corners of the room). The plain lookup (P's map as it
    // is) must be far off.
    const glm::dvec3 lo(0, 0, 0), hi(8, 3, 12);
    auto radiance = [](const glm::dvec3& h) {
        return glm::dvec3(1.0 + 0.5 * std::sin(0.6 * h.x) + 0.3 * std::cos(0.4 * h.z), 1.0 + 0.25 * h.y,
                          1.5 + 0.4 * std::sin(0.3 * (h.x + h.z)));
    };
    auto view = [&](const glm::dvec3& from) {
        std::vector<float> m(EvalFloats);
        for (int j = 0; j < EvalHeight; ++j)
            for (int i = 0; i < EvalWidth; ++i) {
                const double th = std::numbers::pi * (j + 0.5) / EvalHeight;
                const double ph = 2 * std::numbers::pi * (i + 0.5) / EvalWidth;
                const glm::dvec3 w(std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph));
                double t = 1e300;
                for (int a = 0; a < 3; ++a)
                    t = std::min(t, ((w[a] > 0 ? hi[a] : lo[a]) - from[a]) / w[a]);
                const glm::dvec3 L = radiance(from + t * w);
                for (int c = 0; c < 3; ++c)
                    m[c * EvalPixels + j * EvalWidth + i] = float(L[c]);
            }
        return m;
    };
    const glm::vec3 P(4, 1.5f, 6);
    const std::vector<float> probe = view(P);
    const ProjectionBox box{glm::vec3(lo), glm::vec3(hi)};
    for (const glm::vec3 x :
         {glm::vec3(1, 0.5f, 1), glm::vec3(7, 2.5f, 11), glm::vec3(2, 1.5f, 9), glm::vec3(6, 1, 3)}) {
        INFO("x = " << x.x << ", " << x.y << ", " << x.z);
        const std::vector<float> own = view(x);
        std::vector<float> looked(EvalFloats);
        boxLookup(probe.data(), P, box, x, looked.data());
        const double box = mapError(own.data(), looked.data()), plain = mapError(own.data(), probe.data());
        INFO("box " << box << ", plain " << plain);
        // Measured in numpy for these four points: box 0.007–0.016, plain 7–10 times that.
        CHECK(box < 0.03);
        CHECK(plain > 5 * box);
    }
}

TEST_CASE("box lookup: a probe read at its own position is its own map", "[evaluate][lookup]") {
    std::mt19937_64 rng(7);
    const std::vector<float> map = randomMap(rng);
    const ProjectionBox b{{0, 0, 0}, {8, 3, 12}};
    std::vector<float> out(EvalFloats);
    boxLookup(map.data(), {4, 1.5f, 6}, b, {4, 1.5f, 6}, out.data());
    for (int k = 0; k < EvalFloats; ++k)
        REQUIRE(out[k] == Approx(map[k]).margin(1e-3));
}

TEST_CASE("box lookup: a box far away reads the map as the plain lookup does", "[evaluate][lookup]") {
    std::mt19937_64 rng(8);
    const std::vector<float> map = randomMap(rng);
    const ProjectionBox b{glm::vec3(-1e8f), glm::vec3(1e8f)};
    std::vector<double> ref(EvalFloats);
    boxLookupReference(map.data(), {0, 0, 0}, b.min, b.max, {0.5, 0.2, -0.3}, ref.data());
    for (int k = 0; k < EvalFloats; ++k)
        REQUIRE(ref[k] == Approx(map[k]).margin(1e-3));
}

TEST_CASE("box lookup: a constant map stays constant through any box", "[evaluate][lookup]") {
    std::vector<float> map(EvalFloats, 0.25f);
    std::vector<float> out(EvalFloats);
    boxLookup(map.data(), {1, 1, 1}, {{0, 0, 0}, {2, 3, 4}}, {0.2f, 2.9f, 3.5f}, out.data());
    for (float v : out)
        REQUIRE(v == Approx(0.25f).epsilon(1e-6));
}

TEST_CASE("box lookup: degenerate boxes and rays give finite values", "[evaluate][lookup]") {
    std::mt19937_64 rng(9);
    const std::vector<float> map = randomMap(rng);
    struct Case {
        const char* what;
        ProjectionBox box;
        glm::vec3 probe, x;
    };
    const Case cases[] = {
        {"zero-extent box", {{1, 1, 1}, {1, 1, 1}}, {1, 1, 1}, {1, 1, 1}},
        {"zero-extent box, probe elsewhere", {{1, 1, 1}, {1, 1, 1}}, {0, 0, 0}, {1, 1, 1}},
        {"flat box", {{0, 1, 0}, {4, 1, 4}}, {2, 1, 2}, {1, 1, 3}},
        {"probe outside its box", {{0, 0, 0}, {2, 2, 2}}, {5, 5, 5}, {1, 1, 1}},
        {"x on a face", {{0, 0, 0}, {2, 2, 2}}, {1, 1, 1}, {2, 1, 1}},
        {"x on a corner", {{0, 0, 0}, {2, 2, 2}}, {1, 1, 1}, {0, 0, 0}},
        {"x outside the box", {{0, 0, 0}, {2, 2, 2}}, {1, 1, 1}, {3, -1, 1}},
        {"x at the probe on a face", {{0, 0, 0}, {2, 2, 2}}, {2, 1, 1}, {2, 1, 1}},
        {"inverted box", {{2, 2, 2}, {0, 0, 0}}, {1, 1, 1}, {1, 1, 1}},
    };
    for (const Case& c : cases) {
        INFO(c.what);
        std::vector<float> fast(EvalFloats);
        std::vector<double> ref(EvalFloats);
        boxLookup(map.data(), c.probe, c.box, c.x, fast.data());
        boxLookupReference(map.data(), c.probe, c.box.min, c.box.max, c.x, ref.data());
        for (int k = 0; k < EvalFloats; ++k) {
            REQUIRE(std::isfinite(fast[k]));
            REQUIRE(std::isfinite(ref[k]));
        }
        CHECK(maxRelativeDifference(fast.data(), ref.data()) < 2e-3);
    }
}

TEST_CASE("lookup names", "[evaluate][lookup]") {
    CHECK(parseLookup("box") == LookupModel::Box);
    CHECK(parseLookup("plain") == LookupModel::Plain);
    CHECK_FALSE(parseLookup("cube"));
    CHECK(std::string(lookupName(LookupModel::Box)) == "box");
}

TEST_CASE("box order: the exact lookup from a fine map agrees with its float64 twin", "[evaluate][lookup]") {
    const uint64_t seed = test::freshSeed();
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (const auto [W, H] : {std::pair{64, 32}, std::pair{32, 16}, std::pair{48, 24}}) {
        for (int trial = 0; trial < 40; ++trial) {
            std::vector<float> fine(3 * W * H);
            for (float& v : fine)
                v = 4.0f * u(rng);
            ProjectionBox b;
            b.min = {-u(rng) * 5, -u(rng) * 2, -u(rng) * 5};
            b.max = {u(rng) * 5 + 0.1f, u(rng) * 2 + 0.1f, u(rng) * 5 + 0.1f};
            auto inside = [&] { return b.min + glm::vec3(u(rng), u(rng), u(rng)) * (b.max - b.min); };
            const glm::vec3 P = inside(), x = inside();
            for (const bool prefilter : {false, true}) {
                std::vector<float> fast(EvalFloats);
                std::vector<double> ref(EvalFloats);
                boxExactLookup(FineLookupMap(fine.data(), W, H), P, b, x, prefilter, fast.data());
                boxExactReference(fine.data(), W, H, P, b.min, b.max, x, prefilter, ref.data());
                INFO(W << "x" << H << " prefilter " << prefilter);
                CHECK(maxRelativeDifference(fast.data(), ref.data()) < 2e-3);
            }
        }
    }
}

TEST_CASE("box order: a probe read at its own position is its own map, prefiltered", "[evaluate][lookup]") {
    // x = P: every corrected direction is the direction itself, so the exact order gives P's
    // map reduced and prefiltered, whatever the box; and through prepareLookup e to that map is 0.
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<float> u(0.0f, 3.0f);
    const int W = 64, H = 32;
    std::vector<float> fine(3 * W * H);
    for (float& v : fine)
        v = u(rng);
    EvalMaps maps;
    maps.keepFine = true, maps.fineWidth = W, maps.fineHeight = H;
    maps.resize(1);
    maps.add(fine.data(), 1, W, H, 0);
    const ProjectionBox b{{-2, -1, -3}, {4, 2, 5}};
    const glm::vec3 P(0.5f, 0.2f, -0.4f);
    const ProbeLookup probe = prepareLookup(maps, 0, LookupModel::Box, false);
    REQUIRE_FALSE(probe.fine.empty());
    CHECK(boxLookupError(maps.filteredOf(0), maps.filteredNorm[0], probe, P, b, P) < 1e-4);
    // Degenerate boxes and points stay finite: a flat box, x outside it, P on a face.
    for (const ProjectionBox& d :
         {ProjectionBox{{0, 0, 0}, {0, 0, 0}}, ProjectionBox{{0, 0, 0}, {1, 0, 1}}}) {
        const double e =
            boxLookupError(maps.filteredOf(0), maps.filteredNorm[0], probe, {0, 0, 0}, d, {3, 3, 3});
        CHECK(std::isfinite(e));
        CHECK(e >= 0.0);
        CHECK(e <= 1.0);
    }
}

TEST_CASE("lookup names: box, box-fixed, plain", "[evaluate][lookup]") {
    for (LookupModel m : {LookupModel::Box, LookupModel::BoxFixed, LookupModel::Plain})
        CHECK(parseLookup(lookupName(m)) == m);
    CHECK(std::string(lookupName(LookupModel::BoxFixed)) == "box-fixed");
}
