// The axis rays and the median faces of host/evaluate/box_fit.hpp.
#include "evaluate/box_fit.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "core/parallel.hpp"
#include "render/embree_scene.hpp"

namespace pp {
namespace {

const glm::vec3 axisDir[6] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};

} // namespace

BoxFitter::BoxFitter(const std::vector<glm::vec3>& points, const EmbreeScene* embree, int threads,
                     float openReach)
    : embree_(embree) {
    openMin_ = glm::vec3(std::numeric_limits<float>::infinity());
    openMax_ = -openMin_;
    for (const auto& p : points)
        openMin_ = glm::min(openMin_, p), openMax_ = glm::max(openMax_, p);
    if (points.empty()) openMin_ = openMax_ = glm::vec3(0.0f);
    if (embree)
        openMin_ = glm::min(openMin_, embree->boundsMin()),
        openMax_ = glm::max(openMax_, embree->boundsMax());
    else
        openMin_ -= glm::vec3(openReach), openMax_ += glm::vec3(openReach);
    hits_.assign(6 * points.size(), 0.0f);
    // Packets of 16 neighbouring points along one axis: coherent rays.
    const size_t packets = (points.size() + 15) / 16;
    parallelFor(packets, threads, [&](size_t b, size_t e) {
        for (size_t pk = b; pk < e; ++pk) {
            const size_t first = pk * 16, n = std::min<size_t>(16, points.size() - first);
            for (int a = 0; a < 6; ++a) {
                float t[16];
                std::fill(t, t + 16, std::numeric_limits<float>::infinity());
                if (embree) {
                    Ray16Input in;
                    for (size_t k = 0; k < 16; ++k) {
                        const glm::vec3 o = points[first + std::min(k, n - 1)];
                        in.ox[k] = o.x, in.oy[k] = o.y, in.oz[k] = o.z;
                        in.dx[k] = axisDir[a].x, in.dy[k] = axisDir[a].y, in.dz[k] = axisDir[a].z;
                        in.tnear[k] = embree->epsilon();
                        in.tfar[k] = std::numeric_limits<float>::infinity();
                        in.valid[k] = k < n ? -1 : 0;
                    }
                    Hit out[16];
                    embree->intersect16(in, out, true, MaskSurfaces);
                    for (size_t k = 0; k < n; ++k)
                        if (out[k].valid()) t[k] = out[k].t;
                }
                const int axis = a / 2;
                const float open = a % 2 ? openMax_[axis] : openMin_[axis];
                for (size_t k = 0; k < n; ++k) {
                    const float o = points[first + k][axis];
                    hits_[6 * (first + k) + a] = std::isfinite(t[k]) ? o + axisDir[a][axis] * t[k] : open;
                }
            }
        }
    });
}

std::array<float, 6> BoxFitter::cast(const glm::vec3& o) const {
    std::array<float, 6> h{};
    for (int a = 0; a < 6; ++a) {
        const int axis = a / 2;
        float t = std::numeric_limits<float>::infinity();
        if (embree_) {
            const Hit hit = embree_->intersect(o, axisDir[a], embree_->epsilon(),
                                               std::numeric_limits<float>::infinity(), MaskSurfaces);
            if (hit.valid()) t = hit.t;
        }
        h[a] = std::isfinite(t) ? o[axis] + axisDir[a][axis] * t : (a % 2 ? openMax_[axis] : openMin_[axis]);
    }
    return h;
}

void BoxFitter::fix(const glm::vec3& probe, const ProjectionBox& box) {
    for (auto& [at, b] : fixed_)
        if (at == probe) {
            b = box;
            return;
        }
    fixed_.emplace_back(probe, box);
}

ProjectionBox BoxFitter::fit(const std::vector<uint32_t>& served, const glm::vec3& probe) const {
    for (const auto& [at, b] : fixed_)
        if (at == probe) return b;
    ProjectionBox box;
    if (served.empty()) {
        const auto h = cast(probe);
        for (int axis = 0; axis < 3; ++axis)
            box.min[axis] = h[2 * axis], box.max[axis] = h[2 * axis + 1];
        return box;
    }
    std::vector<float> v(served.size());
    for (int a = 0; a < 6; ++a) {
        for (size_t k = 0; k < served.size(); ++k)
            v[k] = hits_[6 * size_t(served[k]) + a];
        // The median (the upper one of an even count): a face most of the served points see.
        auto mid = v.begin() + v.size() / 2;
        std::nth_element(v.begin(), mid, v.end());
        (a % 2 ? box.max : box.min)[a / 2] = *mid;
    }
    return box;
}

} // namespace pp
