// See render_memo.hpp.
#include "render/render_memo.hpp"

#include <algorithm>
#include <bit>

#include "render/path_tracer.hpp"

namespace pp {

RenderMemo::Key RenderMemo::keyOf(glm::vec3 p, uint64_t id, const RenderOptions& o) {
    return {std::bit_cast<uint32_t>(p.x),
            std::bit_cast<uint32_t>(p.y),
            std::bit_cast<uint32_t>(p.z),
            id,
            o.width,
            o.height,
            o.spp,
            o.bounces,
            o.seed,
            o.bsdfOnly,
            o.sunsApart,
            o.stratifyPixels,
            o.stratifyPaths,
            o.emissionSpp};
}

void RenderMemo::render(std::span<const glm::vec3> positions, std::span<const uint64_t> probeIds,
                        const RenderOptions& o, float* out, const RenderFn& renderMissing) {
    const size_t probeSize = size_t(3) * o.width * o.height;
    std::vector<glm::vec3> missPos;
    std::vector<uint64_t> missIds;
    std::vector<size_t> missAt;
    {
        const std::lock_guard lock(mutex_);
        for (size_t k = 0; k < positions.size(); ++k) {
            auto it = probes_.find(keyOf(positions[k], probeIds[k], o));
            if (it != probes_.end()) {
                std::copy(it->second.begin(), it->second.end(), out + k * probeSize);
            } else {
                missPos.push_back(positions[k]);
                missIds.push_back(probeIds[k]);
                missAt.push_back(k);
            }
        }
    }
    if (missAt.empty()) return;
    std::vector<float> fresh(missAt.size() * probeSize);
    renderMissing(missPos, missIds, fresh.data());
    const std::lock_guard lock(mutex_);
    for (size_t m = 0; m < missAt.size(); ++m) {
        const float* px = fresh.data() + m * probeSize;
        std::copy(px, px + probeSize, out + missAt[m] * probeSize);
        probes_.try_emplace(keyOf(missPos[m], missIds[m], o), px, px + probeSize);
    }
}

size_t RenderMemo::size() const {
    const std::lock_guard lock(mutex_);
    return probes_.size();
}

} // namespace pp
