// The region medoid a cluster's probe stands at (place/representatives.hpp).
#include <catch2/catch.hpp>

#include "place/representatives.hpp"

namespace {

// Ten points 1 m apart along x, their maps alike but for a pixel brighter the further along.
struct Line {
    std::vector<glm::vec3> points;
    pp::EvalMaps maps;
    std::vector<uint32_t> key;
    std::vector<int32_t> room;
    Line() {
        maps.resize(10);
        for (uint32_t v = 0; v < 10; ++v) {
            points.push_back({float(v), 1.5f, 1.5f});
            key.push_back(v);
            room.push_back(v < 7 ? 0 : 1);
            for (int c = 0; c < 3; ++c)
                for (int px = 0; px < pp::EvalPixels; ++px) {
                    const float value = 1.0f + (px == 0 ? 0.1f * float(v) : 0.0f);
                    maps.raw[v * pp::EvalFloats + c * pp::EvalPixels + px] = value;
                    maps.filtered[v * pp::EvalFloats + c * pp::EvalPixels + px] = value;
                }
        }
        maps.refreshNorms();
        maps.site.assign(10, 0);
        for (uint32_t v : {4u, 5u, 8u})
            maps.site[v] = 1; // the clear sites
    }
};

} // namespace

TEST_CASE("a region without a clear site puts its probe at the nearest clear site of its room", "[place]") {
    const Line l;
    const pp::ValidPoints at{l.points, l.maps, l.key, l.room};
    // Points 0 to 2 (under a ceiling lamp, say) have no clear site: the nearest of their room (4),
    // not the nearer-by-index 8 of the next room, nor 5.
    CHECK(at.medoidOf({0, 1, 2}, 0) == 4);
    // Point 9's room (1) has site 8.
    CHECK(at.medoidOf({9}, 9) == 8);
    // A region with a clear site keeps its own.
    CHECK(l.maps.site[at.medoidOf({3, 4, 5, 6}, 3)]);
    // Without rooms, the region's medoid stands.
    const std::vector<int32_t> none;
    const pp::ValidPoints bare{l.points, l.maps, l.key, none};
    CHECK(bare.medoidOf({0, 1, 2}, 0) == 1);
}
