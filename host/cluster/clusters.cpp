// Candidates, initial clusters, split and merge (docs/design.md#tracing,
// docs/design.md#clusters-representatives-control).
#include "cluster/clusters.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <unordered_map>

namespace pp {

namespace {

// The grid index of the point with a probe nearest grid point g (ties: the lowest valid index).
uint32_t nearestProbed(const ClusterGrid& grid, uint32_t g) {
    const glm::ivec3 cg = grid.coords(g);
    uint32_t best = grid.gridIndex.front();
    long bestD = std::numeric_limits<long>::max();
    for (uint32_t h : grid.gridIndex) {
        const glm::ivec3 d = grid.coords(h) - cg;
        const long d2 = long(d.x) * d.x + long(d.y) * d.y + long(d.z) * d.z;
        if (d2 < bestD) bestD = d2, best = h;
    }
    return best;
}

} // namespace

Candidates findCandidates(const ClusterGrid& grid, const std::vector<uint32_t>& endCellGrid,
                          int minParticles) {
    const size_t n = grid.gridIndex.size();
    std::unordered_map<uint32_t, uint32_t> count; // end cell grid index -> particles
    for (uint32_t e : endCellGrid)
        ++count[e];
    // Only a point with a probe can be a candidate: on the adaptive grid a particle may end at a
    // valid point that was interpolated, not rendered (a trap window's centre); its particles join
    // the nearest candidate.
    auto probed = [&](uint32_t g) { return g < grid.validIndex.size() && grid.validIndex[g] >= 0; };
    std::vector<uint32_t> cells;
    for (auto& [g, c] : count)
        if (int(c) >= minParticles && probed(g)) cells.push_back(g);
    if (cells.empty() && !count.empty()) {
        uint32_t best = 0, bestCount = 0;
        for (auto& [g, c] : count)
            if (c > bestCount || (c == bestCount && g < best)) best = g, bestCount = c;
        if (!probed(best)) best = nearestProbed(grid, best);
        cells.push_back(best);
    }
    std::sort(cells.begin(), cells.end());
    Candidates out;
    std::unordered_map<uint32_t, uint32_t> candOf;
    for (uint32_t g : cells) {
        candOf[g] = uint32_t(out.point.size());
        out.point.push_back(uint32_t(grid.validIndex[g]));
        out.particles.push_back(count[g]);
    }
    // Particles whose end cell is no candidate join the nearest candidate (ties: lowest grid index).
    std::unordered_map<uint32_t, uint32_t> nearestOf;
    out.basin.resize(n);
    for (size_t p = 0; p < n; ++p) {
        const uint32_t e = endCellGrid[p];
        auto it = candOf.find(e);
        if (it != candOf.end()) {
            out.basin[p] = it->second;
            continue;
        }
        auto [nit, fresh] = nearestOf.try_emplace(e, 0);
        if (fresh) {
            const glm::ivec3 ce = grid.coords(e);
            long best = std::numeric_limits<long>::max();
            for (uint32_t c = 0; c < cells.size(); ++c) {
                const glm::ivec3 d = grid.coords(cells[c]) - ce;
                const long d2 = long(d.x) * d.x + long(d.y) * d.y + long(d.z) * d.z;
                if (d2 < best) best = d2, nit->second = c; // cells ascend: first minimum has the lowest index
            }
        }
        out.basin[p] = nit->second;
    }
    return out;
}

std::vector<uint32_t> connectedComponents(const ClusterGrid& grid, const Candidates& c, int& count,
                                          const Visibility& visible) {
    const size_t m = c.point.size();
    std::vector<uint32_t> parent(m);
    std::iota(parent.begin(), parent.end(), 0u);
    auto find = [&](uint32_t x) {
        while (parent[x] != x)
            x = parent[x] = parent[parent[x]];
        return x;
    };
    std::unordered_map<uint32_t, uint32_t> candAt;
    for (uint32_t k = 0; k < m; ++k)
        candAt[grid.gridIndex[c.point[k]]] = k;
    for (uint32_t k = 0; k < m; ++k) {
        const glm::ivec3 p = grid.coords(grid.gridIndex[c.point[k]]);
        for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    const glm::ivec3 q = p + glm::ivec3(dx, dy, dz);
                    if (q.x < 0 || q.y < 0 || q.z < 0 || q.x >= grid.dims.x || q.y >= grid.dims.y ||
                        q.z >= grid.dims.z)
                        continue;
                    auto it = candAt.find(uint32_t((q.z * grid.dims.y + q.y) * grid.dims.x + q.x));
                    if (it == candAt.end() || it->second <= k) continue; // each pair once
                    if (visible && !visible(c.point[k], c.point[it->second])) continue;
                    const uint32_t a = find(k), b = find(it->second);
                    if (a != b) parent[std::max(a, b)] = std::min(a, b); // the root is the lowest grid index
                }
    }
    // Number components by their lowest candidate (= lowest grid index: candidates ascend).
    std::vector<uint32_t> label(m, UINT32_MAX), out(m);
    count = 0;
    for (uint32_t k = 0; k < m; ++k) {
        const uint32_t r = find(k);
        if (label[r] == UINT32_MAX) label[r] = uint32_t(count++);
        out[k] = label[r];
    }
    return out;
}

std::vector<uint32_t> completeLinkage(const std::vector<float>& dist, const std::vector<uint32_t>& order,
                                      int& groups) {
    const size_t m = order.size();
    std::vector<float> L = dist;
    std::vector<uint32_t> key = order; // lowest key of each active group
    std::vector<bool> alive(m, true);
    std::vector<uint32_t> group(m);
    std::iota(group.begin(), group.end(), 0u);
    // Strict "better" on (link, lower key, higher key): a total order, so ties never depend on
    // the order of the input.
    auto better = [&](float d, size_t i, size_t j, float bd, size_t bi, size_t bj) {
        if (d != bd) return d < bd;
        const auto a = std::minmax(key[i], key[j]), b = std::minmax(key[bi], key[bj]);
        return a < b;
    };
    std::vector<size_t> best(m, SIZE_MAX);
    auto refresh = [&](size_t i) {
        best[i] = SIZE_MAX;
        for (size_t j = 0; j < m; ++j) {
            if (j == i || !alive[j]) continue;
            const float d = L[i * m + j];
            if (!(d <= 1.0f)) continue;
            if (best[i] == SIZE_MAX || better(d, i, j, L[i * m + best[i]], i, best[i])) best[i] = j;
        }
    };
    for (size_t i = 0; i < m; ++i)
        refresh(i);
    for (;;) {
        size_t bi = SIZE_MAX;
        for (size_t i = 0; i < m; ++i) {
            if (!alive[i] || best[i] == SIZE_MAX) continue;
            if (bi == SIZE_MAX || better(L[i * m + best[i]], i, best[i], L[bi * m + best[bi]], bi, best[bi]))
                bi = i;
        }
        if (bi == SIZE_MAX) break;
        size_t a = bi, b = best[bi];
        if (key[b] < key[a]) std::swap(a, b); // keep the group with the lower key
        alive[b] = false;
        key[a] = std::min(key[a], key[b]);
        for (size_t k = 0; k < m; ++k) {
            if (!alive[k] || k == a) continue;
            const float d = std::max(L[a * m + k], L[b * m + k]);
            L[a * m + k] = L[k * m + a] = d;
        }
        for (size_t k = 0; k < m; ++k)
            if (group[k] == b) group[k] = uint32_t(a);
        // Links only grow under complete linkage: only rows that pointed at a or b need a rescan.
        for (size_t k = 0; k < m; ++k)
            if (alive[k] && (k == a || best[k] == a || best[k] == b)) refresh(k);
    }
    // Number groups by their lowest key.
    std::vector<std::pair<uint32_t, uint32_t>> roots; // (key, root)
    for (size_t i = 0; i < m; ++i)
        if (alive[i]) roots.push_back({key[i], uint32_t(i)});
    std::sort(roots.begin(), roots.end());
    std::vector<uint32_t> label(m);
    for (size_t r = 0; r < roots.size(); ++r)
        label[roots[r].second] = uint32_t(r);
    for (auto& g : group)
        g = label[g];
    groups = int(roots.size());
    return group;
}

ClusterResult splitAndMerge(const ClusterGrid& grid, const Candidates& cands, const PairMetric& metric,
                            const ClusterSettings& settings,
                            const std::function<float(uint32_t)>& radiusScale, const Visibility& visible) {
    ClusterResult out;
    out.initialOf = connectedComponents(grid, cands, out.initialCount, visible);
    const size_t m = cands.point.size();

    // Split: complete linkage inside each initial cluster; the medoid of each part under D.
    std::vector<std::vector<uint32_t>> members(out.initialCount); // candidate indices, ascending
    for (uint32_t k = 0; k < m; ++k)
        members[out.initialOf[k]].push_back(k);
    struct Part {
        std::vector<uint32_t> cands;
        uint32_t medoid; // candidate index
        uint32_t initial;
    };
    std::vector<Part> parts;
    // All pairs inside every initial cluster in one batch: one trip to the device, not one per cluster.
    std::vector<std::array<uint32_t, 2>> inner;
    std::vector<size_t> innerStart;
    for (int c = 0; c < out.initialCount; ++c) {
        innerStart.push_back(inner.size());
        const auto& mem = members[c];
        for (size_t i = 0; i < mem.size(); ++i)
            for (size_t j = i + 1; j < mem.size(); ++j) {
                const uint32_t a = cands.point[mem[i]], b = cands.point[mem[j]];
                inner.push_back({std::min(a, b), std::max(a, b)});
            }
    }
    const std::vector<float> innerD = metric(inner);
    for (int c = 0; c < out.initialCount; ++c) {
        const auto& mem = members[c];
        const size_t n = mem.size();
        std::vector<uint32_t> keys;
        for (uint32_t k : mem)
            keys.push_back(grid.gridIndex[cands.point[k]]);
        std::vector<float> L(n * n, 0.0f);
        size_t q = innerStart[c];
        for (size_t i = 0; i < n; ++i)
            for (size_t j = i + 1; j < n; ++j, ++q)
                L[i * n + j] = L[j * n + i] = innerD[q];
        int groups = 0;
        const std::vector<uint32_t> g = completeLinkage(L, keys, groups);
        const size_t first = parts.size();
        parts.resize(first + groups);
        std::vector<std::vector<size_t>> local(groups); // member positions within mem
        for (size_t i = 0; i < n; ++i) {
            parts[first + g[i]].cands.push_back(mem[i]);
            parts[first + g[i]].initial = c;
            local[g[i]].push_back(i);
        }
        for (int p = 0; p < groups; ++p) {
            // Medoid under D: least sum of D to the other members (ties: lowest grid index).
            double bestSum = std::numeric_limits<double>::infinity();
            for (size_t ia : local[p]) {
                double sum = 0;
                for (size_t ib : local[p])
                    sum += L[ia * n + ib];
                if (sum < bestSum) bestSum = sum, parts[first + p].medoid = mem[ia];
            }
        }
    }
    out.splitCount = int(parts.size());

    // Merge: parts whose medoids lie within the merge radius and match, complete linkage.
    const size_t np = parts.size();
    std::vector<std::array<uint32_t, 2>> pairs;
    std::vector<std::pair<size_t, size_t>> where;
    for (size_t i = 0; i < np; ++i)
        for (size_t j = i + 1; j < np; ++j) {
            const uint32_t a = cands.point[parts[i].medoid], b = cands.point[parts[j].medoid];
            const glm::vec3 d(grid.coords(grid.gridIndex[a]) - grid.coords(grid.gridIndex[b]));
            float radius = settings.mergeRadius;
            if (radiusScale) radius *= 0.5f * (radiusScale(a) + radiusScale(b));
            if (glm::length(d) > radius) continue;
            if (visible && !visible(a, b)) continue;
            pairs.push_back({std::min(a, b), std::max(a, b)});
            where.push_back({i, j});
        }
    const std::vector<float> d = metric(pairs);
    std::vector<float> L(np * np, std::numeric_limits<float>::infinity());
    for (size_t i = 0; i < np; ++i)
        L[i * np + i] = 0.0f;
    for (size_t k = 0; k < pairs.size(); ++k) {
        auto [i, j] = where[k];
        L[i * np + j] = L[j * np + i] = d[k];
    }
    std::vector<uint32_t> keys;
    for (const Part& p : parts)
        keys.push_back(grid.gridIndex[cands.point[p.cands.front()]]);
    int groups = 0;
    const std::vector<uint32_t> g = completeLinkage(L, keys, groups);
    out.clusters.resize(groups);
    std::vector<uint32_t> clusterOfCand(m);
    for (size_t p = 0; p < np; ++p) {
        Cluster& c = out.clusters[g[p]];
        if (c.candidates.empty()) c.initial = parts[p].initial, c.medoid = cands.point[parts[p].medoid];
        c.candidates.insert(c.candidates.end(), parts[p].cands.begin(), parts[p].cands.end());
        for (uint32_t k : parts[p].cands)
            clusterOfCand[k] = g[p];
    }
    for (Cluster& c : out.clusters)
        std::sort(c.candidates.begin(), c.candidates.end());
    for (uint32_t v = 0; v < cands.basin.size(); ++v)
        out.clusters[clusterOfCand[cands.basin[v]]].region.push_back(v);
    return out;
}

} // namespace pp
