// See representatives.hpp.
#include "place/representatives.hpp"

namespace pp {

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
