// The baselines of docs/design.md#error on synthetic evaluation maps: a row of 60
// points whose maps are constant on plateaus, so the right answers are known.
#include <algorithm>
#include <set>

#include <catch2/catch.hpp>

#include "core/errors.hpp"
#include "evaluate/baselines.hpp"
#include "evaluate/box_fit.hpp"
#include "evaluate/evaluate.hpp"

namespace {

constexpr size_t RowPoints = 60;
constexpr float Spacing = 0.5f;

std::vector<glm::vec3> row() {
    std::vector<glm::vec3> p(RowPoints);
    for (size_t i = 0; i < RowPoints; ++i)
        p[i] = {1.0f + Spacing * float(i), 1.5f, 2.0f};
    return p;
}

// Plateau r of `regions` equal plateaus: bright in one band of rows, dim elsewhere; a slight
// gradient along the row keeps the maps of one plateau from being identical.
pp::EvalMaps plateaus(int regions) {
    pp::EvalMaps maps;
    maps.resize(RowPoints);
    for (size_t i = 0; i < RowPoints; ++i) {
        const int r = int(i * regions / RowPoints);
        const float gain = 1.0f + 0.002f * float(i);
        for (int c = 0; c < 3; ++c)
            for (int px = 0; px < pp::EvalPixels; ++px) {
                const int band = (px / pp::EvalWidth) * regions / pp::EvalHeight;
                const float v = gain * (band == r ? 1.0f : 0.1f);
                maps.raw[i * pp::EvalFloats + c * pp::EvalPixels + px] = v;
                maps.filtered[i * pp::EvalFloats + c * pp::EvalPixels + px] = v;
            }
    }
    maps.refreshNorms();
    return maps;
}

std::vector<uint32_t> keys() {
    std::vector<uint32_t> k(RowPoints);
    for (size_t i = 0; i < RowPoints; ++i)
        k[i] = uint32_t(1000 + i);
    return k;
}

// The mean error on the row of probes at the picked points: plain, or under the box lookup with
// a fitter.
double meanError(const std::vector<uint32_t>& pick, const pp::EvalMaps& maps,
                 const pp::BoxFitter* fitter = nullptr) {
    const auto points = row();
    std::vector<glm::vec3> probes;
    pp::EvalMaps probeMaps;
    probeMaps.resize(pick.size());
    for (size_t k = 0; k < pick.size(); ++k) {
        probes.push_back(points[pick[k]]);
        probeMaps.copyFrom(k, maps, pick[k]);
    }
    return pp::evaluatePlacement(points, maps, probes, probeMaps, nullptr, 0, pp::RawErrors::No, fitter)
        .stats.mean;
}

void requireDistinctInRange(const std::vector<uint32_t>& pick, size_t n) {
    REQUIRE(pick.size() == n);
    CHECK(std::set<uint32_t>(pick.begin(), pick.end()).size() == n);
    for (uint32_t p : pick)
        CHECK(p < RowPoints);
}

} // namespace

TEST_CASE("uniform baseline: exactly N distinct points spread over the row", "[evaluate]") {
    const auto points = row();
    for (size_t n : {1, 2, 3, 4, 5, 7, 10, 13, 25, 59}) {
        INFO("N = " << n);
        const auto pick = pp::uniformBaseline(points, Spacing, n);
        requireDistinctInRange(pick, n);
        REQUIRE(std::is_sorted(pick.begin(), pick.end()));
        // No gap (the ends of the row included) wider than twice the even share.
        const double share = double(RowPoints) / double(n);
        CHECK(pick.front() <= 2 * share);
        CHECK(RowPoints - 1 - pick.back() <= 2 * share);
        for (size_t k = 1; k < pick.size(); ++k)
            CHECK(pick[k] - pick[k - 1] <= 2 * share);
    }
    CHECK(pp::uniformBaseline(points, Spacing, 4) == std::vector<uint32_t>{7, 22, 37, 52});
    CHECK(pp::uniformBaseline(points, Spacing, 100).size() == RowPoints);
    CHECK(pp::uniformBaseline(points, Spacing, 0).empty());
}

TEST_CASE("uniform baseline: a 2x2 sub-grid of an 8x8 layer", "[evaluate]") {
    std::vector<glm::vec3> points;
    for (int z = 0; z < 8; ++z)
        for (int x = 0; x < 8; ++x)
            points.push_back({0.25f * x, 0.0f, 0.25f * z});
    const auto pick = pp::uniformBaseline(points, 0.25f, 4);
    std::vector<uint32_t> expect{1 * 8 + 1, 1 * 8 + 5, 5 * 8 + 1, 5 * 8 + 5};
    CHECK(pick == expect);
}

TEST_CASE("k-means baseline: deterministic, N distinct valid points", "[evaluate]") {
    const auto points = row();
    for (size_t n : {1, 2, 3, 6, 20}) {
        INFO("N = " << n);
        const auto a = pp::kmeansBaseline(points, n);
        requireDistinctInRange(a, n);
        CHECK(a == pp::kmeansBaseline(points, n));
    }
    // Two clusters of a row: one centre in each half.
    auto two = pp::kmeansBaseline(points, 2);
    std::sort(two.begin(), two.end());
    CHECK(two[0] < RowPoints / 2);
    CHECK(two[1] >= RowPoints / 2);
}

TEST_CASE("greedy baseline: one probe per region, and the best second probe for its first", "[evaluate]") {
    const auto points = row();
    const auto maps = plateaus(2);
    const auto pick = pp::greedyBaseline(points, maps, 2, keys());
    requireDistinctInRange(pick, 2);
    CHECK(std::min(pick[0], pick[1]) < RowPoints / 2);
    CHECK(std::max(pick[0], pick[1]) >= RowPoints / 2);
    // With 64 candidates per step every one of the 60 points is tried: no other second probe
    // does better with the same first. (Greedy need not beat an ideal uniform pair: its first
    // probe is the medoid of all points, and it keeps it.)
    const double err = meanError(pick, maps);
    for (uint32_t c = 0; c < RowPoints; ++c)
        if (c != pick[0]) CHECK(err <= meanError({pick[0], c}, maps) + 1e-12);
}

TEST_CASE("greedy baseline: the error never rises as N grows, and runs nest", "[evaluate]") {
    const auto points = row();
    const auto maps = plateaus(3);
    for (size_t candidates : {size_t(64), size_t(8)}) {
        INFO("candidates per step " << candidates);
        double last = 2.0;
        std::vector<uint32_t> previous;
        for (size_t n = 1; n <= 4; ++n) {
            const auto pick = pp::greedyBaseline(points, maps, n, keys(), candidates);
            requireDistinctInRange(pick, n);
            CHECK(std::equal(previous.begin(), previous.end(), pick.begin()));
            CHECK(pick == pp::greedyBaseline(points, maps, n, keys(), candidates));
            const double e = meanError(pick, maps);
            CHECK(e <= last + 1e-12);
            last = e;
            previous = pick;
        }
    }
    // With all candidates, three probes cover the three plateaus.
    auto three = pp::greedyBaseline(points, maps, 3, keys());
    std::sort(three.begin(), three.end());
    CHECK(three[0] < 20);
    CHECK(three[1] >= 20);
    CHECK(three[1] < 40);
    CHECK(three[2] >= 40);
}

TEST_CASE("greedy baseline with boxes: the box medoid first, runs nest, better under the box error",
          "[evaluate][boxfit]") {
    const auto points = row();
    const auto maps = plateaus(3);
    // No geometry: every box is the row's bounds widened by 2 m, close enough that the box lookup
    // reads other directions than the plain one.
    const pp::BoxFitter fitter(points, nullptr, 0, 2.0f);
    std::vector<uint32_t> all(RowPoints);
    for (uint32_t i = 0; i < RowPoints; ++i)
        all[i] = i;
    const auto four = pp::greedyBaseline(points, maps, 4, keys(), 64, 1, 0, &fitter);
    requireDistinctInRange(four, 4);
    CHECK(four[0] == pp::boxMedoid(maps, all, keys(), points, fitter.fit(all, points[0]), fitter.lookup));
    for (size_t n = 1; n < 4; ++n) {
        const auto pick = pp::greedyBaseline(points, maps, n, keys(), 64, 1, 0, &fitter);
        CHECK(std::equal(pick.begin(), pick.end(), four.begin()));
    }
    // Searching with the box error serves the row better under it than searching with the plain
    // one, at every count.
    auto boxMean = [&](const std::vector<uint32_t>& pick) { return meanError(pick, maps, &fitter); };
    for (size_t n = 2; n <= 4; ++n) {
        const auto box = pp::greedyBaseline(points, maps, n, keys(), 64, 1, 0, &fitter);
        const auto plain = pp::greedyBaseline(points, maps, n, keys());
        INFO(n << " probes: box search " << boxMean(box) << ", plain search " << boxMean(plain));
        CHECK(boxMean(box) <= boxMean(plain) + 1e-12);
    }
    // By name, with the fitter: the same search.
    CHECK(pp::runBaseline("greedy", points, Spacing, maps, keys(), 4, &fitter) == four);
}

TEST_CASE("baselines by name", "[evaluate]") {
    const auto points = row();
    const auto maps = plateaus(2);
    CHECK(pp::baselineNames() == std::vector<std::string>{"uniform", "kmeans", "greedy"});
    for (const auto& name : pp::baselineNames())
        CHECK(pp::runBaseline(name, points, Spacing, maps, keys(), 3).size() == 3);
    CHECK_THROWS_AS(pp::runBaseline("nope", points, Spacing, maps, keys(), 3), pp::InputError);
    CHECK_THROWS_WITH(pp::runBaseline("nope", points, Spacing, maps, keys(), 3),
                      Catch::Contains("--baseline"));
}
