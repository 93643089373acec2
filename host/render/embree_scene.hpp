// The one owner of Embree: device and scene built from a pp::Scene,
// the per-triangle data the renderer and the grid need (geometric normal,
// material, emissive triangles), and the ray queries. Nothing else in the
// project calls the Embree API.
#pragma once
#include <atomic>
#include <cstdint>
#include <limits>
#include <mutex>
#include <string>
#include <vector>

#include <embree3/rtcore.h>
#include <glm/glm.hpp>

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
    glm::vec3 emission;   ///< radiance W/(sr m^2)
};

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
    ~EmbreeScene();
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
    /// A ray offset that is safe for this scene's extent (metres).
    float epsilon() const { return epsilon_; }

    /// Closest hit along o + t d, t in (tnear, tfar).
    Hit intersect(const glm::vec3& o, const glm::vec3& d, float tnear = 0.0f,
                  float tfar = std::numeric_limits<float>::infinity(), uint32_t mask = MaskAll) const;
    /// True when anything blocks o + t d for t in (tnear, tfar).
    bool occluded(const glm::vec3& o, const glm::vec3& d, float tnear, float tfar,
                  uint32_t mask = MaskAll) const;
    /// 16 closest-hit queries at once; coherent says the rays start close and point alike.
    void intersect16(const Ray16Input& rays, Hit out[16], bool coherent = false,
                     uint32_t mask = MaskAll) const;
    /// 16 occlusion queries at once; out[k] is true when ray k is blocked.
    void occluded16(const Ray16Input& rays, bool out[16], uint32_t mask = MaskAll) const;
    /// True when a surface triangle lies within radius of p (exact, through rtcPointQuery).
    bool surfaceWithin(const glm::vec3& p, float radius) const;
    /// Distance from p to the closest surface triangle, searching up to maxRadius (inf beyond).
    float closestSurfaceDistance(const glm::vec3& p, float maxRadius) const;

    RTCScene handle() const { return scene_; }

  private:
    void check(const char* what) const;
    float pointQuery(const glm::vec3& p, float radius, float best, bool anyHit) const;
    static void errorCallback(void* user, RTCError code, const char* message);

    RTCDevice device_ = nullptr;
    RTCScene scene_ = nullptr;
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
    mutable std::mutex errorMutex_;
    mutable std::string error_;
};

} // namespace pp
