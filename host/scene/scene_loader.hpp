// Scene files (docs/scene-format.md, docs/scene-format.md) to pp::Scene: strict JSON
// reading with messages that name the file and the field, the analytic shapes
// turned into triangles, and mesh files (OBJ+MTL, glTF/GLB, FBX) through assimp.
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

/// One of the scenes compiled into the binary, by name with or without ".json" ("station").
/// Mesh paths resolve against the source tree's scenes/ folder.
Scene loadEmbeddedScene(const std::string& name, SceneWarnings* warnings = nullptr);

/// Names of the embedded scenes, without ".json", sorted.
std::vector<std::string> embeddedSceneNames();

/// Appends the 12 triangles of an axis-aligned box: normals inward (a room, seen from inside) or
/// outward (a solid obstacle). Faces are wound counter-clockwise seen from the side their normal
/// points to, so (p1-p0)x(p2-p0) agrees with the vertex normals. Parts of the faces that lie
/// inside one of the openings (boxes that the face's plane passes strictly through) are left out.
void appendBox(TriangleMesh& mesh, const Box& box, bool inward, uint32_t material,
               const std::vector<Box>& openings = {});

/// Appends the rectangle corner + s u + t v (s,t in [0,1]) as two triangles, front side u x v.
void appendQuad(TriangleMesh& mesh, const glm::vec3& corner, const glm::vec3& u, const glm::vec3& v,
                uint32_t material);

} // namespace pp
