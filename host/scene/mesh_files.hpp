// The mesh files a scene names, each with the transform the loader applies to it, without reading
// the meshes: what an exporter that carries a file itself (the glTF export) needs to know.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "scene/scene.hpp"

namespace pp {

struct MeshFileShape {
    std::string field;          ///< "shapes[3].file"; the mesh it made has source "<field> (<file name>)"
    std::filesystem::path file; ///< resolved as the loader resolves it
    glm::mat4 transform{1.0f};  ///< the scene's scale, the shape's translate, rotate_deg and scale
    bool flipWinding = false;   ///< the shape's flip_winding
};

/// The mesh shapes of `scene`, read again from scene.file, else from the embedded scene of its
/// name; empty when the scene came from neither. InputError as loadScene's for a bad shape.
std::vector<MeshFileShape> meshFileShapes(const Scene& scene);

} // namespace pp
