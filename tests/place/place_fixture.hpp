// What the placement tests share: a shipped scene by name, and quick placement options.
#pragma once
#include <filesystem>
#include <string>

#include "../fixture.hpp"
#include "place/pipeline.hpp"
#include "scene/scene_loader.hpp"

namespace pp::test {

/// scenes/<name>.json of the source tree.
inline Scene shipped(const std::string& name) {
    return loadScene(std::filesystem::path(PROBEPLACE_SOURCE_DIR) / "scenes" / (name + ".json"));
}

/// The device under test, no bake, spp samples, refinement off (it has its own cases).
inline PlaceOptions quickOptions(int spp) {
    PlaceOptions o;
    o.device = deviceSelector();
    o.spp = spp;
    o.refine = false;
    return o;
}

} // namespace pp::test
