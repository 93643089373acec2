// probes.json read back (docs/design.md): the one parser of our own output that the exporters,
// `probeplace export` and the tests share. It keeps what an engine needs of each probe.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scene/scene.hpp"

namespace pp {

struct ProbeRecord {
    int id = 0;
    glm::vec3 position{0.0f};
    std::string source = "auto";
    Box influence;                 ///< the box around the points the probe serves
    Box projection;                ///< the box an engine projects onto; `influence` where the file has none
    bool fittedProjection = false; ///< the file gave `projection` (issue 10's fitted box)
    std::string baked; ///< "probes/000.exr", relative to the probes.json folder; "" when not baked
};

struct ProbesFile {
    std::filesystem::path file; ///< where it was read from ("" for a value in memory)
    std::string sceneName, sceneHash;
    std::string sceneFile; ///< scene.file: the scene, relative to the probes.json folder ("" when absent)
    float spacing = 0;     ///< grid spacing, metres
    std::vector<ProbeRecord> probes;

    /// The folder that `baked` and `sceneFile` are relative to.
    std::filesystem::path folder() const {
        return file.empty() ? std::filesystem::path() : file.parent_path();
    }
};

/// Checks and converts a probes.json value; `where` names it in messages. Throws InputError naming
/// the field ("probes.json: probes[3].position: expected an array of 3 finite numbers").
ProbesFile parseProbesFile(const nlohmann::json& j, const std::string& where);

/// Reads and parses a probes.json file.
ProbesFile readProbesFile(const std::filesystem::path& file);

} // namespace pp
