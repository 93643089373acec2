// The incremental evaluation (evaluate/reevaluate.hpp) against evaluatePlacement
// in the three rooms joined by doorways, with seeded random maps and volume
// weights: Lloyd's moves and refinement's additions give the same evaluation,
// bit for bit, and the screen stops a trial whose sample's mean rises.
#include <catch2/catch.hpp>

#include "../fixture.hpp"
#include "evaluate/box_fit.hpp"
#include "evaluate/reevaluate.hpp"
#include "render/embree_scene.hpp"
#include "scene/scene_loader.hpp"

using namespace pp;

namespace {

uint64_t splitmix(uint64_t& s) {
    uint64_t z = (s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}
float uniform(uint64_t& s) {
    return float(splitmix(s) >> 40) / float(1ull << 24);
}

struct Level {
    Scene scene;
    std::vector<glm::vec3> points;
    std::vector<uint32_t> key;
    EvalMaps maps;
};

// three_rooms' grid at 1 m: 324 points in the rooms' air; each room's maps share a base map and
// differ by noise, so that a probe serves its own room best.
Level level(uint64_t seed) {
    Level l{
        loadScene(std::filesystem::path(PROBEPLACE_SOURCE_DIR) / "scenes" / "three_rooms.json"), {}, {}, {}};
    for (float y = 0.25f; y < 3.0f; y += 1.0f)
        for (float z = 0.25f; z < 6.0f; z += 1.0f)
            for (float x = 0.25f; x < 18.0f; x += 1.0f) {
                l.key.push_back(uint32_t(l.points.size()));
                l.points.push_back({x, y, z});
            }
    l.maps.resize(l.points.size());
    uint64_t s = seed;
    std::vector<float> base(3 * EvalFloats);
    for (float& v : base)
        v = uniform(s);
    for (size_t p = 0; p < l.points.size(); ++p) {
        const int room = int(l.points[p].x / 6.0f);
        for (int f = 0; f < EvalFloats; ++f) {
            const float v = base[room * EvalFloats + f] * (0.8f + 0.4f * uniform(s));
            l.maps.raw[p * EvalFloats + f] = v;
            l.maps.filtered[p * EvalFloats + f] = v;
        }
        l.maps.weight.push_back(float(1 + splitmix(s) % 8));
    }
    l.maps.refreshNorms();
    return l;
}

struct Placement {
    std::vector<glm::vec3> positions;
    EvalMaps maps;
};

Placement at(const Level& l, const std::vector<uint32_t>& points) {
    Placement p;
    p.maps.resize(points.size());
    for (size_t k = 0; k < points.size(); ++k) {
        p.positions.push_back(l.points[points[k]]);
        p.maps.copyFrom(k, l.maps, points[k]);
    }
    return p;
}

void requireSame(const Evaluation& a, const Evaluation& b) {
    REQUIRE(a.assigned == b.assigned);
    REQUIRE(a.covered == b.covered);
    REQUIRE(a.boxes.size() == b.boxes.size());
    for (size_t k = 0; k < a.boxes.size(); ++k) {
        CHECK(a.boxes[k].min == b.boxes[k].min);
        CHECK(a.boxes[k].max == b.boxes[k].max);
    }
    CHECK(a.error == b.error);
    CHECK(a.stats.mean == b.stats.mean);
    CHECK(a.stats.p95 == b.stats.p95);
    CHECK(a.uncoveredFraction == b.uncoveredFraction);
}

} // namespace

TEST_CASE("the incremental evaluation is evaluatePlacement's, bit for bit", "[evaluate][reevaluate]") {
    const uint64_t seed = test::freshSeed();
    INFO("seed " << seed);
    const Level l = level(seed);
    const EmbreeScene embree(l.scene);
    const BoxFitter fitter(l.points, &embree);
    for (const BoxFitter* boxes : {&fitter, static_cast<const BoxFitter*>(nullptr)}) {
        INFO((boxes ? "box" : "plain") << " lookup");
        // Two probes in the first room, one in each other.
        const std::vector<uint32_t> start = {20, 40, 100, 160};
        const Placement before = at(l, start);
        const Evaluation ev = evaluatePlacement(l.points, l.maps, before.positions, before.maps, &embree, 0,
                                                RawErrors::No, boxes);
        // Lloyd: probes 1 and 3 move to other points.
        std::vector<uint32_t> moved = start;
        moved[1] = 60, moved[3] = 170;
        const Placement next = at(l, moved);
        const std::vector<uint8_t> changed = {0, 1, 0, 1};
        const std::optional<Evaluation> inc =
            reevaluate(ev, l.points, l.maps, next.positions, next.maps, changed, &embree, boxes);
        REQUIRE(inc);
        requireSame(*inc, evaluatePlacement(l.points, l.maps, next.positions, next.maps, &embree, 0,
                                            RawErrors::No, boxes));
        // Refinement: one probe more, in the last room.
        std::vector<uint32_t> added = start;
        added.push_back(250);
        const Placement more = at(l, added);
        const std::optional<Evaluation> add =
            reevaluate(ev, l.points, l.maps, more.positions, more.maps, {0, 0, 0, 0, 1}, &embree, boxes);
        REQUIRE(add);
        requireSame(*add, evaluatePlacement(l.points, l.maps, more.positions, more.maps, &embree, 0,
                                            RawErrors::No, boxes));
    }
}

TEST_CASE("the screen stops a trial whose sample's mean rises, and only such a trial",
          "[evaluate][reevaluate]") {
    const Level l = level(7);
    const EmbreeScene embree(l.scene);
    const BoxFitter fitter(l.points, &embree);
    const Placement before = at(l, {20, 100, 160});
    const Evaluation ev = evaluatePlacement(l.points, l.maps, before.positions, before.maps, &embree, 0,
                                            RawErrors::No, &fitter);
    const Screen screen{strideSample(l.points.size(), l.key, 64)};
    REQUIRE(screen.sample.size() == 64);
    // The middle room's probe takes the first room's map: its room's points get worse.
    Placement worse = before;
    worse.maps.copyFrom(1, l.maps, 20);
    const std::vector<uint8_t> changed = {0, 1, 0};
    CHECK_FALSE(
        reevaluate(ev, l.points, l.maps, worse.positions, worse.maps, changed, &embree, &fitter, &screen));
    const Evaluation full =
        *reevaluate(ev, l.points, l.maps, worse.positions, worse.maps, changed, &embree, &fitter);
    CHECK(full.stats.mean > ev.stats.mean);
    // Nothing changed: the trial runs to the end and is the evaluation before.
    const std::optional<Evaluation> same =
        reevaluate(ev, l.points, l.maps, before.positions, before.maps, {0, 0, 0}, &embree, &fitter, &screen);
    REQUIRE(same);
    CHECK(same->error == ev.error);
}
