// Bounded resources (host/place/resources.hpp): the estimate grows with what a run holds, the
// sizes parse, and a run that would not fit is refused before anything renders.
#include <algorithm>
#include <cmath>

#include <catch2/catch.hpp>

#include "core/errors.hpp"
#include "evaluate/error.hpp"
#include "grid/validity.hpp"
#include "place/pipeline.hpp"
#include "place/resources.hpp"
#include "render/embree_scene.hpp"
#include "scene/scene_loader.hpp"

using namespace pp;

namespace {

// The message of the InputError that f throws; the case fails when f throws none.
template <class F> std::string inputErrorOf(F&& f) {
    try {
        f();
    } catch (const InputError& e) {
        return e.what();
    }
    FAIL("expected an InputError");
    return {};
}

} // namespace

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
    const std::string m = inputErrorOf([&] { place(s, o); });
    CHECK_THAT(m, Catch::Contains("two_rooms: grid: the run needs an estimated"));
    CHECK_THAT(m, Catch::Contains("valid points x"));
    CHECK_THAT(m, Catch::Contains("--max-memory is 129.0 MiB"));
}

TEST_CASE("the adaptive grid is held to the memory of what it renders, round by round",
          "[resources][pipeline]") {
    const Scene s = loadScene(PROBEPLACE_SOURCE_DIR "/scenes/two_rooms.json");
    PlaceOptions o;
    o.device = "reference";
    o.spp = 1;
    const PlacementResult free = place(s, o);
    const size_t rendered = free.counts.rendered, valid = free.counts.valid;
    REQUIRE(rendered < valid);
    // The estimate it was held to is that of its rendered points; the full grid's is larger.
    PlaceOptions full = o;
    full.adaptive = false;
    const size_t fullEstimate = place(s, full).estimatedMemoryBytes;
    REQUIRE(free.estimatedMemoryBytes < fullEstimate);
    // A limit between the two: the adaptive run goes through, the full grid is refused up front.
    o.maxMemory = full.maxMemory = (free.estimatedMemoryBytes + fullEstimate) / 2;
    CHECK(place(s, o).counts.rendered == rendered);
    CHECK_THROWS_WITH(place(s, full), Catch::Contains("two_rooms: grid: the run needs an estimated"));
    // A limit the coarse lattice fits but the refined rounds do not: refused before the round
    // that would not fit is rendered, naming the adaptive grid and its rendered points.
    o.maxMemory = free.estimatedMemoryBytes - 1;
    const std::string m = inputErrorOf([&] { place(s, o); });
    CHECK_THAT(m, Catch::Contains("two_rooms: adaptive grid: the run needs an estimated"));
    CHECK_THAT(m, Catch::Contains("rendered points x"));
}

TEST_CASE("the lattice check samples only when the lattice could not fit, and refuses on the sample's "
          "lower bound",
          "[resources]") {
    ResourceInputs in;
    in.gridPoints = 1'000'000; // 12 GiB if every point were valid
    const size_t limit = size_t(1) << 30;
    size_t calls = 0;
    const auto share = [&](size_t valid) {
        return [&calls, valid](size_t n) {
            ++calls;
            return ValiditySample{n, std::min(valid, n)};
        };
    };
    // A lattice that fits as a whole is not sampled.
    ResourceInputs small = in;
    small.gridPoints = 10'000;
    CHECK_NOTHROW(checkLattice(small, limit, "s: grid", share(4096)));
    CHECK(calls == 0);
    // No sampled point valid: nothing but the lattice itself, which fits.
    CHECK_NOTHROW(checkLattice(in, limit, "s: grid", share(0)));
    CHECK(calls == 1);
    // 20 of 4,096: at least about 0.2 % valid, 2,000 points, 25 MiB: fits.
    CHECK_NOTHROW(checkLattice(in, limit, "s: grid", share(20)));
    // Every sampled point valid: at least 99.6 % of a million points do not fit in 1 GiB.
    CHECK_THROWS_WITH(checkLattice(in, limit, "s: grid", share(4096)),
                      Catch::Contains("s: grid: the run needs an estimated") &&
                          Catch::Contains("of 1000000 lattice points, 4096 of 4096 sampled pass the validity "
                                          "rules, so at least 99.6 % are valid") &&
                          Catch::Contains("--max-memory is 1.00 GiB"));
    // Half of them: refused too (at least 46.9 %, about 5.6 GiB).
    CHECK_THROWS_WITH(checkLattice(in, limit, "s: grid", share(2048)), Catch::Contains("at least 46.9 %"));
    // Mostly outside the level (a grid box 100 km tall): refused as such, whatever is valid.
    const auto outside = [](size_t n) { return ValiditySample{n, 2, n - 100}; };
    CHECK_THROWS_WITH(checkLattice(in, limit, "s: grid", outside),
                      Catch::Contains("s: grid: the grid box reaches far outside the level") &&
                          Catch::Contains("3996 of 4096 sampled") &&
                          Catch::Contains("expected a grid box around the level"));
    const auto halfOutside = [](size_t n) { return ValiditySample{n, 0, n / 2 - 200}; };
    CHECK_NOTHROW(checkLattice(in, limit, "s: grid", halfOutside)); // under half, at its lower bound
    // Without a sampler (player starts) only the lattice's own bytes are checked.
    CHECK_NOTHROW(checkLattice(in, limit, "s: grid", nullptr));
    in.gridPoints = 100'000'000; // 2.2 GiB of lattice state alone
    CHECK_THROWS_WITH(checkLattice(in, limit, "s: grid", nullptr), Catch::Contains("100000000 grid points"));
}

TEST_CASE("the validity sample agrees with buildGrid", "[resources]") {
    // two_rooms with its grid box a metre past the walls: some points are outside the rooms
    // (inside geometry, by the back faces they see) or too close to a wall.
    Scene s = loadScene(PROBEPLACE_SOURCE_DIR "/scenes/two_rooms.json");
    s.grid.min -= glm::vec3(1.0f);
    s.grid.max += glm::vec3(1.0f);
    const EmbreeScene embree(s);
    const Grid built = buildGrid(s, embree);
    const Grid layout = gridLayout(s);
    REQUIRE(s.playerStarts.empty()); // reachability is not sampled
    const size_t valid = countStates(built).valid;
    REQUIRE(valid > 0);
    REQUIRE(valid < built.size());
    // Every point sampled: exactly buildGrid's count.
    const ValiditySample all = sampleValidity(s, embree, layout, layout.size() + 1);
    CHECK(all.sampled == layout.size());
    CHECK(all.valid == valid);
    // A sample of 1,000: the same points every time, and within 4.5 standard errors of the share.
    const ValiditySample a = sampleValidity(s, embree, layout, 1000),
                         b = sampleValidity(s, embree, layout, 1000);
    CHECK(a.sampled == 1000);
    CHECK(a.valid == b.valid);
    const double p = double(valid) / double(built.size());
    CHECK(std::abs(double(a.valid) / 1000.0 - p) < 4.5 * std::sqrt(p * (1 - p) / 1000.0));
}
