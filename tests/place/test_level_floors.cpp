// Probes stand on a floor: in living_room (../shared/scenes), whose file is open below its floors
// (the house's floor slab has nothing under it, the grass lies in a trench down to the file's
// bottom), no rendered grid point and no placed probe may lie below the lowest surface under it.
// Below that surface a straight-down ray meets nothing, so that is what is checked.
#include <filesystem>
#include <unistd.h>

#include <catch2/catch.hpp>

#include "../cli/cli_run.hpp"
#include "grid/validity.hpp"
#include "output/probes_file.hpp"
#include "render/embree_scene.hpp"
#include "scene/scene_loader.hpp"

using namespace pp;
namespace fs = std::filesystem;

namespace {

/// A surface lies straight below p (lights excluded).
bool floorUnder(const EmbreeScene& e, const glm::vec3& p) {
    return e.intersect(p, {0, -1, 0}, 0.0f, std::numeric_limits<float>::infinity(), MaskSurfaces).valid();
}

} // namespace

TEST_CASE("living_room: no grid point rendered and no probe placed below the lowest floor under it",
          "[place][cli]") {
    const fs::path glb = fs::path(PROBEPLACE_SHARED_DIR) / "scenes" / "living_room" / "living_room.glb";
    if (!fs::exists(glb)) {
        WARN("skipped: " + glb.string() + " is absent");
        return;
    }
    const fs::path sceneFile = fs::path(PROBEPLACE_SOURCE_DIR) / "scenes" / "living_room.json";
    const Scene scene = loadScene(sceneFile);
    const EmbreeScene embree(scene);
    const Grid grid = buildGrid(scene, embree);
    size_t valid = 0, below = 0;
    for (size_t i = 0; i < grid.size(); ++i) {
        if (!grid.valid(i)) continue;
        ++valid;
        if (!floorUnder(embree, grid.position(i))) {
            ++below;
            UNSCOPED_INFO("grid point " << i << " at y = " << grid.position(i).y << " has no floor under it");
        }
    }
    REQUIRE(valid > 0);
    CHECK(below == 0);

    const fs::path dir = fs::temp_directory_path() / ("pp_floors_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    const test::CliResult r =
        test::runCli("place '" + sceneFile.string() + "' --no-cache --spp 2 --bake-resolution 0x0 -o '" +
                     dir.string() + "'");
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const ProbesFile probes = readProbesFile(dir / "probes.json");
    REQUIRE(!probes.probes.empty());
    for (const ProbeRecord& p : probes.probes) {
        INFO("probe " << p.id << " at (" << p.position.x << ", " << p.position.y << ", " << p.position.z
                      << ")");
        CHECK(floorUnder(embree, p.position));
    }
    fs::remove_all(dir);
}
