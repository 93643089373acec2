// Scene loading (host/scene/scene_loader.hpp): the shipped scenes, the analytic
// shapes' orientation, mesh files through assimp (OBJ, glTF, FBX), and one case
// per kind of malformed scene, each of which must name the field at fault.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "../fixture.hpp"
#include "core/embedded.hpp"
#include "core/errors.hpp"
#include "scene/scene_loader.hpp"

namespace fs = std::filesystem;

namespace {

// A fresh folder per test, named for this file.
struct TempDir : pp::test::TempDir {
    TempDir() : pp::test::TempDir("pp_scene_test_") {}
};

fs::path sharedScenes() {
    return fs::path(PROBEPLACE_SHARED_DIR) / "scenes";
}

/// Loads scene JSON (mesh paths relative to dir) and returns the InputError's message, or "" if none.
std::string loadError(const std::string& json, const fs::path& dir = fs::temp_directory_path()) {
    try {
        pp::SceneWarnings w;
        pp::loadSceneText(json, dir, "bad.json", &w);
    } catch (const pp::InputError& e) {
        return e.what();
    }
    return "";
}

size_t triangleCount(const pp::Scene& s) {
    size_t n = 0;
    for (auto& m : s.meshes)
        n += m.triangles.size();
    return n;
}

glm::vec3 faceNormal(const pp::TriangleMesh& m, size_t t) {
    auto tri = m.triangles[t];
    return glm::normalize(
        glm::cross(m.positions[tri.y] - m.positions[tri.x], m.positions[tri.z] - m.positions[tri.x]));
}

float totalArea(const pp::TriangleMesh& m) {
    float a = 0.0f;
    for (auto tri : m.triangles)
        a += 0.5f * glm::length(glm::cross(m.positions[tri.y] - m.positions[tri.x],
                                           m.positions[tri.z] - m.positions[tri.x]));
    return a;
}

std::string base64(const std::vector<uint8_t>& bytes) {
    static const char* abc = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    for (size_t i = 0; i < bytes.size(); i += 3) {
        uint32_t v = uint32_t(bytes[i]) << 16;
        if (i + 1 < bytes.size()) v |= uint32_t(bytes[i + 1]) << 8;
        if (i + 2 < bytes.size()) v |= bytes[i + 2];
        out += abc[(v >> 18) & 63];
        out += abc[(v >> 12) & 63];
        out += i + 1 < bytes.size() ? abc[(v >> 6) & 63] : '=';
        out += i + 2 < bytes.size() ? abc[v & 63] : '=';
    }
    return out;
}

template <class T> void append(std::vector<uint8_t>& b, const T& v) {
    const auto* p = reinterpret_cast<const uint8_t*>(&v);
    b.insert(b.end(), p, p + sizeof(T));
}

} // namespace

TEST_CASE("every shipped scene loads", "[scene]") {
    const auto& all = pp::embeddedScenes();
    REQUIRE(all.size() >= 8);
    for (const char* required : {"room_single_light", "room_pillar", "two_rooms", "wall_two_lights_door_open",
                                 "wall_two_lights_door_closed", "ring_room", "lift_shaft", "station"})
        CHECK(all.count(std::string(required) + ".json") == 1);
    for (const auto& [file, text] : all) {
        INFO(file);
        // The wrappers of ../shared levels need their mesh files; skip them, saying so, when absent.
        bool needsShared = text.find("../../shared/scenes/") != std::string::npos;
        if (needsShared && !fs::exists(sharedScenes())) {
            WARN("skipping " << file << ": " << sharedScenes() << " is absent");
            continue;
        }
        pp::SceneWarnings warnings;
        pp::Scene s = pp::loadEmbeddedScene(file, &warnings);
        CHECK(s.name == fs::path(file).stem().string());
        CHECK(triangleCount(s) > 0);
        CHECK((s.lights.size() > 0 ||
               std::any_of(s.materials.begin(), s.materials.end(),
                           [](const pp::Material& m) { return m.emission != glm::vec3(0.0f); })));
        CHECK((s.grid.spacing || s.grid.dims));
        for (int k = 0; k < 3; ++k)
            CHECK(s.grid.min[k] <= s.grid.max[k]);
        for (auto& m : s.meshes) {
            CHECK(m.normals.size() == m.positions.size());
            CHECK(m.materialIds.size() == m.triangles.size());
            for (auto id : m.materialIds)
                REQUIRE(id < s.materials.size());
        }
        // The file on disk is the embedded text, and reads the same.
        fs::path onDisk = fs::path(PROBEPLACE_SOURCE_DIR) / "scenes" / file;
        if (fs::exists(onDisk)) CHECK(triangleCount(pp::loadScene(onDisk, &warnings)) == triangleCount(s));
    }
}

TEST_CASE("the small test scenes have the grid sizes the tests expect", "[scene]") {
    for (const char* name : {"room_single_light", "room_pillar", "two_rooms", "wall_two_lights_door_open",
                             "wall_two_lights_door_closed", "ring_room", "lift_shaft"}) {
        INFO(name);
        pp::Scene s = pp::loadEmbeddedScene(name);
        REQUIRE(s.grid.spacing);
        glm::vec3 n = (s.grid.max - s.grid.min) / *s.grid.spacing + 1.0f;
        double points = double(int(n.x + 1e-3f)) * int(n.y + 1e-3f) * int(n.z + 1e-3f);
        CHECK(points >= 300);
        CHECK(points <= 3000);
        CHECK(s.render.width == 32);
        CHECK(s.render.height == 16);
    }
    // The station renders at 64x32, 2 spp, so the README's main job fits in a minute on 2 cores
    // (docs/decisions.md); --resolution 128x64 gives the paper's size.
    pp::Scene station = pp::loadEmbeddedScene("station");
    CHECK(station.render.width == 64);
    CHECK(station.render.height == 32);
    CHECK(station.playerStarts.size() == 1);
}

TEST_CASE("a room's normals point inward and a box's outward", "[scene]") {
    pp::Scene s = pp::loadSceneText(R"({
        "shapes": [{"type": "room", "min": [0, 0, 0], "max": [4, 3, 2]},
                   {"type": "box", "min": [1, 0, 0.5], "max": [2, 1, 1.5]}]})",
                                    ".", "t.json");
    REQUIRE(s.meshes.size() == 2);
    const glm::vec3 roomCentre(2, 1.5, 1), boxCentre(1.5, 0.5, 1);
    for (int which = 0; which < 2; ++which) {
        const auto& m = s.meshes[size_t(which)];
        REQUIRE(m.triangles.size() == 12);
        glm::vec3 centre = which == 0 ? roomCentre : boxCentre;
        for (size_t t = 0; t < m.triangles.size(); ++t) {
            glm::vec3 n = faceNormal(m, t);
            glm::vec3 toCentre = centre - m.positions[m.triangles[t].x];
            if (which == 0)
                CHECK(glm::dot(n, toCentre) > 0.0f); // inward
            else
                CHECK(glm::dot(n, toCentre) < 0.0f); // outward
            for (int k = 0; k < 3; ++k)
                CHECK(glm::dot(m.normals[m.triangles[t][k]], n) == Approx(1.0f));
        }
    }
    // The default material is grey 0.5.
    REQUIRE(s.materials.size() == 1);
    CHECK(s.materials[0].albedo == glm::vec3(0.5f));
}

TEST_CASE("room openings cut exactly the doorway out of the walls", "[scene]") {
    pp::Scene s = pp::loadSceneText(R"({
        "shapes": [{"type": "room", "min": [0, 0, 0], "max": [4, 3, 2],
                    "openings": [{"min": [3.95, 0, 0.4], "max": [4.05, 2.2, 1.6]}]}]})",
                                    ".", "t.json");
    const auto& m = s.meshes[0];
    const float full = 2 * (4 * 3 + 4 * 2 + 3 * 2);
    CHECK(totalArea(m) == Approx(full - 2.2f * 1.2f));
    // The floor (plane y = 0) touches the opening but is not cut: it does not pass through it.
    float floorArea = 0.0f;
    for (size_t t = 0; t < m.triangles.size(); ++t)
        if (faceNormal(m, t).y > 0.5f)
            floorArea +=
                0.5f * glm::length(glm::cross(m.positions[m.triangles[t].y] - m.positions[m.triangles[t].x],
                                              m.positions[m.triangles[t].z] - m.positions[m.triangles[t].x]));
    CHECK(floorArea == Approx(8.0f));
    // No triangle of the x = 4 wall covers the doorway's centre.
    for (size_t t = 0; t < m.triangles.size(); ++t) {
        auto tri = m.triangles[t];
        if (std::abs(m.positions[tri.x].x - 4.0f) > 1e-5f || std::abs(faceNormal(m, t).x) < 0.5f) continue;
        glm::vec3 lo = glm::min(m.positions[tri.x], glm::min(m.positions[tri.y], m.positions[tri.z]));
        glm::vec3 hi = glm::max(m.positions[tri.x], glm::max(m.positions[tri.y], m.positions[tri.z]));
        CHECK_FALSE((lo.y < 1.1f && hi.y > 1.1f && lo.z < 1.0f && hi.z > 1.0f));
    }
}

TEST_CASE("quad shapes face u x v; lights, grid and settings are read with their defaults", "[scene]") {
    pp::Scene s = pp::loadSceneText(R"({
        "name": "t", "notes": ["ours", "lights too"], "scale": 2,
        "materials": {"lamp": {"emission": [5, 4, 3]}},
        "shapes": [{"type": "quad", "corner": [0, 1, 0], "u": [1, 0, 0], "v": [0, 0, 1], "material": "lamp"}],
        "lights": [{"type": "point", "position": [1, 1, 1]},
                   {"type": "spot", "position": [0, 1, 0], "direction": [0, -2, 0], "angle_deg": 30},
                   {"type": "quad", "corner": [0, 1, 0], "u": [1, 0, 0], "v": [0, 0, 1], "radiance": [2, 2, 2]},
                   {"type": "sun", "direction": [0, -1, 1]}],
        "grid": {"spacing": 0.25, "min": [0, 0, 0], "max": [1, 1, 1], "min_clearance": 0.1},
        "render": {"resolution": [64, 32], "spp": 2, "bounces": 0, "seed": 7},
        "placement": {"aggressiveness": 1.5, "max_probes": 12},
        "importance": [{"min": [0, 0, 0], "max": [1, 1, 1], "weight": 2}],
        "exclude": [{"min": [0, 0, 0], "max": [0.5, 0.5, 0.5]}], "only_importance": true,
        "cluster_scale": [{"min": [0, 0, 0], "max": [1, 1, 1], "scale": 0.5}],
        "player_starts": [[0.5, 0.5, 0.5]], "existing_probes": [[0.25, 0.25, 0.25]]})",
                                    ".", "t.json");
    CHECK(s.name == "t");
    CHECK(glm::dot(faceNormal(s.meshes[0], 0), glm::vec3(0, -1, 0)) == Approx(1.0f));
    CHECK(s.meshes[0].positions[1] == glm::vec3(2, 2, 0)); // scale 2 applies to positions
    REQUIRE(s.lights.size() == 4);
    CHECK(s.lights[0].intensity == glm::vec3(1.0f));
    CHECK(s.lights[1].type == pp::LightType::Spot);
    CHECK(s.lights[1].direction.y == Approx(-1.0f));
    CHECK(s.lights[1].blend == Approx(0.15f));
    CHECK(s.lights[2].u == glm::vec3(2, 0, 0));
    CHECK(s.lights[3].angleDeg == Approx(0.53f));
    CHECK(glm::length(s.lights[3].direction) == Approx(1.0f));
    CHECK(*s.grid.spacing == Approx(0.5f));
    CHECK(s.grid.minClearance == Approx(0.2f));
    CHECK(s.render.width == 64);
    CHECK(s.render.seed == 7);
    CHECK(s.placement.maxProbes == 12);
    CHECK(s.onlyImportance);
    CHECK(s.importance[0].weight == 2.0f);
    CHECK(s.clusterScale[0].scale == 0.5f);
    CHECK(s.existingProbes[0] == glm::vec3(0.5f));

    // Defaults: grid box = geometry bounds half a spacing inside, spacing 0.5, render 128x64.
    pp::Scene d = pp::loadSceneText(R"({"shapes": [{"type": "room", "min": [0, 0, 0], "max": [4, 3, 2]}]})",
                                    ".", "d.json");
    CHECK(d.name == "d");
    CHECK(*d.grid.spacing == 0.5f);
    CHECK(d.grid.min == glm::vec3(0.25f));
    CHECK(d.grid.max == glm::vec3(3.75f, 2.75f, 1.75f));
    CHECK(d.render.width == 128);
    CHECK(d.render.height == 64);
    CHECK_FALSE(d.placement.maxProbes);
}

TEST_CASE("OBJ with negative indices, no normals and a missing texture", "[scene]") {
    TempDir dir;
    dir.write("m.mtl", "newmtl red\nKd 0.8 0.1 0.1\nmap_Kd textures/missing.png\n"
                       "newmtl lamp\nKd 0.5 0.5 0.5\nKe 4 3 2\n"
                       "newmtl white\nKd 1.2 1 1\n");
    dir.write("m.obj", "mtllib m.mtl\n"
                       "v 0 0 0\nv 1 0 0\nv 1 0 1\nv 0 0 1\n"
                       "usemtl red\nf -4 -1 -2 -3\n" // the floor, wound so that its normal is +y
                       "v 0 1 0\nv 1 1 0\nv 1 1 1\n"
                       "usemtl lamp\nf -3 -2 -1\n"
                       "v 0 2 0\nv 1 2 0\nv 1 2 1\n"
                       "usemtl white\nf -3 -2 -1\n");
    pp::SceneWarnings warnings;
    pp::Scene s =
        pp::loadSceneText(R"({"shapes": [{"type": "mesh", "file": "m.obj", "translate": [10, 0, 0]}]})",
                          dir.path, "obj.json", &warnings);
    REQUIRE(s.meshes.size() == 1);
    const auto& m = s.meshes[0];
    REQUIRE(m.triangles.size() == 4);
    // Negative indices resolved: the quad spans x 10..11, z 0..1 at y 0.
    glm::vec3 lo(1e9f), hi(-1e9f);
    for (auto& p : m.positions)
        lo = glm::min(lo, p), hi = glm::max(hi, p);
    CHECK(lo == glm::vec3(10, 0, 0));
    CHECK(hi == glm::vec3(11, 2, 1));
    // Normals computed, unit length, agreeing with the winding.
    for (size_t t = 0; t < m.triangles.size(); ++t)
        for (int k = 0; k < 3; ++k)
            CHECK(glm::dot(m.normals[m.triangles[t][k]], faceNormal(m, t)) == Approx(1.0f).margin(1e-4));
    CHECK(faceNormal(m, 0).y == Approx(1.0f));
    // Materials: Kd to albedo (clamped below 1), Ke to emission; the texture is a warning only.
    auto mat = [&](const std::string& suffix) {
        for (auto& x : s.materials)
            if (x.name.size() >= suffix.size() &&
                x.name.compare(x.name.size() - suffix.size(), suffix.size(), suffix) == 0)
                return x;
        FAIL("no material " << suffix);
        return pp::Material{};
    };
    CHECK(mat("/red").albedo.x == Approx(0.8f));
    CHECK(mat("/lamp").emission == glm::vec3(4, 3, 2));
    CHECK(mat("/white").albedo.x < 1.0f);
    REQUIRE(warnings.size() == 1);
    CHECK(warnings[0].find("missing.png") != std::string::npos);
}

TEST_CASE("glTF: emissive material with emissive strength and KHR_lights_punctual lights", "[scene]") {
    TempDir dir;
    // One quad at y = 0 facing +y, indices 0 2 1 / 0 3 2.
    std::vector<uint8_t> buf;
    for (float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 1.f, 0.f, 1.f, 0.f, 0.f, 1.f})
        append(buf, v);
    for (uint16_t i : {0, 2, 1, 0, 3, 2})
        append(buf, i);
    std::string gltf = R"({
      "asset": {"version": "2.0"},
      "extensionsUsed": ["KHR_lights_punctual", "KHR_materials_emissive_strength"],
      "extensions": {"KHR_lights_punctual": {"lights": [
        {"type": "point", "color": [1, 0.5, 1], "intensity": 683},
        {"type": "spot", "color": [1, 1, 1], "intensity": 1366, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.4}}]}},
      "scene": 0, "scenes": [{"nodes": [0, 1, 2]}],
      "nodes": [{"mesh": 0, "name": "floor"},
                {"name": "bulb", "translation": [1, 2, 3], "extensions": {"KHR_lights_punctual": {"light": 0}}},
                {"name": "spot", "translation": [0, 3, 0], "rotation": [-0.70710678, 0, 0, 0.70710678],
                 "extensions": {"KHR_lights_punctual": {"light": 1}}}],
      "materials": [{"name": "glow", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.2, 0.2, 1]},
                     "emissiveFactor": [1, 0.5, 0.25],
                     "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4}}}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
      "buffers": [{"byteLength": )" +
                       std::to_string(buf.size()) + R"(, "uri": "data:application/octet-stream;base64,)" +
                       base64(buf) + R"("}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 12}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 0, 1]},
                    {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}]
    })";
    dir.write("lamp.gltf", gltf);
    pp::SceneWarnings warnings;
    pp::Scene s = pp::loadSceneText(R"({"shapes": [{"type": "mesh", "file": "lamp.gltf"}]})", dir.path,
                                    "g.json", &warnings);
    CHECK(warnings.empty());
    REQUIRE(s.meshes.size() == 1);
    REQUIRE(s.meshes[0].triangles.size() == 2);
    CHECK(faceNormal(s.meshes[0], 0).y == Approx(1.0f));
    const pp::Material& glow = s.materials[s.meshes[0].materialIds[0]];
    CHECK(glow.albedo.x == Approx(0.8f));
    CHECK(glow.albedo.y == Approx(0.2f));
    CHECK(glow.emission.x == Approx(4.0f));
    CHECK(glow.emission.y == Approx(2.0f));
    CHECK(glow.emission.z == Approx(1.0f));
    REQUIRE(s.lights.size() == 2);
    // Candela to W/sr at 683 lm/W.
    const pp::Light& p = s.lights[0];
    CHECK(p.type == pp::LightType::Point);
    CHECK(p.position.x == Approx(1.0f));
    CHECK(p.position.y == Approx(2.0f));
    CHECK(p.position.z == Approx(3.0f));
    CHECK(p.intensity.x == Approx(1.0f));
    CHECK(p.intensity.y == Approx(0.5f));
    const pp::Light& sp = s.lights[1];
    CHECK(sp.type == pp::LightType::Spot);
    CHECK(sp.position.y == Approx(3.0f));
    CHECK(sp.direction.y == Approx(-1.0f).margin(1e-5));
    CHECK(sp.intensity.x == Approx(2.0f));
    CHECK(sp.angleDeg == Approx(0.4 * 180.0 / M_PI));
    CHECK(sp.blend == Approx(0.5f));
}

TEST_CASE("FBX (ASCII 7.4) meshes and materials are read", "[scene]") {
    TempDir dir;
    dir.write("quad.fbx", R"(; FBX 7.4.0 project file
FBXHeaderExtension:  {
	FBXHeaderVersion: 1003
	FBXVersion: 7400
}
GlobalSettings:  {
	Version: 1000
	Properties70:  {
		P: "UpAxis", "int", "Integer", "",1
		P: "UpAxisSign", "int", "Integer", "",1
		P: "FrontAxis", "int", "Integer", "",2
		P: "FrontAxisSign", "int", "Integer", "",1
		P: "CoordAxis", "int", "Integer", "",0
		P: "CoordAxisSign", "int", "Integer", "",1
		P: "UnitScaleFactor", "double", "Number", "",1
	}
}
Objects:  {
	Geometry: 1000, "Geometry::quad", "Mesh" {
		Vertices: *12 {
			a: 0,0,0,1,0,0,1,0,1,0,0,1
		}
		PolygonVertexIndex: *4 {
			a: 0,3,2,-2
		}
		GeometryVersion: 124
		LayerElementMaterial: 0 {
			Version: 101
			Name: ""
			MappingInformationType: "AllSame"
			ReferenceInformationType: "IndexToDirect"
			Materials: *1 {
				a: 0
			}
		}
		Layer: 0 {
			Version: 100
			LayerElement:  {
				Type: "LayerElementMaterial"
				TypedIndex: 0
			}
		}
	}
	Model: 2000, "Model::quad", "Mesh" {
		Version: 232
		Properties70:  {
			P: "Lcl Translation", "Lcl Translation", "", "A",0,1,0
		}
	}
	Material: 3000, "Material::glow", "" {
		Version: 102
		ShadingModel: "phong"
		Properties70:  {
			P: "DiffuseColor", "Color", "", "A",0.2,0.4,0.6
			P: "EmissiveColor", "Color", "", "A",1,2,3
			P: "EmissiveFactor", "Number", "", "A",1
		}
	}
}
Connections:  {
	C: "OO",2000,0
	C: "OO",1000,2000
	C: "OO",3000,2000
}
)");
    pp::Scene s =
        pp::loadSceneText(R"({"shapes": [{"type": "mesh", "file": "quad.fbx", "rotate_deg": [0, 90, 0]}]})",
                          dir.path, "f.json");
    REQUIRE(s.meshes.size() == 1);
    const auto& m = s.meshes[0];
    REQUIRE(m.triangles.size() == 2);
    // The node's translation (y = 1) applies, then the JSON rotation (90 deg about y: x -> -z).
    for (auto& p : m.positions) {
        CHECK(p.y == Approx(1.0f));
        CHECK(p.x >= -1e-5f);
        CHECK(p.z <= 1e-5f);
    }
    CHECK(faceNormal(m, 0).y == Approx(1.0f));
    const pp::Material& glow = s.materials[m.materialIds[0]];
    CHECK(glow.albedo.y == Approx(0.4f));
    CHECK(glow.emission == glm::vec3(1, 2, 3));
}

TEST_CASE("the real Cornell box loads with its light material emissive", "[scene]") {
    fs::path obj = sharedScenes() / "cornell_box" / "CornellBox-Original.obj";
    if (!fs::exists(obj)) {
        WARN("skipping: " << obj << " is absent");
        return;
    }
    pp::SceneWarnings warnings;
    pp::Scene s = pp::loadScene(fs::path(PROBEPLACE_SOURCE_DIR) / "scenes" / "cornell_box.json", &warnings);
    REQUIRE(triangleCount(s) == 36);
    bool found = false;
    for (auto& m : s.materials)
        if (m.name.size() >= 6 && m.name.compare(m.name.size() - 6, 6, "/light") == 0) {
            found = true;
            CHECK(m.emission == glm::vec3(17, 12, 4));
        }
    CHECK(found);
    // Negative indices: the floor lies at y = 0 with its normal up, inside the box.
    glm::vec3 lo(1e9f), hi(-1e9f);
    for (auto& p : s.meshes[0].positions)
        lo = glm::min(lo, p), hi = glm::max(hi, p);
    CHECK(lo.y == Approx(0.0f));
    CHECK(hi.y == Approx(1.99f));
}

TEST_CASE("the shared game maps load with their textures missing as warnings", "[scene]") {
    for (const char* name : {"dutility", "pandora", "living_room"}) {
        fs::path file = fs::path(PROBEPLACE_SOURCE_DIR) / "scenes" / (std::string(name) + ".json");
        if (!fs::exists(sharedScenes() / name)) {
            WARN("skipping " << name << ": " << (sharedScenes() / name) << " is absent");
            continue;
        }
        INFO(name);
        pp::SceneWarnings warnings;
        pp::Scene s = pp::loadScene(file, &warnings);
        CHECK(triangleCount(s) > 1000);
        CHECK(!s.lights.empty());
        if (std::string(name) != "living_room") CHECK(warnings.size() == 1);
    }
}

TEST_CASE("malformed scenes throw InputError naming the field", "[scene]") {
    auto expect = [](const std::string& json, std::initializer_list<const char*> parts) {
        std::string msg = loadError(json);
        INFO(json);
        INFO(msg);
        REQUIRE_FALSE(msg.empty());
        CHECK(msg.rfind("bad.json: ", 0) == 0);
        for (const char* p : parts)
            CHECK(msg.find(p) != std::string::npos);
    };
    const std::string room = R"({"type": "room", "min": [0, 0, 0], "max": [1, 1, 1]})";
    SECTION("unknown field") {
        expect(R"({"shapes": [)" + room + R"(], "colour": 1})", {"colour", "unknown field"});
        expect(R"({"shapes": [)" + room +
                   R"(, {"type": "box", "min": [0, 0, 0], "max": [1, 1, 1], "colur": "x"}]})",
               {"shapes[1].colur", "unknown field"});
        expect(R"({"materials": {"w": {"albedo": [0.5, 0.5, 0.5], "rough": 1}}})", {"materials.w.rough"});
        expect(R"({"shapes": [)" + room + R"(], "render": {"sp": 4}})", {"render.sp"});
    }
    SECTION("wrong type") {
        expect(R"({"shapes": [{"type": "room", "min": "zero", "max": [1, 1, 1]}]})",
               {"shapes[0].min", "expected an array of 3 numbers, got a string"});
        expect(R"({"shapes": [)" + room + R"(], "render": {"spp": 2.5}})",
               {"render.spp", "expected an integer"});
        expect(R"({"shapes": [)" + room + R"(], "only_importance": "yes"})",
               {"only_importance", "true or false"});
        expect(R"({"shapes": {}})", {"shapes", "expected an array"});
        expect(R"({"shapes": [{"type": "sphere"}]})", {"shapes[0].type", "sphere"});
        expect(R"({"shapes": [)" + room +
                   R"(], "lights": [{"type": "point", "position": [0, 0, 0], "intensity": [1, "a", 1]}]})",
               {"lights[0].intensity", "element 1 is a string"});
    }
    SECTION("wrong length") {
        expect(R"({"shapes": [{"type": "room", "min": [0, 0], "max": [1, 1, 1]}]})",
               {"shapes[0].min", "expected an array of 3 numbers, got an array of 2 elements"});
        expect(R"({"shapes": [)" + room + R"(], "render": {"resolution": [32]}})",
               {"render.resolution", "2 integers"});
    }
    SECTION("missing mesh file") {
        expect(R"({"shapes": [{"type": "mesh", "file": "nowhere/level.obj"}]})",
               {"shapes[0].file", "mesh file not found", "level.obj"});
    }
    SECTION("negative or zero spacing") {
        expect(R"({"shapes": [)" + room + R"(], "grid": {"spacing": -0.5}})",
               {"grid.spacing", "> 0", "-0.5"});
        expect(R"({"shapes": [)" + room + R"(], "grid": {"spacing": 0}})", {"grid.spacing"});
    }
    SECTION("bad JSON, with line and column") {
        expect("{\n  \"name\": \"x\",\n  \"shapes\": [,]\n}", {"invalid JSON", "line 3"});
        expect("", {"invalid JSON"});
    }
    SECTION("ranges and references") {
        expect(R"({"materials": {"w": {"albedo": [1, 0.5, 0.5]}}})", {"materials.w.albedo", "[0, 1)"});
        expect(R"({"shapes": [{"type": "room", "min": [0, 0, 0], "max": [1, -1, 1]}]})",
               {"shapes[0]", "min < max"});
        expect(R"({"shapes": [{"type": "box", "min": [0, 0, 0], "max": [1, 1, 1], "material": "steel"}]})",
               {"shapes[0].material", "unknown material \"steel\""});
        expect(R"({"shapes": [)" + room + R"(], "render": {"resolution": [0, 16]}})",
               {"render.resolution[0]"});
        expect(R"({"shapes": [)" + room +
                   R"(], "lights": [{"type": "spot", "position": [0, 0, 0], "angle_deg": 120}]})",
               {"lights[0].angle_deg"});
        expect(R"({"shapes": [)" + room +
                   R"(], "lights": [{"type": "quad", "corner": [0, 0, 0], "u": [1, 0, 0], "v": [2, 0, 0]}]})",
               {"lights[0]", "parallel"});
        expect(R"({"shapes": [)" + room + R"(], "grid": {"spacing": 0.5, "dims": [2, 2, 2]}})",
               {"grid", "not both"});
        expect(R"({"shapes": [)" + room + R"(], "only_importance": true})", {"only_importance"});
        expect(R"({"shapes": [)" + room + R"(], "placement": {"max_probes": 0}})", {"placement.max_probes"});
        expect(R"({"name": "a", "name": "b"})", {"\"name\"", "twice"});
        expect(R"({"shapes": [{"type": "mesh"}]})", {"shapes[0].file", "required"});
    }
}

TEST_CASE("a mesh file assimp cannot read is an InputError naming the field", "[scene]") {
    TempDir dir;
    dir.write("junk.fbx", "Kaydara FBX Binary  \x00\x1a\x00 garbage");
    for (const char* f : {"junk.fbx"}) {
        std::string msg =
            loadError(std::string(R"({"shapes": [{"type": "mesh", "file": ")") + f + "\"}]}", dir.path);
        INFO(msg);
        CHECK(msg.find("shapes[0].file") != std::string::npos);
    }
}

TEST_CASE("loadScene reports a missing scene file and an unknown built-in scene", "[scene]") {
    CHECK_THROWS_AS(pp::loadScene("/nonexistent/x.json"), pp::InputError);
    try {
        pp::loadEmbeddedScene("no_such_scene");
        FAIL("no error");
    } catch (const pp::InputError& e) {
        CHECK(std::string(e.what()).find("station") != std::string::npos); // lists what there is
    }
}

TEST_CASE("coordinates beyond the bound and numbers beyond double are input errors naming the field",
          "[scene]") {
    const std::string room = R"({"type": "room", "min": [0, 0, 0], "max": [4, 3, 4]})";
    const std::pair<std::string, std::string> cases[] = {
        {R"({"shapes": [{"type": "box", "min": [0, 0, 0], "max": [1e25, 1, 1]}]})", "shapes[0].max"},
        {R"({"shapes": [)" + room + R"(], "lights": [{"type": "point", "position": [1000001, 1, 1]}]})",
         "lights[0].position"},
        {R"({"shapes": [)" + room + R"(], "lights": [{"type": "quad", "corner": [1, 1, 1], "u": [2e6, 0, 0],
           "v": [0, 0, 1]}]})",
         "lights[0]: corner + u + v"},
        {R"({"scale": 1e20, "shapes": [)" + room + "]}", "shapes[0].max"},
        {R"({"shapes": [)" + room + R"(], "grid": {"spacing": 1e-300}})", "grid.spacing"},
        {R"({"shapes": [)" + room + R"(], "grid": {"spacing": 1e309}})", "number overflow"},
        {R"({"shapes": [)" + room + R"(], "grid": {"min": [0, 0, 0], "max": [1e7, 1, 1]}})", "grid.max"},
    };
    for (const auto& [text, field] : cases) {
        INFO(text);
        CHECK_THROWS_WITH(pp::loadSceneText(text, ".", "bounds.json"), Catch::Contains(field));
        CHECK_THROWS_AS(pp::loadSceneText(text, ".", "bounds.json"), pp::InputError);
    }
    // At the bound itself a scene is still taken.
    CHECK_NOTHROW(pp::loadSceneText(
        R"({"shapes": [{"type": "box", "min": [-1e6, 0, 0], "max": [1e6, 1, 1]}]})", ".", "bounds.json"));
}

TEST_CASE("an existing probe may give its projection box; a bad one names the field", "[scene]") {
    const std::string room = R"({"type": "room", "min": [0, 0, 0], "max": [8, 3, 6]})";
    const pp::Scene s = pp::loadSceneText(R"({"scale": 2, "shapes": [)" + room +
                                              R"(], "existing_probes": [[1, 1, 1], {"position": [2, 1, 1]},
               {"position": [3, 1, 1], "projection": {"min": [0, 0, 0], "max": [4, 1.5, 3]}}]})",
                                          ".", "p.json");
    REQUIRE(s.existingProbes.size() == 3);
    REQUIRE(s.existingProjections.size() == 3);
    CHECK(s.existingProbes[1] == glm::vec3(4, 2, 2)); // scale 2
    CHECK_FALSE(s.existingProjections[0]);
    CHECK_FALSE(s.existingProjections[1]);
    REQUIRE(s.existingProjections[2]);
    CHECK(s.existingProjections[2]->min == glm::vec3(0.0f));
    CHECK(s.existingProjections[2]->max == glm::vec3(8, 3, 6)); // scale 2 applies to the box too
    for (const auto& [probe, field, what] : std::vector<std::array<std::string, 3>>{
             {R"({"position": [1, 1, 1], "projection": {"min": [2, 0, 0], "max": [1, 3, 6]}})",
              "existing_probes[0].projection", "min < max"},
             {R"({"position": [1, 1, 1], "projection": {"min": [0, 0, 0]}})",
              "existing_probes[0].projection.max", "required"},
             {R"({"position": [1, 1, 1], "projection": {"min": [0, 0, 0], "max": [1e7, 3, 6]}})",
              "existing_probes[0].projection.max", "within"},
             {R"({"projection": {"min": [0, 0, 0], "max": [1, 3, 6]}})", "existing_probes[0].position",
              "required"},
             {R"({"position": [1, 1, 1], "box": {}})", "existing_probes[0].box", "unknown field"}}) {
        const std::string msg =
            loadError(R"({"shapes": [)" + room + R"(], "existing_probes": [)" + probe + "]}");
        INFO(probe << "\n" << msg);
        CHECK(msg.find(field) != std::string::npos);
        CHECK(msg.find(what) != std::string::npos);
    }
}
