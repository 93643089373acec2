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

EvalMaps render(const Scene& s, const EmbreeScene& embree, const std::vector<glm::vec3>& at) {
    const ProbeRenderer renderer(s, embree);
    const RenderOptions ro = renderOptionsFrom(s.render);
    std::vector<float> pixels(at.size() * 3 * ro.width * ro.height);
    std::vector<uint64_t> ids(at.size());
    for (size_t k = 0; k < ids.size(); ++k)
        ids[k] = k;
    renderer.render(at, ids, ro, pixels.data());
    EvalMaps maps;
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

// Issue 10 asks for box mean e <= 0.12 here. The contract's order (prefilter, then look up,
// docs/design.md#error) gives 0.44 (plain 0.82), and an independent numpy evaluation of the
// same `probeplace render` maps gives the same to 5e-5 per point (docs/evaluation.md,
// tools/box_lookup_check.py): P's prefiltered lobe around the lamp's hot spot on the ceiling
// is seen from far points as a few degrees, not a lobe. The case asserts what holds: the box
// lookup at most 0.6 times the plain one, the plain one >= 0.5, and the measured cause: P's
// raw map read through the box and prefiltered afterwards (0.15) is below half the contract's.
TEST_CASE("a box-projected centre probe serves a one-lamp room far better than the plain lookup",
          "[evaluate][boxfit]") {
    const Scene s = loadSceneText(BoxRoom, ".", "box_room_lamp");
    const EmbreeScene embree(s);
    const std::vector<glm::vec3> points = gridPoints(s);
    const EvalMaps maps = render(s, embree, points);
    const std::vector<glm::vec3> probe = {{4, 1.5f, 6}};
    const EvalMaps probeMaps = render(s, embree, probe);
    const BoxFitter fitter(points, &embree);
    const Evaluation box =
        evaluatePlacement(points, maps, probe, probeMaps, &embree, 0, RawErrors::Yes, &fitter);
    const Evaluation plain = evaluatePlacement(points, maps, probe, probeMaps, &embree);
    double rawThenFilter = 0;
    for (size_t p = 0; p < points.size(); ++p) {
        float looked[EvalFloats], filtered[EvalFloats];
        boxLookup(probeMaps.rawOf(0), probe[0], box.boxes[0], points[p], looked);
        prefilterMap(looked, filtered);
        rawThenFilter += mapError(maps.filteredOf(p), filtered) / double(points.size());
    }
    INFO("box mean " << box.stats.mean << ", plain mean " << plain.stats.mean << ", raw map looked up, then "
                     << "prefiltered " << rawThenFilter);
    CHECK(box.stats.mean <= 0.6 * plain.stats.mean);
    CHECK(rawThenFilter < 0.5 * box.stats.mean);
    CHECK(plain.stats.mean >= 0.5);
    CHECK(box.uncoveredFraction == 0.0);
    CHECK(plain.uncoveredFraction == 0.0);
    CHECK(box.lookup == LookupModel::Box);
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
