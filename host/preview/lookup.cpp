// The engine lookup of the preview; see lookup.hpp.
#include "preview/lookup.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "render/embree_scene.hpp"

namespace pp {

const char* lobeModelName(LobeModel m) {
    return m == LobeModel::Box ? "box" : "box-fixed";
}

glm::vec3 boxCorrected(const glm::vec3& probe, const ProjectionBox& box, const glm::vec3& x,
                       const glm::vec3& w) {
    float t = box.contains(x) ? std::numeric_limits<float>::infinity() : 0.0f;
    for (int a = 0; a < 3 && t > 0.0f; ++a) {
        if (w[a] > 0.0f)
            t = std::min(t, (box.max[a] - x[a]) / w[a]);
        else if (w[a] < 0.0f)
            t = std::min(t, (box.min[a] - x[a]) / w[a]);
    }
    if (!std::isfinite(t)) t = 0.0f;
    const glm::vec3 d = x + std::max(t, 0.0f) * w - probe;
    const float len = glm::length(d);
    return len > 1e-6f ? d / len : w;
}

std::optional<glm::vec3> intoBox(const ProjectionBox& box, const glm::vec3& x) {
    const glm::vec3 c = glm::clamp(x, box.min, box.max);
    if (glm::any(glm::greaterThan(glm::abs(c - x), glm::vec3(BoxSlack)))) return std::nullopt;
    return c;
}

float godotBlendWeight(const ProjectionBox& box, float blendDistance, const glm::vec3& x) {
    if (!box.contains(x)) return 0.0f;
    if (blendDistance <= 0.0f) return 1.0f;
    const glm::vec3 half = 0.5f * (box.max - box.min), local = glm::abs(x - 0.5f * (box.max + box.min));
    float w = 1.0f;
    for (int a = 0; a < 3; ++a) {
        const float bd = std::min(blendDistance, half[a]);
        if (bd > 0.0f) w *= std::clamp((half[a] - local[a]) / bd, 0.0f, 1.0f);
    }
    return w * w;
}

EngineLookup::EngineLookup(std::vector<EngineProbe> probes, const EmbreeScene* embree)
    : probes_(std::move(probes)), embree_(embree) {
    bySize_.resize(probes_.size());
    std::iota(bySize_.begin(), bySize_.end(), 0u);
    std::stable_sort(bySize_.begin(), bySize_.end(), [&](uint32_t a, uint32_t b) {
        return probes_[a].box.volume() < probes_[b].box.volume();
    });
}

int EngineLookup::serve(const glm::vec3& x, Serving out[MaxServing]) const {
    // Step 1: the boxes that hold x, smallest first, each taking its blend weight of what is left.
    int n = 0;
    float total = 0.0f;
    for (uint32_t p : bySize_) {
        if (n == MaxServing || total >= 1.0f) break;
        const std::optional<glm::vec3> inside = intoBox(probes_[p].box, x);
        if (!inside) continue;
        const float w = godotBlendWeight(probes_[p].box, probes_[p].blendDistance, *inside);
        const float share = std::min(std::max(w, n == 0 ? 1e-6f : 0.0f), 1.0f - total);
        if (share <= 0.0f) continue;
        out[n++] = {p, share, true};
        total += share;
    }
    if (n > 0) {
        for (int k = 0; k < n; ++k)
            out[k].weight /= total;
        return n;
    }
    // Step 2: in no box: the nearest probe in line of sight, else the nearest, read plainly.
    std::vector<uint32_t> order(probes_.size());
    std::iota(order.begin(), order.end(), 0u);
    std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
        const float da = glm::length(probes_[a].position - x), db = glm::length(probes_[b].position - x);
        return da < db || (da == db && a < b);
    });
    uint32_t pick = order.front();
    for (uint32_t p : order)
        if (!embree_ || embree_->sees(x, probes_[p].position)) {
            pick = p;
            break;
        }
    out[0] = {pick, 1.0f, false};
    return 1;
}

glm::vec3 EngineLookup::readBox(const Serving& s, const glm::vec3& x, const glm::vec3& w) const {
    const EngineProbe& p = probes_[s.probe];
    return p.map.sample(s.boxed ? boxCorrected(p.position, p.box, intoBox(p.box, x).value_or(x), w) : w);
}

glm::vec3 EngineLookup::readFixed(const Serving& s, size_t roughness, const glm::vec3& x,
                                  const glm::vec3& r) const {
    const EngineProbe& p = probes_[s.probe];
    return p.prefiltered[roughness].sample(
        s.boxed ? boxCorrected(p.position, p.box, intoBox(p.box, x).value_or(x), r) : r);
}

} // namespace pp
