// The same probes on every OpenCL platform this process can see and on the float64 reference:
// place() on the three scenes of the golden files (tests/golden), on a generated level with
// textures and on the station's defaults, each device in turn, every probe's position and source
// compared bit for bit. Hidden ([.]): ctest runs each case once as "... (every platform)" with
// OCL_ICD_VENDORS naming build/opencl-vendors (PoCL, Intel's CPU runtime where scripts/setup
// installed it, any other vendor's ICD file in /etc/OpenCL/vendors), CMakeLists.txt. A difference
// names the scene, the two devices and the first probe that differs.
#include <sstream>

#include "place/pipeline.hpp"
#include "place_fixture.hpp"
#include "scene/generator.hpp"

using namespace pp;

namespace {

struct Target {
    std::string selector, name;
};

std::vector<Target> everyDevice() {
    std::vector<Target> out{{"reference", "reference"}};
    for (const DeviceInfo& d : listDevices())
        out.push_back({std::to_string(d.index), d.name + " [" + d.platform + "]"});
    return out;
}

std::string describe(const PlacementResult& r) {
    std::ostringstream s;
    s.precision(9);
    s << r.probes.size() << " probes, " << r.candidates.point.size() << " candidates:";
    for (const PlacedProbe& p : r.probes)
        s << " (" << p.position.x << "," << p.position.y << "," << p.position.z << " " << toString(p.source)
          << ")";
    return s.str();
}

// Places `scene` on every device and checks that each gives the first one's probes.
void sameEverywhere(const std::string& label, const Scene& scene, PlaceOptions o) {
    const std::vector<Target> devices = everyDevice();
    std::vector<PlacementResult> results;
    for (const Target& t : devices) {
        o.device = t.selector;
        results.push_back(place(scene, o));
    }
    for (size_t d = 1; d < devices.size(); ++d) {
        const PlacementResult &a = results[0], &b = results[d];
        INFO(label << ": " << devices[0].name << " gives " << describe(a) << "\n"
                   << devices[d].name << " gives " << describe(b));
        REQUIRE(a.probes.size() == b.probes.size());
        CHECK(a.candidates.point == b.candidates.point);
        for (size_t k = 0; k < a.probes.size(); ++k) {
            INFO("probe " << k);
            CHECK(a.probes[k].position.x == b.probes[k].position.x);
            CHECK(a.probes[k].position.y == b.probes[k].position.y);
            CHECK(a.probes[k].position.z == b.probes[k].position.z);
            CHECK(a.probes[k].source == b.probes[k].source);
        }
    }
}

// The golden files' settings: 32x16 probes at 4 spp over the full grid, no bake.
PlaceOptions goldenOptions() {
    PlaceOptions o;
    o.resolution = glm::ivec2(32, 16);
    o.spp = 4;
    o.adaptive = false;
    return o;
}

} // namespace

TEST_CASE("place gives the same probes on every OpenCL platform and on the reference", "[.][platforms]") {
    const std::vector<Target> devices = everyDevice();
    std::string names;
    for (const Target& t : devices)
        names += " " + t.name + ";";
    WARN("devices:" << names);
    REQUIRE(devices.size() >= 2); // the reference and at least PoCL
    SECTION("room_single_light") {
        sameEverywhere("room_single_light", test::shipped("room_single_light"), goldenOptions());
    }
    SECTION("two_rooms, mean representatives and a budget") {
        PlaceOptions o = goldenOptions();
        o.aggressiveness = 0.3f;
        o.representative = Representative::Mean;
        o.maxProbes = 4;
        sameEverywhere("two_rooms", test::shipped("two_rooms"), o);
    }
    SECTION("wall_two_lights_door_open, no refinement") {
        PlaceOptions o = goldenOptions();
        o.refine = false;
        sameEverywhere("wall_two_lights_door_open", test::shipped("wall_two_lights_door_open"), o);
    }
    SECTION("a generated level with textures, the default adaptive grid") {
        test::TempDir dir("pp_platforms_");
        GeneratorOptions g;
        g.rooms = 2;
        g.seed = 3;
        g.spacing = 1.0f;
        const GeneratedLevel level = generateTexturedLevel(g, dir.path / "level.json");
        dir.write("level.json", level.json);
        PlaceOptions o;
        o.resolution = glm::ivec2(32, 16);
        o.spp = 2;
        sameEverywhere("generated textured level", loadScene(dir.path / "level.json"), o);
    }
}

// The station's default placement (`probeplace place` with no scene: scenes/station.json, every
// default) on every platform. Rendering is most of a run (Embree on the CPU, the same bits on any
// device), so the devices share one memo of the probes rendered: the first device renders them,
// the others run only what the OpenCL device does (features, advection, distances) and the host's
// stages after it, and render only the probes the memo lacks.
TEST_CASE("the station's default placement is the same on every OpenCL platform and on the reference",
          "[.][platforms]") {
    REQUIRE(everyDevice().size() >= 2);
    PlaceOptions o;
    o.renderMemo = std::make_shared<RenderMemo>();
    sameEverywhere("station", test::shipped("station"), o);
}
