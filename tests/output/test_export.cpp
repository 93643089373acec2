// Exports (issue 12, docs/export.md): probes.json read back, the engine box of a probe, and the
// Godot, Unity and glTF files read by the engines' own parsers from PyPI (tests/output/
// check_exports.py, in the build's virtual environment) and, for glTF, by our assimp loader too.
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include <assimp/Importer.hpp>
#include <assimp/scene.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "../cli/cli_run.hpp"
#include "core/errors.hpp"
#include "output/export.hpp"
#include "scene/scene_loader.hpp"
#include "scene/shapes.hpp"

using namespace pp;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

fs::path tempDir(const std::string& name) {
    const fs::path d = fs::temp_directory_path() / ("pp_export_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

std::string q(const fs::path& p) {
    return "'" + p.string() + "'";
}

/// The build's Python with the parsers, or "" (and a warning saying why) when setup could not install them.
std::string parserPython() {
    const fs::path py = fs::path(PROBEPLACE_BINARY).parent_path() / "pyenv" / "bin" / "python";
    if (!fs::exists(py) ||
        test::runCommand(q(py) + " -c 'import godot_parser, unityparser, pygltflib'").exitCode != 0) {
        WARN("skipped: godot-parser, unityparser and pygltflib are not installed in " + py.string() +
             " (scripts/setup installs them; it needs PyPI)");
        return "";
    }
    return py.string();
}

/// check_exports.py on the three files (and, for each glTF file the level's meshes came from, that
/// the export carries its meshes, UVs, materials and images); requires exit 0.
void checkWithParsers(const fs::path& probes, const fs::path& tscn, const fs::path& prefab,
                      const fs::path& gltf, const std::vector<fs::path>& gltfSources = {}) {
    const std::string py = parserPython();
    if (py.empty()) return;
    const fs::path script = fs::path(PROBEPLACE_SOURCE_DIR) / "tests" / "output" / "check_exports.py";
    std::string sources;
    for (const fs::path& s : gltfSources)
        sources += " --gltf-source " + q(s);
    const test::CliResult r =
        test::runCommand("'" + py + "' " + q(script) + " " + q(probes) + " --tscn " + q(tscn) + " --prefab " +
                         q(prefab) + " --gltf " + q(gltf) + sources);
    INFO(r.output);
    CHECK(r.exitCode == 0);
    CHECK(r.output.find("godot: ") != std::string::npos);
    CHECK(r.output.find("unity: ") != std::string::npos);
    CHECK(r.output.find("gltf: ") != std::string::npos);
    for (const fs::path& s : gltfSources)
        CHECK(r.output.find("gltf source " + s.filename().string() + ": ") != std::string::npos);
}

size_t triangles(const Scene& s) {
    size_t n = 0;
    for (const auto& m : s.meshes)
        n += m.triangles.size();
    return n;
}

/// The most texture coordinate sets of any mesh, and the materials that sample a texture.
size_t texcoordSets(const Scene& s) {
    size_t n = 0;
    for (const auto& m : s.meshes)
        n = std::max(n, m.texcoords.size());
    return n;
}

size_t texturedMaterials(const Scene& s) {
    size_t n = 0;
    for (const Material& m : s.materials)
        n += m.textured();
    return n;
}

Box bounds(const Scene& s) {
    Box b{glm::vec3(1e30f), glm::vec3(-1e30f)};
    for (const auto& m : s.meshes)
        for (const auto& p : m.positions)
            b.min = glm::min(b.min, p), b.max = glm::max(b.max, p);
    return b;
}

/// The exported glTF read back: the level through our scene loader (same triangles, same bounds, the
/// same texture coordinate sets, textured materials and textures), the probe nodes through assimp
/// (their world positions).
void checkGltfRoundTrip(const fs::path& gltf, const Scene& original, const ProbesFile& probes) {
    const fs::path sceneFile = gltf.parent_path() / "roundtrip.json";
    std::ofstream(sceneFile) << R"({"name": "roundtrip", "shapes": [{"type": "mesh", "file": ")" +
                                    gltf.filename().string() +
                                    R"("}], "grid": {"min": [0, 0, 0], "max": [1, 1, 1], "spacing": 0.5}})";
    const Scene back = loadScene(sceneFile);
    CHECK(triangles(back) == triangles(original));
    CHECK(texcoordSets(back) == texcoordSets(original));
    CHECK(texturedMaterials(back) == texturedMaterials(original));
    CHECK(back.textures.size() == original.textures.size());
    CHECK(back.textureProblems.empty());
    const Box a = bounds(original), b = bounds(back);
    for (int i = 0; i < 3; ++i) {
        CHECK(b.min[i] == Approx(a.min[i]).margin(1e-5));
        CHECK(b.max[i] == Approx(a.max[i]).margin(1e-5));
    }
    Assimp::Importer importer;
    const aiScene* s = importer.ReadFile(gltf.string(), 0);
    REQUIRE(s);
    for (const ProbeRecord& p : probes.probes) {
        char name[32];
        std::snprintf(name, sizeof name, "Probe_%03d", p.id);
        const aiNode* n = s->mRootNode->FindNode(name);
        REQUIRE(n);
        aiMatrix4x4 m = n->mTransformation;
        for (const aiNode* up = n->mParent; up; up = up->mParent)
            m = up->mTransformation * m;
        CHECK(m.a4 == Approx(p.position.x).margin(1e-5));
        CHECK(m.b4 == Approx(p.position.y).margin(1e-5));
        CHECK(m.c4 == Approx(p.position.z).margin(1e-5));
    }
}

/// Runs inside Blender after the import: every probe's boxes are those of probes.json (projection,
/// else influence), and its parallax box, centred on the probe, holds the projection box.
const char* kBlenderCheck = R"PY(
import bpy, json, sys
doc = json.load(open(sys.argv[sys.argv.index('--') + 1]))
objs = {o['probeplace_id']: o for o in bpy.data.objects if o.get('probeplace_kind') == 'probe'}
assert sorted(objs) == sorted(p['id'] for p in doc['probes']), sorted(objs)
for p in doc['probes']:
    o, box = objs[p['id']], p.get('projection') or p['influence']
    for key, want in (('probeplace_projection_min', box['min']), ('probeplace_projection_max', box['max'])):
        assert all(abs(a - b) < 1e-5 for a, b in zip(o[key], want)), (p['id'], key, list(o[key]), want)
    assert o.data.use_custom_parallax and o.data.parallax_type == 'BOX'
    half = (o.scale[0], o.scale[2], o.scale[1])  # Blender (x, y, z) scale -> probeplace (x, z, y) extents
    for i in range(3):
        assert p['position'][i] - half[i] <= box['min'][i] + 1e-5 and p['position'][i] + half[i] >= box['max'][i] - 1e-5
print('blender: %d probes ok' % len(objs))
)PY";

void checkBlenderBoxes(const fs::path& dir) {
    if (test::runCommand("command -v blender").exitCode != 0) {
        WARN("skipped the Blender import: blender is not installed");
        return;
    }
    std::ofstream(dir / "blender_check.py") << kBlenderCheck;
    const std::string blender = "cd " + q(dir) + " && timeout 120 blender -b --factory-startup ";
    test::CliResult r =
        test::runCommand(blender + "--python " + q(dir / "probeplace_blender.py") + " -- --import " +
                         q(dir / "probes.json") + " --save " + q(dir / "level.blend"));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    r = test::runCommand(blender + q(dir / "level.blend") + " --python-exit-code 3 --python " +
                         q(dir / "blender_check.py") + " -- " + q(dir / "probes.json"));
    INFO(r.output);
    CHECK(r.exitCode == 0);
    CHECK(r.output.find("blender: ") != std::string::npos);
}

/// Probes at chosen points of a level with projection boxes (issue 10's field), written as probes.json.
fs::path handMadeProbes(const fs::path& dir, const std::string& scene, const std::vector<Box>& boxes) {
    json probes = json::array();
    for (size_t k = 0; k < boxes.size(); ++k) {
        const glm::vec3 c = 0.5f * (boxes[k].min + boxes[k].max), p = c + 0.25f * (boxes[k].max - c);
        probes.push_back(
            {{"id", k},
             {"position", {p.x, p.y, p.z}},
             {"influence", {{"min", {p.x - 1, p.y - 1, p.z - 1}}, {"max", {p.x + 1, p.y + 1, p.z + 1}}}},
             {"projection",
              {{"min", {boxes[k].min.x, boxes[k].min.y, boxes[k].min.z}},
               {"max", {boxes[k].max.x, boxes[k].max.y, boxes[k].max.z}}}},
             {"baked", nullptr}});
    }
    const fs::path file = dir / "probes.json";
    std::ofstream(file) << json{
        {"scene", {{"name", scene}, {"hash", ""}}},
        {"grid", {{"min", {0, 0, 0}}, {"spacing", 0.5}, {"dims", {1, 1, 1}}}},
        {"probes", probes}}.dump(2);
    return file;
}

/// `probeplace export` to all four formats from a hand-made probes.json of a scene whose meshes came
/// from `gltfSources` (none: shapes and other mesh files).
void exportLevel(const std::string& name, const fs::path& sceneFile, const std::vector<Box>& boxes,
                 const std::vector<fs::path>& gltfSources = {}) {
    const fs::path dir = tempDir(name);
    const fs::path probes = handMadeProbes(dir, name, boxes);
    for (const char* f : {"godot", "unity", "gltf", "blender"}) {
        const test::CliResult r =
            test::runCli("export " + q(probes) + " --format " + f + " --scene " + q(sceneFile));
        INFO(r.output);
        REQUIRE(r.exitCode == 0);
    }
    checkWithParsers(probes, dir / "probes.tscn", dir / "probes.prefab", dir / "level.gltf", gltfSources);
    checkGltfRoundTrip(dir / "level.gltf", loadScene(sceneFile), readProbesFile(probes));
    checkBlenderBoxes(dir); // issue 12: the Blender import of the same probes.json gives the same boxes
    fs::remove_all(dir);
}

} // namespace

TEST_CASE("probes.json read back: projection when given, else influence; bad files name the field",
          "[export]") {
    const json j =
        json::parse(R"({"scene": {"name": "s", "hash": "h", "file": "../s.json"}, "grid": {"spacing": 0.5},
      "probes": [{"id": 3, "position": [1, 2, 3], "influence": {"min": [0, 0, 0], "max": [2, 3, 4]}},
                 {"id": 4, "position": [1, 2, 3], "influence": {"min": [0, 0, 0], "max": [2, 3, 4]},
                  "projection": {"min": [-1, 0, 0], "max": [5, 3, 4]}, "baked": "probes/001.exr"}]})");
    const ProbesFile f = parseProbesFile(j, "p.json");
    REQUIRE(f.probes.size() == 2);
    CHECK(f.sceneFile == "../s.json");
    CHECK_FALSE(f.probes[0].fittedProjection);
    CHECK(f.probes[0].projection.max == glm::vec3(2, 3, 4));
    CHECK(f.probes[1].fittedProjection);
    CHECK(f.probes[1].projection.min == glm::vec3(-1, 0, 0));
    CHECK(f.probes[1].baked == "probes/001.exr");

    const auto fails = [](const std::string& text, const std::string& field) {
        try {
            parseProbesFile(json::parse(text), "p.json");
        } catch (const InputError& e) {
            INFO(e.what());
            CHECK(std::string(e.what()).find("p.json: " + field) != std::string::npos);
            return;
        }
        FAIL("accepted " << text);
    };
    fails(R"({"name": "not ours"})", "scene.name");
    fails(R"({"scene": {"name": "s"}, "probes": []})", "grid.spacing");
    fails(
        R"({"scene": {"name": "s"}, "grid": {"spacing": 1}, "probes": [{"id": 0, "position": [0, 0, 0]}, {"id": 1}]})",
        "probes[1].position");
    fails(R"({"scene": {"name": "s"}, "grid": {"spacing": 1}, "probes": [{"position": [0, "a", 0]}]})",
          "probes[0].position");
    fails(R"({"scene": {"name": "s"}, "grid": {"spacing": 1},
              "probes": [{"position": [0, 0, 0], "projection": {"min": [1, 0, 0], "max": [0, 1, 1]}}]})",
          "probes[0].projection");
    fails(R"({"scene": {"name": "s"}, "grid": {"spacing": 1}, "probes": [{"id": 1, "position": [0, 0, 0]},
              {"id": 1, "position": [0, 0, 0]}]})",
          "probes[1].id");
}

TEST_CASE("an engine box: centre, size, blend and far distance from the box; interior from geometry above",
          "[export]") {
    ProbeRecord p;
    p.position = {1, 1, 1};
    p.projection = {{0, 0, 0}, {4, 2, 3}};
    Scene room;
    shapes::addBox(room, {0, 0, 0}, {4, 2, 3}, shapes::addMaterial(room, "w", glm::vec3(0.5f)), true);
    const EngineBox e = engineBox(p, 0.5f, &room);
    CHECK(e.centre == glm::vec3(2, 1, 1.5f));
    CHECK(e.size == glm::vec3(4, 2, 3));
    CHECK(e.blendDistance == Approx(0.5));                      // one cell, under a quarter of 2 m
    CHECK(e.farDistance == Approx(std::sqrt(9.0 + 1.0 + 4.0))); // to the corner (4, 2|0, 3)
    CHECK(e.interior);
    CHECK(engineBox(p, 2.0f, &room).blendDistance == Approx(0.5)); // a quarter of the smallest side
    Scene floor;
    shapes::addRectangle(floor, {-5, 0, -5}, {0, 0, 10}, {10, 0, 0},
                         shapes::addMaterial(floor, "f", glm::vec3(0.5f)));
    CHECK_FALSE(engineBox(p, 0.5f, &floor).interior); // open sky above
    CHECK_FALSE(engineBox(p, 0.5f, nullptr).interior);
    p.projection = {p.position, p.position}; // a point box is widened to Godot's smallest size
    CHECK(engineBox(p, 0.5f, nullptr).size == glm::vec3(kMinSide));
}

TEST_CASE("export formats: a comma list, no repeats; anything else names the option", "[export]") {
    CHECK(parseExportFormats("godot,unity,godot", "--export") ==
          std::vector<ExportFormat>{ExportFormat::Godot, ExportFormat::Unity});
    CHECK(parseExportFormats("gltf,blender", "--export") ==
          std::vector<ExportFormat>{ExportFormat::Gltf, ExportFormat::Blender});
    CHECK_THROWS_WITH(parseExportFormats("godot,unreal", "--export"),
                      Catch::Contains("--export") && Catch::Contains("unreal"));
    CHECK_THROWS_AS(parseExportFormats("", "--format"), InputError);
    CHECK(exportNumber(0.1f) == "0.1");
    CHECK(std::strtof(exportNumber(1.0f / 3).c_str(), nullptr) == 1.0f / 3);
    CHECK(exportNumber(-0.0f) == "0");
}

TEST_CASE("place --export: two_rooms in Godot, Unity, glTF and Blender, read by their parsers",
          "[export][cli]") {
    const fs::path dir = tempDir("two_rooms");
    const fs::path scene = fs::path(PROBEPLACE_SOURCE_DIR) / "scenes" / "two_rooms.json";
    const test::CliResult r =
        test::runCli("place " + q(scene) + " --no-cache --spp 4 --bake-resolution 32x16 -o " + q(dir) +
                     " --export godot,unity,gltf,blender");
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const ProbesFile f = readProbesFile(dir / "probes.json");
    REQUIRE(f.probes.size() >= 2);
    CHECK(fs::equivalent(f.folder() / f.sceneFile, scene)); // probes.json knows its scene
    for (const ProbeRecord& p : f.probes) {
        CHECK(fs::exists(dir / (p.baked + ".meta")));
    }
    checkWithParsers(dir / "probes.json", dir / "probes.tscn", dir / "probes.prefab", dir / "level.gltf");
    checkGltfRoundTrip(dir / "level.gltf", loadScene(scene), f);
    // The Blender add-on, as shipped; where Blender is installed, the exported add-on imports the same
    // probes.json with the same boxes (checkBlenderBoxes).
    CHECK(test::readText(dir / "probeplace_blender.py") ==
          test::readText(fs::path(PROBEPLACE_SOURCE_DIR) / "tools" / "blender" / "probeplace_blender.py"));
    checkBlenderBoxes(dir);
    // The same probes.json through `probeplace export` gives the same files, GLB too.
    const fs::path again = dir / "again";
    const test::CliResult e =
        test::runCli("export " + q(dir / "probes.json") + " --format godot,unity -o " + q(again));
    INFO(e.output);
    REQUIRE(e.exitCode == 0);
    CHECK(test::readText(again / "probes.tscn") == test::readText(dir / "probes.tscn"));
    CHECK(test::readText(again / "probes.prefab") == test::readText(dir / "probes.prefab"));
    REQUIRE(test::runCli("export " + q(dir / "probes.json") + " --format gltf -o " + q(dir / "level.glb"))
                .exitCode == 0);
    checkGltfRoundTrip(dir / "level.glb", loadScene(scene), f);
    fs::remove_all(dir);
}

TEST_CASE("export of the station and of a glTF level from ../shared/scenes, read by the parsers",
          "[export][cli]") {
    exportLevel("station", fs::path(PROBEPLACE_SOURCE_DIR) / "scenes" / "station.json",
                {{{0.2f, 0.1f, 0.2f}, {7.7f, 3.1f, 7.2f}}, {{0.1f, 0.1f, 7.7f}, {23.8f, 2.5f, 9.3f}}});
    const fs::path living = fs::path(PROBEPLACE_SHARED_DIR) / "scenes" / "living_room" / "living_room.glb";
    if (!fs::exists(living)) {
        WARN("skipped the glTF level: " + living.string() + " is absent");
        return;
    }
    exportLevel("living_room", fs::path(PROBEPLACE_SOURCE_DIR) / "scenes" / "living_room.json",
                {{{-4.0f, 1.0f, -2.0f}, {4.0f, 3.5f, 2.3f}}, {{-4.0f, 0.9f, 2.5f}, {4.0f, 2.8f, 8.0f}}},
                {living});
}

TEST_CASE("glTF export of a textured glTF level carries its meshes, UVs, materials and images",
          "[export][cli][textures]") {
    const fs::path dir = tempDir("textured");
    const test::CliResult g =
        test::runCli("generate --rooms 2 --seed 3 --textured -o " + q(dir / "src" / "level.json"));
    INFO(g.output);
    REQUIRE(g.exitCode == 0);
    const Scene scene = loadScene(dir / "src" / "level.json");
    REQUIRE(scene.textures.size() == 4); // what the test is about: a level whose glTF has textures
    REQUIRE(texcoordSets(scene) == 2);
    const fs::path probes = handMadeProbes(dir, scene.name, {{{0.5f, 0.5f, 0.5f}, {4, 2.5f, 4}}});
    for (const char* out : {"level.gltf", "level.glb"}) {
        const test::CliResult r = test::runCli("export " + q(probes) + " --format gltf --scene " +
                                               q(dir / "src" / "level.json") + " -o " + q(dir / "out" / out));
        INFO(r.output);
        REQUIRE(r.exitCode == 0);
        // One file: the images are in it, not beside it (none was copied to the output folder).
        CHECK_FALSE(fs::exists(dir / "out" / "level_textures"));
        checkGltfRoundTrip(dir / "out" / out, scene, readProbesFile(probes));
    }
    // The scene file's transform of the shape becomes the node's matrix: the same glTF under a
    // scene scale, a rotation, a translation and a non-uniform scale reads back at the same place.
    std::ofstream(dir / "src" / "moved.json") << R"({"name": "moved", "scale": 2, "shapes": [{"type": "mesh",
        "file": "level.gltf", "translate": [1, 2, 3], "rotate_deg": [10, 90, 0], "scale": [0.5, 1, 1.5]}],
        "grid": {"min": [0, 0, 0], "max": [1, 1, 1], "spacing": 0.5}})";
    const Scene moved = loadScene(dir / "src" / "moved.json");
    const test::CliResult m =
        test::runCli("export " + q(probes) + " --format gltf --scene " + q(dir / "src" / "moved.json") +
                     " -o " + q(dir / "out" / "moved.glb"));
    INFO(m.output);
    REQUIRE(m.exitCode == 0);
    checkGltfRoundTrip(dir / "out" / "moved.glb", moved, readProbesFile(probes));
    const std::string py = parserPython();
    if (!py.empty()) {
        const fs::path script = fs::path(PROBEPLACE_SOURCE_DIR) / "tests" / "output" / "check_exports.py";
        for (const char* out : {"level.gltf", "level.glb", "moved.glb"}) {
            const test::CliResult r =
                test::runCommand(q(py) + " " + q(script) + " " + q(probes) + " --gltf " +
                                 q(dir / "out" / out) + " --gltf-source " + q(dir / "src" / "level.gltf"));
            INFO(r.output);
            CHECK(r.exitCode == 0);
            CHECK(r.output.find("gltf source level.gltf: ") != std::string::npos);
            CHECK(r.output.find(" 0 texcoord sets") == std::string::npos);
            CHECK(r.output.find(" 0 texture images") == std::string::npos);
        }
    }
    fs::remove_all(dir);
}

TEST_CASE("export: bad input exits 2 naming the field; an existing file is replaced whole", "[export][cli]") {
    const fs::path dir = tempDir("bad");
    std::ofstream(dir / "other.json") << R"({"levels": []})";
    test::CliResult r = test::runCli("export " + q(dir / "other.json") + " --format godot");
    INFO(r.output);
    CHECK(r.exitCode == 2);
    CHECK(r.output.find("other.json: scene.name") != std::string::npos);
    std::ofstream(dir / "nopos.json")
        << R"({"scene": {"name": "x"}, "grid": {"spacing": 0.5}, "probes": [{"id": 0, "source": "auto"}]})";
    r = test::runCli("export " + q(dir / "nopos.json") + " --format unity");
    CHECK(r.exitCode == 2);
    CHECK(r.output.find("nopos.json: probes[0].position") != std::string::npos);
    const fs::path probes = handMadeProbes(dir, "x", {{{0, 0, 0}, {2, 2, 2}}});
    r = test::runCli("export " + q(probes) + " --format unreal");
    CHECK(r.exitCode == 2);
    CHECK(r.output.find("unreal") != std::string::npos);
    r = test::runCli("export " + q(probes) + " --format gltf -o " + q(dir / "x.obj"));
    CHECK(r.exitCode == 2);
    CHECK(r.output.find(".gltf or .glb") != std::string::npos);

    std::ofstream(dir / "probes.tscn") << "an older file, much longer than the new one will be ... ";
    r = test::runCli("export " + q(probes) + " --format godot");
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    CHECK(test::readText(dir / "probes.tscn").rfind("[gd_scene format=3]", 0) == 0);
    for (const auto& e : fs::directory_iterator(dir)) // no temporary left behind
        CHECK(e.path().filename().string().find(".tmp") == std::string::npos);
    fs::remove_all(dir);
}
