// The box lookup of DESIGN.md §8 (evaluate/lookup.hpp): the float version
// against its float64 twin on fresh random inputs, the analytic cases (a probe
// read at its own position is its own map; a far box is the plain lookup), and
// the degenerate cases of issue 10, which must stay finite.
#include <cmath>
#include <random>

#include <catch2/catch.hpp>

#include "../fixture.hpp"
#include "evaluate/lookup.hpp"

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
