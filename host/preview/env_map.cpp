// Equirect maps, their mip chains and the GGX prefilter; see env_map.hpp.
#include "preview/env_map.hpp"

#include <algorithm>
#include <cmath>

#include "core/parallel.hpp"
#include "preview/ggx.hpp"

namespace pp {

namespace {
constexpr float Pi = 3.14159265358979323846f;

glm::vec3 directionOf(int i, int j, int W, int H) {
    const float th = Pi * (float(j) + 0.5f) / float(H), ph = 2.0f * Pi * (float(i) + 0.5f) / float(W);
    return {std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph)};
}

EnvLevel halve(const EnvLevel& a) {
    EnvLevel b;
    b.width = std::max(1, a.width / 2);
    b.height = std::max(1, a.height / 2);
    b.texel.resize(size_t(b.width) * b.height);
    for (int j = 0; j < b.height; ++j)
        for (int i = 0; i < b.width; ++i) {
            glm::vec3 sum(0.0f);
            int n = 0;
            for (int dj = 0; dj < 2; ++dj)
                for (int di = 0; di < 2; ++di) {
                    const int sj = std::min(a.height - 1, 2 * j + dj), si = std::min(a.width - 1, 2 * i + di);
                    sum += a.texel[size_t(sj) * a.width + si];
                    ++n;
                }
            b.texel[size_t(j) * b.width + i] = sum / float(n);
        }
    return b;
}
} // namespace

glm::vec3 EnvLevel::sample(const glm::vec3& d) const {
    // Map coordinates of d in texel units, centres at +0.5 (DESIGN.md §2).
    const float theta = std::acos(std::clamp(d.y, -1.0f, 1.0f));
    float phi = std::atan2(d.z, d.x);
    if (phi < 0.0f) phi += 2.0f * Pi;
    const float u = phi / (2.0f * Pi) * float(width) - 0.5f;
    const float v = std::clamp(theta / Pi * float(height) - 0.5f, 0.0f, float(height - 1));
    const float fu = std::floor(u), fv = std::floor(v);
    const float au = u - fu, av = v - fv;
    int i0 = int(fu) % width;
    if (i0 < 0) i0 += width;
    const int i1 = (i0 + 1) % width;
    const int j0 = int(fv), j1 = std::min(height - 1, j0 + 1);
    const glm::vec3* r0 = &texel[size_t(j0) * width];
    const glm::vec3* r1 = &texel[size_t(j1) * width];
    return (1.0f - av) * ((1.0f - au) * r0[i0] + au * r0[i1]) + av * ((1.0f - au) * r1[i0] + au * r1[i1]);
}

EnvMap::EnvMap(const PlanarImage& image) {
    EnvLevel top;
    top.width = image.width;
    top.height = image.height;
    const size_t plane = size_t(image.width) * image.height;
    top.texel.resize(plane);
    for (size_t k = 0; k < plane; ++k)
        top.texel[k] = {image.pixels[k], image.pixels[plane + k], image.pixels[2 * plane + k]};
    levels_.push_back(std::move(top));
    while (levels_.back().height > 1)
        levels_.push_back(halve(levels_.back()));
}

glm::vec3 EnvMap::sampleLevel(const glm::vec3& d, float lod) const {
    lod = std::clamp(lod, 0.0f, float(levels_.size() - 1));
    const int l0 = int(lod);
    const float a = lod - float(l0);
    if (a <= 0.0f || l0 + 1 >= int(levels_.size())) return levels_[l0].sample(d);
    return (1.0f - a) * levels_[l0].sample(d) + a * levels_[l0 + 1].sample(d);
}

float EnvMap::lodFor(float omega) const {
    const float texel = 2.0f * Pi * Pi / (float(width()) * float(height()));
    return std::max(0.0f, 0.5f * std::log2(std::max(omega, 1e-12f) / texel));
}

EnvLevel prefilterGgx(const EnvMap& map, float alpha, int width, int height, int samples, int threads) {
    EnvLevel out;
    out.width = width;
    out.height = height;
    out.texel.assign(size_t(width) * height, glm::vec3(0.0f));
    // The lobe's samples in the local frame of r (n = v = r): the same Hammersley set for every
    // texel, each with the mip level that its density calls for.
    struct Tap {
        glm::vec3 l;
        float weight, lod;
    };
    std::vector<Tap> taps;
    const glm::vec3 v(0, 0, 1);
    for (int k = 0; k < samples; ++k) {
        uint32_t bits = uint32_t(k);
        bits = (bits << 16u) | (bits >> 16u);
        bits = ((bits & 0x55555555u) << 1u) | ((bits & 0xAAAAAAAAu) >> 1u);
        bits = ((bits & 0x33333333u) << 2u) | ((bits & 0xCCCCCCCCu) >> 2u);
        bits = ((bits & 0x0F0F0F0Fu) << 4u) | ((bits & 0xF0F0F0F0u) >> 4u);
        bits = ((bits & 0x00FF00FFu) << 8u) | ((bits & 0xFF00FF00u) >> 8u);
        const float u1 = (float(k) + 0.5f) / float(samples), u2 = float(bits) * 0x1p-32f;
        const glm::vec3 m = sampleVisibleNormal(v, alpha, u1, u2);
        const glm::vec3 l = 2.0f * m.z * m - v;
        if (l.z <= 0.0f) continue;
        // pdf of l with n = v: D(m) / 4.
        const float a2 = alpha * alpha, c2 = m.z * m.z;
        const float den = c2 * (a2 - 1.0f) + 1.0f;
        const float D = a2 / (Pi * den * den);
        const float omega = 1.0f / (float(samples) * std::max(D * 0.25f, 1e-12f));
        taps.push_back({l, l.z, map.lodFor(omega) + 1.0f});
    }
    parallelFor(size_t(height), threads, [&](size_t j0, size_t j1) {
        for (size_t j = j0; j < j1; ++j)
            for (int i = 0; i < width; ++i) {
                const Frame f(directionOf(i, int(j), width, height));
                glm::vec3 sum(0.0f);
                float wsum = 0.0f;
                for (const Tap& t : taps) {
                    sum += t.weight * map.sampleLevel(f.toWorld(t.l), t.lod);
                    wsum += t.weight;
                }
                out.texel[j * width + i] = wsum > 0.0f ? sum / wsum : glm::vec3(0.0f);
            }
    });
    return out;
}

glm::ivec2 prefilterResolution(float alpha, int mapWidth, int mapHeight) {
    // About four texels across the lobe's half width (≈ 2α radians of reflected direction).
    const float texel = std::max(2.0f * alpha / 4.0f, 1e-3f);
    int w = 32;
    while (w < mapWidth && 2.0f * Pi / float(w) > texel && w < 256)
        w *= 2;
    w = std::min(w, mapWidth);
    return {w, std::max(1, std::min(mapHeight, w / 2))};
}

} // namespace pp
