// See representatives.hpp.
#include "place/representatives.hpp"

#include <limits>

namespace pp {

uint32_t ValidPoints::medoidOf(const std::vector<uint32_t>& region, uint32_t fallback) const {
    const uint32_t m = medoid(maps, region.empty() ? std::vector<uint32_t>{fallback} : region, validGrid);
    if (maps.site.empty() || maps.site[m] || room.empty() || room[m] < 0) return m;
    uint32_t best = m;
    float bestDistance = std::numeric_limits<float>::infinity();
    for (uint32_t v = 0; v < points.size(); ++v) {
        if (!maps.site[v] || room[v] != room[m]) continue;
        const float d = glm::distance(points[v], points[m]);
        // Ties to the lower grid index, so that the answer does not depend on how points are numbered.
        if (d < bestDistance || (d == bestDistance && validGrid[v] < validGrid[best]))
            best = v, bestDistance = d;
    }
    return best;
}

std::vector<ClusterProbe> clusterProbes(const ClusterResult& clusters, const Candidates& candidates,
                                        const ValidPoints& at, bool atMean) {
    std::vector<ClusterProbe> probes;
    for (size_t c = 0; c < clusters.clusters.size(); ++c) {
        const Cluster& cl = clusters.clusters[c];
        ClusterProbe p;
        p.cluster = int(c);
        for (uint32_t k : cl.candidates)
            p.members.push_back(at.validGrid[candidates.point[k]]);
        p.region = cl.region;
        const uint32_t m = at.medoidOf(cl.region, cl.medoid);
        p.point = int32_t(m);
        p.position = at.points[m];
        if (atMean) {
            glm::vec3 mean(0.0f);
            for (uint32_t k : cl.candidates)
                mean += at.points[candidates.point[k]];
            mean /= float(cl.candidates.size());
            p.position = mean;
            p.point = -1;
            p.atMean = true;
        }
        probes.push_back(std::move(p));
    }
    return probes;
}

void checkMeans(std::vector<ClusterProbe>& probes, const ClusterResult& clusters, const ValidPoints& at,
                const std::function<float(size_t cluster, uint32_t medoid)>& distance) {
    for (size_t c = 0; c < probes.size(); ++c) {
        const uint32_t med = clusters.clusters[c].medoid;
        if (distance(c, med) <= 1.0f) continue;
        const uint32_t m = at.medoidOf(probes[c].region, med);
        probes[c].point = int32_t(m);
        probes[c].position = at.points[m];
        probes[c].atMean = false;
    }
}

} // namespace pp
