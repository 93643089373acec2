// Fuzz target: a scene file (scene/scene_loader.cpp), then what a scene drives first: the Embree
// scene, the validity rules at the grid's corners and centre, and one tiny probe rendered at the
// centre, so that a value the loader lets through cannot crash Embree or the path tracer.
#include <algorithm>

#include "fuzz_input.hpp"
#include "grid/validity.hpp"
#include "render/embree_scene.hpp"
#include "render/path_tracer.hpp"
#include "scene/scene_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    return pp::fuzz::expectInputErrorOnly([&] {
        const std::string text(reinterpret_cast<const char*>(data), size);
        // Mesh files are found beside the hostile corpus (its small OBJ files).
        pp::SceneWarnings warnings;
        const pp::Scene scene =
            pp::loadSceneText(text, PROBEPLACE_SOURCE_DIR "/tests/hostile", "fuzz.json", &warnings);
        const pp::EmbreeScene embree(scene);
        const glm::vec3 mid = 0.5f * (scene.grid.min + scene.grid.max);
        for (const glm::vec3& p : {scene.grid.min, scene.grid.max, mid})
            (void)pp::pointState(scene, embree, p);
        pp::RenderOptions ro = pp::renderOptionsFrom(scene.render);
        ro.width = 4;
        ro.height = 2;
        ro.spp = 1;
        ro.bounces = std::min(ro.bounces, 1);
        const pp::ProbeRenderer renderer(scene, embree);
        (void)renderer.renderOne(mid, 1, ro);
    });
}
