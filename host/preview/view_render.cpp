// Camera views with a glossy coat; see view_render.hpp.
#include "preview/view_render.hpp"

#include <cmath>

#include "core/parallel.hpp"
#include "preview/ggx.hpp"
#include "render/embree_scene.hpp"

namespace pp {

namespace {

uint64_t mix(uint64_t z) {
    z += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

glm::vec2 uniform2(uint64_t key, uint64_t dim) {
    const uint64_t h = mix(key ^ mix(dim + 0x51ed2701ull));
    return {float(h >> 40) * 0x1p-24f, float((h >> 8) & 0xffffffu) * 0x1p-24f};
}

bool finite(const glm::vec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// What one camera sample adds: the diffuse radiance, and per roughness the truth's and every
// set's reflections under both lobe models.
struct PixelSums {
    glm::vec3 diffuse{0.0f};
    std::vector<glm::vec3> truth;               ///< per roughness
    std::vector<std::array<glm::vec3, 2>> read; ///< per set × roughness, per model
    int surface = 0;
    PixelSums(size_t roughness, size_t sets) : truth(roughness, glm::vec3(0.0f)), read(roughness * sets) {
        for (auto& r : read)
            r = {glm::vec3(0.0f), glm::vec3(0.0f)};
    }
    void add(const PixelSums& o) {
        diffuse += o.diffuse;
        surface += o.surface;
        for (size_t k = 0; k < truth.size(); ++k)
            truth[k] += o.truth[k];
        for (size_t k = 0; k < read.size(); ++k)
            read[k] = {read[k][0] + o.read[k][0], read[k][1] + o.read[k][1]};
    }
};

// One camera sample of pixel (i, j).
void cameraSample(const ProbeRenderer& renderer, const EmbreeScene& embree, const Pinhole& pin,
                  const std::vector<const EngineLookup*>& sets, const ViewSettings& s, int i, int j,
                  uint64_t key, PixelSums& sum) {
    const size_t R = s.roughness.size();
    const glm::vec2 jitter = uniform2(key, 0);
    const glm::vec3 dir = pin.ray(float(i) + jitter.x, float(j) + jitter.y);
    const float spread = pin.pixelAngle / std::sqrt(float(s.spp));
    const glm::vec3 L = renderer.radiance(pin.origin, dir, mix(key ^ 0x99), spread, s.trace);
    if (!finite(L)) return;
    sum.diffuse += L;
    const Hit hit = embree.intersect(pin.origin, dir);
    if (!hit.valid() || hit.quadLight) {
        // No coated surface: every image shows the same radiance.
        for (size_t r = 0; r < R; ++r)
            sum.truth[r] += L;
        for (auto& m : sum.read)
            m = {m[0] + L, m[1] + L};
        return;
    }
    ++sum.surface;
    const SurfacePoint sp = embree.surfacePoint(hit);
    const glm::vec3 ng = embree.normal(hit.prim);
    const glm::vec3 n = glm::dot(dir, ng) < 0.0f ? ng : -ng;
    const glm::vec3 v = -dir, mirror = glm::reflect(dir, n);
    Serving serving[MaxSets][MaxServing];
    int count[MaxSets];
    for (size_t k = 0; k < sets.size(); ++k)
        count[k] = sets[k]->serve(sp.p, serving[k]);
    for (size_t r = 0; r < R; ++r) {
        const glm::vec2 u = uniform2(key, 1 + r);
        const CoatSample c = sampleCoat(v, n, alphaOf(s.roughness[r]), u.x, u.y);
        if (c.weight <= 0.0f) continue;
        const glm::vec3 Lt = renderer.radiance(offsetRayOrigin(sp, n, c.l), c.l, mix(key ^ (0x100 + r)),
                                               s.roughness[r], s.trace);
        if (finite(Lt)) sum.truth[r] += c.weight * Lt;
        for (size_t k = 0; k < sets.size(); ++k) {
            glm::vec3 box(0.0f), fixed(0.0f);
            for (int q = 0; q < count[k]; ++q) {
                box += serving[k][q].weight * sets[k]->readBox(serving[k][q], sp.p, c.l);
                fixed += serving[k][q].weight * sets[k]->readFixed(serving[k][q], r, sp.p, mirror);
            }
            sum.read[k * R + r][0] += c.weight * box;
            sum.read[k * R + r][1] += c.weight * fixed;
        }
    }
}

} // namespace

ViewImages renderView(const ProbeRenderer& renderer, const EmbreeScene& embree, const Camera& camera,
                      const std::vector<const EngineLookup*>& sets, const ViewSettings& s) {
    if (sets.size() > MaxSets) throw std::invalid_argument("renderView: more than MaxSets probe sets");
    const int W = s.width, H = s.height;
    const size_t R = s.roughness.size(), plane = size_t(W) * H;
    ViewImages out;
    out.width = W;
    out.height = H;
    out.diffuse.assign(3 * plane, 0.0f);
    out.truth.assign(R, std::vector<float>(3 * plane, 0.0f));
    out.probes.resize(sets.size());
    for (auto& set : out.probes) {
        set.resize(R);
        for (auto& m : set)
            m = {std::vector<float>(3 * plane, 0.0f), std::vector<float>(3 * plane, 0.0f)};
    }
    out.surface.assign(plane, 0.0f);
    if (s.spp >= 2) {
        out.truthEven.assign(R, std::vector<float>(3 * plane, 0.0f));
        out.truthOdd.assign(R, std::vector<float>(3 * plane, 0.0f));
    }
    const Pinhole pin(camera, W, H, s.fovDeg);
    const float inv = 1.0f / float(s.spp);
    auto storeScaled = [&](std::vector<float>& img, size_t px, const glm::vec3& v, float scale) {
        img[px] = v.x * scale;
        img[plane + px] = v.y * scale;
        img[2 * plane + px] = v.z * scale;
    };
    auto store = [&](std::vector<float>& img, size_t px, const glm::vec3& v) {
        storeScaled(img, px, v, inv);
    };
    parallelForDynamic(size_t(H), 1, s.threads, [&](size_t j0, size_t j1) {
        for (size_t j = j0; j < j1; ++j)
            for (int i = 0; i < W; ++i) {
                // Even and odd samples apart: the truth's two halves measure its noise.
                PixelSums half[2] = {PixelSums(R, sets.size()), PixelSums(R, sets.size())};
                const size_t px = j * W + size_t(i);
                for (int k = 0; k < s.spp; ++k)
                    cameraSample(renderer, embree, pin, sets, s, i, int(j), mix(s.seed ^ mix((px << 20) ^ k)),
                                 half[k % 2]);
                PixelSums sum = half[0];
                sum.add(half[1]);
                if (s.spp >= 2)
                    for (size_t r = 0; r < R; ++r) {
                        storeScaled(out.truthEven[r], px, half[0].truth[r], 1.0f / float((s.spp + 1) / 2));
                        storeScaled(out.truthOdd[r], px, half[1].truth[r], 1.0f / float(s.spp / 2));
                    }
                store(out.diffuse, px, sum.diffuse);
                out.surface[px] = float(sum.surface) * inv;
                for (size_t r = 0; r < R; ++r) {
                    store(out.truth[r], px, sum.truth[r]);
                    for (size_t k = 0; k < sets.size(); ++k)
                        for (int m = 0; m < 2; ++m)
                            store(out.probes[k][r][m], px, sum.read[k * R + r][m]);
                }
            }
    });
    return out;
}

std::vector<float> composite(const std::vector<float>& diffuse, const std::vector<float>& reflection,
                             float coat) {
    std::vector<float> out(diffuse.size());
    for (size_t k = 0; k < out.size(); ++k)
        out[k] = (1.0f - coat) * diffuse[k] + coat * reflection[k];
    return out;
}

} // namespace pp
