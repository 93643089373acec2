// The whole method on the shipped scenes (issue "probeplace place"): what the
// paper observed, cluster control, and order independence.
#include <algorithm>
#include <cmath>

#include "output/outputs.hpp"
#include "place/pipeline.hpp"
#include "place_fixture.hpp"
#include "render/embree_scene.hpp"
#include "scene/scene_loader.hpp"

using namespace pp;

namespace {

using test::shipped;

// Refinement off: the method of the paper and docs/design.md#clusters-representatives-control.
PlaceOptions quick() {
    return test::quickOptions(4);
}

// The paper's own representative: the mean position of a cluster's candidates, rendered and
// checked, with no Lloyd refinement. The paper's observations (one probe in the middle of the
// room, at both ends of a shaft) are about this choice; the default region medoid + Lloyd moves
// probes to where the error of docs/design.md#error is least, which in a room lit from the middle
// of the ceiling is off-centre (docs/decisions.md). The paper's error is the plain lookup, and it
// keeps every cluster: no decimation (issue 10).
PlaceOptions paper() {
    PlaceOptions o = quick();
    o.representative = Representative::Mean;
    o.lloyd = false;
    o.lookup = LookupModel::Plain;
    o.decimate = false;
    return o;
}

PlacementResult run(const Scene& s, PlaceOptions o = quick()) {
    return place(s, o);
}

std::string describe(const PlacementResult& r) {
    std::string s = std::to_string(r.probes.size()) + " probes:";
    for (const auto& p : r.probes)
        s += " (" + std::to_string(p.position.x) + "," + std::to_string(p.position.y) + "," +
             std::to_string(p.position.z) + " " + toString(p.source) + ")";
    s += "; candidates " + std::to_string(r.candidates.point.size()) + ", blocked " +
         std::to_string(r.counts.particles[size_t(Termination::Blocked)]) + ", trapped " +
         std::to_string(r.counts.particles[size_t(Termination::Trapped)]) + ", stagnated " +
         std::to_string(r.counts.particles[size_t(Termination::Stagnated)]);
    return s;
}

size_t probesIn(const PlacementResult& r, const Box& b) {
    return size_t(std::count_if(r.probes.begin(), r.probes.end(),
                                [&](const PlacedProbe& p) { return b.contains(p.position); }));
}

} // namespace

TEST_CASE("room_single_light: one probe near the middle of the room", "[pipeline][device]") {
    const PlacementResult def = run(shipped("room_single_light"));
    INFO("default: " << describe(def));
    CHECK(def.probes.size() == 1);
    const PlacementResult r = run(shipped("room_single_light"), paper());
    INFO("paper: " << describe(r));
    REQUIRE(r.probes.size() == 1);
    CHECK(r.probes[0].representative == Representative::Mean);
    // The room spans 10 x 6 m horizontally.
    CHECK(std::fabs(r.probes[0].position.x - 5.0f) <= 0.15f * 10.0f);
    CHECK(std::fabs(r.probes[0].position.z - 3.0f) <= 0.15f * 6.0f);
    CHECK(r.counts.particles[size_t(Termination::Unterminated)] == 0);
}

TEST_CASE("two_rooms: a probe in each room and none in the wall", "[pipeline]") {
    const Scene s = shipped("two_rooms");
    const PlacementResult r = run(s);
    INFO(describe(r));
    // The rooms are the two largest shapes' interiors: find them as the two 'room' halves by x.
    const float wallX = 5.0f;
    size_t left = 0, right = 0;
    for (const auto& p : r.probes) {
        CHECK(std::fabs(p.position.x - wallX) > 0.05f);
        (p.position.x < wallX ? left : right)++;
    }
    CHECK(left >= 1);
    CHECK(right >= 1);
}

TEST_CASE("ring_room: the manifold of candidates collapses to one probe near the centre", "[pipeline]") {
    const Scene s = shipped("ring_room");
    const PlacementResult r = run(s, paper());
    INFO(describe(r));
    REQUIRE(r.probes.size() == 1);
    const glm::vec3 c = 0.5f * (s.grid.min + s.grid.max);
    const glm::vec3 size = s.grid.max - s.grid.min;
    CHECK(std::fabs(r.probes[0].position.x - c.x) <= 0.2f * size.x);
    CHECK(std::fabs(r.probes[0].position.z - c.z) <= 0.2f * size.z);
    CHECK(r.candidates.point.size() > 4);
}

TEST_CASE("a door open or closed gives the same number of probes", "[pipeline]") {
    const PlacementResult open = run(shipped("wall_two_lights_door_open"));
    const PlacementResult closed = run(shipped("wall_two_lights_door_closed"));
    INFO("open: " << describe(open) << "\nclosed: " << describe(closed));
    CHECK(open.probes.size() == closed.probes.size());
}

TEST_CASE("lift_shaft: probes at both ends and at most one in between", "[pipeline]") {
    const Scene s = shipped("lift_shaft");
    const PlacementResult r = run(s, paper());
    INFO(describe(r));
    const float y0 = s.grid.min.y, y1 = s.grid.max.y, h = y1 - y0;
    size_t bottom = 0, top = 0, middle = 0;
    for (const auto& p : r.probes) {
        if (p.position.y < y0 + 0.25f * h)
            ++bottom;
        else if (p.position.y > y1 - 0.25f * h)
            ++top;
        else
            ++middle;
    }
    CHECK(bottom >= 1);
    CHECK(top >= 1);
    CHECK(middle <= 1);
}

TEST_CASE("an importance volume raises the probes inside it; an exclude volume holds none", "[pipeline]") {
    Scene s = shipped("two_rooms");
    const Box right{{5.1f, 0.0f, 0.0f}, {10.0f, 3.0f, 6.0f}};
    const PlacementResult plain = run(s);
    Scene important = s;
    important.importance.push_back({right, 8.0f});
    const PlacementResult more = run(important);
    INFO("plain: " << describe(plain) << "\nimportance: " << describe(more));
    CHECK(probesIn(more, right) > probesIn(plain, right));

    Scene excluded = s;
    excluded.exclude.push_back(right);
    const PlacementResult none = run(excluded);
    INFO("exclude: " << describe(none));
    CHECK(probesIn(none, right) == 0);
    CHECK(none.probes.size() >= 1);
}

TEST_CASE("max_probes is respected", "[pipeline]") {
    Scene s = shipped("two_rooms");
    PlaceOptions o = quick();
    o.aggressiveness = 0.2f; // tight thresholds: many clusters to remove down to the budget
    o.decimate = false;
    const PlacementResult many = run(s, o);
    INFO(describe(many));
    REQUIRE(many.probes.size() > 2);
    o.maxProbes = 2;
    const PlacementResult two = run(s, o);
    INFO(describe(two));
    REQUIRE(two.probes.size() == 2);
    // The budget takes the decimation's order, which keeps a probe in each room.
    CHECK((two.probes[0].position.x < 5.0f) != (two.probes[1].position.x < 5.0f));
}

// Issue 10's one-lamp box room: empty, 8×3×12 m, a 1×1 m lamp at the ceiling's centre.
const char* BoxRoomLamp = R"({"name": "box_room_lamp", "materials": {"wall": {"albedo": [0.6, 0.6, 0.6]}},
  "shapes": [{"type": "room", "min": [0, 0, 0], "max": [8, 3, 12], "material": "wall"}],
  "lights": [{"type": "quad", "corner": [3.5, 2.99, 5.5], "u": [1, 0, 0], "v": [0, 0, 1], "radiance": [15, 15, 15]}],
  "sky": {"radiance": [0, 0, 0]}, "grid": {"min": [0.25, 0.25, 0.25], "max": [7.75, 2.75, 11.75], "spacing": 0.5},
  "render": {"resolution": [32, 16], "spp": 8, "bounces": 1, "seed": 1}})";

// The default placement (box lookup with the lobe at the shading point, the probe clearance,
// decimation with the room guard, Lloyd and refinement) at 4 spp: one probe per room, off the
// walls. Rooms are split along x at the given walls; `far` rooms must hold their probe at least
// 1 m from every wall of the room (DESIGN.md §6: a one-lamp room's probe stands near its middle).
TEST_CASE("the default placement: one probe per room, off the walls, a side room keeps its own",
          "[pipeline][decimate]") {
    struct Level {
        std::string name;
        std::vector<float> walls; // along x
        glm::vec2 zRange;         // the rooms' extent along z
        bool far;                 // each probe at least 1 m from its room's walls
    };
    for (const Level& l : std::vector<Level>{{"room_single_light", {0.0f, 10.0f}, {0, 6}, true},
                                             {"box_room_lamp", {0.0f, 8.0f}, {0, 12}, true},
                                             {"ring_room", {-1e9f, 1e9f}, {-1e9f, 1e9f}, false},
                                             {"two_rooms", {0.0f, 5.0f, 10.0f}, {0, 6}, false},
                                             {"three_rooms", {0.0f, 6.0f, 12.0f, 18.0f}, {0, 6}, true},
                                             {"side_room", {0.0f, 10.1f, 13.2f}, {0, 8}, false}}) {
        PlaceOptions o = quick();
        o.refine = true;
        const PlacementResult r =
            run(l.name == "box_room_lamp" ? loadSceneText(BoxRoomLamp, ".", l.name) : shipped(l.name), o);
        REQUIRE(r.parameters.at("adaptive") == "on");
        INFO(l.name << ": " << describe(r));
        REQUIRE(r.probes.size() == l.walls.size() - 1);
        for (size_t k = 0; k + 1 < l.walls.size(); ++k) {
            size_t in = 0;
            for (const auto& p : r.probes) {
                if (!(p.position.x > l.walls[k] && p.position.x < l.walls[k + 1])) continue;
                ++in;
                if (l.walls.size() > 2) {
                    CHECK(p.projection.min.x >= l.walls[k] - 0.25f * r.grid.spacing);
                    CHECK(p.projection.max.x <= l.walls[k + 1] + 0.25f * r.grid.spacing);
                }
                if (l.far) {
                    const float toWall = std::min({p.position.x - l.walls[k], l.walls[k + 1] - p.position.x,
                                                   p.position.z - l.zRange.x, l.zRange.y - p.position.z});
                    CHECK(toWall >= 1.0f - 0.1f * r.grid.spacing);
                }
                CHECK(p.clearance >= 0.5f);
            }
            CHECK(in == 1);
        }
        CHECK(r.parameters.at("lookup") == "box");
        CHECK(r.evaluation.uncoveredFraction < 0.05);
        CHECK(r.rooms.rooms.size() >= l.walls.size() - 1);
    }
}

TEST_CASE("a probe clearance keeps automatic probes off the walls where the rooms allow", "[pipeline]") {
    for (const char* name : {"two_rooms", "three_rooms", "room_pillar"}) {
        const Scene s = shipped(name);
        PlaceOptions o = quick();
        o.refine = true;
        o.probeClearance = 0.5f;
        const PlacementResult r = run(s, o);
        INFO(name << ": " << describe(r));
        CHECK(r.parameters.at("probe_clearance") == std::to_string(0.5f));
        REQUIRE(!r.probes.empty());
        // Every automatic probe, refinement's included: these rooms have clear points near every
        // region (each room is at least 5 m across and 3 m high).
        const EmbreeScene embree(s);
        for (const PlacedProbe& p : r.probes)
            CHECK_FALSE(embree.surfaceWithin(p.position, 0.5f));
    }
}

TEST_CASE("the plain lookup and --merge-error off keep today's behaviour", "[pipeline][decimate]") {
    PlaceOptions o = quick();
    o.decimate = false;
    const PlacementResult all = run(shipped("two_rooms"), o);
    CHECK_FALSE(all.counts.decimated);
    o.lookup = LookupModel::Plain;
    const PlacementResult plain = run(shipped("two_rooms"), o);
    CHECK(plain.evaluation.lookup == LookupModel::Plain);
    CHECK(plain.evaluation.uncoveredFraction == 0.0);
    CHECK(plain.parameters.at("lookup") == "plain");
    // Projection boxes are fitted for probes.json all the same.
    for (const auto& p : plain.probes)
        CHECK(p.projection.volume() > 0.0f);
}

TEST_CASE("an existing probe suppresses the automatic probe that matches it", "[pipeline]") {
    Scene s = shipped("room_single_light");
    // Cluster control on the clusters' own probes (no room selection, no Lloyd): the existing
    // probe next to the cluster's probe drops it.
    PlaceOptions o = quick();
    o.lloyd = false;
    o.decimate = false;
    const PlacementResult plain = run(s, o);
    REQUIRE(plain.probes.size() == 1);
    s.existingProbes.push_back(plain.probes[0].position + glm::vec3(0.3f, 0.0f, 0.2f));
    const PlacementResult r = run(s, o);
    INFO(describe(r));
    REQUIRE(r.probes.size() == 1);
    CHECK(r.probes[0].source == ProbeSource::Existing);
    CHECK(r.counts.droppedForExisting == 1);
    // By default the room's selection starts from an existing probe next to where its own would
    // stand, and adds none beside it.
    Scene t = shipped("room_single_light");
    const PlacementResult alone = run(t, quick());
    REQUIRE(alone.probes.size() == 1);
    t.existingProbes.push_back(alone.probes[0].position + glm::vec3(0.3f, 0.0f, 0.2f));
    const PlacementResult byRoom = run(t, quick());
    INFO(describe(byRoom));
    REQUIRE(byRoom.probes.size() == 1);
    CHECK(byRoom.probes[0].source == ProbeSource::Existing);
}

TEST_CASE("an existing probe's projection box from the scene file is used instead of the fit",
          "[pipeline][decimate]") {
    Scene s = shipped("room_single_light");
    // The artist's box stops 1 m short of the walls on x and z; the fitted one lies on the walls.
    const Box artist{{1.0f, 0.0f, 1.0f}, {9.0f, 3.0f, 5.0f}};
    s.existingProbes = {{5.25f, 1.25f, 3.25f}};
    s.existingProjections = {artist};
    for (LookupModel lookup : {LookupModel::Box, LookupModel::Plain}) {
        PlaceOptions o = quick();
        o.lookup = lookup;
        const PlacementResult r = run(s, o);
        INFO(lookupName(lookup) << ": " << describe(r));
        const auto existing = std::find_if(r.probes.begin(), r.probes.end(), [](const PlacedProbe& p) {
            return p.source == ProbeSource::Existing;
        });
        REQUIRE(existing != r.probes.end());
        CHECK(existing->projection.min == artist.min);
        CHECK(existing->projection.max == artist.max);
        if (lookup == LookupModel::Box) {
            // The evaluation read it through that box: points outside it are not covered by it.
            const size_t k = size_t(existing - r.probes.begin());
            REQUIRE(r.evaluation.boxes.size() == r.probes.size());
            CHECK(r.evaluation.boxes[k].min == artist.min);
            for (size_t v = 0; v < r.evaluation.assigned.size(); ++v)
                if (r.evaluation.covered[v] && r.evaluation.assigned[v] == k)
                    CHECK(artist.contains(r.grid.position(r.validGrid[v])));
        }
    }
    // Without the projection the same probe's box is fitted to the room's walls.
    s.existingProjections.clear();
    const PlacementResult fitted = run(s);
    for (const auto& p : fitted.probes)
        if (p.source == ProbeSource::Existing) CHECK(p.projection.min.x < 0.5f);
}

TEST_CASE("Lloyd refinement never raises the error and stops within its rounds", "[pipeline]") {
    for (const char* name : {"room_single_light", "room_pillar", "two_rooms", "wall_two_lights_door_open",
                             "lift_shaft", "ring_room"}) {
        // On the clusters' own probes: after the rooms' selection Lloyd does not run.
        PlaceOptions o = quick();
        o.decimate = false;
        const PlacementResult r = run(shipped(name), o);
        INFO(name << ": " << describe(r) << ", before " << r.errorBeforeLloyd << " after "
                  << r.evaluation.stats.mean);
        REQUIRE(r.errorBeforeLloyd >= 0);
        CHECK(r.evaluation.stats.mean <= r.errorBeforeLloyd + 1e-12);
        CHECK(r.lloydRounds <= 10);
    }
}

TEST_CASE("the order of grid points does not change the probes; the same seed repeats",
          "[pipeline][device]") {
    const Scene s = shipped("two_rooms");
    const PlacementResult a = run(s);
    PlaceOptions o = quick();
    o.shuffle = true;
    o.shuffleSeed = test::freshSeed();
    INFO("shuffle seed " << o.shuffleSeed);
    const PlacementResult b = run(s, o);
    const PlacementResult c = run(s);
    REQUIRE(a.probes.size() == b.probes.size());
    for (size_t k = 0; k < a.probes.size(); ++k) {
        CHECK(a.probes[k].position == b.probes[k].position);
        CHECK(a.probes[k].members == b.probes[k].members);
        CHECK(a.probes[k].position == c.probes[k].position);
    }
    CHECK(a.evaluation.error == c.evaluation.error);
    // probes.json of two runs with one seed are identical but for timings and memory.
    nlohmann::json ja = probesJson(a, "h"), jc = probesJson(c, "h");
    for (auto* j : {&ja, &jc})
        j->erase("seconds"), j->erase("memory");
    CHECK(ja.dump() == jc.dump());
}

TEST_CASE("PoCL and the float64 reference place the same probes", "[pipeline]") {
    PP_REQUIRE_OPENCL();
    for (const char* name : {"room_single_light", "two_rooms", "lift_shaft"}) {
        const Scene s = shipped(name);
        PlaceOptions o = quick();
        const PlacementResult dev = run(s, o);
        o.device = "reference";
        const PlacementResult ref = run(s, o);
        INFO(name << "\ndevice: " << describe(dev) << "\nreference: " << describe(ref));
        REQUIRE(dev.probes.size() == ref.probes.size());
        for (size_t k = 0; k < dev.probes.size(); ++k)
            CHECK(glm::distance(dev.probes[k].position, ref.probes[k].position) <=
                  dev.grid.spacing * 1.0001f * std::sqrt(3.0f));
    }
}

TEST_CASE("refinement puts a probe in the pillar's shadow and lowers the error", "[pipeline][refine]") {
    const Scene s = shipped("room_pillar");
    PlaceOptions o = quick();
    // On the full grid: with the adaptive grid's points refinement adds no probe here (issue 13's
    // report, an open item).
    o.adaptive = false;
    // Under the box order one probe serves this room to within refinement's minimum gain (mean e
    // 0.22, the shadow a few per cent of the points); the lobe kept at the probe (box-fixed) leaves
    // the shadow badly served, which is the case refinement exists for. The shadow lies within
    // 0.5 m of the pillar on this grid, so the clearance is off.
    o.lookup = LookupModel::BoxFixed;
    o.probeClearance = 0.0f;
    // One probe before refinement, whatever a second one would buy under box-fixed (a corner
    // probe lowers the room's mean by more than the room gain there): refinement is under test.
    o.roomSettings.gain = 1.0;
    const PlacementResult plain = run(s, o);
    o.refine = true;
    const PlacementResult r = run(s, o);
    INFO("without: " << describe(plain) << "\nwith: " << describe(r));
    // In the shadow: the segment to the lamp's centre passes through the pillar.
    const glm::vec3 lamp(5.0f, 2.99f, 3.0f);
    const Box pillar{{6.5f, 0.0f, 2.5f}, {7.5f, 3.0f, 3.5f}};
    auto shadowed = [&](glm::vec3 p) {
        for (int k = 1; k < 200; ++k)
            if (pillar.contains(p + (lamp - p) * (k / 200.0f))) return true;
        return false;
    };
    size_t inShadow = 0, refined = 0;
    for (const auto& p : r.probes) {
        if (p.source != ProbeSource::Refine) continue;
        ++refined;
        CHECK(p.representative == Representative::Refine);
        inShadow += shadowed(p.position);
    }
    CHECK(plain.probes.size() == 1);
    CHECK(std::none_of(plain.probes.begin(), plain.probes.end(),
                       [&](const PlacedProbe& p) { return shadowed(p.position); }));
    CHECK(refined >= 1);
    CHECK(inShadow >= 1);
    CHECK(r.evaluation.stats.mean < plain.evaluation.stats.mean);
    CHECK(r.errorBeforeRefine == Approx(plain.evaluation.stats.mean));
}
