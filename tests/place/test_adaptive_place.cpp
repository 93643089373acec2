// The adaptive grid in the whole method (issue 13): the same probes as the
// full grid where the answer is known, weights that add up, and
// grid.max_above_floor on the open-sky arena.
#include <cmath>

#include "core/errors.hpp"
#include "grid/validity.hpp"
#include "place/pipeline.hpp"
#include "place_fixture.hpp"
#include "render/embree_scene.hpp"
#include "scene/scene_loader.hpp"

using namespace pp;

namespace {

using test::shipped;

PlaceOptions quick() {
    return test::quickOptions(2);
}

// Distance from p straight down to the first surface (infinity when there is none).
float heightOverFloor(const EmbreeScene& embree, glm::vec3 p) {
    const Hit h = embree.intersect(p, {0, -1, 0}, 0.0f, std::numeric_limits<float>::infinity(), MaskSurfaces);
    return h.valid() ? h.t : std::numeric_limits<float>::infinity();
}

} // namespace

TEST_CASE("two_rooms at density 2: adaptive finds both rooms, like the full grid", "[pipeline][adaptive]") {
    // At density 2 the full grid itself gives the brighter-lit right room one or two probes (the
    // merge radius is 4 cells, half the metres of density 1); what must hold for both is a probe
    // in each room and none in the wall.
    const Scene s = shipped("two_rooms");
    PlaceOptions o = quick();
    o.densityScale = 2;
    const PlacementResult a = place(s, o);
    o.adaptive = false;
    const PlacementResult full = place(s, o);
    for (const PlacementResult* r : {&a, &full}) {
        size_t left = 0, right = 0;
        for (const auto& p : r->probes) {
            CHECK(std::fabs(p.position.x - 5.0f) > 0.05f);
            (p.position.x < 5.0f ? left : right)++;
        }
        CHECK(left >= 1);
        CHECK(right >= 1);
    }
    // Fewer points rendered, standing for every valid point between them.
    const size_t valid = a.counts.valid;
    CHECK(a.counts.probePoints < valid / 2);
    CHECK(full.counts.probePoints == valid);
    CHECK(a.counts.probePoints + a.counts.interpolated.value_or(0) == valid);
    size_t basins = 0;
    for (const auto& p : a.probes)
        basins += p.basinSize;
    CHECK(std::abs(double(basins) - double(valid)) <= double(a.probes.size())); // rounding per probe
    // Candidates are rendered points only.
    for (uint32_t v : a.candidates.point)
        CHECK(v < a.validGrid.size());
    // The error estimated on the rendered points, by volume, is near the full grid's.
    CHECK(a.evaluation.stats.mean == Approx(full.evaluation.stats.mean).epsilon(0.2));
}

TEST_CASE("arena_sky: max_above_floor removes the points in the open sky", "[pipeline][adaptive][grid]") {
    Scene s = shipped("arena_sky");
    REQUIRE(s.grid.maxAboveFloor);
    const float limit = *s.grid.maxAboveFloor;
    const EmbreeScene embree(s);
    const Grid with = buildGrid(s, embree);
    Scene open = s;
    open.grid.maxAboveFloor.reset();
    const Grid without = buildGrid(open, embree);
    size_t high = 0, removed = 0;
    for (size_t k = 0; k < without.size(); ++k) {
        const bool above = heightOverFloor(embree, without.position(k)) > limit;
        if (without.valid(k) && above) ++high;
        if (without.valid(k)) CHECK(with.valid(k) == !above);
        removed += with.state[k] == PointState::AboveFloor;
    }
    CHECK(high > without.validCount() / 2); // most of the open grid is sky
    CHECK(removed == high);
    CHECK(countStates(with).aboveFloor == high);

    PlaceOptions o = quick();
    const PlacementResult r = place(s, o);
    REQUIRE(!r.probes.empty());
    for (const auto& p : r.probes)
        CHECK(heightOverFloor(embree, p.position) <= limit);
    bool said = false;
    for (const auto& sk : r.skipped)
        said = said || sk.why.find("max_above_floor") != std::string::npos;
    CHECK(said);
}

TEST_CASE("grid.max_above_floor: a bad value names the field", "[scene][adaptive]") {
    for (const char* bad : {"0", "-1", "\"high\""}) {
        const std::string text = std::string(R"({"name": "x", "shapes": [{"type": "room", "min": [0,0,0],
            "max": [2,2,2]}], "grid": {"spacing": 0.5, "max_above_floor": )") +
                                 bad + "}}";
        try {
            loadSceneText(text, ".", "x.json");
            FAIL("no error for max_above_floor " << bad);
        } catch (const InputError& e) {
            CHECK(std::string(e.what()).find("grid.max_above_floor") != std::string::npos);
        }
    }
}
