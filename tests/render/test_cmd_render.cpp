// `probeplace render` in-process: a probe EXR with its metadata, and bad
// options rejected with InputError naming the option.
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <catch2/catch.hpp>

#include "cli/commands.hpp"
#include "core/errors.hpp"
#include "core/image.hpp"

namespace fs = std::filesystem;

namespace {

fs::path writeScene(const fs::path& dir) {
    fs::create_directories(dir);
    const fs::path f = dir / "room.json";
    std::ofstream(f) << R"({
  "name": "render_cli_room",
  "materials": {"wall": {"albedo": [0.6, 0.6, 0.6]}},
  "shapes": [{"type": "room", "min": [0, 0, 0], "max": [4, 3, 4], "material": "wall"}],
  "lights": [{"type": "quad", "corner": [1.5, 2.99, 1.5], "u": [1, 0, 0], "v": [0, 0, 1], "radiance": [10, 10, 10]}],
  "grid": {"min": [0.5, 0.5, 0.5], "max": [3.5, 2.5, 3.5], "spacing": 0.5},
  "render": {"resolution": [32, 16], "spp": 2, "bounces": 1, "seed": 3}
})";
    return f;
}

void runCli(std::vector<std::string> args) {
    CLI::App app;
    pp::cli::addRenderCommand(app);
    std::vector<const char*> argv{"probeplace"};
    for (auto& a : args)
        argv.push_back(a.c_str());
    app.parse(int(argv.size()), argv.data());
}

} // namespace

TEST_CASE("probeplace render writes one probe EXR with the mapping in its metadata", "[render][cli]") {
    const fs::path dir = fs::temp_directory_path() / ("pp_render_cli_" + std::to_string(::getpid()));
    const fs::path scene = writeScene(dir), out = dir / "probe.exr";
    runCli({"render", scene.string(), "--at", "2,1.5,2", "-o", out.string(), "--resolution", "24x12", "--spp",
            "3", "--bounces", "0", "--seed", "9"});
    std::map<std::string, std::string> meta;
    const pp::PlanarImage img = pp::readImage(out, nullptr, &meta);
    CHECK(img.width == 24);
    CHECK(img.height == 12);
    // The ceiling light is straight up: the top row is bright, and brighter than the bottom.
    double top = 0, bottom = 0;
    for (int i = 0; i < 24; ++i) {
        top += img.plane(1)[i];
        bottom += img.plane(1)[11 * 24 + i];
    }
    CHECK(top > bottom);
    CHECK(bottom > 0);
    CHECK(meta["probeplace:mapping"].find("theta = pi*(j+0.5)/H") != std::string::npos);
    CHECK(meta["probeplace:position"] == "2,1.5,2");
    CHECK(meta["probeplace:spp"] == "3");
    CHECK(meta["probeplace:bounces"] == "0");
    CHECK(meta["probeplace:seed"] == "9");

    // On a grid point the probe is that grid point's probe; re-rendering gives the same bits.
    const fs::path again = dir / "again.exr";
    runCli({"render", scene.string(), "--at", "2,1.5,2", "-o", again.string(), "--resolution", "24x12",
            "--spp", "3", "--bounces", "0", "--seed", "9"});
    CHECK(pp::readImage(again).pixels == img.pixels);

    CHECK_THROWS_WITH(runCli({"render", scene.string(), "--at", "2,1.5"}), Catch::Contains("--at"));
    CHECK_THROWS_AS(runCli({"render", scene.string(), "--at", "a,b,c"}), pp::InputError);
    CHECK_THROWS_WITH(runCli({"render", scene.string(), "--at", "1,1,1", "--resolution", "32"}),
                      Catch::Contains("--resolution"));
    CHECK_THROWS_AS(runCli({"render", scene.string(), "--at", "1,1,1", "--resolution", "0x8"}),
                    pp::InputError);
    CHECK_THROWS_AS(runCli({"render", scene.string(), "--at", "1,1,1", "--spp", "0"}), pp::InputError);
    CHECK_FALSE(fs::exists(dir / "probe.exr.tmp"));
    fs::remove_all(dir);
}
