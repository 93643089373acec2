// The probe renderer: a unidirectional path tracer with next-event estimation
// and multiple importance sampling that writes equirect HDR probes in the
// mapping of docs/design.md#conventions. docs/renderer.md explains the choices.
#pragma once
#include <algorithm>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <glm/glm.hpp>

#include "core/image.hpp"
#include "render/embree_scene.hpp"
#include "render/render_memo.hpp"
#include "scene/scene.hpp"

namespace pp {

/// Bumped whenever a change makes the renderer give other pixels for the same scene, settings
/// and seed: it is part of the feature cache's key and of baked probes' cache names.
constexpr int RendererRevision = 4;

struct RenderOptions {
    int width = 128, height = 64;
    int spp = 16;
    int bounces = 3;       ///< diffuse bounces after the first hit, Cycles' counting: 0 = direct only
    uint64_t seed = 1;     ///< render seed; each probe's seed is a hash of it and the probe id
    int threads = 0;       ///< 0: all hardware threads
    bool progress = false; ///< a progress bar on stderr (when it is a terminal)
    bool bsdfOnly = false; ///< debug: no next-event estimation for area lights (delta lights keep it)
    /// Every vertex samples each sun that faces it with a shadow ray of its own, and one of the
    /// other lights by weight. Off, a sun is one of the lights picked by weight (L·Ω), which
    /// indoors outweighs the lamps and is mostly occluded; the bake turns it on (docs/renderer.md).
    bool sunsApart = false;
    /// A pixel's spp samples jittered one in each cell of an a × b grid over its (φ, cos θ)
    /// (a·b = spp, a the largest divisor of spp up to √spp), not independently: unbiased, and the
    /// edges of small bright emitters are far less noisy. The bake turns it on.
    bool stratifyPixels = false;
    /// The other dimensions of a pixel's spp paths (the light picked and its point, the bounce's
    /// direction, at every vertex) stratified too: sample s of a pixel takes point s of an
    /// Owen-scrambled Sobol sequence per dimension pair, shuffled per pixel and pair (padding),
    /// not independent numbers. Unbiased; off in the bake too (it lowers the prefiltered error, not
    /// the denoised map's: docs/benchmarks.md, "The bake").
    bool stratifyPaths = false;
    /// What the camera rays see emitted (lights, emitters, the sky, the sun's disc: the edges of a
    /// small light are the noisiest pixels of a few-spp probe) estimated with this many camera
    /// rays per pixel of its own, stratified over the pixel, in place of the spp paths' share of
    /// it; 0: from the paths. Unbiased; the aux image `emission` then holds this estimate. The
    /// bake sets it.
    int emissionSpp = 0;
};

/// The grid of RenderOptions::stratifyPixels for spp samples: {columns, rows}, columns·rows = spp.
glm::ivec2 pixelStrata(int spp);

/// Settings of the scene file as render options.
RenderOptions renderOptionsFrom(const RenderSettings& settings);

struct RenderStats {
    uint64_t rays = 0;             ///< camera, bounce and shadow rays traced
    uint64_t samples = 0;          ///< path samples (pixels x spp)
    uint64_t nonFiniteSamples = 0; ///< samples dropped because they were NaN or Inf
    double seconds = 0.0;
};

/// The seed of one probe: a hash of the render seed and the probe id (its grid index).
uint64_t probeSeed(uint64_t renderSeed, uint64_t probeId);

/// Renders probes of one scene; thread-safe, holds no per-render state.
class ProbeRenderer {
  public:
    /// Both must outlive the renderer. With a memo, render() takes the probes it holds from it
    /// and keeps the others there (render/render_memo.hpp); the memo must serve this scene alone.
    ProbeRenderer(const Scene& scene, const EmbreeScene& embree, std::shared_ptr<RenderMemo> memo = nullptr);

    /// Renders one probe per position into out (planar, probe k at out + k*3*W*H, the layout of
    /// PlanarImage), bands of rows of all probes spread over the threads. Each probe is a pure
    /// function of the scene, its position, probeSeed(seed, id) and the options: the bits do not
    /// depend on the thread count or the batch. Stats are added to *stats.
    void render(std::span<const glm::vec3> positions, std::span<const uint64_t> probeIds,
                const RenderOptions& options, float* out, RenderStats* stats = nullptr) const;

    /// One probe; the same bits as render() gives it in any batch.
    PlanarImage renderOne(glm::vec3 position, uint64_t probeId, const RenderOptions& options,
                          RenderStats* stats = nullptr) const;

    /// What a denoiser takes beside the colour (core/denoiser.hpp), from the camera ray's first
    /// hit, averaged over each pixel's samples: the albedo (a light or the sky: its colour scaled
    /// to a largest component of 1) and the unit normal facing the probe (0 where the ray escapes).
    /// emission: what the camera ray itself sees emitted (a light's or emitter's front, the sky,
    /// the sun's disc), averaged like the colour, which holds it: the part of the colour a
    /// denoiser must leave alone (output/bake.hpp).
    struct Aux {
        PlanarImage albedo, normal, emission;
    };
    /// One probe and its auxiliary images, in the same pass; the colour has the bits of renderOne.
    PlanarImage renderWithAux(glm::vec3 position, uint64_t probeId, const RenderOptions& options, Aux& aux,
                              RenderStats* stats = nullptr) const;

    /// The radiance arriving at origin from unit direction dir, path traced exactly as one
    /// sample of a probe pixel is (the sky and the sun's disc where the ray escapes, emitters at
    /// full weight, options.bounces diffuse bounces after the first hit). key: the sample's random
    /// stream (distinct keys: independent samples); spread: the angular width of the sample's
    /// cone, for texture footprints. For rays that do not start at a probe: camera views and
    /// glossy reflections (host/preview/). Thread-safe.
    glm::vec3 radiance(const glm::vec3& origin, const glm::vec3& dir, uint64_t key, float spread,
                       const RenderOptions& options) const;

  private:
    enum class Kind : uint8_t { Point, Spot, Sun, Quad, Emissive };
    struct LightEntry {
        Kind kind;
        glm::vec3 position{0.0f}, axis{0.0f}; ///< point/spot position; spot axis, sun: towards the sun
        glm::vec3 color{0.0f};                ///< intensity (point, spot) or radiance (sun, quad)
        float lum = 0.0f;                     ///< luminance of color (or of the group's power)
        float cosOuter = -1.0f, outer = 0.0f, inner = 0.0f; ///< spot cone; sun: cosOuter = cos(half-angle)
        float solidAngle = 0.0f, sinOuter = 0.0f;           ///< sun
        glm::vec3 corner{0.0f}, u{0.0f}, v{0.0f}, normal{0.0f}; ///< quad
        float area = 0.0f;           ///< quad; emissive group: total area (corner/u: its box)
        uint32_t begin = 0, end = 0; ///< emissive group: its range of emissiveOrder_
    };
    /// What a hit needs of its material, compact (Scene::Material also holds its name).
    struct Shading {
        glm::vec3 albedo, emission; ///< the factors
        bool emits, reflects;
        TextureSlot baseColor, emissive;
    };
    struct Counters {
        uint64_t rays = 0, samples = 0, nonFinite = 0;
    };
    /// Per-vertex light selection state, kept for the MIS weight of the next hit: each light is
    /// sampled on its own with probability prob(k) (docs/renderer.md).
    struct Selection {
        std::vector<float> weights;  ///< per light, at the vertex
        float inv = 0.0f;            ///< 1 over what the weights are measured against
        const float* seen = nullptr; ///< per light: 1 where the probe sees it, else 0; null: all
        /// Light k's probability of a sample here: its weight over the seen lights' sum, capped
        /// at 1; a light the probe does not see at UnseenShare of that, capped at UnseenMax, so
        /// that few rays go to lights behind walls (indoors a sun outweighs the lamps tenfold),
        /// each with a bounded weight where one does reach.
        float prob(size_t k) const {
            constexpr float UnseenShare = 0.05f, UnseenMax = 0.1f;
            const float q = weights[k] * inv;
            return seen && seen[k] == 0.0f ? std::min(UnseenMax, UnseenShare * q) : std::min(1.0f, q);
        }
    };

    struct EmissiveRange;
    struct Sampler;

    // The constructor's steps, in its order.
    std::vector<int> addAnalyticLights();
    static LightEntry analyticEntry(const Light& light);
    void buildPointLikeArrays();
    void mapQuadLights(const std::vector<int>& entryOfLight);
    void buildShading();
    std::vector<EmissiveRange> splitEmissiveGroups();
    void addEmissiveGroups(const std::vector<EmissiveRange>& ranges);
    void buildGroupArrays();

    struct AuxOut {
        float *albedo, *normal, *emission;
    };
    void renderBatch(std::span<const glm::vec3> positions, std::span<const uint64_t> probeIds,
                     const RenderOptions& options, float* out, const AuxOut* aux, RenderStats* stats) const;
    void renderRows(const glm::vec3& p, uint64_t seed, const RenderOptions& o, int row0, int row1, float* out,
                    const AuxOut* aux, const float* seen, Counters& c) const;
    void emissionSeen(const glm::vec3& p, uint64_t seed, const RenderOptions& o, int j, int i0, int n,
                      float spread, glm::vec3* sum, Counters& c) const;
    glm::vec3 firstHitEmission(const glm::vec3& dir, const Hit& hit, float spread) const;
    void firstHitAux(const glm::vec3& dir, const Hit& hit, float spread, glm::vec3& albedo,
                     glm::vec3& normal) const;
    glm::vec3 tracePath(const glm::vec3& origin, glm::vec3 dir, Hit hit, const Sampler& rng, float spread,
                        const RenderOptions& o, Selection& sel, Counters& c) const;
    void selectionWeights(const glm::vec3& x, const glm::vec3& n, bool areaLights, bool sunsApart,
                          Selection& sel) const;
    glm::vec3 directLight(const SurfacePoint& x, const glm::vec3& n, const Sampler& rng, uint32_t dim,
                          const Selection& sel, Counters& c) const;
    glm::vec3 lightSample(size_t k, float pSel, const SurfacePoint& x, const glm::vec3& n, const Sampler& rng,
                          uint32_t dim, uint32_t stream, Counters& c) const;
    /// A point on light k (u, ut: its sample) and whether it lights o unoccluded from the side n
    /// faces (n = 0: any side).
    bool lightReaches(const glm::vec3& o, const glm::vec3& n, size_t k, glm::vec2 u, float ut) const;
    std::vector<float> lightsSeen(const glm::vec3& p, Counters& c) const;
    glm::vec3 sunLight(const glm::vec3& o, const glm::vec3& n, const LightEntry& e, glm::vec2 u, float pSel,
                       Counters& c) const;
    static glm::vec3 inSunCone(const LightEntry& e, glm::vec2 u);
    uint32_t emissiveTriangle(const LightEntry& e, float ut) const;

    const Scene& scene_;
    const EmbreeScene& embree_;
    std::shared_ptr<RenderMemo> memo_;
    std::vector<Shading> shading_;        ///< per Scene::materials entry
    std::vector<LightEntry> lights_;      ///< points and quads, spots, suns, then the emissive groups
    std::vector<uint32_t> quadEntry_;     ///< quad light q of EmbreeScene -> index into lights_
    std::vector<uint32_t> emissiveOrder_; ///< emissive triangle indices, each group's contiguous
    std::vector<float> emissiveCdf_;  ///< along emissiveOrder_: running power within the group, 1 at its end
    std::vector<float> emissiveProb_; ///< per emissive triangle: its probability inside its group
    std::vector<int32_t> emissiveGroupOf_; ///< per emissive triangle: index into lights_ of its group, or -1
    std::vector<int32_t> emissiveOfPrim_;  ///< surface triangle -> emissive triangle index, or -1
    bool hasAreaLights_ = false;
    size_t numPointLike_ = 0; ///< lights_[0, numPointLike_) are points and quads, also as arrays:
    std::vector<float> plX_, plY_, plZ_, plNx_, plNy_, plNz_, plLumA_, plArea_, plReach_, plQuad_;
    size_t firstGroup_ = 0; ///< lights_[firstGroup_, end) are the emissive groups, also as arrays:
    std::vector<float> gCentre_[3], gHalf_[3], gPow_, gArea_; ///< box centre, half extent, power, area
    std::vector<uint32_t> suns_;     ///< indices into lights_ of the suns, for camera rays
    float unseenScale_ = 0.0f;       ///< a weight of the scene's lights alone (the brightest at 2 m)
    std::vector<float> allSeen_;     ///< 1 per light: where no probe says which it sees
    std::vector<float> lightOffset_; ///< per light k: k·φ mod 1 (directLight)
};

} // namespace pp
