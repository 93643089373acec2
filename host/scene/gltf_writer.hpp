// A small glTF 2.0 writer for levels built in code: quads with texture
// coordinates and metallic-roughness materials with base colour and emissive
// textures, as a .gltf (buffers in a data: URI, images as files beside it) or a
// .glb (buffers and images in its binary chunk). `probeplace generate
// --textured` and the texture tests use it; the loader reads its files back
// through assimp like any other.
#pragma once
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace pp::gltf {

struct Image {
    std::string uri;                  ///< file name relative to the .gltf (written by the caller)
    std::vector<unsigned char> bytes; ///< or the encoded PNG, embedded in a .glb
};

struct TextureRef {
    int image = -1;   ///< index into Document::images; -1: none
    int texCoord = 0; ///< TEXCOORD_n of the primitive
    int wrap = 10497; ///< sampler wrapS and wrapT (10497 repeat, 33071 clamp, 33648 mirror)
};

struct Material {
    std::string name;
    glm::vec4 baseColorFactor{1.0f};
    TextureRef baseColorTexture;
    glm::vec3 emissiveFactor{0.0f};
    TextureRef emissiveTexture;
    std::string alphaMode = "OPAQUE"; ///< OPAQUE, MASK or BLEND
    float alphaCutoff = 0.5f;
};

/// corner + s u + t v, front side u x v; texture coordinates (0,0) at corner, (uvScale.x, 0) at
/// corner + u, (0, uvScale.y) at corner + v; set 1 is set 0 times 2 (to test texCoord).
struct Quad {
    glm::vec3 corner{0.0f}, u{0.0f}, v{0.0f};
    glm::vec2 uvScale{1.0f};
    int material = 0;
};

struct Document {
    std::vector<Image> images;
    std::vector<Material> materials;
    std::vector<Quad> quads;
};

/// The .gltf text: geometry in a base64 data: URI, images by their uri.
std::string toGltf(const Document& doc);

/// The .glb bytes: geometry and every image's bytes in the binary chunk.
std::vector<unsigned char> toGlb(const Document& doc);

} // namespace pp::gltf
