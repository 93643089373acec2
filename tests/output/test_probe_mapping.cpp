// The direction mapping of a baked probe in each engine that reads it (docs/export.md, "Which
// way a baked probe faces"): a probe in a room with a red wall at +X and a blue wall at −Z, read
// through each engine's documented latitude-longitude lookup after the export's change of frame.
// Each engine's formula is written out here from its shader or kernel source, as the docs cite it.
#include <cmath>
#include <filesystem>
#include <functional>

#include <catch2/catch.hpp>

#include "render/embree_scene.hpp"
#include "render/path_tracer.hpp"
#include "scene/scene_loader.hpp"

using namespace pp;

namespace {

const char* kLandmarks = R"({
  "name": "landmarks",
  "materials": {"grey": {"albedo": [0.6, 0.6, 0.6]}, "red": {"albedo": [0.8, 0.05, 0.05]},
                "blue": {"albedo": [0.05, 0.05, 0.8]}},
  "shapes": [{"type": "room", "min": [0, 0, 0], "max": [4, 3, 4], "material": "grey"},
             {"type": "box", "min": [3.9, 0, 0], "max": [4, 3, 4], "material": "red"},
             {"type": "box", "min": [0, 0, 0], "max": [4, 3, 0.1], "material": "blue"}],
  "lights": [{"type": "point", "position": [2, 2.5, 2], "intensity": [30, 30, 30]}],
  "render": {"resolution": [64, 32], "spp": 4, "bounces": 0, "seed": 1}
})";

constexpr double Pi = 3.14159265358979323846;

/// (u, v) with v from the top row, both in [0, 1).
using Lookup = std::function<glm::dvec2(glm::dvec3 world)>;

double wrap01(double u) {
    return u - std::floor(u);
}

enum class Wall { Red, Blue, Grey };

Wall wallAt(const PlanarImage& img, glm::dvec2 uv) {
    const int i = std::min(img.width - 1, int(wrap01(uv.x) * img.width));
    const int j = std::min(img.height - 1, int(uv.y * img.height));
    const size_t px = size_t(j) * img.width + i;
    const float r = img.plane(0)[px], g = img.plane(1)[px], b = img.plane(2)[px];
    if (r > 4 * b && r > 4 * g) return Wall::Red;
    if (b > 4 * r && b > 4 * g) return Wall::Blue;
    return Wall::Grey;
}

} // namespace

TEST_CASE("each engine reads a baked probe a half turn about the vertical from ours", "[output][export]") {
    const Scene scene = loadSceneText(kLandmarks, std::filesystem::temp_directory_path(), "landmarks.json");
    const EmbreeScene embree(scene);
    const ProbeRenderer renderer(scene, embree);
    const PlanarImage probe = renderer.renderOne({2.0f, 1.5f, 2.0f}, 1, renderOptionsFrom(scene.render));

    // Ours (docs/design.md#conventions): φ = atan2(z, x) from column 0, θ from the top row.
    const Lookup ours = [](glm::dvec3 d) {
        return glm::dvec2(wrap01(std::atan2(d.z, d.x) / (2 * Pi)), std::acos(d.y) / Pi);
    };
    // Unity's Skybox/Panoramic shader (ToRadialCoords): u = 0.5 − atan2(z, x)/2π, v = 1 − acos(y)/π
    // from the bottom, in Unity's frame, which the export reaches by negating z.
    const Lookup unity = [](glm::dvec3 w) {
        const glm::dvec3 d(w.x, w.y, -w.z);
        return glm::dvec2(wrap01(0.5 - std::atan2(d.z, d.x) / (2 * Pi)), std::acos(d.y) / Pi);
    };
    // Blender Cycles' Environment Texture (direction_to_equirectangular): u = 0.5 − atan2(y, x)/2π,
    // v = 1 − acos(z)/π from the bottom, in Blender's +Z-up frame: (x, y, z) -> (x, −z, y).
    const Lookup blender = [](glm::dvec3 w) {
        const glm::dvec3 d(w.x, -w.z, w.y);
        return glm::dvec2(wrap01(0.5 - std::atan2(d.y, d.x) / (2 * Pi)), std::acos(d.z) / Pi);
    };
    // three.js (equirectUv), the usual glTF viewer: u = atan2(z, x)/2π + 0.5, v = asin(y)/π + 0.5
    // from the bottom, in glTF's frame, which is ours.
    const Lookup threejs = [](glm::dvec3 d) {
        return glm::dvec2(wrap01(std::atan2(d.z, d.x) / (2 * Pi) + 0.5), 0.5 - std::asin(d.y) / Pi);
    };

    // Our own mapping shows the walls where they are.
    CHECK(wallAt(probe, ours({1, 0, 0})) == Wall::Red);
    CHECK(wallAt(probe, ours({0, 0, -1})) == Wall::Blue);
    CHECK(wallAt(probe, ours({-1, 0, 0})) == Wall::Grey);
    CHECK(wallAt(probe, ours({0, 0, 1})) == Wall::Grey);
    // Every engine agrees with the others, and with ours turned by 180° about +Y: looking at the
    // red wall (+X) it shows the wall behind the probe.
    for (const auto& [name, lookup] :
         {std::pair<const char*, Lookup>{"unity", unity}, {"blender", blender}, {"three.js", threejs}}) {
        INFO(name);
        for (int k = 0; k < 16; ++k) {
            const double a = 2 * Pi * (k + 0.5) / 16, up = 0.3 * std::sin(3.0 * k);
            const glm::dvec3 d = glm::normalize(glm::dvec3(std::cos(a), up, std::sin(a)));
            const glm::dvec2 e = lookup(d), o = ours({-d.x, d.y, -d.z});
            CHECK(std::fabs(wrap01(e.x - o.x + 0.5) - 0.5) < 1e-9);
            CHECK(e.y == Approx(o.y).margin(1e-9));
        }
        CHECK(wallAt(probe, lookup({-1, 0, 0})) == Wall::Red);
        CHECK(wallAt(probe, lookup({0, 0, 1})) == Wall::Blue);
        CHECK(wallAt(probe, lookup({1, 0, 0})) == Wall::Grey);
    }
}
