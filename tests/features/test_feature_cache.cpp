// The feature cache: a re-run renders nothing and places the same probes; other render
// settings miss; shards must cover the grid exactly once.
#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "../cli/cli_run.hpp"
#include "../fixture.hpp"
#include "core/image.hpp"
#include "features/feature_cache.hpp"
#include "output/outputs.hpp"
#include "output/report.hpp"
#include "place/pipeline.hpp"
#include "scene/scene_loader.hpp"

using namespace pp;
namespace fs = std::filesystem;

namespace {

// two_rooms at 2 spp, refinement off (it has its own test), the cache in cacheDir, no bake.
PlaceOptions cachedTwoRooms(const fs::path& cacheDir) {
    PlaceOptions o;
    o.device = test::deviceSelector();
    o.bakeResolution = {0, 0};
    o.spp = 2;
    o.refine = false;
    o.cacheDir = cacheDir.string();
    o.sceneKey = "two_rooms";
    return o;
}

const fs::path kTwoRooms = fs::path(PROBEPLACE_SOURCE_DIR) / "scenes" / "two_rooms.json";

} // namespace

TEST_CASE("a re-run from the feature cache renders nothing and places the same probes", "[features][cache]") {
    const fs::path dir = fs::temp_directory_path() / ("probeplace-cache-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    const Scene s = loadScene(kTwoRooms);
    PlaceOptions o = cachedTwoRooms(dir);
    o.batchProbes = 500; // several shards of 4,096 would need a bigger grid; the batch does not matter
    const PlacementResult first = place(s, o);
    REQUIRE_FALSE(first.fromCache);
    CHECK(first.counts.rendered == first.counts.valid);
    const PlacementResult again = place(s, o);
    CHECK(again.fromCache);
    CHECK(again.counts.rendered == 0);
    CHECK(again.seconds("render") == 0.0);
    REQUIRE(again.probes.size() == first.probes.size());
    for (size_t k = 0; k < first.probes.size(); ++k)
        CHECK(again.probes[k].position == first.probes[k].position);
    CHECK(again.evaluation.error == first.evaluation.error);

    // Other placement parameters still hit; another render setting misses.
    PlaceOptions other = o;
    other.aggressiveness = 0.5f;
    CHECK(place(s, other).fromCache);
    PlaceOptions spp = o;
    spp.spp = 3;
    CHECK_FALSE(place(s, spp).fromCache);

    // A shard missing: the cache is not used (and is written anew).
    const fs::path folder = first.cacheFolder;
    size_t removed = 0;
    for (const auto& e : fs::directory_iterator(folder))
        if (e.path().filename().string().rfind("shard-", 0) == 0 && !removed++) fs::remove(e.path());
    REQUIRE(removed == 1);
    FeatureCache cache(dir, fs::path(folder).filename().string());
    CachedProbes cp;
    CHECK_FALSE(cache.load(cp, o.features));
    CHECK_FALSE(place(s, o).fromCache);
    CHECK(cache.load(cp, o.features));
    fs::remove_all(dir);
}

TEST_CASE("a feature cache that cannot be written is skipped with a note, not an error",
          "[features][cache]") {
    const Scene s = loadScene(kTwoRooms);
    PlaceOptions o = cachedTwoRooms("/proc/probeplace-no-such-folder"); // nobody can create folders there
    o.lloyd = false;
    PlacementResult r;
    REQUIRE_NOTHROW(r = place(s, o));
    CHECK_FALSE(r.probes.empty());
    const bool noted = std::any_of(r.skipped.begin(), r.skipped.end(), [](const auto& k) {
        return k.what == "feature cache" && k.why.find("not written") != std::string::npos;
    });
    CHECK(noted);
}

TEST_CASE("shards written apart merge into one cache", "[features][cache]") {
    const fs::path dir = fs::temp_directory_path() / ("probeplace-shards-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    Grid g;
    g.dims = {5, 1, 2};
    g.spacing = 0.5f;
    g.state.assign(g.size(), PointState::Valid);
    g.state[3] = PointState::InsideGeometry;
    std::vector<uint32_t> order{0, 1, 2, 4, 5, 6, 7, 8, 9};
    FeatureSet f;
    f.resize(order.size());
    EvalMaps m;
    m.resize(order.size());
    for (size_t k = 0; k < f.light.size(); ++k)
        f.light[k] = float(k);
    for (size_t k = 0; k < m.filtered.size(); ++k)
        m.filtered[k] = float(k % 97);
    FeatureCache cache(dir, "k");
    cache.writeGrid(g, order);
    // Two "machines" write their ranges; the order of writing does not matter.
    cache.writeShard(4, 9, f, m);
    CachedProbes cp;
    CHECK_FALSE(cache.load(cp, f.settings)); // [0, 4) missing
    cache.writeShard(0, 4, f, m);
    REQUIRE(cache.load(cp, f.settings));
    CHECK(cp.validGrid == order);
    CHECK(cp.grid.state == g.state);
    CHECK(cp.features.light == f.light);
    CHECK(cp.maps.filtered == m.filtered);
    CHECK(cp.maps.raw == m.raw);
    CHECK(cp.maps.filteredNorm == m.filteredNorm);
    // Shards on page boundaries are mapped, not copied (4 maps of 6 KiB are 6 pages of 4 KiB);
    // writing to the loaded maps never reaches the files.
    if (::sysconf(_SC_PAGESIZE) == 4096) CHECK(cp.maps.filtered.viewing());
    cp.maps.filtered[5] = -1.0f;
    const EvalMaps copy = cp.maps;
    CHECK_FALSE(copy.filtered.viewing());
    CHECK(copy.filtered[5] == -1.0f);
    CachedProbes reloaded;
    REQUIRE(cache.load(reloaded, f.settings));
    CHECK(reloaded.maps.filtered == m.filtered);
    // A shard that starts off a page boundary (3 maps = 18 KiB) is read instead, to the same values.
    FeatureCache odd(dir, "odd");
    odd.writeGrid(g, order);
    odd.writeShard(0, 3, f, m);
    odd.writeShard(3, 9, f, m);
    CachedProbes cpOdd;
    REQUIRE(odd.load(cpOdd, f.settings));
    CHECK_FALSE(cpOdd.maps.filtered.viewing());
    CHECK(cpOdd.maps.filtered == m.filtered);
    CHECK(cpOdd.maps.raw == m.raw);
    // A shard whose header lies about its layout, or that lost its tail, is a miss, not a crash.
    {
        FeatureCache bad(dir, "bad");
        bad.writeGrid(g, order);
        bad.writeShard(0, 9, f, m);
        const fs::path shard = dir / "bad" / "shard-00000000-00000009.bin";
        REQUIRE(fs::exists(shard));
        const std::string good = test::readText(shard);
        // rawOffset sits after magic (8), key (4 + 3), range (16), four ints (16) and two floats (8).
        std::string lying = good;
        const uint64_t huge = ~uint64_t(0) - 4096;
        std::memcpy(lying.data() + 8 + 4 + 3 + 16 + 16 + 8, &huge, 8);
        std::ofstream(shard, std::ios::binary | std::ios::trunc) << lying;
        CachedProbes cpBad;
        bool loaded = true;
        CHECK_NOTHROW(loaded = bad.load(cpBad, f.settings));
        CHECK_FALSE(loaded);
        std::ofstream(shard, std::ios::binary | std::ios::trunc) << good.substr(0, good.size() - 100);
        CHECK_FALSE(bad.load(cpBad, f.settings));
        std::ofstream(shard, std::ios::binary | std::ios::trunc) << good;
        CHECK(bad.load(cpBad, f.settings));
    }
    // A shard of another key is not mixed in.
    FeatureCache otherKey(dir, "other");
    CHECK_FALSE(otherKey.load(cp, f.settings));
    fs::remove_all(dir);
}

TEST_CASE("a re-run bakes only the probes at new positions, to the same bits", "[features][cache]") {
    const fs::path dir = fs::temp_directory_path() / ("probeplace-bake-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    const Scene s = loadScene(kTwoRooms);
    PlaceOptions o = cachedTwoRooms(dir / "cache");
    o.bakeResolution = {16, 8};
    o.lloyd = false;
    const PlacementResult first = place(s, o);
    REQUIRE(first.probes.size() >= 2);
    CHECK(first.counts.bakedRendered.value() == first.probes.size());
    writeOutputs(dir / "a", first, "h");
    const PlacementResult again = place(s, o);
    CHECK(again.counts.bakedRendered.value() == 0);
    CHECK(again.counts.bakedFromCache.value() == first.probes.size());
    writeOutputs(dir / "b", again, "h");
    for (size_t k = 0; k < first.probes.size(); ++k) {
        const std::string name = report::bakedName(k);
        CHECK(test::readText(dir / "a" / name) == test::readText(dir / "b" / name));
        CHECK(readImage(dir / "b" / name).width == 16);
    }
    // An artist adds one probe: only it is rendered; the others come from the cache.
    PlaceOptions edited = o;
    edited.edits =
        Edits{"edits.json", s.name, {Edit{Edit::Op::Add, first.grid.position(first.validGrid[0])}}};
    const PlacementResult third = place(s, edited);
    CHECK(third.probes.size() == first.probes.size() + 1);
    CHECK(third.counts.bakedRendered.value() == 1);
    fs::remove_all(dir);
}
