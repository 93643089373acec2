// The feature cache: a re-run renders nothing and places the same probes; other render
// settings miss; shards must cover the grid exactly once.
#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include <unistd.h>
#include <xxhash.h>

#include "../cli/cli_run.hpp"
#include "../fixture.hpp"
#include "core/image.hpp"
#include "features/feature_cache.hpp"
#include "output/bake.hpp"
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
    o.spp = 2;
    o.refine = false;
    o.cacheDir = cacheDir.string();
    o.sceneKey = "two_rooms";
    return o;
}

const fs::path kTwoRooms = fs::path(PROBEPLACE_SOURCE_DIR) / "scenes" / "two_rooms.json";

// place() and then the bake stage, at 16x8 without the denoiser (its own tests are in
// tests/output/test_bake.cpp): what the CLI's place command does.
PlacementResult placeBaked(const Scene& s, const PlaceOptions& o) {
    PlacementResult r = place(s, o);
    BakeSettings b = bakeSettingsFrom(s.render);
    b.resolution = {16, 8};
    b.denoise = DenoiseMode::Off;
    bakeStage(s, b, r);
    return r;
}

// two_rooms placed once with 16x8 bakes into a fresh folder (name + pid under the temp folder),
// the outputs written to dir/a: where the bake-cache tests start.
struct BakedTwoRooms {
    fs::path dir;
    Scene s = loadScene(kTwoRooms);
    PlaceOptions o;
    PlacementResult first;
    explicit BakedTwoRooms(const std::string& name)
        : dir(fs::temp_directory_path() / (name + std::to_string(::getpid()))) {
        fs::remove_all(dir);
        o = cachedTwoRooms(dir / "cache");
        o.lloyd = false;
        first = placeBaked(s, o);
        REQUIRE(first.probes.size() >= 2);
        writeOutputs(dir / "a", first, "h");
    }
    ~BakedTwoRooms() { fs::remove_all(dir); }
};

} // namespace

TEST_CASE("a re-run from the feature cache renders nothing and places the same probes", "[features][cache]") {
    const fs::path dir = fs::temp_directory_path() / ("probeplace-cache-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    const Scene s = loadScene(kTwoRooms);
    PlaceOptions o = cachedTwoRooms(dir);
    o.batchProbes = 500; // several shards of 4,096 would need a bigger grid; the batch does not matter
    const PlacementResult first = place(s, o);
    REQUIRE_FALSE(first.fromCache);
    CHECK(first.counts.rendered == first.counts.probePoints);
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
    const BakedTwoRooms t("probeplace-bake-");
    const auto& [dir, s, o, first] = t;
    CHECK(first.counts.bakedRendered.value() == first.probes.size());
    const PlacementResult again = placeBaked(s, o);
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
    const PlacementResult third = placeBaked(s, edited);
    CHECK(third.probes.size() == first.probes.size() + 1);
    CHECK(third.counts.bakedRendered.value() == 1);
}

TEST_CASE("a damaged baked probe in the cache is baked again, never copied", "[features][cache]") {
    const BakedTwoRooms t("probeplace-bakesum-");
    const auto& [dir, s, o, first] = t;
    // Each cache file is the output's EXR followed by the XXH3-64 of its bytes.
    std::vector<fs::path> files;
    for (size_t k = 0; k < first.baked.size(); ++k) {
        const fs::path file = first.baked[k].cached;
        const std::string bytes = test::readText(file),
                          exr = test::readText(dir / "a" / report::bakedName(k));
        REQUIRE(bytes.size() == exr.size() + 8);
        CHECK(bytes.substr(0, exr.size()) == exr);
        uint64_t stored = 0;
        std::memcpy(&stored, bytes.data() + exr.size(), 8);
        CHECK(stored == XXH3_64bits(exr.data(), exr.size()));
        files.push_back(file);
    }
    // Any flipped bit of the first file, header, pixels or checksum, fails the check.
    const std::string good = test::readText(files[0]);
    size_t caught = 0;
    for (size_t k = 0; k < good.size(); ++k) {
        std::string bad = good;
        bad[k] = char(bad[k] ^ (1 << (k % 8)));
        std::ofstream(files[0], std::ios::binary | std::ios::trunc) << bad;
        std::string why;
        caught += !bakeCacheSound(files[0], &why) && why == "checksum mismatch";
    }
    CHECK(caught == good.size());
    std::ofstream(files[0], std::ios::binary | std::ios::trunc)
        << good.substr(0, good.size() - 3); // cut short
    CHECK_FALSE(bakeCacheSound(files[0]));
    std::string bad = good;
    bad[bad.size() / 2] ^= 0x10;
    std::ofstream(files[0], std::ios::binary | std::ios::trunc) << bad;
    CHECK_THROWS(restoreBake(files[0], dir / "never.exr"));
    CHECK_FALSE(fs::exists(dir / "never.exr"));

    // place bakes the damaged probe again, says so, and the outputs hold the clean run's pixels
    // (the EXR's capture date differs).
    const PlacementResult again = placeBaked(s, o);
    CHECK(again.counts.bakedRendered.value() == 1);
    CHECK(again.counts.bakedFromCache.value() == first.probes.size() - 1);
    CHECK(std::any_of(again.skipped.begin(), again.skipped.end(), [&](const auto& k) {
        return k.what == "bake cache file" &&
               k.why == files[0].filename().string() + ": checksum mismatch; baked again";
    }));
    writeOutputs(dir / "b", again, "h");
    for (size_t k = 0; k < first.probes.size(); ++k)
        CHECK(readImage(dir / "a" / report::bakedName(k)).pixels ==
              readImage(dir / "b" / report::bakedName(k)).pixels);
    // Rewritten: the new output's bytes under a sound checksum.
    CHECK(bakeCacheSound(files[0]));
    const std::string rewritten = test::readText(files[0]);
    CHECK(rewritten.substr(0, rewritten.size() - 8) == test::readText(dir / "b" / report::bakedName(0)));
    CHECK(placeBaked(s, o).counts.bakedFromCache.value() == first.probes.size());
}

namespace {

// The 9-point cache of the shard tests, in two shards and with a plan.
struct SmallCache {
    Grid g;
    std::vector<uint32_t> order{0, 1, 2, 4, 5, 6, 7, 8, 9};
    FeatureSet f;
    EvalMaps m;
    SmallCache() {
        g.dims = {5, 1, 2};
        g.spacing = 0.5f;
        g.state.assign(g.size(), PointState::Valid);
        g.state[3] = PointState::InsideGeometry;
        f.resize(order.size());
        m.resize(order.size());
        for (size_t k = 0; k < f.light.size(); ++k)
            f.light[k] = float(k);
        for (size_t k = 0; k < m.filtered.size(); ++k)
            m.filtered[k] = float(k % 97);
    }
    void write(const FeatureCache& c) const {
        c.writeGrid(g, order);
        c.writeShard(0, 4, f, m);
        c.writeShard(4, 9, f, m);
        c.writePlan({2, order.size()});
    }
};

// Rewrites a file with its checksum made right again: the damage then has to be caught by the
// range checks alone.
void reseal(const fs::path& file, std::string body) {
    const uint64_t sum = XXH3_64bits(body.data(), body.size());
    body.append(reinterpret_cast<const char*>(&sum), 8);
    std::ofstream(file, std::ios::binary | std::ios::trunc) << body;
}

} // namespace

TEST_CASE("a damaged byte anywhere in a cache file never gives other data", "[features][cache]") {
    const fs::path dir = fs::temp_directory_path() / ("probeplace-damage-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    const SmallCache sc;
    const FeatureCache cache(dir, "k");
    sc.write(cache);
    CachedProbes clean;
    REQUIRE(cache.load(clean, sc.f.settings));
    std::mt19937 rng(unsigned(test::freshSeed()));
    INFO("seed " << test::freshSeed());
    size_t tried = 0, loadedSame = 0;
    for (const auto& entry : std::vector<fs::directory_entry>(fs::directory_iterator(dir / "k"), {})) {
        const fs::path file = entry.path();
        const std::string good = test::readText(file);
        // Every byte of the small files and of the shards' headers and tails; a sample of the maps.
        std::vector<size_t> at;
        for (size_t k = 0; k < good.size(); ++k)
            if (good.size() < 8192 || k < 1024 || k + 64 >= good.size()) at.push_back(k);
        for (int k = 0; k < 300; ++k)
            at.push_back(std::uniform_int_distribution<size_t>(0, good.size() - 1)(rng));
        for (size_t k : at) {
            std::string bad = good;
            bad[k] = char(bad[k] ^ (1 << (k % 8)));
            std::ofstream(file, std::ios::binary | std::ios::trunc) << bad;
            CachedProbes cp;
            CacheScan scan;
            bool loaded = false;
            REQUIRE_NOTHROW(loaded = cache.load(cp, sc.f.settings, &scan));
            ++tried;
            if (!loaded) {
                CHECK_FALSE(scan.notes.empty()); // a miss says which file and why
                continue;
            }
            // Only plan.bin may be damaged and still load: it holds no data.
            INFO(file.filename().string() << " byte " << k);
            CHECK(file.filename() == "plan.bin");
            CHECK_FALSE(scan.plan);
            CHECK(cp.validGrid == clean.validGrid);
            CHECK(cp.features.light == clean.features.light);
            CHECK(cp.maps.filtered == clean.maps.filtered);
            ++loadedSame;
        }
        std::ofstream(file, std::ios::binary | std::ios::trunc) << good;
    }
    CHECK(tried > 1000);
    CHECK(loadedSame > 0);
    CachedProbes back;
    CHECK(cache.load(back, sc.f.settings));
    fs::remove_all(dir);
}

TEST_CASE("grid.bin indices and counts are range-checked even under a good checksum", "[features][cache]") {
    const fs::path dir = fs::temp_directory_path() / ("probeplace-ranges-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    const SmallCache sc;
    const FeatureCache cache(dir, "k");
    sc.write(cache);
    const fs::path grid = dir / "k" / "grid.bin";
    const std::string good = test::readText(grid);
    const std::string body = good.substr(0, good.size() - 8);
    Grid g;
    std::vector<uint32_t> valid;
    std::string why;
    // The last valid[] entry past the grid (the heap overflow the pipeline once wrote through).
    std::string past = body;
    const uint32_t beyond = 1000;
    std::memcpy(past.data() + past.size() - 4, &beyond, 4);
    reseal(grid, past);
    CHECK_FALSE(cache.loadGrid(g, valid, &why));
    CHECK(why.find("entry 8 ") != std::string::npos);
    CachedProbes cp;
    CHECK_FALSE(cache.load(cp, sc.f.settings));
    // A count of 2^64 - 1 is refused before anything is sized by it.
    std::string huge = body;
    const uint64_t all = ~uint64_t(0);
    std::memcpy(huge.data() + huge.size() - 4 * sc.order.size() - 8, &all, 8);
    reseal(grid, huge);
    CHECK_NOTHROW(cache.loadGrid(g, valid, &why));
    CHECK(why.find("count") != std::string::npos);
    // A point state outside the enum.
    std::string state = body;
    state[8 + 4 + 1 + 12 + 4 + 12 + 8] = char(77);
    reseal(grid, state);
    CHECK_FALSE(cache.loadGrid(g, valid, &why));
    CHECK(why.find("out of range") != std::string::npos);
    reseal(grid, body);
    CHECK(cache.loadGrid(g, valid, &why));
    fs::remove_all(dir);
}

TEST_CASE("stray files are ignored with a note and old temporaries are removed", "[features][cache]") {
    const fs::path dir = fs::temp_directory_path() / ("probeplace-stray-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    const SmallCache sc;
    const FeatureCache cache(dir, "k");
    sc.write(cache);
    std::ofstream(dir / "k" / "shard-zz.bin") << "stray";
    const fs::path old = dir / "k" / ".shard-00000000-00000004.tmp4242-0.bin",
                   young = dir / "k" / ".grid.tmp4243-0.bin";
    std::ofstream(old) << "half";
    std::ofstream(young) << "half";
    fs::last_write_time(old, fs::file_time_type::clock::now() - std::chrono::hours(1));
    CachedProbes cp;
    CacheScan scan;
    CHECK(cache.load(cp, sc.f.settings, &scan));
    REQUIRE(scan.notes.size() == 1);
    CHECK(scan.notes[0].find("shard-zz.bin: not a feature-cache file") != std::string::npos);
    CHECK_FALSE(fs::exists(old));
    CHECK(fs::exists(young)); // may belong to a writer at work
    fs::remove_all(dir);
}

TEST_CASE("place re-renders past a damaged shard to the clean run's probes, and rewrites it",
          "[features][cache]") {
    const fs::path dir = fs::temp_directory_path() / ("probeplace-redo-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    const Scene s = loadScene(kTwoRooms);
    PlaceOptions o = cachedTwoRooms(dir);
    o.lloyd = false;
    const PlacementResult first = place(s, o);
    REQUIRE_FALSE(first.fromCache);
    fs::path shard;
    for (const auto& e : fs::directory_iterator(first.cacheFolder))
        if (e.path().filename().string().rfind("shard-", 0) == 0) shard = e.path();
    REQUIRE_FALSE(shard.empty());
    std::string bytes = test::readText(shard);
    bytes[bytes.size() / 2] ^= 0x10;
    std::ofstream(shard, std::ios::binary | std::ios::trunc) << bytes;
    const PlacementResult second = place(s, o);
    CHECK_FALSE(second.fromCache);
    CHECK(std::any_of(second.skipped.begin(), second.skipped.end(), [](const auto& k) {
        return k.what == "feature cache file" && k.why.find("checksum mismatch") != std::string::npos;
    }));
    REQUIRE(second.probes.size() == first.probes.size());
    for (size_t k = 0; k < first.probes.size(); ++k)
        CHECK(second.probes[k].position == first.probes[k].position);
    CHECK(place(s, o).fromCache); // written anew
    fs::remove_all(dir);
}
