// Grid layout and the validity rules of docs/design.md#validity on rooms with known answers.
#include <catch2/catch.hpp>

#include "core/errors.hpp"
#include "grid/validity.hpp"
#include "scene/shapes.hpp"

using namespace pp;

namespace {

// A 10 x 3 x 6 room with a pillar from floor to ceiling; grid points 0.25 m off every wall.
Scene pillarRoom() {
    Scene s;
    const uint32_t m = shapes::addMaterial(s, "wall", glm::vec3(0.5f));
    shapes::addBox(s, {0, 0, 0}, {10, 3, 6}, m, true);
    shapes::addBox(s, {4, 0, 2}, {6, 3, 4}, m, false);
    s.grid.min = {0.25f, 0.25f, 0.25f};
    s.grid.max = {9.75f, 2.75f, 5.75f};
    s.grid.spacing = 0.5f;
    return s;
}

bool inPillar(const glm::vec3& p) {
    return p.x > 4 && p.x < 6 && p.z > 2 && p.z < 4;
}

float distanceToSurfaces(const glm::vec3& p) {
    float d = std::min({p.x, 10 - p.x, p.y, 3 - p.y, p.z, 6 - p.z});
    const glm::vec3 q = glm::max(glm::vec3(4, 0, 2) - p, glm::max(glm::vec3(0), p - glm::vec3(6, 3, 4)));
    return std::min(d, glm::length(q));
}

} // namespace

TEST_CASE("grid layout: spacing, dims, density scale and centring", "[grid]") {
    Scene s = pillarRoom();
    Grid g = gridLayout(s);
    CHECK(g.dims == glm::ivec3(20, 6, 12));
    CHECK(g.spacing == 0.5f);
    CHECK(g.position(0).x == Approx(0.25f));
    GridOptions k2;
    k2.densityScale = 2;
    g = gridLayout(s, k2);
    CHECK(g.dims == glm::ivec3(39, 11, 23));
    CHECK(g.spacing == 0.25f);
    GridOptions sp;
    sp.spacing = 2.0f;
    g = gridLayout(s, sp);
    CHECK(g.dims == glm::ivec3(5, 2, 3));
    // 9.5 m does not divide by 2 m: the 1.5 m left over is split between both ends.
    CHECK(g.min.x == Approx(0.25f + 0.75f));
    s.grid.spacing.reset();
    s.grid.dims = glm::ivec3(11, 3, 7);
    g = gridLayout(s);
    CHECK(g.dims == glm::ivec3(11, 3, 7));
    CHECK(g.spacing == Approx(1.25f)); // the widest of 9.5/10, 2.5/2, 5.5/6
    sp.spacing = -1.0f;
    CHECK_THROWS_AS(gridLayout(s, sp), InputError);
    s.grid.max.x = -1;
    CHECK_THROWS_AS(gridLayout(s), InputError);
}

TEST_CASE("fibonacci directions are unit and well spread", "[grid]") {
    const auto d = fibonacciDirections(InsideTestRays);
    REQUIRE(d.size() == size_t(InsideTestRays));
    glm::vec3 sum(0);
    for (const auto& v : d) {
        CHECK(glm::length(v) == Approx(1.0f).epsilon(1e-5));
        sum += v;
    }
    CHECK(glm::length(sum) / d.size() < 0.02f);
}

TEST_CASE("validity: points inside a pillar are inside geometry, the rest valid", "[grid]") {
    const Scene s = pillarRoom();
    const EmbreeScene e(s);
    const Grid g = buildGrid(s, e);
    size_t inside = 0;
    for (size_t i = 0; i < g.size(); ++i) {
        INFO("point " << i);
        REQUIRE(g.state[i] == (inPillar(g.position(i)) ? PointState::InsideGeometry : PointState::Valid));
        inside += inPillar(g.position(i));
    }
    const GridCounts c = countStates(g);
    CHECK(c.total == g.size());
    CHECK(c.insideGeometry == inside);
    CHECK(c.valid == g.size() - inside);
    CHECK(inside == 4 * 6 * 4);
}

TEST_CASE("validity: min_clearance marks points closer than it to any surface", "[grid]") {
    Scene s = pillarRoom();
    s.grid.minClearance = 0.6f;
    const EmbreeScene e(s);
    GridOptions o;
    o.threads = 2;
    const Grid g = buildGrid(s, e, o);
    size_t close = 0;
    for (size_t i = 0; i < g.size(); ++i) {
        const glm::vec3 p = g.position(i);
        INFO("point " << i << " at " << p.x << "," << p.y << "," << p.z);
        if (inPillar(p))
            REQUIRE(g.state[i] == PointState::InsideGeometry);
        else if (distanceToSurfaces(p) < 0.6f) {
            REQUIRE(g.state[i] == PointState::TooClose);
            ++close;
        } else
            REQUIRE(g.state[i] == PointState::Valid);
    }
    CHECK(countStates(g).tooClose == close);
    CHECK(close > 0);
    // The same rules off the grid.
    CHECK(pointState(s, e, {5, 1.5f, 3}) == PointState::InsideGeometry);
    CHECK(pointState(s, e, {2, 1.5f, 3}) == PointState::Valid);
    CHECK(pointState(s, e, {2, 0.3f, 3}) == PointState::TooClose);
    CHECK(pointState(s, e, {-1, 1.5f, 3}) == PointState::InsideGeometry); // outside the room
    CHECK(std::string(stateName(PointState::TooClose)) == "too_close");
}

TEST_CASE("validity: exclude and only_importance volumes", "[grid]") {
    Scene s = pillarRoom();
    s.exclude.push_back(Box{{0, 0, 0}, {2, 3, 6}});
    s.importance.push_back(ImportanceVolume{Box{{0, 0, 0}, {8, 3, 6}}, 2.0f});
    s.onlyImportance = true;
    const EmbreeScene e(s);
    const Grid g = buildGrid(s, e);
    for (size_t i = 0; i < g.size(); ++i) {
        const glm::vec3 p = g.position(i);
        INFO("point " << i);
        PointState want = PointState::Valid;
        if (p.x < 2)
            want = PointState::Excluded;
        else if (p.x > 8)
            want = PointState::OutsideImportance;
        else if (inPillar(p))
            want = PointState::InsideGeometry;
        REQUIRE(g.state[i] == want);
    }
    const GridCounts c = countStates(g);
    CHECK(c.excluded == 4 * 6 * 12);
    CHECK(c.outsideImportance == 4 * 6 * 12);
}

TEST_CASE("validity: only points connected to a player start stay valid", "[grid]") {
    Scene s;
    const uint32_t m = shapes::addMaterial(s, "wall", glm::vec3(0.5f));
    shapes::addBox(s, {0, 0, 0}, {4, 3, 4}, m, true);
    shapes::addBox(s, {5, 0, 0}, {9, 3, 4}, m, true);
    s.grid.min = {0.25f, 0.25f, 0.25f};
    s.grid.max = {8.75f, 2.75f, 3.75f};
    s.grid.spacing = 0.5f;
    s.playerStarts.push_back({2, 1.5f, 2});
    const EmbreeScene e(s);
    const Grid g = buildGrid(s, e);
    for (size_t i = 0; i < g.size(); ++i) {
        const float x = g.position(i).x;
        INFO("point " << i << " x " << x);
        if (x < 4)
            REQUIRE(g.state[i] == PointState::Valid);
        else if (x < 5)
            REQUIRE(g.state[i] == PointState::InsideGeometry); // between the rooms: in the void
        else
            REQUIRE(g.state[i] == PointState::Unreachable);
    }
    // A start in each room: both stay valid.
    s.playerStarts.push_back({7.2f, 0.1f, 3.9f});
    const Grid both = buildGrid(s, e);
    CHECK(countStates(both).unreachable == 0);
    CHECK(countStates(both).valid == 2 * 8 * 6 * 8);
}

TEST_CASE("validity: a wall thinner than the spacing separates rooms; a door joins them", "[grid]") {
    // One 8.2 m hall split at x = 4..4.2 by a wall; the grid steps over the wall (3.75 -> 4.25).
    auto hall = [](bool door) {
        Scene s;
        const uint32_t m = shapes::addMaterial(s, "wall", glm::vec3(0.5f));
        shapes::addBox(s, {0, 0, 0}, {8.2f, 3, 4}, m, true);
        if (door) {
            shapes::addBox(s, {4, 0, 0}, {4.2f, 3, 1.5f}, m, false);
            shapes::addBox(s, {4, 0, 2.5f}, {4.2f, 3, 4}, m, false);
            shapes::addBox(s, {4, 2.2f, 1.5f}, {4.2f, 3, 2.5f}, m, false);
        } else {
            shapes::addBox(s, {4, 0, 0}, {4.2f, 3, 4}, m, false);
        }
        s.grid.min = {0.25f, 0.25f, 0.25f};
        s.grid.max = {7.75f, 2.75f, 3.75f};
        s.grid.spacing = 0.5f;
        s.playerStarts.push_back({1, 1, 1});
        return s;
    };
    const Scene closed = hall(false), open = hall(true);
    const EmbreeScene ec(closed), eo(open);
    const Grid gc = buildGrid(closed, ec), go = buildGrid(open, eo);
    REQUIRE(gc.dims == go.dims);
    for (size_t i = 0; i < gc.size(); ++i) {
        const float x = gc.position(i).x;
        INFO("point " << i << " x " << x);
        REQUIRE(gc.state[i] == (x < 4 ? PointState::Valid : PointState::Unreachable));
    }
    CHECK(countStates(go).unreachable == 0);
    CHECK(countStates(go).valid == gc.size());
}
