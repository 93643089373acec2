// Bring your own probes: a folder of engine-rendered probes gives the same
// placement as rendering them, and bad folders are input errors naming the file.
#include <filesystem>
#include <fstream>

#include "../cli/cli_run.hpp"
#include "../fixture.hpp"
#include "core/errors.hpp"
#include "core/image.hpp"
#include "grid/validity.hpp"
#include "place/engine_probes.hpp"
#include "place/pipeline.hpp"
#include "render/embree_scene.hpp"
#include "render/path_tracer.hpp"
#include "scene/scene_loader.hpp"

using namespace pp;
namespace fs = std::filesystem;

namespace {

// Writes grid.json and one EXR per valid point, rendered by our own renderer as an engine would.
fs::path exportProbes(const Scene& s, const fs::path& dir, Grid& grid) {
    fs::create_directories(dir);
    EmbreeScene em(s);
    grid = buildGrid(s, em);
    ProbeRenderer renderer(s, em);
    const RenderOptions ro = renderOptionsFrom(s.render);
    std::string valid;
    for (size_t k = 0; k < grid.size(); ++k) {
        valid += (k ? "," : "") + std::string(grid.valid(k) ? "1" : "0");
        if (!grid.valid(k)) continue;
        writeProbeExr(probeFile(dir, uint32_t(k)), renderer.renderOne(grid.position(k), k, ro));
    }
    std::ofstream(dir / "grid.json") << "{\"min\": [" << grid.min.x << "," << grid.min.y << "," << grid.min.z
                                     << "], \"spacing\": " << grid.spacing << ", \"dims\": [" << grid.dims.x
                                     << "," << grid.dims.y << "," << grid.dims.z << "], \"valid\": [" << valid
                                     << "]}";
    return dir;
}

} // namespace

TEST_CASE("probes from an engine's folder place exactly what rendering them places",
          "[pipeline][probes-dir]") {
    const fs::path dir = fs::temp_directory_path() / ("probeplace-engine-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    const Scene s = loadScene(fs::path(PROBEPLACE_SOURCE_DIR) / "scenes" / "room_single_light.json");
    Grid grid;
    exportProbes(s, dir, grid);
    PlaceOptions o;
    o.device = test::deviceSelector();
    o.adaptive = false; // an engine's folder holds every valid point: compare with the full grid
    const PlacementResult rendered = place(s, o);
    o.probesDir = dir.string();
    const PlacementResult read = place(s, o);
    CHECK(read.counts.rendered == 0);
    CHECK(read.counts.valid == rendered.counts.valid);
    REQUIRE(read.probes.size() == rendered.probes.size());
    for (size_t k = 0; k < read.probes.size(); ++k)
        CHECK(read.probes[k].position == rendered.probes[k].position);
    CHECK(read.evaluation.error == rendered.evaluation.error);

    // A probe of another size, one with a NaN, and a missing one: exit 2 naming the file.
    const uint32_t g0 = [&] {
        for (size_t k = 0; k < grid.size(); ++k)
            if (grid.valid(k)) return uint32_t(k);
        return 0u;
    }();
    const std::string cmd =
        "place --probes-dir '" + dir.string() + "' --no-cache -o '" + (dir / "out").string() + "'";
    const fs::path victim = probeFile(dir, g0 + 7);
    REQUIRE(fs::exists(victim));
    const fs::path keep = dir / "keep.bin";
    fs::copy_file(victim, keep);
    writeProbeExr(victim, PlanarImage{8, 4, std::vector<float>(3 * 8 * 4, 1.0f)});
    test::CliResult r = test::runCli(cmd);
    CHECK(r.exitCode == 2);
    CHECK(r.output.find(victim.filename().string()) != std::string::npos);
    CHECK(r.output.find("expected 32x16") != std::string::npos);
    PlanarImage nan{32, 16, std::vector<float>(3 * 32 * 16, 1.0f)};
    nan.pixels[40] = std::nanf("");
    writeProbeExr(victim, nan);
    r = test::runCli(cmd);
    CHECK(r.exitCode == 2);
    CHECK(r.output.find("NaN") != std::string::npos);
    fs::remove(victim);
    r = test::runCli(cmd);
    CHECK(r.exitCode == 2);
    CHECK(r.output.find(victim.filename().string()) != std::string::npos);
    CHECK(!fs::exists(dir / "out" / "probes.json"));
    // Without a scene it still places (no line of sight, no bake).
    fs::copy_file(keep, victim);
    r = test::runCli(cmd);
    INFO(r.output);
    CHECK(r.exitCode == 0);
    CHECK(fs::exists(dir / "out" / "probes.json"));
    fs::remove_all(dir);
}

TEST_CASE("a bad grid.json names the field", "[probes-dir]") {
    const fs::path dir = fs::temp_directory_path() / ("probeplace-grid-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    std::ofstream(dir / "grid.json")
        << R"({"min": [0,0,0], "spacing": 0.5, "dims": [2,2,2], "valid": [1,1,0]})";
    CHECK_THROWS_WITH(loadProbeGrid(dir), Catch::Contains("grid.json") && Catch::Contains("valid"));
    std::ofstream(dir / "grid.json") << R"({"min": [0,0,0], "spacing": -1, "dims": [2,2,2]})";
    CHECK_THROWS_WITH(loadProbeGrid(dir), Catch::Contains("spacing"));
    std::ofstream(dir / "grid.json") << R"({"min": [0,0,0], "spacing": 1, "dims": [2,2,2], "extra": 1})";
    CHECK_THROWS_WITH(loadProbeGrid(dir), Catch::Contains("extra"));
    fs::remove_all(dir);
    CHECK_THROWS_AS(loadProbeGrid(dir), InputError);
}
