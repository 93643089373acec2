// Mesh files (OBJ+MTL, glTF/GLB, FBX) to triangles, materials and lights
// through assimp: the part of a scene file's "mesh" shape that reads the file.
// The loader parses the shape's JSON (path, transform, material) and calls this.
#pragma once
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include <glm/glm.hpp>

#include "scene/scene.hpp"

namespace pp {

struct MeshImport {
    std::filesystem::path file;
    glm::mat4 transform{1.0f};     ///< applied after the file's own node transforms
    bool flipWinding = false;      ///< turns every face (and normal) of the file inside out
    uint32_t fallbackMaterial = 0; ///< index into Scene::materials for faces the file gives none
    std::string label;             ///< the scene file, for messages
    std::string field;             ///< the shape's "file" field ("shapes[3].file"), for messages
};

/// Non-fatal findings, without the scene file's label (the caller adds it).
using MeshWarn = std::function<void(const std::string&)>;

/// Appends the file's triangles to scene as one mesh, its materials to scene.materials and its
/// glTF KHR_lights_punctual lights to scene.lights. Throws InputError "label: field: ..." when the
/// file cannot be read.
void importMesh(const MeshImport& in, Scene& scene, const MeshWarn& warn);

} // namespace pp
