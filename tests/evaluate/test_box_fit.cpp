// Projection boxes fitted to the walls (evaluate/box_fit.hpp) and the box
// lookup's error in the analytic rooms of issue 10: an empty 8×3×12 m room with
// one ceiling lamp (the box lookup of a centre probe is far closer to every
// point's own reflections than the plain one), and three rooms joined by
// doorways, where each room's box must stop at its own walls.
#include <cmath>

#include <catch2/catch.hpp>

#include "../place/place_fixture.hpp"
#include "evaluate/box_fit.hpp"
#include "evaluate/evaluate.hpp"
#include "render/embree_scene.hpp"
#include "render/path_tracer.hpp"
#include "scene/scene_loader.hpp"

using namespace pp;

namespace {

const char* BoxRoom = R"({
  "name": "box_room_lamp",
  "materials": {"wall": {"albedo": [0.6, 0.6, 0.6]}},
  "shapes": [{"type": "room", "min": [0, 0, 0], "max": [8, 3, 12], "material": "wall"}],
  "lights": [{"type": "point", "position": [4, 2.8, 6], "intensity": [40, 40, 40]}],
  "sky": {"radiance": [0, 0, 0]},
  "grid": {"min": [0.5, 0.5, 0.5], "max": [7.5, 2.5, 11.5], "spacing": 1.0},
  "render": {"resolution": [64, 32], "spp": 16, "bounces": 1, "seed": 1}
})";

using test::shipped;

// Every grid position of the scene's grid box (all inside the rooms' air in these scenes).
std::vector<glm::vec3> gridPoints(const Scene& s) {
    std::vector<glm::vec3> p;
    const float h = *s.grid.spacing;
    for (float y = s.grid.min.y; y <= s.grid.max.y + 1e-4f; y += h)
        for (float z = s.grid.min.z; z <= s.grid.max.z + 1e-4f; z += h)
            for (float x = s.grid.min.x; x <= s.grid.max.x + 1e-4f; x += h)
                p.push_back({x, y, z});
    return p;
}

// With fine, the maps at the rendered resolution are kept too (the exact box order reads them).
EvalMaps render(const Scene& s, const EmbreeScene& embree, const std::vector<glm::vec3>& at,
                bool fine = false) {
    const ProbeRenderer renderer(s, embree);
    const RenderOptions ro = renderOptionsFrom(s.render);
    std::vector<float> pixels(at.size() * 3 * ro.width * ro.height);
    std::vector<uint64_t> ids(at.size());
    for (size_t k = 0; k < ids.size(); ++k)
        ids[k] = k;
    renderer.render(at, ids, ro, pixels.data());
    EvalMaps maps;
    maps.keepFine = fine, maps.fineWidth = ro.width, maps.fineHeight = ro.height;
    maps.resize(at.size());
    maps.add(pixels.data(), at.size(), ro.width, ro.height, 0);
    return maps;
}

} // namespace

TEST_CASE("the fitted box of an empty room is the room within one spacing", "[evaluate][boxfit]") {
    const Scene s = loadSceneText(BoxRoom, ".", "box_room_lamp");
    const EmbreeScene embree(s);
    const std::vector<glm::vec3> points = gridPoints(s);
    const BoxFitter fitter(points, &embree);
    std::vector<uint32_t> all(points.size());
    for (uint32_t k = 0; k < all.size(); ++k)
        all[k] = k;
    const ProjectionBox b = fitter.fit(all, {4, 1.5f, 6});
    const float h = *s.grid.spacing;
    CHECK(glm::all(glm::lessThanEqual(glm::abs(b.min - glm::vec3(0, 0, 0)), glm::vec3(h))));
    CHECK(glm::all(glm::lessThanEqual(glm::abs(b.max - glm::vec3(8, 3, 12)), glm::vec3(h))));
    // A probe with no point to serve gets the box its own axis rays see.
    const ProjectionBox own = fitter.fit({}, {1, 1, 1});
    CHECK(glm::all(glm::lessThanEqual(glm::abs(own.max - glm::vec3(8, 3, 12)), glm::vec3(1e-3f))));
}

TEST_CASE("a doorway does not pull a room's box into the next room", "[evaluate][boxfit]") {
    const Scene s = shipped("three_rooms");
    const EmbreeScene embree(s);
    const std::vector<glm::vec3> points = gridPoints(s);
    const BoxFitter fitter(points, &embree);
    const float h = *s.grid.spacing;
    // One probe per room, each serving the points it sees first (the plain assignment).
    const std::vector<glm::vec3> probes = {{3, 1.5f, 3}, {9, 1.5f, 3}, {15, 1.5f, 3}};
    const std::vector<uint32_t> owner = nearestInSight(points, probes, &embree);
    std::vector<std::vector<uint32_t>> served(3);
    for (uint32_t p = 0; p < points.size(); ++p)
        served[owner[p]].push_back(p);
    for (int r = 0; r < 3; ++r) {
        INFO("room " << r);
        const ProjectionBox b = fitter.fit(served[r], probes[r]);
        // The rooms' inner faces along x: 0 | 5.9 6.1 | 11.9 12.1 | 18.
        const float expectMin = r == 0 ? 0.0f : (r == 1 ? 6.1f : 12.1f);
        const float expectMax = r == 0 ? 5.9f : (r == 1 ? 11.9f : 18.0f);
        CHECK(b.min.x >= expectMin - 0.25f * h);
        CHECK(b.max.x <= expectMax + 0.25f * h);
        CHECK(std::abs(b.min.x - expectMin) <= h);
        CHECK(std::abs(b.max.x - expectMax) <= h);
        CHECK(std::abs(b.min.y - 0.0f) <= h);
        CHECK(std::abs(b.max.y - 3.0f) <= h);
        CHECK(std::abs(b.min.z - 0.0f) <= h);
        CHECK(std::abs(b.max.z - 6.0f) <= h);
    }
}

// DESIGN.md §8's measurement: one probe at the centre of an empty 8×3×12 m room with a ceiling
// lamp, the room as its box. The box order (P's unfiltered 64×32 map read through the box, then
// prefiltered at x) serves the room (mean e <= 0.16); the lobe kept at P (box-fixed, what Godot
// and Unity show) is far worse, and the plain lookup worse still (>= 0.5). From P's 32×16
// reduction the box order reads a coarser map and lies between the two.
TEST_CASE("a box-projected centre probe serves a one-lamp room far better than the plain lookup",
          "[evaluate][boxfit]") {
    const Scene s = loadSceneText(BoxRoom, ".", "box_room_lamp");
    const EmbreeScene embree(s);
    const std::vector<glm::vec3> points = gridPoints(s);
    const EvalMaps maps = render(s, embree, points);
    const std::vector<glm::vec3> probe = {{4, 1.5f, 6}};
    const EvalMaps probeMaps = render(s, embree, probe, true), reduced = render(s, embree, probe);
    BoxFitter fitter(points, &embree);
    auto under = [&](LookupModel m, const EvalMaps& pm) {
        fitter.lookup = m;
        return evaluatePlacement(points, maps, probe, pm, &embree, 0, RawErrors::Yes,
                                 m == LookupModel::Plain ? nullptr : &fitter);
    };
    const Evaluation box = under(LookupModel::Box, probeMaps),
                     fixed = under(LookupModel::BoxFixed, probeMaps);
    const Evaluation coarse = under(LookupModel::Box, reduced), plain = under(LookupModel::Plain, probeMaps);
    INFO("box " << box.stats.mean << ", from the 32x16 map " << coarse.stats.mean << ", box-fixed "
                << fixed.stats.mean << ", plain " << plain.stats.mean);
    CHECK(box.stats.mean <= 0.16);
    CHECK(box.stats.mean < coarse.stats.mean);
    CHECK(coarse.stats.mean < fixed.stats.mean);
    CHECK(fixed.stats.mean <= 0.6 * plain.stats.mean);
    CHECK(plain.stats.mean >= 0.5);
    CHECK(box.uncoveredFraction == 0.0);
    CHECK(plain.uncoveredFraction == 0.0);
    CHECK(box.lookup == LookupModel::Box);
    CHECK(fixed.lookup == LookupModel::BoxFixed);
    REQUIRE(box.boxes.size() == 1);
    CHECK(glm::all(glm::lessThanEqual(glm::abs(box.boxes[0].max - glm::vec3(8, 3, 12)), glm::vec3(1.0f))));
}

TEST_CASE("the box rule: the smallest box that holds a point, ties to the plain owner, else none",
          "[evaluate][boxfit]") {
    const std::vector<glm::vec3> probes = {{1, 1, 1}, {5, 1, 1}, {2, 1, 1}};
    const std::vector<ProjectionBox> boxes = {
        {{0, 0, 0}, {10, 2, 2}}, {{4, 0, 0}, {6, 2, 2}}, {{0, 0, 0}, {10, 2, 2}}};
    CHECK(boxOwner({5, 1, 1}, probes, boxes, 0, nullptr) == 1);    // the small box wins
    CHECK(boxOwner({1, 1, 1}, probes, boxes, 2, nullptr) == 2);    // a tie goes to the plain owner
    CHECK(boxOwner({1.9f, 1, 1}, probes, boxes, 1, nullptr) == 2); // else the nearest of the tied
    CHECK(boxOwner({11, 1, 1}, probes, boxes, 0, nullptr) == -1);
    CHECK(boxOwner({5, 1, 1}, probes, boxes, 0, nullptr, {1, 0, 1}) == 0); // a masked probe is gone
}
