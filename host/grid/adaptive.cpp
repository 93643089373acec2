// Coarse to fine (adaptive.hpp). Cells are processed a level at a time, so
// that each level renders its new corners in one call and compares them in one
// batch of distances.
#include "grid/adaptive.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/parallel.hpp"

namespace pp {

const char* refineReasonName(RefineReason r) {
    switch (r) {
    case RefineReason::Particle:
        return "particle";
    case RefineReason::Geometry:
        return "geometry";
    case RefineReason::Turn:
        return "turn";
    case RefineReason::Mismatch:
        return "mismatch";
    }
    return "?";
}

int coarseLevels(float fineSpacing, float coarseSpacing) {
    if (!(fineSpacing > 0) || !(coarseSpacing > fineSpacing)) return 0;
    return std::max(0, int(std::lround(std::log2(double(coarseSpacing) / fineSpacing))));
}

std::array<float, 8> trilinearWeights(const AdaptiveCell& c, glm::ivec3 p) {
    float t[3];
    for (int a = 0; a < 3; ++a)
        t[a] = c.hi[a] > c.lo[a] ? float(p[a] - c.lo[a]) / float(c.hi[a] - c.lo[a]) : 0.0f;
    std::array<float, 8> w{};
    for (int k = 0; k < 8; ++k)
        w[k] = (k & 1 ? t[0] : 1 - t[0]) * (k & 2 ? t[1] : 1 - t[1]) * (k & 4 ? t[2] : 1 - t[2]);
    return w;
}

uint32_t AdaptiveGrid::representative(const Grid& grid, uint32_t g) const {
    if (slotOf[g] >= 0 || leafOf[g] < 0) return g;
    const AdaptiveCell& c = leaves[leafOf[g]];
    const auto w = trilinearWeights(c, grid.coords(g));
    uint32_t best = g;
    float bestW = -1;
    for (int k = 0; k < 8; ++k) {
        const glm::ivec3 q = cellCorner(c, k);
        const uint32_t h = uint32_t(grid.index(q.x, q.y, q.z));
        if (slotOf[h] < 0) continue;
        if (w[k] > bestW || (w[k] == bestW && h < best)) best = h, bestW = w[k];
    }
    return best;
}

namespace {

bool hasInterior(const AdaptiveCell& c) {
    return glm::any(glm::greaterThanEqual(c.hi - c.lo, glm::ivec3(2)));
}

// The unit light vector of a slot, 0 where its light is isotropic (the test of DESIGN.md §5).
glm::dvec3 unitLight(const float* f) {
    const glm::dvec3 v(f[0], f[1], f[2]);
    const double len = glm::length(v);
    return len > 1e-6 * double(f[3]) && len > 0 ? v / len : glm::dvec3(0.0);
}

// The twelve edges of a cell, as pairs of corners (bits as trilinearWeights).
constexpr int Edges[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3},
                              {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};

struct Refiner {
    const Grid& grid;
    const AdaptiveSettings& settings;
    const AdaptiveHooks& hooks;
    AdaptiveGrid& out;
    std::vector<uint8_t> target; ///< per grid point: a particle ended here (particle rounds)

    uint32_t at(glm::ivec3 q) const { return uint32_t(grid.index(q.x, q.y, q.z)); }

    // Gives points not rendered yet (marked pending) the next slots, in grid order, and renders them.
    void renderFresh(std::vector<uint32_t> fresh) {
        if (fresh.empty()) return;
        std::sort(fresh.begin(), fresh.end());
        for (uint32_t g : fresh) {
            out.slotOf[g] = int32_t(out.rendered.size());
            out.rendered.push_back(g);
        }
        hooks.render(fresh);
    }

    // Renders the valid corners of the cells that have no slot yet, in grid order.
    void renderCorners(const std::vector<AdaptiveCell>& cells) {
        std::vector<uint32_t> fresh;
        for (const AdaptiveCell& c : cells)
            for (int k = 0; k < 8; ++k) {
                const uint32_t g = at(cellCorner(c, k));
                if (grid.valid(g) && out.slotOf[g] == -1) {
                    out.slotOf[g] = -2; // pending: asked for once
                    fresh.push_back(g);
                }
            }
        renderFresh(std::move(fresh));
    }

    // Geometry and particles first: they need no features. A cell is interpolated from its
    // valid corners (renormalised, as tracing does, DESIGN.md §5), so what matters is whether
    // they see each other and every valid point between them: a wall thinner than the spacing
    // makes no invalid point, and furniture inside a cell blocks some of its points. A cell
    // with valid points and no valid corner cannot be interpolated at all.
    int scanReason(const AdaptiveCell& c) const {
        std::vector<glm::ivec3> corners;
        for (int k = 0; k < 8; ++k) {
            const glm::ivec3 q = cellCorner(c, k);
            if (grid.valid(at(q)) && std::find(corners.begin(), corners.end(), q) == corners.end())
                corners.push_back(q);
        }
        std::vector<glm::ivec3> inner;
        bool particle = false;
        for (int z = c.lo.z; z <= c.hi.z; ++z)
            for (int y = c.lo.y; y <= c.hi.y; ++y)
                for (int x = c.lo.x; x <= c.hi.x; ++x) {
                    const size_t g = grid.index(x, y, z);
                    particle = particle || (!target.empty() && target[g]);
                    if (grid.valid(g) &&
                        std::find(corners.begin(), corners.end(), glm::ivec3(x, y, z)) == corners.end())
                        inner.push_back({x, y, z});
                }
        if (particle) return int(RefineReason::Particle);
        if (inner.empty()) return -1;
        if (corners.empty()) return int(RefineReason::Geometry);
        if (!hooks.blocked) return -1;
        auto blocked = [&](glm::ivec3 a, glm::ivec3 b) {
            return hooks.blocked(grid.position(at(a)), grid.position(at(b)));
        };
        for (size_t i = 0; i < corners.size(); ++i)
            for (size_t j = i + 1; j < corners.size(); ++j)
                if (blocked(corners[i], corners[j])) return int(RefineReason::Geometry);
        for (const glm::ivec3& p : inner)
            for (const glm::ivec3& q : corners)
                if (blocked(p, q)) return int(RefineReason::Geometry);
        return -1;
    }

    // The distinct rendered corners of a cell (a flat cell repeats some).
    std::vector<uint32_t> cornerSlots(const AdaptiveCell& c) const {
        std::vector<uint32_t> s;
        for (int k = 0; k < 8; ++k) {
            const int32_t slot = out.slotOf[at(cellCorner(c, k))];
            if (slot >= 0 && std::find(s.begin(), s.end(), uint32_t(slot)) == s.end())
                s.push_back(uint32_t(slot));
        }
        return s;
    }

    // Which cells refine: true per cell, and the reason counted.
    std::vector<bool> decide(const std::vector<AdaptiveCell>& cells) {
        const double cosTurn = std::cos(glm::radians(double(settings.turnDegrees)));
        std::vector<int> reason(cells.size(), -1);
        std::vector<std::array<uint32_t, 2>> pairs;
        std::vector<size_t> pairCell;
        std::vector<uint8_t> open(cells.size(), 0);
        for (size_t i = 0; i < cells.size(); ++i)
            open[i] = cells[i].level > 0 && hasInterior(cells[i]);
        // The rays are most of the work: cells in parallel (the hooks are thread-safe).
        parallelFor(cells.size(), 0, [&](size_t b, size_t e) {
            for (size_t i = b; i < e; ++i)
                if (open[i]) reason[i] = scanReason(cells[i]);
        });
        for (size_t i = 0; i < cells.size(); ++i) {
            const AdaptiveCell& c = cells[i];
            if (!open[i] || reason[i] >= 0) continue;
            // The turn along each edge: what trilinear interpolation spans between two corners.
            for (const auto& e : Edges) {
                const int32_t sa = out.slotOf[at(cellCorner(c, e[0]))],
                              sb = out.slotOf[at(cellCorner(c, e[1]))];
                if (sa < 0 || sb < 0 || sa == sb) continue;
                const glm::dvec3 ga = unitLight(hooks.light(uint32_t(sa))),
                                 gb = unitLight(hooks.light(uint32_t(sb)));
                const bool za = ga == glm::dvec3(0.0), zb = gb == glm::dvec3(0.0);
                if (za != zb || (!za && glm::dot(ga, gb) < cosTurn)) {
                    reason[i] = int(RefineReason::Turn);
                    break;
                }
            }
            const std::vector<uint32_t> s = cornerSlots(c);
            if (reason[i] >= 0 || !hooks.distance) continue;
            for (size_t a = 0; a < s.size(); ++a)
                for (size_t b = a + 1; b < s.size(); ++b) {
                    pairs.push_back({std::min(s[a], s[b]), std::max(s[a], s[b])});
                    pairCell.push_back(i);
                }
        }
        if (!pairs.empty()) {
            const std::vector<float> D = hooks.distance(pairs);
            for (size_t k = 0; k < pairs.size(); ++k)
                if (D[k] > 1.0f && reason[pairCell[k]] < 0) reason[pairCell[k]] = int(RefineReason::Mismatch);
        }
        std::vector<bool> refine(cells.size());
        for (size_t i = 0; i < cells.size(); ++i)
            if (reason[i] >= 0) {
                refine[i] = true;
                ++out.refined[reason[i]];
            }
        return refine;
    }

    static void children(const AdaptiveCell& c, std::vector<AdaptiveCell>& into) {
        const int half = 1 << (c.level - 1);
        int n[3];
        for (int a = 0; a < 3; ++a)
            n[a] = c.hi[a] - c.lo[a] > half ? 2 : 1;
        for (int bz = 0; bz < n[2]; ++bz)
            for (int by = 0; by < n[1]; ++by)
                for (int bx = 0; bx < n[0]; ++bx) {
                    AdaptiveCell k;
                    k.level = c.level - 1;
                    const glm::ivec3 b(bx, by, bz);
                    for (int a = 0; a < 3; ++a) {
                        k.lo[a] = c.lo[a] + b[a] * half;
                        k.hi[a] = b[a] ? c.hi[a] : std::min(c.lo[a] + half, c.hi[a]);
                    }
                    into.push_back(k);
                }
    }

    // Splits cells level by level until nothing refines; what stays coarse becomes a leaf.
    void split(std::vector<AdaptiveCell> cells) {
        while (!cells.empty()) {
            std::vector<AdaptiveCell> next;
            for (const AdaptiveCell& c : cells)
                children(c, next);
            renderCorners(next);
            const std::vector<bool> refine = decide(next);
            cells.clear();
            for (size_t i = 0; i < next.size(); ++i) {
                if (refine[i])
                    cells.push_back(next[i]);
                else if (next[i].level > 0 && hasInterior(next[i]))
                    out.leaves.push_back(next[i]);
            }
        }
    }

    // The light of every grid point and the volume weights, from the leaves as they are.
    void interpolate() {
        const size_t n = grid.size();
        out.light.assign(4 * n, 0.0f);
        out.leafOf.assign(n, -1);
        out.weight.assign(out.rendered.size(), 1.0f);
        out.interpolated = 0;
        for (size_t s = 0; s < out.rendered.size(); ++s)
            std::copy_n(hooks.light(uint32_t(s)), 4, &out.light[4 * size_t(out.rendered[s])]);
        for (size_t l = 0; l < out.leaves.size(); ++l) {
            const AdaptiveCell& c = out.leaves[l];
            int32_t slot[8];
            for (int k = 0; k < 8; ++k)
                slot[k] = out.slotOf[at(cellCorner(c, k))];
            for (int z = c.lo.z; z <= c.hi.z; ++z)
                for (int y = c.lo.y; y <= c.hi.y; ++y)
                    for (int x = c.lo.x; x <= c.hi.x; ++x) {
                        const size_t g = grid.index(x, y, z);
                        if (!grid.valid(g) || out.slotOf[g] >= 0 || out.leafOf[g] >= 0) continue;
                        // Over the rendered corners only, renormalised (a leaf has all eight).
                        auto w = trilinearWeights(c, {x, y, z});
                        float sum = 0;
                        for (int k = 0; k < 8; ++k)
                            sum += slot[k] >= 0 ? w[k] : 0.0f;
                        if (sum <= 0) continue;
                        out.leafOf[g] = int32_t(l);
                        ++out.interpolated;
                        for (int k = 0; k < 8; ++k) {
                            if (slot[k] < 0 || w[k] == 0) continue;
                            const float wk = w[k] / sum;
                            const float* f = hooks.light(uint32_t(slot[k]));
                            for (int i = 0; i < 4; ++i)
                                out.light[4 * g + i] += wk * f[i];
                            out.weight[slot[k]] += wk;
                        }
                    }
        }
    }

    // Each leaf without a rendered site among its corners or inside renders its valid site nearest
    // its middle (ties: the lowest grid index), where it holds one.
    void renderLeafSites() {
        if (!hooks.site) return;
        std::vector<uint32_t> fresh;
        for (const AdaptiveCell& c : out.leaves) {
            const glm::vec3 mid = 0.5f * glm::vec3(c.lo + c.hi);
            bool has = false;
            int64_t best = -1;
            float bestD = std::numeric_limits<float>::infinity();
            for (int z = c.lo.z; z <= c.hi.z && !has; ++z)
                for (int y = c.lo.y; y <= c.hi.y && !has; ++y)
                    for (int x = c.lo.x; x <= c.hi.x && !has; ++x) {
                        const uint32_t g = at({x, y, z});
                        if (!grid.valid(g) || !hooks.site(g)) continue;
                        if (out.slotOf[g] != -1) has = true;
                        const float d = glm::length(glm::vec3(x, y, z) - mid);
                        if (d < bestD) bestD = d, best = g;
                    }
            if (!has && best >= 0) {
                out.slotOf[best] = -2;
                fresh.push_back(uint32_t(best));
            }
        }
        out.leafSites += fresh.size();
        renderFresh(std::move(fresh));
    }

    // The points the caller requires that are not rendered yet, in grid order.
    void renderRequired() {
        std::vector<uint32_t> fresh;
        for (uint32_t g : hooks.required)
            if (grid.valid(g) && out.slotOf[g] == -1) {
                out.slotOf[g] = -2;
                fresh.push_back(g);
            }
        renderFresh(std::move(fresh));
    }

    // Leaves in which a particle ended are split towards that point; false when none.
    bool refineParticleEnds(const std::vector<uint32_t>& ends) {
        target.assign(grid.size(), 0);
        std::vector<uint8_t> hit(out.leaves.size(), 0);
        bool any = false;
        for (uint32_t e : ends)
            if (out.slotOf[e] < 0 && out.leafOf[e] >= 0) {
                target[e] = 1;
                hit[out.leafOf[e]] = 1;
                any = true;
            }
        if (!any) return false;
        std::vector<AdaptiveCell> cells, kept;
        for (size_t l = 0; l < out.leaves.size(); ++l)
            (hit[l] ? cells : kept).push_back(out.leaves[l]);
        out.refined[int(RefineReason::Particle)] += cells.size();
        out.leaves = std::move(kept);
        split(std::move(cells));
        target.clear();
        return true;
    }
};

} // namespace

AdaptiveGrid refineAdaptive(const Grid& grid, const AdaptiveSettings& settings, const AdaptiveHooks& hooks) {
    AdaptiveGrid out;
    out.slotOf.assign(grid.size(), -1);
    out.levels = coarseLevels(grid.spacing, settings.coarseSpacing);
    Refiner r{grid, settings, hooks, out, {}};

    // Step 1: the coarse cells, clipped at the far faces; a flat axis (one point) stays flat.
    const int s = 1 << out.levels;
    std::vector<AdaptiveCell> coarse;
    glm::ivec3 count;
    for (int a = 0; a < 3; ++a)
        count[a] = std::max(1, (grid.dims[a] - 1 + s - 1) / s);
    for (int z = 0; z < count.z; ++z)
        for (int y = 0; y < count.y; ++y)
            for (int x = 0; x < count.x; ++x) {
                AdaptiveCell c;
                c.level = out.levels;
                c.lo = glm::ivec3(x, y, z) * s;
                c.hi = glm::min(c.lo + s, grid.dims - 1);
                coarse.push_back(c);
            }
    r.renderCorners(coarse);
    r.renderRequired();

    // Step 2: refine top-down by geometry, turn and mismatch.
    const std::vector<bool> refine = r.decide(coarse);
    std::vector<AdaptiveCell> cells;
    for (size_t i = 0; i < coarse.size(); ++i) {
        if (refine[i])
            cells.push_back(coarse[i]);
        else if (coarse[i].level > 0 && hasInterior(coarse[i]))
            out.leaves.push_back(coarse[i]);
    }
    r.split(std::move(cells));
    r.renderLeafSites();
    r.interpolate();

    // Step 3: particles that end in a coarse cell refine it, and the field is traced again.
    for (int round = 0; hooks.trace && round < settings.particleRounds; ++round) {
        if (!r.refineParticleEnds(hooks.trace(out.light))) break;
        ++out.particleRounds;
        r.renderLeafSites();
        r.interpolate();
    }
    return out;
}

AdaptiveGrid fullGrid(const Grid& grid, const AdaptiveHooks& hooks) {
    AdaptiveGrid out;
    out.slotOf.assign(grid.size(), -1);
    out.leafOf.assign(grid.size(), -1);
    for (size_t g = 0; g < grid.size(); ++g)
        if (grid.valid(g)) {
            out.slotOf[g] = int32_t(out.rendered.size());
            out.rendered.push_back(uint32_t(g));
        }
    if (!out.rendered.empty()) hooks.render(out.rendered);
    out.weight.assign(out.rendered.size(), 1.0f);
    out.light.assign(4 * grid.size(), 0.0f);
    for (size_t s = 0; s < out.rendered.size(); ++s)
        std::copy_n(hooks.light(uint32_t(s)), 4, &out.light[4 * size_t(out.rendered[s])]);
    return out;
}

} // namespace pp
