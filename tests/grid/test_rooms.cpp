// The room segmentation of grid/rooms.hpp on shipped levels whose rooms are known: a doorway
// parts two rooms, every valid point belongs to one, and the rooms do not depend on the seed.
#include <catch2/catch.hpp>

#include "../place/place_fixture.hpp"
#include "grid/rooms.hpp"
#include "grid/validity.hpp"
#include "render/embree_scene.hpp"

using namespace pp;

namespace {

Rooms roomsOf(const Scene& s, const EmbreeScene& embree, const Grid& g) {
    return findRooms(g, [&](uint32_t p) { return !embree.surfaceWithin(g.position(p), RoomClearance); });
}

} // namespace

TEST_CASE("rooms: doorways part the rooms of the shipped levels", "[grid][rooms]") {
    for (const auto& [name, expected] : std::vector<std::pair<std::string, size_t>>{{"room_single_light", 1},
                                                                                    {"two_rooms", 2},
                                                                                    {"three_rooms", 3},
                                                                                    {"side_room", 2},
                                                                                    {"station", 8}}) {
        const Scene s = test::shipped(name);
        const EmbreeScene embree(s);
        GridOptions go;
        const Grid g = buildGrid(s, embree, go);
        const Rooms r = roomsOf(s, embree, g);
        INFO(name);
        CHECK(r.rooms.size() == expected);
        size_t assigned = 0;
        for (size_t p = 0; p < g.size(); ++p) {
            if (!g.valid(p)) {
                CHECK(r.of[p] == -1);
                continue;
            }
            assigned += r.of[p] >= 0;
        }
        CHECK(assigned == g.validCount());
        for (const Room& room : r.rooms) {
            CHECK(room.sites >= 8);
            CHECK(glm::all(glm::lessThanEqual(room.min, room.centre)));
            CHECK(glm::all(glm::lessThanEqual(room.centre, room.max)));
        }
    }
}

TEST_CASE("rooms: the station's rooms at density 2 are its rooms at density 1", "[grid][rooms]") {
    // A 0.25 m grid has points in the middle of the station's 1.2 m doorways, 0.6 m from both jambs.
    const Scene s = test::shipped("station");
    const EmbreeScene embree(s);
    GridOptions go;
    go.densityScale = 2;
    const Grid g = buildGrid(s, embree, go);
    const Rooms r = roomsOf(s, embree, g);
    CHECK(r.rooms.size() == 8);
    size_t largest = 0;
    for (const Room& room : r.rooms)
        largest = std::max(largest, room.points);
    CHECK(largest < g.validCount() / 4);
}

TEST_CASE("rooms: the side room behind a 1 m doorway is a room of its own", "[grid][rooms]") {
    const Scene s = test::shipped("side_room");
    const EmbreeScene embree(s);
    const Grid g = buildGrid(s, embree, GridOptions{});
    const Rooms r = roomsOf(s, embree, g);
    REQUIRE(r.rooms.size() == 2);
    const int32_t big = r.at(g, {5, 1.5f, 4}), side = r.at(g, {11.7f, 1.5f, 4});
    CHECK(big >= 0);
    CHECK(side >= 0);
    CHECK(big != side);
    CHECK(r.rooms[side].max.x <= 13.2f);
    CHECK(r.rooms[side].min.x >= 10.0f);
    CHECK(r.at(g, {500, 0, 0}) == -1);
}
