// Each room's probes (place/room_probes.hpp): the pick among near-best sites, a corridor served
// in parts, the same probes on every seed, and a lamp moved in one room moving no other room's.
#include <catch2/catch.hpp>

#include <cmath>

#include "place/pipeline.hpp"
#include "place/room_probes.hpp"
#include "place_fixture.hpp"
#include "render/embree_scene.hpp"

using namespace pp;

namespace {

PlaceOptions roomOptions(uint32_t seed) {
    PlaceOptions o = test::quickOptions(4);
    o.refine = true;
    o.seed = seed;
    return o;
}

// Probes per room, and whether every probe of a has one of b within a grid spacing.
std::vector<size_t> perRoom(const PlacementResult& r) {
    std::vector<size_t> n(r.rooms.rooms.size(), 0);
    for (const PlacedProbe& p : r.probes)
        if (p.room >= 0) ++n[size_t(p.room)];
    return n;
}

bool sameProbes(const PlacementResult& a, const PlacementResult& b) {
    for (const PlacedProbe& p : a.probes) {
        bool near = false;
        for (const PlacedProbe& q : b.probes)
            near = near || glm::distance(p.position, q.position) <= a.grid.spacing * 1.001f;
        if (!near) return false;
    }
    return true;
}

std::string describe(const PlacementResult& r) {
    std::string s = std::to_string(r.probes.size()) + " probes:";
    for (const auto& p : r.probes)
        s += " (" + std::to_string(p.position.x) + "," + std::to_string(p.position.y) + "," +
             std::to_string(p.position.z) + " room " + std::to_string(p.room) + ")";
    return s;
}

// A 24 × 2.5 × 2 m corridor lit evenly by six ceiling lamps: one room, three times the span.
const char* Corridor = R"({"name": "corridor", "materials": {"wall": {"albedo": [0.6, 0.6, 0.6]}},
  "shapes": [{"type": "room", "min": [0, 0, 0], "max": [24, 2.5, 2], "material": "wall"}],
  "lights": [
    {"type": "quad", "corner": [1.75, 2.49, 0.75], "u": [0.5, 0, 0], "v": [0, 0, 0.5], "radiance": [20, 20, 20]},
    {"type": "quad", "corner": [5.75, 2.49, 0.75], "u": [0.5, 0, 0], "v": [0, 0, 0.5], "radiance": [20, 20, 20]},
    {"type": "quad", "corner": [9.75, 2.49, 0.75], "u": [0.5, 0, 0], "v": [0, 0, 0.5], "radiance": [20, 20, 20]},
    {"type": "quad", "corner": [13.75, 2.49, 0.75], "u": [0.5, 0, 0], "v": [0, 0, 0.5], "radiance": [20, 20, 20]},
    {"type": "quad", "corner": [17.75, 2.49, 0.75], "u": [0.5, 0, 0], "v": [0, 0, 0.5], "radiance": [20, 20, 20]},
    {"type": "quad", "corner": [21.75, 2.49, 0.75], "u": [0.5, 0, 0], "v": [0, 0, 0.5], "radiance": [20, 20, 20]}],
  "sky": {"radiance": [0, 0, 0]}, "grid": {"min": [0.25, 0.25, 0.25], "max": [23.75, 2.25, 1.75], "spacing": 0.5},
  "render": {"resolution": [32, 16], "spp": 4, "bounces": 1, "seed": 1}})";

// A 10 × 4 × 8 m room and, behind a 1 m doorway, a 4 × 4 × 4 m closet with its own orange lamp,
// on a 1 m grid: the closet is 64 points, under RoomSettings::pointsPerProbe.
const char* Closet = R"({"name": "closet", "materials": {"wall": {"albedo": [0.6, 0.6, 0.6]}},
  "shapes": [{"type": "room", "min": [0, 0, 0], "max": [10, 4, 8], "material": "wall", "openings": [{"min": [9.9, 0, 3.5], "max": [10.3, 2.2, 4.5]}]},
             {"type": "room", "min": [10.2, 0, 2], "max": [14.2, 4, 6], "material": "wall", "openings": [{"min": [9.9, 0, 3.5], "max": [10.3, 2.2, 4.5]}]},
             {"type": "room", "min": [10, 0, 3.5], "max": [10.2, 2.2, 4.5], "material": "wall", "openings": [{"min": [9.9, 0, 3.5], "max": [10.3, 2.2, 4.5]}]}],
  "lights": [{"type": "quad", "corner": [4.5, 3.99, 3.5], "u": [1, 0, 0], "v": [0, 0, 1], "radiance": [15, 15, 15]},
             {"type": "point", "position": [12.2, 3.0, 4.0], "intensity": [24, 8, 2]}],
  "sky": {"radiance": [0, 0, 0]}, "grid": {"min": [0.5, 0.5, 0.5], "max": [13.5, 3.5, 7.5], "spacing": 1.0},
  "render": {"resolution": [32, 16], "spp": 8, "bounces": 1, "seed": 1}})";

} // namespace

TEST_CASE("a closet smaller than a probe's share of points keeps its probe where its own lamp lights it",
          "[pipeline][rooms]") {
    const Scene scene = loadSceneText(Closet, ".", "closet");
    CHECK(EmbreeScene(scene).sees({9.5f, 1.0f, 4.0f}, {10.7f, 1.0f, 4.0f})); // the doorway is open
    const PlacementResult r = place(scene, roomOptions(1));
    INFO(describe(r));
    REQUIRE(r.rooms.rooms.size() == 2);
    const int32_t closet = r.rooms.at(r.grid, {12.5f, 2.5f, 4.0f});
    REQUIRE(closet >= 0);
    CHECK(r.rooms.rooms[size_t(closet)].points < RoomSettings{}.pointsPerProbe);
    CHECK(perRoom(r) == std::vector<size_t>{1, 1});
    size_t inside = 0;
    for (const PlacedProbe& p : r.probes)
        inside += p.position.x > 10.2f && p.room == closet;
    CHECK(inside == 1);
}

TEST_CASE("a room's pick: the near-best site nearest the anchor, else nearest their middle", "[rooms]") {
    const std::vector<glm::vec3> at{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}, {4, 0, 0}};
    const std::vector<double> cost{0.30, 0.21, 0.20, 0.22, 0.50};
    const glm::vec3 middle(2.9f, 0.0f, 0.0f), left(-5.0f, 0.0f, 0.0f);
    // Within 0.22: sites 1, 2, 3.
    CHECK(pickRoomSite(cost, 0.22, at, &middle) == 3);
    CHECK(pickRoomSite(cost, 0.22, at, &left) == 1);
    CHECK(pickRoomSite(cost, 0.22, at) == 2);          // their middle is x = 2
    CHECK(pickRoomSite(cost, 0.20, at, &middle) == 2); // only the best is within
    CHECK(pickRoomSite(cost, 1.00, at, &left) == 0);   // every site: the nearest to the anchor
}

TEST_CASE("a corridor three spans long gets a probe in each third", "[pipeline][rooms]") {
    const PlacementResult r = place(loadSceneText(Corridor, ".", "corridor"), roomOptions(1));
    INFO(describe(r));
    REQUIRE(r.rooms.rooms.size() == 1);
    REQUIRE(r.probes.size() == 3);
    for (int third = 0; third < 3; ++third) {
        size_t in = 0;
        for (const PlacedProbe& p : r.probes)
            in += p.position.x > 8.0f * float(third) && p.position.x < 8.0f * float(third + 1);
        CHECK(in == 1);
    }
}

TEST_CASE("a corridor's parts try sites of their own third, clear of the walls, and place on them",
          "[pipeline][rooms]") {
    const PlacementResult r = place(loadSceneText(Corridor, ".", "corridor"), roomOptions(1));
    REQUIRE(r.roomLattice.sites.size() == 3);
    for (size_t part = 0; part < 3; ++part) {
        INFO("part " << part);
        const auto& sites = r.roomLattice.sites[part];
        CHECK(!sites.empty());
        CHECK(sites.size() <= RoomSettings{}.candidates);
        for (uint32_t g : sites) {
            const glm::vec3 p = r.grid.position(g);
            CHECK(p.x > 8.0f * float(part));
            CHECK(p.x < 8.0f * float(part + 1));
            CHECK(std::min({p.y, 2.5f - p.y, p.z, 2.0f - p.z}) >= r.probeClearance);
        }
    }
    const std::vector<uint32_t> all = r.roomLattice.all();
    for (const PlacedProbe& p : r.probes) {
        bool onSite = false;
        for (uint32_t g : all)
            onSite = onSite || glm::distance(r.grid.position(g), p.position) < 1e-4f;
        CHECK(onSite);
    }
}

TEST_CASE("three_rooms on three seeds: the same probes per room, each within a grid spacing",
          "[pipeline][rooms]") {
    const Scene s = test::shipped("three_rooms");
    const PlacementResult one = place(s, roomOptions(1));
    for (uint32_t seed : {2u, 3u}) {
        const PlacementResult other = place(s, roomOptions(seed));
        INFO("seed 1: " << describe(one) << "\nseed " << seed << ": " << describe(other));
        CHECK(perRoom(one) == perRoom(other));
        CHECK(sameProbes(one, other));
        CHECK(sameProbes(other, one));
    }
}

TEST_CASE("a lamp moved in one room moves no probe in a room it does not light", "[pipeline][rooms]") {
    // three_rooms: the left room's lamp moves 1 m; the right room sees it through two doorways.
    Scene s = test::shipped("three_rooms");
    const PlacementResult before = place(s, roomOptions(1));
    s.lights[0].corner.z += 1.0f;
    const PlacementResult after = place(s, roomOptions(1));
    INFO("before: " << describe(before) << "\nafter: " << describe(after));
    for (const PlacedProbe& p : before.probes) {
        if (p.position.x < 12.0f) continue;
        bool kept = false;
        for (const PlacedProbe& q : after.probes)
            kept = kept || glm::distance(p.position, q.position) < 1e-4f;
        CHECK(kept);
    }
}
