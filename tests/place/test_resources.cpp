// Bounded resources (host/place/resources.hpp): the estimate grows with what a run holds, the
// sizes parse, and a run that would not fit is refused before anything renders.
#include <catch2/catch.hpp>

#include "core/errors.hpp"
#include "evaluate/error.hpp"
#include "place/pipeline.hpp"
#include "place/resources.hpp"
#include "scene/scene_loader.hpp"

using namespace pp;

TEST_CASE("the resource estimate counts features, maps, pixels and the cache per point", "[resources]") {
    ResourceInputs in;
    in.gridPoints = 1000;
    in.batch = 1; // pixels in flight fixed, so that the difference is per point
    in.validPoints = 100;
    const ResourceEstimate a = estimateResources(in);
    in.validPoints = 200;
    const ResourceEstimate b = estimateResources(in);
    // Each valid point holds at least its two evaluation maps and its features.
    const size_t perPoint = (b.memoryBytes - a.memoryBytes) / 100;
    CHECK(perPoint >= 2 * sizeof(float) * EvalFloats + sizeof(float) * (4 + 64 + 36 + 43));
    CHECK(perPoint < 16 * 1024); // the ~12.6 KB per valid point measured in issue 11, plus a little
    CHECK(a.cacheBytes == 0);
    in.cache = true;
    const ResourceEstimate c = estimateResources(in);
    CHECK(c.cacheBytes >= 200 * 2 * sizeof(float) * EvalFloats);
    // Pixels in flight: four more probes of 512x256 in a batch are four more float RGB images.
    in.width = 512, in.height = 256, in.batch = 4;
    const size_t four = estimateResources(in).memoryBytes;
    in.batch = 8;
    CHECK(estimateResources(in).memoryBytes - four == size_t(4) * 3 * sizeof(float) * 512 * 256);
    CHECK(machineMemoryBytes() > (size_t(64) << 20));
}

TEST_CASE("memory sizes parse with units and bad ones name the option", "[resources]") {
    CHECK(parseMemorySize("8G", "--max-memory") == size_t(8) << 30);
    CHECK(parseMemorySize("512M", "--max-memory") == size_t(512) << 20);
    CHECK(parseMemorySize("1.5GiB", "--max-memory") == size_t(3) << 29);
    CHECK(parseMemorySize("2000000000", "--max-memory") == 2000000000u);
    for (const char* bad : {"", "G", "-1G", "nan", "1e400", "8Q", "10", "1e30T"})
        CHECK_THROWS_WITH(parseMemorySize(bad, "--max-memory"), Catch::Contains("--max-memory"));
}

TEST_CASE("a placement estimated beyond --max-memory is refused with the estimate", "[resources][pipeline]") {
    const Scene s = loadScene(PROBEPLACE_SOURCE_DIR "/scenes/two_rooms.json");
    PlaceOptions o;
    o.device = "reference";
    // The runtime's 128 MiB and the bare grid fit; the maps of its valid points do not.
    o.maxMemory = size_t(129) << 20;
    try {
        place(s, o);
        FAIL("expected an InputError");
    } catch (const InputError& e) {
        const std::string m = e.what();
        CHECK_THAT(m, Catch::Contains("two_rooms: grid: the run needs an estimated"));
        CHECK_THAT(m, Catch::Contains("valid points x"));
        CHECK_THAT(m, Catch::Contains("--max-memory is 129.0 MiB"));
    }
}
