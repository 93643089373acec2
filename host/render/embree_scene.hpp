// The one owner of Embree: device and scene built from a pp::Scene,
// the per-triangle data the renderer and the grid need (geometric normal,
// material, emissive triangles), and the ray queries. Nothing else in the
// project calls the Embree API.
#pragma once
#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <embree3/rtcore.h>
#include <glm/glm.hpp>

#include "core/texture_io.hpp"
#include "scene/scene.hpp"

namespace pp {

/// Ray masks: which geometry a query sees. Surfaces are the scene's triangles; quad lights are
/// the emitting rectangles of Scene::lights, which camera and bounce rays hit and shadow rays
/// are blocked by, but the grid's validity queries ignore.
enum RayMask : uint32_t { MaskSurfaces = 1u, MaskQuadLights = 2u, MaskAll = 3u };

/// A closest hit. prim indexes the surface triangles (EmbreeScene::normal/material) or, when
/// quadLight is set, the quad lights in their Scene::lights order (EmbreeScene::quadLight).
struct Hit {
    static constexpr uint32_t None = 0xffffffffu;
    float t = std::numeric_limits<float>::infinity();
    float u = 0.0f, v = 0.0f; ///< barycentrics: p = (1-u-v) p0 + u p1 + v p2 of triangle prim
    uint32_t prim = None;
    bool quadLight = false;
    bool valid() const { return prim != None; }
};

/// An emissive surface triangle, for next-event estimation. Emits on its front side only.
struct EmissiveTriangle {
    uint32_t prim;        ///< surface triangle index
    glm::vec3 p0, e1, e2; ///< p = p0 + s e1 + t e2, s,t >= 0, s+t <= 1
    glm::vec3 normal;     ///< unit front normal
    float area;           ///< m^2
    glm::vec3 emission;   ///< radiance W/(sr m^2), the factor of an emissive texture
    bool flipped;         ///< e1, e2 run to the triangle's third and second vertex (not 2nd, 3rd)
};

/// A point on a surface with a bound on its float rounding error per axis.
struct SurfacePoint {
    glm::vec3 p{0.0f};
    glm::vec3 error{0.0f};
};

/// A ray origin just off the surface at sp on the side of n that w points to: offset along n
/// by the point's own error bound, then one float step further (pbrt-v4's OffsetRayOrigin). The
/// offset depends on the hit point's magnitude only, not on the scene's extent, so a level far
/// from the origin gets no more bias than one at it.
glm::vec3 offsetRayOrigin(const SurfacePoint& sp, const glm::vec3& n, const glm::vec3& w);

/// A ray of a 16-wide packet query; tfar = inf means unbounded.
struct Ray16Input {
    alignas(64) float ox[16], oy[16], oz[16], dx[16], dy[16], dz[16], tnear[16], tfar[16];
    alignas(64) int valid[16]; ///< -1 active, 0 inactive (Embree's convention)
};

/// RAII owner of an RTCDevice and an RTCScene built from a pp::Scene. Thread-safe for queries.
/// Embree errors become std::runtime_error (registered once, in the constructor).
class EmbreeScene {
  public:
    explicit EmbreeScene(const Scene& scene);
    EmbreeScene(const EmbreeScene&) = delete;
    EmbreeScene& operator=(const EmbreeScene&) = delete;

    /// Surface triangles (all meshes, in mesh order), not counting the quad lights.
    size_t triangleCount() const { return tris_.size(); }
    size_t quadLightCount() const { return quadLights_.size(); }
    /// Unit front normal of surface triangle prim: the winding (v1-v0)x(v2-v0), flipped to agree
    /// with the mesh's vertex normals where it has them.
    const glm::vec3& normal(uint32_t prim) const { return tris_[prim].normal; }
    uint32_t material(uint32_t prim) const { return tris_[prim].material; }
    /// Index into Scene::lights of quad light q.
    uint32_t quadLight(uint32_t q) const { return quadLights_[q]; }
    const std::vector<EmissiveTriangle>& emissiveTriangles() const { return emissive_; }
    /// Bounds of the surface triangles (and quad lights).
    glm::vec3 boundsMin() const { return boundsMin_; }
    glm::vec3 boundsMax() const { return boundsMax_; }
    /// A ray offset that is safe for this scene's extent (metres), for line-of-sight tests between
    /// points off the surfaces; rays that leave a surface use offsetRayOrigin(surfacePoint(...)).
    float epsilon() const { return epsilon_; }
    /// The point of hit h on its surface triangle, computed from the vertices and barycentrics
    /// (not from the ray, whose t is rounded relative to the ray's length), with its error bound.
    SurfacePoint surfacePoint(const Hit& h) const;

    /// Closest hit along o + t d, t in (tnear, tfar).
    Hit intersect(const glm::vec3& o, const glm::vec3& d, float tnear = 0.0f,
                  float tfar = std::numeric_limits<float>::infinity(), uint32_t mask = MaskAll) const;
    /// True when anything blocks o + t d for t in (tnear, tfar).
    bool occluded(const glm::vec3& o, const glm::vec3& d, float tnear, float tfar,
                  uint32_t mask = MaskAll) const;
    /// Line of sight: true when no surface (lights excluded) blocks the segment from a to b, its
    /// ends kept clear by epsilon(); points closer than 1e-6 m always see each other.
    bool sees(const glm::vec3& a, const glm::vec3& b) const;
    /// 16 closest-hit queries at once; coherent says the rays start close and point alike.
    void intersect16(const Ray16Input& rays, Hit out[16], bool coherent = false,
                     uint32_t mask = MaskAll) const;
    /// 16 occlusion queries at once; out[k] is true when ray k is blocked.
    void occluded16(const Ray16Input& rays, bool out[16], uint32_t mask = MaskAll) const;
    /// True when a surface triangle lies within radius of p (exact, through rtcPointQuery).
    bool surfaceWithin(const glm::vec3& p, float radius) const;
    /// Distance from p to the closest surface triangle, searching up to maxRadius (inf beyond).
    float closestSurfaceDistance(const glm::vec3& p, float maxRadius) const;

    RTCScene handle() const { return scene_.get(); }

    /// True when some material has a texture (base colour, emissive or cut-out).
    bool textured() const { return textures_ != nullptr; }
    /// A material channel's texture at barycentrics (u, v) of surface triangle prim: RGB decoded
    /// to linear where the texture is sRGB, and alpha. (1,1,1,1) for an unused slot. footprint:
    /// the width in metres on the surface that the lookup stands for (0: none, the finest level).
    /// blend false: the nearest mip level alone instead of trilinear.
    glm::vec4 sample(const TextureSlot& slot, uint32_t prim, float u, float v, float footprint = 0.0f,
                     bool blend = true) const;
    /// Texture coordinates of set `set` at barycentrics (u, v) of prim; zero when the mesh has none.
    glm::vec2 texcoord(uint32_t prim, float u, float v, uint32_t set) const;
    /// True when the material of prim is cut out at (u, v): its alpha is below the cutoff.
    bool cutOut(uint32_t prim, float u, float v) const;

  private:
    /// Releases whichever Embree handle it holds: the handles are owned from the call that makes
    /// them, so a constructor that throws half-way (check()) leaks none.
    struct Release {
        void operator()(RTCDevice d) const { rtcReleaseDevice(d); }
        void operator()(RTCScene s) const { rtcReleaseScene(s); }
        void operator()(RTCGeometry g) const { rtcReleaseGeometry(g); }
    };
    using GeometryHandle = std::unique_ptr<RTCGeometryTy, Release>;

    void check(const char* what) const;
    void flatten(const Scene& scene);
    void attachSurfaces();
    void attachQuadLights(const Scene& scene);
    void loadTextures(const Scene& scene);
    void measureTexcoords();
    static void alphaFilter(const RTCFilterFunctionNArguments* args);
    float pointQuery(const glm::vec3& p, float radius, float best, bool anyHit) const;
    static void errorCallback(void* user, RTCError code, const char* message);

    // Declared first, so destroyed last: Embree may report errors while the handles go.
    mutable std::mutex errorMutex_;
    mutable std::string error_;
    std::unique_ptr<RTCDeviceTy, Release> device_; ///< released after the scene (declared before it)
    std::unique_ptr<RTCSceneTy, Release> scene_;
    unsigned surfaceGeom_ = RTC_INVALID_GEOMETRY_ID, quadGeom_ = RTC_INVALID_GEOMETRY_ID;
    /// Normal and material side by side: a hit touches one cache line, not two.
    struct TriangleInfo {
        glm::vec3 normal;
        uint32_t material;
    };
    std::vector<TriangleInfo> tris_;
    std::vector<glm::vec3> positions_; ///< flattened surface vertices, for point queries
    std::vector<glm::uvec3> triangles_;
    std::vector<uint32_t> quadLights_;
    std::vector<EmissiveTriangle> emissive_;
    glm::vec3 boundsMin_{0.0f}, boundsMax_{0.0f};
    float epsilon_ = 1e-4f;

    std::unique_ptr<TextureLookup> textures_;       ///< null when no material has a texture
    std::vector<int> lookupId_;                     ///< Scene::textures index -> id in textures_
    std::vector<uint8_t> srgb_;                     ///< per Scene::textures entry
    std::vector<std::vector<glm::vec2>> texcoords_; ///< per set, per flattened vertex
    /// Per set, per triangle: sqrt(uv area / area), texture-coordinate units per metre.
    std::vector<std::vector<float>> uvPerMetre_;
    /// What the alpha filter needs of each material.
    struct Cutout {
        bool active = false;
        TextureSlot slot; ///< opacity (its first channel) or base colour (its alpha)
        bool firstChannel = false;
        float alpha = 1.0f, cutoff = 0.5f;
    };
    std::vector<Cutout> cutouts_; ///< per Scene::materials entry
    bool anyCutout_ = false;
};

} // namespace pp
