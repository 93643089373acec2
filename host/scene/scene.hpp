// The in-memory scene of docs/scene-format.md: what the loader produces and what the
// grid, the renderer and the placement read. Plain data; no Embree, no JSON.
#pragma once
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace pp {

/// An image that materials sample: a file, or the bytes of an encoded file held in memory (the
/// images embedded in a .glb or in data: URIs).
struct Texture {
    std::string name;                 ///< the file path, or "<mesh file>#<image>" when embedded
    std::vector<unsigned char> bytes; ///< the encoded image (PNG, JPEG, ...) when embedded
    bool srgb = true;                 ///< colours stored sRGB-encoded: decoded to linear when sampled
};

enum class TextureWrap : uint8_t { Repeat, Clamp, Mirror };

/// A texture as one material channel uses it.
struct TextureSlot {
    int32_t texture = -1;  ///< index into Scene::textures; -1: none
    uint32_t texcoord = 0; ///< which of the mesh's texture coordinate sets
    TextureWrap wrapS = TextureWrap::Repeat, wrapT = TextureWrap::Repeat;
    bool used() const { return texture >= 0; }
};

/// Opaque: every face stops rays. Mask: a texel whose alpha is below the cutoff lets rays pass
/// (grates, foliage); glTF's BLEND is read as Mask at 0.5.
enum class AlphaMode : uint8_t { Opaque, Mask };

struct Material {
    std::string name;
    glm::vec3 albedo{0.5f};   ///< diffuse reflectance, each channel in [0,1); the base colour factor
    glm::vec3 emission{0.0f}; ///< emitted radiance W/(sr m^2); non-zero makes every face of it a light
    TextureSlot baseColor;    ///< albedo = albedo x its RGB (linear), clamped below 1
    TextureSlot emissive;     ///< emission = emission x its RGB (linear)
    TextureSlot opacity;      ///< alpha from its first channel (OBJ map_d); else baseColor's alpha
    float alpha = 1.0f;       ///< alpha factor (glTF baseColorFactor's 4th, OBJ d)
    AlphaMode alphaMode = AlphaMode::Opaque;
    float alphaCutoff = 0.5f;
    bool textured() const { return baseColor.used() || emissive.used() || opacity.used(); }
};

/// All geometry is triangles after loading: rooms, boxes, quads and meshes alike.
struct TriangleMesh {
    std::string source;                ///< "shapes[3]" or the mesh file, for messages
    std::vector<glm::vec3> positions;  ///< world space, metres
    std::vector<glm::vec3> normals;    ///< per vertex, world space; computed when the file has none
    std::vector<glm::uvec3> triangles; ///< indices into positions/normals
    std::vector<uint32_t> materialIds; ///< per triangle, index into Scene::materials
    /// Texture coordinate sets, each per vertex (empty when the file has none). (0,0) is the
    /// image's top-left corner, as in glTF; v grows downwards.
    std::vector<std::vector<glm::vec2>> texcoords;
};

enum class LightType { Point, Spot, Quad, Sun };

struct Light {
    LightType type = LightType::Point;
    glm::vec3 position{0.0f};               ///< point, spot
    glm::vec3 direction{0.0f, -1.0f, 0.0f}; ///< spot: cone axis; sun: the way its light travels (unit)
    glm::vec3 intensity{0.0f};              ///< point, spot: radiant intensity W/sr
    glm::vec3 radiance{0.0f};               ///< quad, sun: radiance W/(sr m^2)
    float angleDeg = 0.0f;                  ///< spot: half-angle of the cone; sun: angular diameter
    float blend = 0.15f;                    ///< spot: outer fraction of the cone over which it fades to zero
    glm::vec3 corner{0.0f}, u{0.0f}, v{0.0f}; ///< quad: corner + s u + t v, s,t in [0,1]; emits towards u x v
};

struct Box {
    glm::vec3 min{0.0f}, max{0.0f};
    bool contains(const glm::vec3& p) const {
        return p.x >= min.x && p.y >= min.y && p.z >= min.z && p.x <= max.x && p.y <= max.y && p.z <= max.z;
    }
};

struct ImportanceVolume {
    Box box;
    float weight = 1.0f; ///< divides thresholds and merge radius inside it
};

struct ClusterScaleVolume {
    Box box;
    float scale = 1.0f; ///< scales the merge radius inside it
};

struct GridSpec {
    glm::vec3 min{0.0f}, max{0.0f};
    std::optional<float> spacing; ///< metres; either spacing or dims
    std::optional<glm::ivec3> dims;
    float minClearance = 0.0f;          ///< metres
    std::optional<float> maxAboveFloor; ///< metres; points higher over the surface below are not rendered
};

struct RenderSettings {
    int width = 128, height = 64;
    int spp = 16;
    int bounces = 3; ///< diffuse bounces after the first hit (Cycles' counting): 0 = direct only
    uint64_t seed = 1;
    /// The bake of the final probes (output/bake.hpp): its samples per pixel, and its bounces
    /// (unset: `bounces`). Separate from the features' settings, which the method needs unbiased
    /// and small; the bake is what a player sees.
    int bakeSpp = kDefaultBakeSpp;
    std::optional<int> bakeBounces;
    static constexpr int kDefaultBakeSpp = 4; // docs/benchmarks.md, "The bake"
};

struct PlacementSettings {
    float aggressiveness = 1.0f;
    std::optional<int> maxProbes;
};

struct Scene {
    std::string name;
    std::filesystem::path file; ///< the scene file, empty for built-in scenes
    std::vector<Material> materials;
    std::vector<Texture> textures; ///< only those that were found and read (checked by the loader)
    /// Textures that could not be used, each "file: why"; their materials use the factor colours.
    /// Warnings, or an error under --strict-textures.
    std::vector<std::string> textureProblems;
    std::vector<TriangleMesh> meshes;
    std::vector<Light> lights;
    glm::vec3 sky{0.0f}; ///< constant radiance of rays that escape
    GridSpec grid;
    RenderSettings render;
    PlacementSettings placement;
    std::vector<ImportanceVolume> importance;
    std::vector<Box> exclude;
    bool onlyImportance = false;
    std::vector<ClusterScaleVolume> clusterScale;
    std::vector<glm::vec3> playerStarts;
    std::vector<glm::vec3> existingProbes;
    /// Per existing probe: the projection box the scene file gives (used instead of the fitted
    /// one), or none.
    std::vector<std::optional<Box>> existingProjections;
};

} // namespace pp
