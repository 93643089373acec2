// An artist's edits (docs/edits.md): applied in order to the final probes, and
// the same on every re-run; a bad edits file is an input error naming the field.
#include <filesystem>
#include <fstream>

#include "../cli/cli_run.hpp"
#include "../fixture.hpp"
#include "core/errors.hpp"
#include "place/pipeline.hpp"
#include "scene/scene_loader.hpp"

using namespace pp;
namespace fs = std::filesystem;

namespace {

fs::path tempFile(const std::string& name, const std::string& text) {
    const fs::path d = fs::temp_directory_path() / ("probeplace-edits-" + std::to_string(::getpid()));
    fs::create_directories(d);
    std::ofstream(d / name) << text;
    return d / name;
}

std::string vec(glm::vec3 p) {
    return "[" + std::to_string(p.x) + "," + std::to_string(p.y) + "," + std::to_string(p.z) + "]";
}

bool has(const PlacementResult& r, glm::vec3 p) {
    for (const auto& q : r.probes)
        if (glm::distance(q.position, p) < 1e-4f) return true;
    return false;
}

} // namespace

TEST_CASE("edits delete, move, add and lock probes, and hold on a re-run", "[pipeline][edits]") {
    const Scene s = loadScene(fs::path(PROBEPLACE_SOURCE_DIR) / "scenes" / "two_rooms.json");
    PlaceOptions o;
    o.device = test::deviceSelector();
    o.spp = 2;
    o.aggressiveness = 0.3f; // several probes to edit
    o.decimate = false;      // and none removed for the error (issue 10's decimation)
    const PlacementResult before = place(s, o);
    REQUIRE(before.probes.size() >= 3);
    const glm::vec3 gone = before.probes[0].position, from = before.probes[1].position,
                    kept = before.probes[2].position;
    const glm::vec3 to = from + glm::vec3(0.5f, 0.0f, 0.0f), added(8.25f, 1.75f, 4.25f);
    for (const auto& p : before.probes)
        REQUIRE((glm::distance(p.position, to) > 0.01f && glm::distance(p.position, added) > 0.01f));
    const fs::path file = tempFile("edits.json", R"({"version": 1, "scene": "two_rooms", "edits": [
        {"op": "delete", "position": )" + vec(gone + glm::vec3(0.1f, 0, 0)) +
                                                     R"(},
        {"op": "move", "from": )" + vec(from) + R"(, "to": )" +
                                                     vec(to) + R"(},
        {"op": "add", "position": )" + vec(added) + R"(},
        {"op": "lock", "position": )" + vec(kept) + R"(},
        {"op": "add_cluster", "min": [0.1, 0.1, 4.6], "max": [1.4, 2.9, 5.9]}]})");
    o.edits = loadEdits(file);
    const PlacementResult after = place(s, o);
    INFO("before " << before.probes.size() << " probes, after " << after.probes.size());
    CHECK_FALSE(has(after, gone));
    CHECK_FALSE(has(after, from));
    CHECK(has(after, to));
    CHECK(has(after, added));
    CHECK(has(after, kept));
    CHECK(after.counts.edits.value() == 5);
    CHECK(after.counts.editsIgnored.value() == 0);
    size_t artist = 0;
    for (const auto& p : after.probes)
        artist += p.representative == Representative::Artist;
    CHECK(artist == 4); // the moved, the added, the locked and the add_cluster probe
    // The basins follow the edits: every valid point is served by a probe of the new list.
    CHECK(after.evaluation.assigned.size() == after.counts.probePoints); // the adaptive grid's points
    for (uint32_t a : after.evaluation.assigned)
        CHECK(a < after.probes.size());
    // The same inputs, the same probes.
    const PlacementResult again = place(s, o);
    REQUIRE(again.probes.size() == after.probes.size());
    for (size_t k = 0; k < after.probes.size(); ++k)
        CHECK(again.probes[k].position == after.probes[k].position);
}

TEST_CASE("a bad edits file is an input error naming the file and the field", "[edits]") {
    CHECK_THROWS_WITH(loadEdits(tempFile("a.json", R"({"version": 2, "scene": "x", "edits": []})")),
                      Catch::Contains("a.json") && Catch::Contains("version"));
    CHECK_THROWS_WITH(
        loadEdits(tempFile("b.json",
                           R"({"version": 1, "scene": "x", "edits": [{"op": "move", "from": [1,2,3]}]})")),
        Catch::Contains("edits[0].to"));
    CHECK_THROWS_WITH(
        loadEdits(tempFile("c.json", R"({"version": 1, "scene": "x", "edits": [{"op": "teleport"}]})")),
        Catch::Contains("edits[0].op"));
    CHECK_THROWS_WITH(
        loadEdits(tempFile(
            "d.json",
            R"({"version": 1, "scene": "x", "edits": [{"op": "add_cluster", "min": [2,0,0], "max": [1,1,1]}]})")),
        Catch::Contains("edits[0].min"));
    CHECK_THROWS_AS(loadEdits(tempFile("e.json", "{not json")), InputError);
    // Adding a probe inside the wall is refused before anything renders, with exit code 2.
    const fs::path wall =
        tempFile("wall.json",
                 R"({"version": 1, "scene": "two_rooms", "edits": [{"op": "add", "position": [20, 1, 1]}]})");
    const test::CliResult r =
        test::runCli("place '" PROBEPLACE_SOURCE_DIR "/scenes/two_rooms.json' --no-cache --edits '" +
                     wall.string() + "' -o '" + (wall.parent_path() / "out").string() + "'");
    INFO(r.output);
    CHECK(r.exitCode == 2);
    CHECK(r.output.find("edits[0].position") != std::string::npos);
}
