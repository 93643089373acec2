// probeplace preview as a user runs it: bad cameras exit 2 with a message that names them; a
// small view writes its PNGs, preview.json and the report's section.
#include <filesystem>
#include <fstream>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "../cli/cli_run.hpp"

using namespace pp::test;
namespace fs = std::filesystem;

namespace {

// A 6×3×4 m room with a solid crate, a lamp, and one probe with its box.
fs::path writeLevel() {
    const fs::path dir = fs::temp_directory_path() / ("pp_preview_cli_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    std::ofstream(dir / "level.json") << R"({
  "name": "preview_room",
  "materials": {"wall": {"albedo": [0.6, 0.6, 0.6]}},
  "shapes": [
    {"type": "room", "min": [0, 0, 0], "max": [6, 3, 4], "material": "wall"},
    {"type": "box", "min": [4, 0, 1], "max": [5, 1, 2], "material": "wall"}
  ],
  "lights": [{"type": "point", "position": [2, 2.5, 2], "intensity": [20, 18, 15]}],
  "grid": {"min": [0.25, 0.25, 0.25], "max": [5.75, 2.75, 3.75], "spacing": 0.5},
  "render": {"resolution": [32, 16], "spp": 2, "bounces": 1, "seed": 1}
})";
    std::ofstream(dir / "probes.json") << R"({
  "scene": {"name": "preview_room"},
  "grid": {"spacing": 0.5},
  "probes": [{"id": 0, "position": [3, 1.5, 2], "projection": {"min": [0, 0, 0], "max": [6, 3, 4]}}]
})";
    std::ofstream(dir / "report.html") << "<html><body><h1>report</h1></body></html>\n";
    return dir;
}

} // namespace

TEST_CASE("probeplace preview refuses bad cameras with exit 2 and renders a small view", "[cli][preview]") {
    const fs::path dir = writeLevel();
    const std::string base = "preview '" + (dir / "level.json").string() + "' --probes '" +
                             (dir / "probes.json").string() +
                             "' --resolution 32x18 --spp 2 --bake-resolution 32x16";
    SECTION("NaN") {
        const CliResult r = runCli(base + " --camera nan,1,1:2,1,2");
        CHECK(r.exitCode == 2);
        CHECK(r.output.find("--camera 1") != std::string::npos);
        CHECK(r.output.find("finite") != std::string::npos);
    }
    SECTION("target at the position") {
        const CliResult r = runCli(base + " --camera 1,1.6,1:1,1.6,1");
        CHECK(r.exitCode == 2);
        CHECK(r.output.find("target") != std::string::npos);
    }
    SECTION("inside geometry") {
        const CliResult r = runCli(base + " --camera 4.5,0.5,1.5:1,1.6,1");
        CHECK(r.exitCode == 2);
        CHECK(r.output.find("inside geometry") != std::string::npos);
    }
    SECTION("not a camera") {
        const CliResult r = runCli(base + " --camera 1,2:3,4,5");
        CHECK(r.exitCode == 2);
        CHECK(r.output.find("X,Y,Z:TX,TY,TZ") != std::string::npos);
    }
    SECTION("not a baseline") {
        const CliResult r = runCli(base + " --camera 0.5,1.6,0.5:5.5,0.8,3.5 --baseline uniform,best");
        CHECK(r.exitCode == 2);
        CHECK(r.output.find("--baseline 'uniform,best'") != std::string::npos);
    }
    SECTION("a negative seed") {
        const CliResult r = runCli(base + " --camera 0.5,1.6,0.5:5.5,0.8,3.5 --seed -1");
        CHECK(r.exitCode == 2);
        CHECK(r.output.find("--seed -1: expected a non-negative integer") != std::string::npos);
    }
    SECTION("--seed replaces the scene's: the scene's own seed gives its truth, another seed other noise") {
        const std::string view = base + " --camera 0.5,1.6,0.5:5.5,0.8,3.5 --roughness 0.3";
        auto truth = [&](const std::string& extra) {
            const CliResult r = runCli(view + extra);
            INFO(r.output);
            REQUIRE(r.exitCode == 0);
            return readText(dir / "preview" / "v0_r0.30_truth.png");
        };
        const std::string scenes = truth(""), same = truth(" --seed 1"), other = truth(" --seed 2");
        CHECK(scenes == same);
        CHECK(scenes != other);
    }
    SECTION("the greedy baseline beside the placement, at its count") {
        const CliResult r =
            runCli(base + " --camera 0.5,1.6,0.5:5.5,0.8,3.5 --roughness 0.3 --baseline greedy,uniform");
        INFO(r.output);
        REQUIRE(r.exitCode == 0);
        CHECK(fs::exists(dir / "preview" / "v0_r0.30_greedy_box_heat.png"));
        const nlohmann::json j = nlohmann::json::parse(readText(dir / "preview.json"));
        REQUIRE(j.at("sets") == nlohmann::json({"auto", "greedy", "uniform"}));
        CHECK(j.at("set_sizes")[1] == j.at("set_sizes")[0]);
        CHECK(j.at("set_sizes")[2] == j.at("set_sizes")[0]);
    }
    SECTION("a good camera and the default view") {
        CliResult r = runCli(base + " --camera 0.5,1.6,0.5:5.5,0.8,3.5 --roughness 0.3");
        INFO(r.output);
        REQUIRE(r.exitCode == 0);
        CHECK(fs::exists(dir / "preview" / "v0_r0.30_truth.png"));
        CHECK(fs::exists(dir / "preview" / "v0_r0.30_auto_box-fixed_heat.png"));
        CHECK(fs::exists(dir / "preview.json"));
        const std::string report = readText(dir / "report.html");
        CHECK(report.find("What a player sees") != std::string::npos);
        CHECK(report.find("loading=\"lazy\"") != std::string::npos);
        // A second run replaces the section instead of adding another.
        r = runCli(base + " --roughness 0.3 --views 1");
        REQUIRE(r.exitCode == 0);
        const std::string again = readText(dir / "report.html");
        CHECK(again.find("What a player sees") == again.rfind("What a player sees"));
        CHECK(again.find("room 0") != std::string::npos);
    }
    fs::remove_all(dir);
}
