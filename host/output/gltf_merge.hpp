// A glTF level carried into the glTF export (docs/export.md): the source file's default scene with
// its meshes, materials, textures, samplers, images, accessors, skins, animations, cameras and
// KHR_lights_punctual lights, appended to the export's JSON with every index shifted, and its
// buffers and external images copied into the export's one buffer. The mesh data stay the bytes
// the file holds (positions, UVs, tangents, every attribute): nothing is decoded or re-encoded.
#pragma once
#include <filesystem>
#include <string>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

namespace pp {

/// Appends `file` (.gltf or .glb) to `doc` and its buffers and external images to `bin` (each part
/// 8-byte aligned) under one new node named `name` whose matrix is `transform` (left out when it
/// is the identity). Returns that node's index. InputError "file: field: ..." when the file or a
/// buffer or image it names cannot be read.
size_t mergeGltfFile(nlohmann::json& doc, std::string& bin, const std::filesystem::path& file,
                     const glm::mat4& transform, const std::string& name);

/// Adds `extension` to doc's extensionsUsed (and, when `required`, extensionsRequired) once.
void useGltfExtension(nlohmann::json& doc, const std::string& extension, bool required = false);

} // namespace pp
