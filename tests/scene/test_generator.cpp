// The level generator and `probeplace generate`: determinism, scale, and that
// its output is a scene the loader accepts.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

#include "core/errors.hpp"
#include "scene/generator.hpp"
#include "scene/scene_loader.hpp"

namespace fs = std::filesystem;

namespace {
std::string readFile(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}
} // namespace

TEST_CASE("the generator is deterministic and its levels load", "[scene]") {
    pp::GeneratorOptions o;
    o.rooms = 8;
    o.seed = 42;
    pp::GeneratedLevel a = pp::generateLevel(o), b = pp::generateLevel(o);
    CHECK(a.json == b.json);
    o.seed = 43;
    CHECK(pp::generateLevel(o).json != a.json);
    CHECK(a.rooms == 8);
    CHECK(a.corridors >= 7); // a spanning tree, plus loops
    CHECK(a.doors == 2 * a.corridors);

    pp::Scene s = pp::loadSceneText(a.json, ".", "generated.json");
    CHECK(s.name == "generated_rooms8_seed42");
    CHECK(s.meshes.size() >= size_t(a.rooms + a.corridors + a.doors));
    CHECK(s.lights.size() == size_t(a.lights));
    CHECK(s.playerStarts.size() == 1);
    REQUIRE(s.grid.spacing);
    CHECK(*s.grid.spacing == 0.5f);
    // The player start lies inside the first room, which is the first shape.
    const auto& first = s.meshes[0];
    glm::vec3 lo(1e9f), hi(-1e9f);
    for (auto& p : first.positions)
        lo = glm::min(lo, p), hi = glm::max(hi, p);
    CHECK(pp::Box{lo, hi}.contains(s.playerStarts[0]));
    // Stable text: formatting the output again changes nothing.
    CHECK(pp::formatSceneJson(a.json) == a.json);
}

TEST_CASE("the generator scales past 100,000 valid grid points", "[scene]") {
    pp::GeneratorOptions o;
    o.rooms = 60;
    o.seed = 1;
    o.spacing = 0.5f;
    pp::GeneratedLevel level = pp::generateLevel(o);
    CHECK(level.estimatedValidPoints >= 100000.0);
    CHECK(level.estimatedValidPoints == Approx(level.interiorVolume / 0.125));
    pp::Scene s = pp::loadSceneText(level.json, ".", "big.json");
    CHECK(s.meshes.size() > 60);
}

TEST_CASE("the generator rejects bad options", "[scene]") {
    pp::GeneratorOptions o;
    o.rooms = 0;
    CHECK_THROWS_AS(pp::generateLevel(o), pp::InputError);
    o.rooms = 3;
    o.spacing = -1.0f;
    CHECK_THROWS_AS(pp::generateLevel(o), pp::InputError);
}

TEST_CASE("probeplace generate writes the same bytes for the same seed", "[scene][cli]") {
    const fs::path exe = PROBEPLACE_BINARY;
    if (!fs::exists(exe)) {
        WARN("skipping: " << exe << " is not built");
        return;
    }
    fs::path dir = fs::temp_directory_path() / ("pp_generate_test_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    auto run = [&](const std::string& args) {
        std::string cmd =
            "\"" + exe.string() + "\" generate " + args + " > \"" + (dir / "stdout.txt").string() + "\" 2>&1";
        int rc = std::system(cmd.c_str());
        return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
    };
    CHECK(run("--rooms 5 --seed 9 -o \"" + (dir / "a.json").string() + "\"") == 0);
    CHECK(readFile(dir / "stdout.txt").find("valid grid points") != std::string::npos);
    CHECK(run("--rooms 5 --seed 9 -o \"" + (dir / "b.json").string() + "\"") == 0);
    CHECK(run("--rooms 5 --seed 10 -o \"" + (dir / "c.json").string() + "\"") == 0);
    std::string a = readFile(dir / "a.json");
    CHECK(!a.empty());
    CHECK(a == readFile(dir / "b.json"));
    CHECK(a != readFile(dir / "c.json"));
    pp::GeneratorOptions o;
    o.rooms = 5;
    o.seed = 9;
    CHECK(a == pp::generateLevel(o).json); // the CLI writes exactly the library's text
    CHECK(pp::loadScene(dir / "a.json").name == "generated_rooms5_seed9");
    CHECK(run("--rooms 0 -o \"" + (dir / "d.json").string() + "\"") == 2);
    CHECK_FALSE(fs::exists(dir / "d.json"));
    CHECK(run("--rooms 2 --json -o \"" + (dir / "e.json").string() + "\"") == 0);
    CHECK(readFile(dir / "stdout.txt").find("\"estimated_valid_points\"") != std::string::npos);
    std::error_code ec;
    fs::remove_all(dir, ec);
}

TEST_CASE("generate --textured writes a glTF overlay with its textures that loads, the same bytes each time",
          "[scene][textures]") {
    const fs::path dir = fs::temp_directory_path() / ("pp_gen_tex_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    pp::GeneratorOptions o;
    o.rooms = 3;
    o.seed = 5;
    std::string first;
    for (int run = 0; run < 2; ++run) {
        const pp::GeneratedLevel level = pp::generateTexturedLevel(o, dir / "level.json");
        std::ofstream(dir / "level.json", std::ios::binary) << level.json;
        const std::string bytes = readFile(dir / "level.gltf") +
                                  readFile(dir / "level_textures" / "checker.png") +
                                  readFile(dir / "level_textures" / "noise.png") + level.json;
        if (run == 0) first = bytes;
        CHECK(bytes == first);
    }
    pp::SceneWarnings warnings;
    const pp::Scene s = pp::loadScene(dir / "level.json", &warnings);
    CHECK(warnings.empty());
    CHECK(s.textures.size() == 4); // checker, noise, stripes, panel
    CHECK_NOTHROW(pp::requireTextures(s));
    int baseColour = 0, emissive = 0;
    for (const pp::Material& m : s.materials) {
        baseColour += m.baseColor.used();
        emissive += m.emissive.used() && m.emission.x > 0.0f;
    }
    CHECK(baseColour >= 3);
    CHECK(emissive == 1);
    std::error_code ec;
    fs::remove_all(dir, ec);
}
