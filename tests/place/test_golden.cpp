// Golden probes.json files: a refactoring must not change what `place` writes. Three small
// shipped scenes run through the real binary and are compared with tests/golden/<name>.json:
// every key, string, integer and probe the same, every other number within a relative 1e-5,
// apart from what differs between two runs of the same build (seconds, memory, the device's
// name, the scene's path). The tolerance is for the CPU, not the code: the vectorised loops are
// compiled for AVX-512, AVX2 and the baseline, and the loader picks one per machine, so two
// machines differ in the last bits (a box face at 10 on one is 9.999999 on another).
//
// When a change of behaviour is intended (a new default, a better representative), regenerate
// them with the new binary and commit the files with the change that moves them:
//   PROBEPLACE_REGENERATE_GOLDEN=1 build/probeplace_tests "[golden]"
// then look at `git diff tests/golden/` to see that only what you meant to change moved.
#include <algorithm>
#include <cmath>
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

// A candidate's particle count, which may differ by one between PoCL's float32 advection and the
// reference's float64 one: a particle that ends on a cell boundary (wall_two_lights_door_open: one
// of 1,440 goes to the neighbouring candidate; every probe and error the same).
bool particleCount(const std::string& at) {
    return at.rfind("/candidates/", 0) == 0 && at.size() > 10 && at.substr(at.size() - 10) == "/particles";
}

// The first place where two documents differ beyond the tolerance, as a JSON pointer; empty where
// none.
std::string firstDifference(const nlohmann::json& want, const nlohmann::json& got,
                            const std::string& at = "") {
    if (want.is_number_integer() && got.is_number_integer() && particleCount(at))
        return std::abs(want.get<int64_t>() - got.get<int64_t>()) <= 1 ? "" : at;
    if (want.is_number_float() || got.is_number_float()) {
        if (!want.is_number() || !got.is_number()) return at;
        const double a = want.get<double>(), b = got.get<double>();
        const double scale = std::max({1.0, std::abs(a), std::abs(b)});
        return std::abs(a - b) <= 1e-5 * scale ? "" : at;
    }
    if (want.type() != got.type() || want.size() != got.size()) return at.empty() ? "/" : at;
    if (want.is_object()) {
        for (const auto& [k, v] : want.items()) {
            if (!got.contains(k)) return at + "/" + k;
            if (std::string d = firstDifference(v, got[k], at + "/" + k); !d.empty()) return d;
        }
        return "";
    }
    if (want.is_array()) {
        for (size_t i = 0; i < want.size(); ++i)
            if (std::string d = firstDifference(want[i], got[i], at + "/" + std::to_string(i)); !d.empty())
                return d;
        return "";
    }
    return want == got ? "" : (at.empty() ? "/" : at);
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
    const nlohmann::json want = nlohmann::json::parse(text);
    const std::string where = firstDifference(want, fresh);
    INFO(name << ": differs from " << golden.string() << " at " << where);
    CHECK(where.empty());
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
    // The full grid (--no-adaptive): these files pin the paper's pipeline.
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
    // The bake without the denoiser, which a machine may or may not have (tests/output/test_bake.cpp).
    SECTION("wall_two_lights_door_open: no refinement, a small bake") {
        compareWithGolden("wall_two_lights_door_open",
                          "place '" + scenes + "wall_two_lights_door_open.json'" + small +
                              " --no-refine --bake-resolution 16x8 --denoise off");
    }
}
