// Unidirectional path tracer for equirect probes; see path_tracer.hpp and
// docs/renderer.md. Everything random is a hash of (probe seed, pixel, sample,
// dimension), so a probe's bits depend on nothing but its inputs.
#include "render/path_tracer.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>

#include "core/errors.hpp"
#include "core/parallel.hpp"
#include "core/progress.hpp"

namespace pp {

namespace {

constexpr float Pi = 3.14159265358979323846f;
constexpr float InvPi = 1.0f / Pi;
// Sample dimensions: two for the pixel jitter, then DimsPerVertex per path vertex.
constexpr uint32_t DimsPerVertex = 7;
// A 2-D sample takes one dimension (rnd2); the unused neighbours keep the layout simple.
enum VertexDim : uint32_t {
    DimSelect = 0,
    DimLight0,
    DimLight1,
    DimTriangle,
    DimBsdf0,
    DimBsdf1,
    DimRoulette
};

inline uint64_t mix64(uint64_t z) {
    // splitmix64's finaliser: a bijective, well-avalanched 64-bit hash.
    z += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

/// A uniform float in [0,1) for one dimension of one path: a pure function of its inputs.
inline float rnd(uint64_t key, uint32_t dim) {
    return float(mix64(key ^ (uint64_t(dim) * 0xd1b54a32d192ed03ull)) >> 40) * 0x1p-24f;
}

/// Two uniform floats in [0,1) from one hash, for the two coordinates of one 2-D sample.
inline glm::vec2 rnd2(uint64_t key, uint32_t dim) {
    const uint64_t h = mix64(key ^ (uint64_t(dim) * 0xd1b54a32d192ed03ull));
    return {float(h >> 40) * 0x1p-24f, float((h >> 8) & 0xffffffu) * 0x1p-24f};
}

inline uint64_t pathKey(uint64_t seed, uint64_t pixel, uint64_t sample) {
    return mix64(seed ^ mix64((pixel << 24) ^ sample ^ 0x632be59bd9b4e019ull));
}

inline uint32_t reverseBits(uint32_t x) {
    x = (x << 16) | (x >> 16);
    x = ((x & 0x00ff00ffu) << 8) | ((x & 0xff00ff00u) >> 8);
    x = ((x & 0x0f0f0f0fu) << 4) | ((x & 0xf0f0f0f0u) >> 4);
    x = ((x & 0x33333333u) << 2) | ((x & 0xccccccccu) >> 2);
    return ((x & 0x55555555u) << 1) | ((x & 0xaaaaaaaau) >> 1);
}

/// A hash-based Owen scramble of x's bits, most significant first (Burley 2020, "Practical
/// Hash-based Owen Scrambling": the Laine-Karras permutation on the reversed bits). With a
/// uniform seed its output is uniform, whatever x.
inline uint32_t owenScramble(uint32_t x, uint32_t seed) {
    x = reverseBits(x) + seed;
    x ^= x * 0x6c50b47cu;
    x ^= x * 0xb82f1e52u;
    x ^= x * 0xc7afe638u;
    x ^= x * 0x8d22f6e6u;
    return reverseBits(x);
}

/// The second dimension of Sobol's sequence (the first is the bit reversal of the index).
inline uint32_t sobol1(uint32_t i) {
    uint32_t x = 0;
    for (uint32_t v = 1u << 31; i; i >>= 1, v ^= v >> 1)
        if (i & 1) x ^= v;
    return x;
}

inline float unitFloat(uint32_t x) {
    return float(x >> 8) * 0x1p-24f;
}

inline float luminance(const glm::vec3& c) {
    return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z;
}
inline float maxComponent(const glm::vec3& c) {
    return std::max(c.x, std::max(c.y, c.z));
}

inline float powerHeuristic(float a, float b) {
    const float a2 = a * a, b2 = b * b;
    return a2 + b2 > 0.0f ? a2 / (a2 + b2) : 0.0f;
}

/// An orthonormal basis around unit n (Duff et al. 2017).
inline void basis(const glm::vec3& n, glm::vec3& t, glm::vec3& b) {
    const float s = std::copysign(1.0f, n.z);
    const float a = -1.0f / (s + n.z);
    const float c = n.x * n.y * a;
    t = glm::vec3(1.0f + s * n.x * n.x * a, s * c, -s * n.x);
    b = glm::vec3(c, s + n.y * n.y * a, -n.y);
}

inline glm::vec3 cosineSample(const glm::vec3& n, float u1, float u2, float& cosTheta) {
    const float r = std::sqrt(u1), phi = 2.0f * Pi * u2;
    cosTheta = std::sqrt(std::max(0.0f, 1.0f - u1));
    glm::vec3 t, b;
    basis(n, t, b);
    return glm::normalize(t * (r * std::cos(phi)) + b * (r * std::sin(phi)) + n * cosTheta);
}

/// A unit vector, or fallback for a zero (or non-finite) one.
inline glm::vec3 unitOr(const glm::vec3& v, const glm::vec3& fallback) {
    const float l = glm::length(v);
    return l > 0.0f && std::isfinite(l) ? v / l : fallback;
}

inline float smoothstep01(float x) {
    x = std::clamp(x, 0.0f, 1.0f);
    return x * x * (3.0f - 2.0f * x);
}

} // namespace

/// The random numbers of one path sample, by dimension (VertexDim). Independent: hashes of the
/// sample's key. Stratified (RenderOptions::stratifyPaths): point `index` of the pixel's
/// Owen-scrambled Sobol (0,2)-sequence, its index shuffled and its coordinates scrambled with
/// seeds of (pixel, dimension), so that every dimension (pair) spreads the pixel's samples over
/// its own strata, independently of the others (padding), and each sample stays uniform.
struct ProbeRenderer::Sampler {
    uint64_t key;          ///< the sample's stream
    uint64_t pixelKey = 0; ///< the pixel's, shared by its samples; 0: independent samples
    uint32_t index = 0;    ///< the sample's index in its pixel

    float get1(uint32_t dim, uint32_t stream = 0) const {
        if (!pixelKey) return rnd(key + stream, dim);
        const uint64_t h = seeds(dim, stream);
        return unitFloat(owenScramble(reverseBits(owenScramble(index, uint32_t(h))), uint32_t(h >> 32)));
    }
    /// stream: further independent samples of the same dimension (the suns after the first, the
    /// lights the probe does not see).
    glm::vec2 get2(uint32_t dim, uint32_t stream = 0) const {
        if (!pixelKey) return rnd2(key + stream, dim);
        const uint64_t h = seeds(dim, stream), g = mix64(h);
        const uint32_t i = owenScramble(index, uint32_t(h));
        return {unitFloat(owenScramble(reverseBits(i), uint32_t(h >> 32))),
                unitFloat(owenScramble(sobol1(i), uint32_t(g)))};
    }

  private:
    uint64_t seeds(uint32_t dim, uint32_t stream) const {
        return mix64(pixelKey ^ (uint64_t(dim) * 0xd1b54a32d192ed03ull) ^ (uint64_t(stream) << 40));
    }
};

uint64_t probeSeed(uint64_t renderSeed, uint64_t probeId) {
    return mix64(mix64(renderSeed) ^ (probeId * 0x9e3779b97f4a7c15ull + 0x2545f4914f6cdd1dull));
}

glm::ivec2 pixelStrata(int spp) {
    int a = 1;
    for (int d = 1; d * d <= spp; ++d)
        if (spp % d == 0) a = d;
    return {a, std::max(1, spp) / a};
}

RenderOptions renderOptionsFrom(const RenderSettings& s) {
    RenderOptions o;
    o.width = s.width;
    o.height = s.height;
    o.spp = s.spp;
    o.bounces = s.bounces;
    o.seed = s.seed;
    return o;
}

/// A contiguous range of emissiveOrder_ and the bounding box of its triangles (complete before the
/// constructor uses a vector of them: clang requires it).
struct ProbeRenderer::EmissiveRange {
    size_t begin, end;
    glm::vec3 lo, hi;
};

// The set-up runs in the order the lights_ layout needs: analytic lights first (points and quads,
// then spots and suns), the emissive groups after them, each block's arrays once it is complete.
ProbeRenderer::ProbeRenderer(const Scene& scene, const EmbreeScene& embree, std::shared_ptr<RenderMemo> memo)
    : scene_(scene), embree_(embree), memo_(std::move(memo)) {
    const std::vector<int> entryOfLight = addAnalyticLights();
    buildPointLikeArrays();
    mapQuadLights(entryOfLight);
    buildShading();
    addEmissiveGroups(splitEmissiveGroups());
    buildGroupArrays();
    allSeen_.assign(lights_.size(), 1.0f);
    for (size_t k = 0; k < lights_.size(); ++k) // k·φ mod 1, φ the golden ratio's fraction
        lightOffset_.push_back(float(std::fmod(double(k) * 0.6180339887498949, 1.0)));
    // The brightest light's selection weight at 2 m (suns aside): what a light the probe does not
    // see is weighed against where no seen light has weight. A function of the lights' power alone.
    for (const LightEntry& e : lights_) {
        const bool area = e.kind == Kind::Quad || e.kind == Kind::Emissive;
        const float power = e.kind == Kind::Quad ? e.lum * e.area : e.lum;
        if (e.kind != Kind::Sun)
            unseenScale_ = std::max(unseenScale_, power / (4.0f + (area ? e.area : 0.0f)));
    }
}

// Analytic lights; points and quads first (their selection weights are one vectorised loop over
// plain arrays), then spots and suns. Returns, per Scene::lights entry, its index into lights_.
std::vector<int> ProbeRenderer::addAnalyticLights() {
    const Scene& scene = scene_;
    std::vector<int> entryOfLight(scene.lights.size(), -1);
    auto pointLike = [](LightType t) { return t == LightType::Point || t == LightType::Quad; };
    std::vector<size_t> order;
    for (size_t k = 0; k < scene.lights.size(); ++k)
        if (pointLike(scene.lights[k].type)) order.push_back(k);
    numPointLike_ = order.size();
    for (size_t k = 0; k < scene.lights.size(); ++k)
        if (!pointLike(scene.lights[k].type)) order.push_back(k);
    for (size_t k : order) {
        const LightEntry e = analyticEntry(scene.lights[k]);
        if (e.kind == Kind::Sun) suns_.push_back(uint32_t(lights_.size()));
        if (e.kind == Kind::Quad && e.area > 0.0f && e.lum > 0.0f) hasAreaLights_ = true;
        entryOfLight[k] = int(lights_.size());
        lights_.push_back(e);
    }
    return entryOfLight;
}

// One analytic light as the entry the sampler reads, with what it needs precomputed.
ProbeRenderer::LightEntry ProbeRenderer::analyticEntry(const Light& l) {
    LightEntry e{};
    switch (l.type) {
    case LightType::Point:
        e.kind = Kind::Point;
        e.position = l.position;
        e.color = l.intensity;
        break;
    case LightType::Spot: {
        e.kind = Kind::Spot;
        e.position = l.position;
        e.axis = unitOr(l.direction, glm::vec3(0, -1, 0));
        e.color = l.intensity;
        e.outer = glm::radians(std::clamp(l.angleDeg, 0.01f, 180.0f));
        e.inner = e.outer * (1.0f - std::clamp(l.blend, 0.0f, 1.0f));
        e.cosOuter = std::cos(e.outer);
        break;
    }
    case LightType::Sun: {
        e.kind = Kind::Sun;
        e.axis = -unitOr(l.direction, glm::vec3(0, -1, 0));
        e.color = l.radiance;
        // A zero diameter would make radiance meaningless; the sun is never smaller than 0.01°.
        const float half = 0.5f * glm::radians(std::max(l.angleDeg, 0.01f));
        const float s = std::sin(0.5f * half);
        e.cosOuter = std::cos(half);
        e.sinOuter = std::sin(half);
        e.solidAngle = 2.0f * Pi * 2.0f * s * s; // 2π(1 − cos half), without cancellation
        break;
    }
    case LightType::Quad: {
        e.kind = Kind::Quad;
        e.corner = l.corner;
        e.u = l.u;
        e.v = l.v;
        const glm::vec3 c = glm::cross(l.u, l.v);
        e.area = glm::length(c);
        e.normal = e.area > 0.0f ? c / e.area : glm::vec3(0, -1, 0);
        e.color = l.radiance;
        e.position = l.corner + 0.5f * (l.u + l.v);
        break;
    }
    }
    e.lum = luminance(e.color);
    return e;
}

// The points and quads as plain arrays, so that selectionWeights() weighs them in one
// vectorised loop.
void ProbeRenderer::buildPointLikeArrays() {
    for (size_t k = 0; k < numPointLike_; ++k) {
        const LightEntry& e = lights_[k];
        const bool quad = e.kind == Kind::Quad;
        plX_.push_back(e.position.x);
        plY_.push_back(e.position.y);
        plZ_.push_back(e.position.z);
        plNx_.push_back(quad ? e.normal.x : 0.0f);
        plNy_.push_back(quad ? e.normal.y : 0.0f);
        plNz_.push_back(quad ? e.normal.z : 0.0f);
        plLumA_.push_back(quad ? e.lum * e.area : e.lum);
        plArea_.push_back(quad ? e.area : 0.0f);
        plReach_.push_back(quad ? 0.5f * std::max(glm::length(e.u + e.v), glm::length(e.u - e.v)) : 0.0f);
        plQuad_.push_back(quad ? 1.0f : 0.0f);
    }
}

// Quad q of EmbreeScene maps to its entry, so that a ray hitting a quad finds its light.
void ProbeRenderer::mapQuadLights(const std::vector<int>& entryOfLight) {
    quadEntry_.resize(embree_.quadLightCount());
    for (size_t q = 0; q < embree_.quadLightCount(); ++q)
        quadEntry_[q] = uint32_t(entryOfLight[embree_.quadLight(q)]);
}

// What a hit needs of each material, without its name.
void ProbeRenderer::buildShading() {
    for (const Material& m : scene_.materials)
        shading_.push_back({m.albedo, m.emission, maxComponent(m.emission) > 0.0f,
                            maxComponent(m.albedo) > 0.0f, m.baseColor, m.emissive});
}

// Emissive triangles in spatial groups (at most MaxEmissiveGroups, split where they spread over
// more than a metre), so that the panel in this room is picked more often than the ones down the
// corridor. Returns the groups as ranges of emissiveOrder_.
std::vector<ProbeRenderer::EmissiveRange> ProbeRenderer::splitEmissiveGroups() {
    const auto& em = embree_.emissiveTriangles();
    emissiveOfPrim_.assign(embree_.triangleCount(), -1);
    emissiveProb_.assign(em.size(), 0.0f);
    emissiveGroupOf_.assign(em.size(), -1);
    for (size_t k = 0; k < em.size(); ++k)
        emissiveOfPrim_[em[k].prim] = int32_t(k);
    auto centroid = [&](uint32_t t) { return em[t].p0 + (em[t].e1 + em[t].e2) * (1.0f / 3.0f); };
    auto bounds = [&](EmissiveRange& r) {
        r.lo = glm::vec3(std::numeric_limits<float>::max());
        r.hi = glm::vec3(-std::numeric_limits<float>::max());
        for (size_t i = r.begin; i < r.end; ++i) {
            const EmissiveTriangle& t = em[emissiveOrder_[i]];
            for (const glm::vec3& c : {t.p0, t.p0 + t.e1, t.p0 + t.e2}) {
                r.lo = glm::min(r.lo, c);
                r.hi = glm::max(r.hi, c);
            }
        }
    };
    emissiveOrder_.resize(em.size());
    for (size_t k = 0; k < em.size(); ++k)
        emissiveOrder_[k] = uint32_t(k);
    std::vector<EmissiveRange> ranges;
    if (!em.empty()) {
        ranges.push_back({0, em.size(), {}, {}});
        bounds(ranges[0]);
    }
    constexpr size_t MaxEmissiveGroups =
        8;                              // on station 8 and 32 groups cut the error 3 % vs 1; more only costs
    constexpr float GroupExtent = 1.0f; // metres of bounding-box diagonal below which a group stays whole
    while (ranges.size() < MaxEmissiveGroups) {
        size_t widest = ranges.size();
        float widestDiag = GroupExtent;
        for (size_t r = 0; r < ranges.size(); ++r) {
            const float d = glm::length(ranges[r].hi - ranges[r].lo);
            if (ranges[r].end - ranges[r].begin > 1 && d > widestDiag) {
                widest = r;
                widestDiag = d;
            }
        }
        if (widest == ranges.size()) break;
        EmissiveRange r = ranges[widest];
        const glm::vec3 ext = r.hi - r.lo;
        const int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : ext.y >= ext.z ? 1 : 2;
        const size_t mid = (r.begin + r.end) / 2;
        std::nth_element(emissiveOrder_.begin() + r.begin, emissiveOrder_.begin() + mid,
                         emissiveOrder_.begin() + r.end, [&](uint32_t a, uint32_t b) {
                             const float ca = centroid(a)[axis], cb = centroid(b)[axis];
                             return ca < cb || (ca == cb && a < b);
                         });
        EmissiveRange left{r.begin, mid, {}, {}}, right{mid, r.end, {}, {}};
        bounds(left);
        bounds(right);
        ranges[widest] = left;
        ranges.push_back(right);
    }
    return ranges;
}

// One light entry per group with power; inside a group a triangle is picked by power
// (luminance x area) along emissiveCdf_.
void ProbeRenderer::addEmissiveGroups(const std::vector<EmissiveRange>& ranges) {
    const auto& em = embree_.emissiveTriangles();
    emissiveCdf_.assign(em.size(), 0.0f);
    for (const EmissiveRange& r : ranges) {
        double power = 0.0, area = 0.0;
        for (size_t i = r.begin; i < r.end; ++i) {
            const EmissiveTriangle& t = em[emissiveOrder_[i]];
            power += double(luminance(t.emission)) * t.area;
            area += t.area;
            emissiveCdf_[i] = float(power);
        }
        if (!(power > 0.0)) continue;
        for (size_t i = r.begin; i < r.end; ++i) {
            const uint32_t t = emissiveOrder_[i];
            emissiveProb_[t] = float(double(luminance(em[t].emission)) * em[t].area / power);
            emissiveCdf_[i] = float(double(emissiveCdf_[i]) / power);
            emissiveGroupOf_[t] = int32_t(lights_.size());
        }
        emissiveCdf_[r.end - 1] = 1.0f;
        LightEntry e{};
        e.kind = Kind::Emissive;
        e.lum = float(power);
        e.area = float(area);
        e.corner = r.lo; // the group's bounding box
        e.u = r.hi;
        e.begin = uint32_t(r.begin);
        e.end = uint32_t(r.end);
        lights_.push_back(e);
        hasAreaLights_ = true;
    }
}

// The emissive groups as plain arrays (box centre, half extent, power, area), so that
// selectionWeights() weighs them in one loop.
void ProbeRenderer::buildGroupArrays() {
    firstGroup_ = lights_.size();
    while (firstGroup_ > 0 && lights_[firstGroup_ - 1].kind == Kind::Emissive)
        --firstGroup_;
    for (size_t k = firstGroup_; k < lights_.size(); ++k) {
        const LightEntry& e = lights_[k];
        for (int a = 0; a < 3; ++a) {
            gCentre_[a].push_back(0.5f * (e.corner[a] + e.u[a])); // centre
            gHalf_[a].push_back(0.5f * (e.u[a] - e.corner[a]));   // half extent
        }
        gPow_.push_back(e.lum);
        gArea_.push_back(e.area);
    }
}

// Selection weights of the lights at x: a cheap estimate of each light's unshadowed contribution,
// exactly zero only where the light cannot reach x's hemisphere, so that picking one light by
// them is unbiased and the light of the room one stands in wins over the lights of other rooms.
void ProbeRenderer::selectionWeights(const glm::vec3& x, const glm::vec3& n, bool areaLights, bool sunsApart,
                                     Selection& sel) const {
    sel.weights.resize(lights_.size());
    float* w = sel.weights.data();
    // Points and quads: intensity (or radiance times area) over squared distance, zero when the
    // light lies wholly below x's tangent plane or x is behind the quad's emitting side. A quad's
    // distance is padded by its area, so that close to it the weight tends to its radiance.
    // Local restrict pointers and no running sum, so that the compiler vectorises the loop.
    const float quadScale = areaLights ? 1.0f : 0.0f;
    const float* __restrict X = plX_.data();
    const float* __restrict Y = plY_.data();
    const float* __restrict Z = plZ_.data();
    const float* __restrict NX = plNx_.data();
    const float* __restrict NY = plNy_.data();
    const float* __restrict NZ = plNz_.data();
    const float* __restrict LA = plLumA_.data();
    const float* __restrict A = plArea_.data();
    const float* __restrict R = plReach_.data();
    const float* __restrict Q = plQuad_.data();
    float* __restrict W = w;
    const float px = x.x, py = x.y, pz = x.z, nx = n.x, ny = n.y, nz = n.z;
    const size_t count = numPointLike_;
    for (size_t k = 0; k < count; ++k) {
        const float dx = X[k] - px, dy = Y[k] - py, dz = Z[k] - pz;
        const float d2 = dx * dx + dy * dy + dz * dz;
        const bool above = dx * nx + dy * ny + dz * nz >= -R[k]; // n = 0: every light
        const bool front = dx * NX[k] + dy * NY[k] + dz * NZ[k] <= 0.0f;
        const float scale = 1.0f - Q[k] * (1.0f - quadScale);
        const float denom = d2 + A[k] > 1e-12f ? d2 + A[k] : 1e-12f;
        W[k] = float(above & front) * (LA[k] * scale / denom); // no branch: the loop vectorises
    }
    for (size_t k = numPointLike_; k < firstGroup_; ++k) {
        const LightEntry& e = lights_[k];
        float v = 0.0f;
        switch (e.kind) {
        case Kind::Spot: {
            const glm::vec3 d = e.position - x;
            const float d2 = glm::dot(d, d);
            if (glm::dot(d, n) < 0.0f || d2 <= 0.0f) break;
            if (glm::dot(-d, e.axis) <= e.cosOuter * std::sqrt(d2)) break;
            v = e.lum / d2;
            break;
        }
        case Kind::Sun: // sampled on its own when apart (tracePath)
            if (!sunsApart && glm::dot(e.axis, n) > -e.sinOuter) v = e.lum * e.solidAngle;
            break;
        default:
            break;
        }
        w[k] = v;
    }
    // Emissive groups: power over the squared distance to their box, padded by their area.
    {
        const float* __restrict CX = gCentre_[0].data();
        const float* __restrict CY = gCentre_[1].data();
        const float* __restrict CZ = gCentre_[2].data();
        const float* __restrict HX = gHalf_[0].data();
        const float* __restrict HY = gHalf_[1].data();
        const float* __restrict HZ = gHalf_[2].data();
        const float* __restrict P = gPow_.data();
        const float* __restrict GA = gArea_.data();
        float* __restrict WG = w + firstGroup_;
        const size_t groups = gPow_.size();
        for (size_t k = 0; k < groups; ++k) {
            // Distance to the box per axis, |p - centre| - half extent clamped at 0 as (a + |a|)/2:
            // no comparisons, so the loop vectorises.
            float dx = std::fabs(px - CX[k]) - HX[k], dy = std::fabs(py - CY[k]) - HY[k];
            float dz = std::fabs(pz - CZ[k]) - HZ[k];
            dx = 0.5f * (dx + std::fabs(dx));
            dy = 0.5f * (dy + std::fabs(dy));
            dz = 0.5f * (dz + std::fabs(dz));
            WG[k] = quadScale * P[k] / (dx * dx + dy * dy + dz * dz + GA[k]);
        }
    }
    // What the weights are measured against: the seen lights' sum here (else unseenScale_), in
    // eight partial sums so that the loop vectorises.
    const float* __restrict seen = sel.seen ? sel.seen : allSeen_.data();
    float part[8] = {};
    const size_t L = lights_.size();
    for (size_t k = 0; k < L; ++k)
        part[k & 7] += w[k] * seen[k];
    const float seenSum =
        ((part[0] + part[1]) + (part[2] + part[3])) + ((part[4] + part[5]) + (part[6] + part[7]));
    sel.inv = 1.0f / (seenSum > 0.0f ? seenSum : unseenScale_ > 0.0f ? unseenScale_ : 1.0f);
}

// Next-event estimation at x: each light sampled on its own, with probability sel.prob() and from
// numbers of its own (stream k), so that whether one light is sampled and what it gives depend on
// no other light (docs/renderer.md). Light k is sampled where u + k·φ (mod 1, lightOffset_) falls
// below its probability: uniform for each light, from one number (the lights' inclusions are
// correlated, which the sum's expectation does not mind, and spread apart, which lowers its
// variance). The caller multiplies by the albedo.
glm::vec3 ProbeRenderer::directLight(const SurfacePoint& x, const glm::vec3& n, const Sampler& rng,
                                     uint32_t dim, const Selection& sel, Counters& c) const {
    const float u = rng.get1(dim + DimSelect);
    glm::vec3 sum(0.0f);
    for (size_t k = 0; k < lights_.size(); ++k) {
        if (!(sel.weights[k] > 0.0f)) continue;
        const float uk = u + lightOffset_[k], q = sel.prob(k);
        if ((uk < 1.0f ? uk : uk - 1.0f) < q) sum += lightSample(k, q, x, n, rng, dim, uint32_t(k), c);
    }
    return sum;
}

// The triangle of emissive group e that ut picks along the group's power (emissiveCdf_).
uint32_t ProbeRenderer::emissiveTriangle(const LightEntry& e, float ut) const {
    const auto first = emissiveCdf_.begin() + e.begin, last = emissiveCdf_.begin() + e.end;
    const size_t i =
        std::min(size_t(std::upper_bound(first, last, ut) - emissiveCdf_.begin()), size_t(e.end - 1));
    return emissiveOrder_[i];
}

// Light k sampled at x, picked with probability pSel: radiance times cosine over π over the
// sampling density, MIS-weighted for area lights; its numbers from `stream`.
glm::vec3 ProbeRenderer::lightSample(size_t k, float pSel, const SurfacePoint& x, const glm::vec3& n,
                                     const Sampler& rng, uint32_t dim, uint32_t stream, Counters& c) const {
    const LightEntry& e = lights_[k];
    const glm::vec3 o = offsetRayOrigin(x, n, n);
    const glm::vec2 ul = rng.get2(dim + DimLight0, stream);
    const float u1 = ul.x, u2 = ul.y;

    // Step 2: a point or direction on it, and its unoccluded contribution.
    switch (e.kind) {
    case Kind::Point:
    case Kind::Spot: {
        const glm::vec3 d = e.position - o;
        const float d2 = glm::dot(d, d);
        const float dist = std::sqrt(d2);
        const glm::vec3 wi = d / dist;
        const float cosT = glm::dot(n, wi);
        if (cosT <= 0.0f) return glm::vec3(0.0f);
        float falloff = 1.0f;
        if (e.kind == Kind::Spot) {
            const float a = std::acos(std::clamp(glm::dot(-wi, e.axis), -1.0f, 1.0f));
            if (a >= e.outer) return glm::vec3(0.0f);
            falloff = e.outer > e.inner ? smoothstep01((e.outer - a) / (e.outer - e.inner)) : 1.0f;
        }
        ++c.rays;
        if (embree_.occluded(o, wi, 0.0f, dist * (1.0f - 1e-4f))) return glm::vec3(0.0f);
        return e.color * (falloff * cosT * InvPi / (d2 * pSel));
    }
    case Kind::Sun:
        return sunLight(o, n, e, ul, pSel, c);
    case Kind::Quad:
    case Kind::Emissive: {
        glm::vec3 y, ln, radiance;
        float area, pInside = 1.0f;
        if (e.kind == Kind::Quad) {
            y = e.corner + u1 * e.u + u2 * e.v;
            ln = e.normal;
            area = e.area;
            radiance = e.color;
        } else {
            const uint32_t t = emissiveTriangle(e, rng.get1(dim + DimTriangle, stream));
            const EmissiveTriangle& tri = embree_.emissiveTriangles()[t];
            const float su = std::sqrt(u1);
            y = tri.p0 + (1.0f - su) * tri.e1 + (u2 * su) * tri.e2;
            ln = tri.normal;
            area = tri.area;
            radiance = tri.emission;
            const TextureSlot& slot = shading_[embree_.material(tri.prim)].emissive;
            if (slot.used()) {
                // Barycentrics of y in the triangle's own vertex order, for its texture coordinates.
                const float b1 = 1.0f - su, b2 = u2 * su;
                radiance *= glm::vec3(tri.flipped ? embree_.sample(slot, tri.prim, b2, b1)
                                                  : embree_.sample(slot, tri.prim, b1, b2));
            }
            pInside = emissiveProb_[t];
        }
        const glm::vec3 d = y - o;
        const float d2 = glm::dot(d, d);
        const float dist = std::sqrt(d2);
        if (!(dist > 0.0f)) return glm::vec3(0.0f);
        const glm::vec3 wi = d / dist;
        const float cosT = glm::dot(n, wi), cosL = -glm::dot(ln, wi);
        if (cosT <= 0.0f || cosL <= 0.0f) return glm::vec3(0.0f);
        const float pdfLight = pSel * pInside * d2 / (cosL * area);
        const float pdfBsdf = cosT * InvPi;
        ++c.rays;
        if (embree_.occluded(o, wi, 0.0f, dist * (1.0f - 1e-4f))) return glm::vec3(0.0f);
        return radiance * (cosT * InvPi * powerHeuristic(pdfLight, pdfBsdf) / pdfLight);
    }
    }
    return glm::vec3(0.0f);
}

// A direction in sun e's cone, uniform in solid angle (u); about unit length.
glm::vec3 ProbeRenderer::inSunCone(const LightEntry& e, glm::vec2 u) {
    const float cosA = 1.0f - u.x * (1.0f - e.cosOuter);
    const float sinA = std::sqrt(std::max(0.0f, 1.0f - cosA * cosA));
    const float phi = 2.0f * Pi * u.y;
    glm::vec3 t, b;
    basis(e.axis, t, b);
    return t * (sinA * std::cos(phi)) + b * (sinA * std::sin(phi)) + e.axis * cosA;
}

// A direction in the sun's cone, uniform in solid angle (u), and its contribution at o: radiance
// times cosine over π over the cone's density 1/Ω and the probability pSel of picking it, 0 where
// occluded or below the surface.
glm::vec3 ProbeRenderer::sunLight(const glm::vec3& o, const glm::vec3& n, const LightEntry& e, glm::vec2 u,
                                  float pSel, Counters& c) const {
    const glm::vec3 wi = glm::normalize(inSunCone(e, u));
    const float cosT = glm::dot(n, wi);
    if (cosT <= 0.0f) return glm::vec3(0.0f);
    ++c.rays;
    if (embree_.occluded(o, wi, 0.0f, std::numeric_limits<float>::infinity())) return glm::vec3(0.0f);
    return e.color * (cosT * InvPi * e.solidAngle / pSel);
}

// Whether a point on light k (u, ut its sample) lights o, unoccluded, from the side n faces.
bool ProbeRenderer::lightReaches(const glm::vec3& o, const glm::vec3& n, size_t k, glm::vec2 u,
                                 float ut) const {
    const LightEntry& e = lights_[k];
    glm::vec3 y;
    switch (e.kind) {
    case Kind::Sun: {
        const glm::vec3 wi = inSunCone(e, u);
        return glm::dot(n, wi) >= 0.0f &&
               !embree_.occluded(o, wi, 0.0f, std::numeric_limits<float>::infinity());
    }
    case Kind::Point:
    case Kind::Spot:
        y = e.position;
        if (e.kind == Kind::Spot && glm::dot(glm::normalize(o - y), e.axis) <= e.cosOuter) return false;
        break;
    case Kind::Quad:
        y = e.corner + u.x * e.u + u.y * e.v;
        if (glm::dot(o - y, e.normal) <= 0.0f) return false;
        break;
    case Kind::Emissive: {
        const EmissiveTriangle& tri = embree_.emissiveTriangles()[emissiveTriangle(e, ut)];
        const float su = std::sqrt(u.x);
        y = tri.p0 + (1.0f - su) * tri.e1 + (u.y * su) * tri.e2;
        if (glm::dot(o - y, tri.normal) <= 0.0f) return false;
        break;
    }
    }
    const glm::vec3 d = y - o;
    const float dist = glm::length(d);
    if (!(dist > 0.0f) || glm::dot(n, d) < 0.0f) return false;
    return !embree_.occluded(o, d / dist, 0.0f, dist * (1.0f - 1e-4f));
}

// The lights probe p sees: those a shadow ray reaches from p (SeenRaysToLight rays to each), or
// from the first hit of one of SeenSide² rays from p (stratified over the sphere; one ray to each
// light), what lights what p sees. A light behind the walls of p's room is not seen, and nothing
// of it enters the probabilities of the others: moving it changes p's pixels only by the light it
// brings (docs/renderer.md). The rays are the same at every seed and for every probe, so that the
// set is a function of p alone: neighbours agree, and so do seeds (with rays of the probe's seed,
// 74 % of the station's probes stood within a grid spacing across seeds 1–5, against 93 %).
// Where p sees none, every light counts as seen.
std::vector<float> ProbeRenderer::lightsSeen(const glm::vec3& p, Counters& c) const {
    constexpr int SeenRaysToLight = 4, SeenSide = 4;
    const size_t L = lights_.size();
    std::vector<float> seen(L, 0.0f);
    const uint64_t key = 0x3c6ef372fe94f82bull; // the same rays at every seed
    auto look = [&](const glm::vec3& o, const glm::vec3& n, uint32_t point, int rays) {
        for (size_t k = 0; k < L; ++k)
            for (int r = 0; r < rays && seen[k] == 0.0f; ++r) {
                const uint32_t dim =
                    (point * uint32_t(L) + uint32_t(k)) * uint32_t(SeenRaysToLight) + uint32_t(r);
                ++c.rays;
                if (lightReaches(o, n, k, rnd2(key, 2 * dim), rnd(key, 2 * dim + 1))) seen[k] = 1.0f;
            }
    };
    look(p, glm::vec3(0.0f), 0, SeenRaysToLight);
    for (int r = 0; r < SeenSide * SeenSide; ++r) {
        const glm::vec2 u =
            (glm::vec2(float(r % SeenSide), float(r / SeenSide)) + rnd2(key ^ 0x9e37ull, uint32_t(r))) /
            float(SeenSide);
        const float cosT = 1.0f - 2.0f * u.y, sinT = std::sqrt(std::max(0.0f, 1.0f - cosT * cosT));
        const glm::vec3 dir(sinT * std::cos(2.0f * Pi * u.x), cosT, sinT * std::sin(2.0f * Pi * u.x));
        ++c.rays;
        const Hit hit = embree_.intersect(p, dir);
        if (!hit.valid() || hit.quadLight) continue;
        const SurfacePoint x = embree_.surfacePoint(hit);
        const glm::vec3 ng = embree_.normal(hit.prim);
        const glm::vec3 n = glm::dot(dir, ng) < 0.0f ? ng : -ng;
        look(offsetRayOrigin(x, n, n), n, uint32_t(1 + r), 1);
    }
    if (std::find(seen.begin(), seen.end(), 1.0f) == seen.end()) seen.assign(L, 1.0f);
    return seen;
}

glm::vec3 ProbeRenderer::tracePath(const glm::vec3& origin, glm::vec3 dir, Hit hit, const Sampler& rng,
                                   float spread, const RenderOptions& o, Selection& sel, Counters& c) const {
    glm::vec3 radiance(0.0f), beta(1.0f), rayOrigin = origin;
    const bool areaLights = hasAreaLights_ && !o.bsdfOnly;
    float pdfBsdf = 0.0f;   // density of the direction that led to this hit; 0 for the camera ray
    float travelled = 0.0f; // path length so far, for the texture footprint
    const int lastVertex = o.bounces + 1;
    for (int depth = 0;; ++depth) {
        const uint32_t dim = 2 + uint32_t(depth) * DimsPerVertex;
        // Step 1: escaped rays see the sky, and camera rays the sun's disc (elsewhere it is NEE only).
        if (!hit.valid()) {
            radiance += beta * scene_.sky;
            if (depth == 0)
                for (uint32_t s : suns_)
                    if (glm::dot(dir, lights_[s].axis) >= lights_[s].cosOuter) radiance += lights_[s].color;
            break;
        }
        // Step 2: emitters hit by this ray, MIS-weighted against the NEE of the previous vertex.
        if (hit.quadLight) {
            const LightEntry& e = lights_[quadEntry_[hit.prim]];
            const float cosL = -glm::dot(e.normal, dir);
            if (cosL > 0.0f) {
                float w = 1.0f;
                if (depth > 0 && areaLights) {
                    const float pdfLight = sel.prob(quadEntry_[hit.prim]) * hit.t * hit.t / (cosL * e.area);
                    if (pdfLight > 0.0f) w = powerHeuristic(pdfBsdf, pdfLight);
                }
                radiance += beta * e.color * w;
            }
            break; // quad lights are black and opaque
        }
        const SurfacePoint x = embree_.surfacePoint(hit);
        const glm::vec3 ng = embree_.normal(hit.prim);
        const Shading& m = shading_[embree_.material(hit.prim)];
        const bool front = glm::dot(dir, ng) < 0.0f;
        const glm::vec3 n = front ? ng : -ng;
        // Textures multiply the factors, each looked up only where it is used; an untextured
        // material takes none. A lookup filters over the footprint of the camera sample's cone on
        // the surface (its width at the distance travelled, widened by 1/cos up to 20x at grazing
        // angles), so that a distant floor does not alias; later vertices continue the cone on the
        // nearest level alone (the light they gather is an integral over their hemisphere,
        // blurred anyway).
        travelled += hit.t;
        const float footprint = spread * travelled / std::max(std::fabs(glm::dot(dir, ng)), 0.05f);
        if (front && m.emits && emissiveOfPrim_[hit.prim] >= 0) {
            glm::vec3 emission = m.emission;
            if (m.emissive.used())
                emission *=
                    glm::vec3(embree_.sample(m.emissive, hit.prim, hit.u, hit.v, footprint, depth == 0));
            float w = 1.0f;
            const int32_t t = emissiveOfPrim_[hit.prim];
            if (depth > 0 && areaLights && emissiveGroupOf_[t] >= 0) {
                const float cosL = -glm::dot(ng, dir);
                const float pdfLight = sel.prob(size_t(emissiveGroupOf_[t])) * emissiveProb_[t] * hit.t *
                                       hit.t / (cosL * embree_.emissiveTriangles()[t].area);
                if (pdfLight > 0.0f) w = powerHeuristic(pdfBsdf, pdfLight);
            }
            radiance += beta * emission * w;
        }
        if (depth == lastVertex || !m.reflects) break;
        glm::vec3 albedo = m.albedo;
        if (m.baseColor.used())
            albedo *= glm::vec3(embree_.sample(m.baseColor, hit.prim, hit.u, hit.v, footprint, depth == 0));

        // Step 3: next-event estimation at x.
        selectionWeights(x.p, n, areaLights, o.sunsApart, sel);
        glm::vec3 direct = directLight(x, n, rng, dim, sel, c);
        if (o.sunsApart) {
            // Each sun with a sample of its own (the unused second dimension of the light sample;
            // further suns hash their index in), so that the lamps keep every picked sample.
            const glm::vec3 origin = offsetRayOrigin(x, n, n);
            for (size_t s = 0; s < suns_.size(); ++s) {
                const LightEntry& e = lights_[suns_[s]];
                if (glm::dot(e.axis, n) <= -e.sinOuter) continue;
                direct += sunLight(origin, n, e, rng.get2(dim + DimLight1, uint32_t(s)), 1.0f, c);
            }
        }
        radiance += beta * albedo * direct;

        // Step 4: continue with a cosine-weighted direction; f cos / pdf is the albedo.
        float cosT;
        const glm::vec2 ub = rng.get2(dim + DimBsdf0);
        const glm::vec3 wi = cosineSample(n, ub.x, ub.y, cosT);
        pdfBsdf = cosT * InvPi;
        beta *= albedo;
        if (depth >= 2) { // Russian roulette after two bounces, unbiased
            const float q = std::min(1.0f, maxComponent(beta));
            if (rng.get1(dim + DimRoulette) >= q) break;
            beta /= q;
        }
        // The last ray only looks for emitters and sky: skip it when there are none.
        if (depth + 1 == lastVertex && !hasAreaLights_ && maxComponent(scene_.sky) <= 0.0f) break;
        rayOrigin = offsetRayOrigin(x, n, wi);
        dir = wi;
        ++c.rays;
        hit = embree_.intersect(rayOrigin, dir);
        if (!(pdfBsdf > 0.0f)) break;
    }
    return radiance;
}

glm::vec3 ProbeRenderer::firstHitEmission(const glm::vec3& dir, const Hit& hit, float spread) const {
    // What tracePath adds at depth 0, computed the same way.
    if (!hit.valid()) {
        glm::vec3 emission = scene_.sky;
        for (uint32_t s : suns_)
            if (glm::dot(dir, lights_[s].axis) >= lights_[s].cosOuter) emission += lights_[s].color;
        return emission;
    }
    if (hit.quadLight) {
        const LightEntry& e = lights_[quadEntry_[hit.prim]];
        return -glm::dot(e.normal, dir) > 0.0f ? e.color : glm::vec3(0.0f);
    }
    const glm::vec3 ng = embree_.normal(hit.prim);
    const Shading& m = shading_[embree_.material(hit.prim)];
    if (!(glm::dot(dir, ng) < 0.0f && m.emits && emissiveOfPrim_[hit.prim] >= 0)) return glm::vec3(0.0f);
    glm::vec3 emission = m.emission;
    if (m.emissive.used()) {
        const float footprint = spread * hit.t / std::max(std::fabs(glm::dot(dir, ng)), 0.05f);
        emission *= glm::vec3(embree_.sample(m.emissive, hit.prim, hit.u, hit.v, footprint, true));
    }
    return emission;
}

void ProbeRenderer::firstHitAux(const glm::vec3& dir, const Hit& hit, float spread, glm::vec3& albedo,
                                glm::vec3& normal) const {
    // A light's or the sky's colour, scaled to a largest component of 1: what OIDN asks of the
    // albedo where the first hit emits and does not reflect.
    auto hue = [](const glm::vec3& c) {
        const float m = maxComponent(c);
        return m > 0.0f ? c / m : glm::vec3(0.0f);
    };
    if (!hit.valid()) {
        albedo = hue(scene_.sky);
        normal = glm::vec3(0.0f);
        return;
    }
    if (hit.quadLight) {
        const LightEntry& e = lights_[quadEntry_[hit.prim]];
        albedo = hue(e.color);
        normal = glm::dot(e.normal, dir) < 0.0f ? e.normal : -e.normal;
        return;
    }
    const glm::vec3 ng = embree_.normal(hit.prim);
    normal = glm::dot(dir, ng) < 0.0f ? ng : -ng;
    const Shading& m = shading_[embree_.material(hit.prim)];
    if (!m.reflects) {
        albedo = hue(m.emission);
        return;
    }
    albedo = m.albedo;
    if (m.baseColor.used()) {
        const float footprint = spread * hit.t / std::max(std::fabs(glm::dot(dir, ng)), 0.05f);
        albedo *= glm::vec3(embree_.sample(m.baseColor, hit.prim, hit.u, hit.v, footprint, true));
    }
}

glm::vec3 ProbeRenderer::radiance(const glm::vec3& origin, const glm::vec3& dir, uint64_t key, float spread,
                                  const RenderOptions& o) const {
    thread_local Selection sel;
    Counters c;
    const Hit hit = embree_.intersect(origin, dir);
    return tracePath(origin, dir, hit, Sampler{mix64(key)}, spread, o, sel, c);
}

namespace {

// A packet of camera rays from p through the pixels i0 .. i0+n-1 of the row between cos θ = c0
// and c1, pixel k at jitter uj[k] (uniform in its solid angle); lanes from n on are off.
void cameraPacket(const glm::vec3& p, int i0, int n, int W, float c0, float c1, const glm::vec2* uj,
                  Ray16Input& rays, glm::vec3* dirs) {
    for (int k = 0; k < 16; ++k) {
        rays.valid[k] = k < n ? -1 : 0;
        const glm::vec2 u = uj[std::min(k, n - 1)];
        const float phi = 2.0f * Pi * (float(i0 + std::min(k, n - 1)) + u.x) / float(W);
        const float cosT = c0 + u.y * (c1 - c0);
        const float sinT = std::sqrt(std::max(0.0f, 1.0f - cosT * cosT));
        dirs[k] = glm::vec3(sinT * std::cos(phi), cosT, sinT * std::sin(phi));
        rays.ox[k] = p.x;
        rays.oy[k] = p.y;
        rays.oz[k] = p.z;
        rays.dx[k] = dirs[k].x;
        rays.dy[k] = dirs[k].y;
        rays.dz[k] = dirs[k].z;
        rays.tnear[k] = 0.0f;
        rays.tfar[k] = std::numeric_limits<float>::infinity();
    }
}

// Sample s's jitter in its pixel: in cell (s mod a, s div a) of the a x b grid when stratified.
inline glm::vec2 pixelJitter(uint64_t key, int s, glm::ivec2 strata, bool stratified) {
    const glm::vec2 uj = rnd2(key, 0);
    if (!stratified) return uj;
    return (glm::vec2(float(s % strata.x), float(s / strata.x)) + uj) / glm::vec2(strata);
}

} // namespace

void ProbeRenderer::emissionSeen(const glm::vec3& p, uint64_t seed, const RenderOptions& o, int j, int i0,
                                 int n, float spread, glm::vec3* sum, Counters& c) const {
    const int W = o.width, H = o.height;
    const float c0 = std::cos(Pi * float(j) / float(H)), c1 = std::cos(Pi * float(j + 1) / float(H));
    const glm::ivec2 strata = pixelStrata(o.emissionSpp);
    Ray16Input rays;
    Hit hits[16];
    glm::vec3 dirs[16];
    glm::vec2 uj[16];
    for (int t = 0; t < o.emissionSpp; ++t) {
        for (int k = 0; k < n; ++k)
            uj[k] = pixelJitter(
                mix64(pathKey(seed, uint64_t(j) * W + (i0 + k), uint64_t(t)) ^ 0x2b7e151628aed2a6ull), t,
                strata, true);
        cameraPacket(p, i0, n, W, c0, c1, uj, rays, dirs);
        embree_.intersect16(rays, hits, true);
        c.rays += uint64_t(n);
        for (int k = 0; k < n; ++k)
            sum[k] += firstHitEmission(dirs[k], hits[k], spread);
    }
}

void ProbeRenderer::renderRows(const glm::vec3& p, uint64_t seed, const RenderOptions& o, int row0, int row1,
                               float* out, const AuxOut* aux, const float* seen, Counters& c) const {
    const int W = o.width, H = o.height;
    const size_t plane = size_t(W) * H;
    Selection sel;
    sel.weights.reserve(lights_.size());
    sel.seen = seen;
    Ray16Input rays;
    Hit hits[16];
    glm::vec3 dirs[16];
    glm::vec2 uj[16];
    const glm::ivec2 strata = o.stratifyPixels ? pixelStrata(o.spp) : glm::ivec2(1);
    const bool apart = o.emissionSpp > 0;
    for (int j = row0; j < row1; ++j) {
        const float c0 = std::cos(Pi * float(j) / float(H)), c1 = std::cos(Pi * float(j + 1) / float(H));
        // The angular width of one sample's cone: the pixel's solid angle shared among its spp
        // samples (the jitter already averages over the pixel), for the texture footprint.
        const float spread = std::sqrt(2.0f * Pi / float(W) * (c0 - c1) / float(o.spp));
        for (int i0 = 0; i0 < W; i0 += 16) {
            const int n = std::min(16, W - i0);
            // emissionSum: what the camera rays see emitted; with emissionSpp, pathEmission is the
            // paths' part of it, taken out of sum, and emissionSum comes from rays of its own.
            glm::vec3 sum[16], albedoSum[16], normalSum[16], emissionSum[16], pathEmission[16];
            for (int k = 0; k < 16; ++k)
                sum[k] = albedoSum[k] = normalSum[k] = emissionSum[k] = pathEmission[k] = glm::vec3(0.0f);
            for (int s = 0; s < o.spp; ++s) {
                // Step 1: a packet of camera rays, jittered uniformly in solid angle inside each pixel.
                for (int k = 0; k < n; ++k)
                    uj[k] = pixelJitter(pathKey(seed, uint64_t(j) * W + (i0 + k), uint64_t(s)), s, strata,
                                        o.stratifyPixels);
                cameraPacket(p, i0, n, W, c0, c1, uj, rays, dirs);
                embree_.intersect16(rays, hits, true);
                c.rays += uint64_t(n);
                // Step 2: each path on its own from its first hit.
                for (int k = 0; k < n; ++k) {
                    const uint64_t pixel = uint64_t(j) * W + (i0 + k);
                    Sampler rng{pathKey(seed, pixel, uint64_t(s))};
                    if (o.stratifyPaths)
                        rng.pixelKey = mix64(pathKey(seed, pixel, 0) ^ 0x5851f42d4c957f2dull) | 1;
                    rng.index = uint32_t(s);
                    // What the camera ray sees emitted: the aux image's, and with emissionSpp the
                    // part of the path's value that the rays of its own replace.
                    const glm::vec3 seen =
                        aux || apart ? firstHitEmission(dirs[k], hits[k], spread) : glm::vec3(0.0f);
                    if (aux) {
                        glm::vec3 a, nrm;
                        firstHitAux(dirs[k], hits[k], spread, a, nrm);
                        albedoSum[k] += a;
                        normalSum[k] += nrm;
                        emissionSum[k] += seen;
                    }
                    const glm::vec3 v = tracePath(p, dirs[k], hits[k], rng, spread, o, sel, c);
                    ++c.samples;
                    if (std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z)) {
                        sum[k] += v;
                        pathEmission[k] += seen;
                    } else {
                        ++c.nonFinite;
                    }
                }
            }
            float inv = 1.0f / float(o.spp), emissionInv = inv;
            if (apart) {
                // Step 3: the emission seen, from emissionSpp rays of its own in place of the paths'.
                for (int k = 0; k < 16; ++k)
                    emissionSum[k] = glm::vec3(0.0f);
                emissionSeen(p, seed, o, j, i0, n, spread, emissionSum, c);
                emissionInv = 1.0f / float(o.emissionSpp);
                for (int k = 0; k < n; ++k)
                    sum[k] += (emissionSum[k] * emissionInv - pathEmission[k] * inv) * float(o.spp);
            }
            for (int k = 0; k < n; ++k) {
                const size_t px = size_t(j) * W + (i0 + k);
                out[px] = sum[k].x * inv;
                out[plane + px] = sum[k].y * inv;
                out[2 * plane + px] = sum[k].z * inv;
                if (!aux) continue;
                const float len = glm::length(normalSum[k]);
                const glm::vec3 nrm = len > 0.0f ? normalSum[k] / len : glm::vec3(0.0f);
                for (int ch = 0; ch < 3; ++ch) {
                    aux->albedo[ch * plane + px] = albedoSum[k][ch] * inv;
                    aux->normal[ch * plane + px] = nrm[ch];
                    aux->emission[ch * plane + px] = emissionSum[k][ch] * emissionInv;
                }
            }
        }
    }
}

namespace {
void validate(const RenderOptions& o) {
    if (o.width <= 0 || o.height <= 0)
        throw InputError("render: resolution " + std::to_string(o.width) + "x" + std::to_string(o.height) +
                         ": expected positive width and height");
    if (o.spp <= 0) throw InputError("render: spp " + std::to_string(o.spp) + ": expected at least 1");
    if (o.emissionSpp < 0)
        throw InputError("render: emission spp " + std::to_string(o.emissionSpp) + ": expected 0 or more");
    if (o.bounces < 0)
        throw InputError("render: bounces " + std::to_string(o.bounces) + ": expected 0 or more");
}
} // namespace

void ProbeRenderer::render(std::span<const glm::vec3> positions, std::span<const uint64_t> probeIds,
                           const RenderOptions& o, float* out, RenderStats* stats) const {
    if (!memo_) return renderBatch(positions, probeIds, o, out, nullptr, stats);
    validate(o);
    memo_->render(positions, probeIds, o, out,
                  [&](std::span<const glm::vec3> p, std::span<const uint64_t> ids, float* fresh) {
                      renderBatch(p, ids, o, fresh, nullptr, stats);
                  });
}

void ProbeRenderer::renderBatch(std::span<const glm::vec3> positions, std::span<const uint64_t> probeIds,
                                const RenderOptions& o, float* out, const AuxOut* aux,
                                RenderStats* stats) const {
    validate(o);
    if (positions.size() != probeIds.size())
        throw std::invalid_argument("ProbeRenderer::render: " + std::to_string(positions.size()) +
                                    " positions but " + std::to_string(probeIds.size()) + " probe ids");
    const auto start = std::chrono::steady_clock::now();
    // Work items are bands of rows of one probe, handed out one at a time (dynamic chunks): a batch
    // of one probe keeps every thread busy, and no pixel depends on which thread rendered it.
    const size_t probeSize = size_t(3) * o.width * o.height;
    const int rowsPerItem = std::max(1, std::min(o.height, 8));
    const size_t itemsPerProbe = size_t((o.height + rowsPerItem - 1) / rowsPerItem);
    const size_t items = positions.size() * itemsPerProbe;
    std::vector<uint64_t> seeds(positions.size());
    for (size_t k = 0; k < positions.size(); ++k)
        seeds[k] = probeSeed(o.seed, probeIds[k]);
    std::unique_ptr<std::atomic<size_t>[]> bandsDone(new std::atomic<size_t>[positions.size()]);
    for (size_t k = 0; k < positions.size(); ++k)
        bandsDone[k] = 0;
    std::atomic<uint64_t> rays{0}, samples{0}, nonFinite{0};
    // Step 1: the lights each probe sees.
    std::vector<std::vector<float>> seen(positions.size());
    parallelForDynamic(positions.size(), 1, o.threads, [&](size_t begin, size_t end) {
        Counters c;
        for (size_t k = begin; k < end; ++k)
            seen[k] = lightsSeen(positions[k], c);
        rays += c.rays;
    });
    // Step 2: the probes.
    Progress progress("render", positions.size(), o.progress);
    parallelForDynamic(items, 1, o.threads, [&](size_t begin, size_t end) {
        Counters c;
        for (size_t item = begin; item < end; ++item) {
            const size_t k = item / itemsPerProbe;
            const int row0 = int(item % itemsPerProbe) * rowsPerItem;
            AuxOut at;
            if (aux)
                at = {aux->albedo + k * probeSize, aux->normal + k * probeSize,
                      aux->emission + k * probeSize};
            renderRows(positions[k], seeds[k], o, row0, std::min(o.height, row0 + rowsPerItem),
                       out + k * probeSize, aux ? &at : nullptr, seen[k].data(), c);
            if (bandsDone[k].fetch_add(1) + 1 == itemsPerProbe) progress.advance(1);
        }
        rays += c.rays;
        samples += c.samples;
        nonFinite += c.nonFinite;
    });
    progress.finish();
    if (stats) {
        stats->rays += rays;
        stats->samples += samples;
        stats->nonFiniteSamples += nonFinite;
        stats->seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
}

PlanarImage ProbeRenderer::renderOne(glm::vec3 position, uint64_t probeId, const RenderOptions& o,
                                     RenderStats* stats) const {
    validate(o);
    PlanarImage img{o.width, o.height, std::vector<float>(size_t(3) * o.width * o.height)};
    render(std::span<const glm::vec3>(&position, 1), std::span<const uint64_t>(&probeId, 1), o,
           img.pixels.data(), stats);
    return img;
}

PlanarImage ProbeRenderer::renderWithAux(glm::vec3 position, uint64_t probeId, const RenderOptions& o,
                                         Aux& aux, RenderStats* stats) const {
    validate(o);
    const size_t n = size_t(3) * o.width * o.height;
    PlanarImage img{o.width, o.height, std::vector<float>(n)};
    aux.albedo = {o.width, o.height, std::vector<float>(n)};
    aux.normal = {o.width, o.height, std::vector<float>(n)};
    aux.emission = {o.width, o.height, std::vector<float>(n)};
    const AuxOut out{aux.albedo.pixels.data(), aux.normal.pixels.data(), aux.emission.pixels.data()};
    renderBatch(std::span<const glm::vec3>(&position, 1), std::span<const uint64_t>(&probeId, 1), o,
                img.pixels.data(), &out, stats);
    return img;
}

} // namespace pp
