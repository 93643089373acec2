// Scene files (docs/scene-format.md) to pp::Scene: strict JSON
// reading with messages that name the file and the field; the analytic shapes
// become triangles through scene/shapes.hpp, mesh files through scene/mesh_import.hpp.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "scene/scene.hpp"

namespace pp {

/// Non-fatal findings of a load (a texture that is not there, a clamped albedo). When a loader
/// is given no list, each one goes to stderr as "probeplace: warning: ...".
using SceneWarnings = std::vector<std::string>;

/// Reads a scene file. Mesh paths are relative to the file's folder. Throws InputError naming the
/// file, the field (e.g. "shapes[2].min") and what was expected.
Scene loadScene(const std::filesystem::path& file, SceneWarnings* warnings = nullptr);

/// Reads scene JSON from memory; mesh paths are relative to baseDir; label names the source in
/// messages ("station.json (embedded)").
Scene loadSceneText(const std::string& json, const std::filesystem::path& baseDir, const std::string& label,
                    SceneWarnings* warnings = nullptr);

/// --strict-textures: throws InputError naming every texture the scene could not use (missing or
/// unreadable files), which the loader otherwise reports as warnings.
void requireTextures(const Scene& scene);

/// One of the scenes compiled into the binary, by name with or without ".json" ("station").
/// Mesh paths resolve against the source tree's scenes/ folder.
Scene loadEmbeddedScene(const std::string& name, SceneWarnings* warnings = nullptr);

/// Names of the embedded scenes, without ".json", sorted.
std::vector<std::string> embeddedSceneNames();

} // namespace pp
