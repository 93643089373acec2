// Decimation (host/evaluate/decimate.hpp) on synthetic maps: a row of points in
// two plateaus, so that which probe a removal hurts is known.
#include <catch2/catch.hpp>

#include "evaluate/decimate.hpp"

namespace {

// Point i of a row of n at x = i: plateau 0 (bright in the upper half of the map) for x < n/2,
// plateau 1 (bright in the lower half) beyond; a slight gradient keeps the maps apart.
pp::EvalMaps rowMaps(const std::vector<float>& xs, size_t n) {
    pp::EvalMaps maps;
    maps.resize(xs.size());
    for (size_t i = 0; i < xs.size(); ++i) {
        const int plateau = xs[i] < 0.5f * float(n) ? 0 : 1;
        const float gain = 1.0f + 0.01f * xs[i];
        for (int c = 0; c < 3; ++c)
            for (int px = 0; px < pp::EvalPixels; ++px) {
                const int half = (px / pp::EvalWidth) * 2 / pp::EvalHeight;
                const float v = gain * (half == plateau ? 1.0f : 0.05f);
                maps.raw[i * pp::EvalFloats + c * pp::EvalPixels + px] = v;
                maps.filtered[i * pp::EvalFloats + c * pp::EvalPixels + px] = v;
            }
    }
    maps.refreshNorms();
    return maps;
}

struct Row {
    std::vector<glm::vec3> points;
    std::vector<float> xs;
    std::vector<uint32_t> key;
    pp::EvalMaps maps;
};

// The row with point i standing for volume[i] points: once with weights, or expanded into that
// many copies of weight 1 (the full grid the weights stand for).
Row makeRow(const std::vector<float>& volume, bool expand) {
    Row r;
    for (size_t i = 0; i < volume.size(); ++i) {
        const int copies = expand ? int(volume[i]) : 1;
        for (int c = 0; c < copies; ++c) {
            r.points.push_back({float(i), 1.0f, 1.0f});
            r.xs.push_back(float(i));
            r.key.push_back(uint32_t(100 * i + c));
        }
    }
    r.maps = rowMaps(r.xs, volume.size());
    if (!expand) r.maps.weight = volume;
    return r;
}

pp::DecimateResult decimateRow(const Row& r, const std::vector<uint32_t>& probeAt, double mergeError) {
    std::vector<glm::vec3> probes;
    pp::EvalMaps probeMaps;
    probeMaps.resize(probeAt.size());
    for (size_t k = 0; k < probeAt.size(); ++k) {
        // The probe at the first copy of row point probeAt[k].
        size_t p = 0;
        while (r.xs[p] != float(probeAt[k]))
            ++p;
        probes.push_back(r.points[p]);
        probeMaps.copyFrom(k, r.maps, p);
    }
    pp::DecimateSettings s;
    s.mergeError = mergeError;
    return pp::decimate(r.points, r.maps, probes, probeMaps, probes.size(), nullptr, nullptr, r.key, s);
}

} // namespace

TEST_CASE("decimation weighs each point by the volume it stands for", "[evaluate][decimate]") {
    // Plateau 0 is four points standing for 8 each (an adaptive grid's coarse corners), plateau 1
    // eight fine points: the same 32 fine points as the expanded row's.
    const std::vector<float> volume = {8, 8, 8, 8, 1, 1, 1, 1, 1, 1, 1, 1};
    const Row weighted = makeRow(volume, false), expanded = makeRow(volume, true);
    const std::vector<uint32_t> probes = {1, 3, 5, 7, 10};
    // Every removal until one probe is left, in the same order and with the same rises as on the
    // full set of points.
    const pp::DecimateResult a = decimateRow(weighted, probes, 1.0), b = decimateRow(expanded, probes, 1.0);
    REQUIRE(a.removed.size() == probes.size() - 1);
    CHECK(a.removed == b.removed);
    REQUIRE(a.rise.size() == b.rise.size());
    for (size_t k = 0; k < a.rise.size(); ++k)
        CHECK(a.rise[k] == Approx(b.rise[k]).margin(1e-9));
    CHECK(a.meanBefore == Approx(b.meanBefore).margin(1e-9));
    CHECK(a.meanAfter == Approx(b.meanAfter).margin(1e-9));
    // The probe left is the heavy plateau's: it is a third of the points by count, but 32 of the
    // 40 fine points by volume.
    std::vector<uint8_t> gone(probes.size(), 0);
    for (uint32_t k : a.removed)
        gone[k] = 1;
    CHECK((!gone[0] || !gone[1]));
}

TEST_CASE("decimation bounds the total rise, so many rooms are not lost one at a time",
          "[evaluate][decimate]") {
    // 100 "rooms" 10 m apart, three points each, each room's maps bright in a pixel of its own, a
    // probe in each. Losing a room's probe costs its points e near 1, which is under 0.01 of the
    // level's mean: a bound per step would take the rooms one by one down to a single probe.
    const int rooms = 100;
    std::vector<glm::vec3> points;
    std::vector<uint32_t> key;
    pp::EvalMaps maps;
    maps.resize(size_t(rooms) * 3);
    for (int g = 0; g < rooms; ++g)
        for (int i = 0; i < 3; ++i) {
            const size_t p = points.size();
            points.push_back({10.0f * float(g) + 0.5f * float(i), 1.0f, 1.0f});
            key.push_back(uint32_t(p));
            for (int c = 0; c < 3; ++c)
                for (int px = 0; px < pp::EvalPixels; ++px) {
                    const float v = px == (g * 5) % pp::EvalPixels ? 10.0f : 0.01f;
                    maps.raw[p * pp::EvalFloats + c * pp::EvalPixels + px] = v;
                    maps.filtered[p * pp::EvalFloats + c * pp::EvalPixels + px] = v;
                }
        }
    maps.refreshNorms();
    std::vector<glm::vec3> probes;
    pp::EvalMaps probeMaps;
    probeMaps.resize(size_t(rooms));
    for (int g = 0; g < rooms; ++g) {
        probes.push_back(points[size_t(g) * 3 + 1]);
        probeMaps.copyFrom(size_t(g), maps, size_t(g) * 3 + 1);
    }
    pp::DecimateSettings s;
    const pp::DecimateResult r =
        pp::decimate(points, maps, probes, probeMaps, probes.size(), nullptr, nullptr, key, s);
    REQUIRE_FALSE(r.rise.empty());
    INFO("first rise " << r.rise.front() << ", removed " << r.removed.size());
    CHECK(r.rise.front() < s.mergeError);             // one step alone is under the bound
    CHECK(r.meanAfter - r.meanBefore < s.mergeError); // the total stays under it
    CHECK(r.removed.size() < size_t(rooms) / 10);     // nowhere near one probe
}
