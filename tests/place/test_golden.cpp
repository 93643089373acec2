// Golden probes.json files: a refactoring must not change what `place` writes. Three small
// shipped scenes run through the real binary and are compared with tests/golden/<name>.json
// bit for bit, apart from what differs between two runs of the same build (seconds, memory,
// the device's name, the scene's path).
//
// When a change of behaviour is intended (a new default, a better representative), regenerate
// them with the new binary and commit the files with the change that moves them:
//   PROBEPLACE_REGENERATE_GOLDEN=1 build/probeplace_tests "[golden]"
// then look at `git diff tests/golden/` to see that only what you meant to change moved.
#include <cstdlib>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "../cli/cli_run.hpp"
#include "../fixture.hpp"

namespace fs = std::filesystem;

namespace {

const fs::path goldenDir = fs::path(PROBEPLACE_SOURCE_DIR) / "tests" / "golden";

// What two runs of one build on PoCL or the reference may differ in.
nlohmann::json stable(nlohmann::json j) {
    for (const char* k : {"seconds", "memory", "device"})
        j.erase(k);
    // scene.file is relative to the output folder, so it names where this checkout and the temporary folder
    // are.
    if (j.contains("scene") && j["scene"].is_object()) j["scene"].erase("file");
    return j;
}

void compareWithGolden(const std::string& name, const std::string& args) {
    const fs::path out =
        fs::temp_directory_path() / ("probeplace-golden-" + std::to_string(::getpid())) / name;
    fs::remove_all(out);
    const pp::test::CliResult r = pp::test::runCli(args + " --no-cache -o '" + out.string() + "'",
                                                   "PROBEPLACE_DEVICE=" + pp::test::deviceSelector());
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const nlohmann::json fresh = stable(nlohmann::json::parse(pp::test::readText(out / "probes.json")));
    const fs::path golden = goldenDir / (name + ".json");
    if (const char* regen = std::getenv("PROBEPLACE_REGENERATE_GOLDEN"); regen && *regen == '1') {
        std::ofstream(golden) << fresh.dump(2) << "\n";
        WARN("regenerated " << golden.string());
        return;
    }
    const std::string text = pp::test::readText(golden);
    REQUIRE_FALSE(text.empty());
    // Compared as text: doubles are written with all their digits, so equal text is equal bits.
    const std::string want = nlohmann::json::parse(text).dump(2), got = fresh.dump(2);
    if (want != got) {
        // Name the first top-level part that moved, so a failure says where to look.
        const nlohmann::json w = nlohmann::json::parse(text);
        for (const auto& [k, v] : w.items())
            if (!fresh.contains(k) || fresh[k] != v)
                FAIL_CHECK(name << ": '" << k << "' differs from " << golden);
    }
    CHECK(want == got);
    fs::remove_all(out);
}

} // namespace

TEST_CASE("place gives the golden probes.json on three small shipped scenes", "[pipeline][golden][device]") {
    const std::string dev = pp::test::deviceSelector();
    if (dev != "cpu" && dev != "reference") {
        WARN("skipped: the golden files hold PoCL's and the reference's bits, not " << dev << "'s");
        return;
    }
    const std::string scenes = PROBEPLACE_SOURCE_DIR "/scenes/";
    // The full grid (--no-adaptive): these files pin the paper's pipeline, bit for bit.
    const std::string small = " --resolution 32x16 --spp 4 --no-adaptive";
    SECTION("room_single_light: medoid, Lloyd, refinement") {
        compareWithGolden("room_single_light",
                          "place '" + scenes + "room_single_light.json'" + small + " --bake-resolution 0x0");
    }
    SECTION("two_rooms: mean representatives, a budget, an artist's edits") {
        compareWithGolden("two_rooms", "place '" + scenes + "two_rooms.json'" + small +
                                           " --bake-resolution 0x0 --aggressiveness 0.3 --representative mean"
                                           " --max-probes 4 --edits '" +
                                           goldenDir.string() + "/two_rooms.edits.json'");
    }
    SECTION("wall_two_lights_door_open: no refinement, a small bake") {
        compareWithGolden("wall_two_lights_door_open", "place '" + scenes +
                                                           "wall_two_lights_door_open.json'" + small +
                                                           " --no-refine --bake-resolution 16x8");
    }
}
