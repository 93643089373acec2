// Existing-probe suppression and the merge down to the budget; see control.hpp.
#include "cluster/control.hpp"

#include <algorithm>

namespace pp {

size_t suppressByExisting(std::vector<ClusterProbe>& probes, size_t existingCount,
                          const ExistingMatch& matches) {
    std::vector<ClusterProbe> kept;
    size_t dropped = 0;
    for (ClusterProbe& p : probes) {
        bool suppressed = false;
        for (size_t e = 0; e < existingCount && !suppressed; ++e)
            suppressed = matches(p, e);
        if (suppressed)
            ++dropped;
        else
            kept.push_back(std::move(p));
    }
    probes = std::move(kept);
    return dropped;
}

size_t mergeToBudget(std::vector<ClusterProbe>& probes, size_t fixed, size_t budget,
                     const ProbePairMetric& metric, const RegionMedoid& medoidOf,
                     const std::vector<glm::vec3>& points) {
    size_t merges = 0;
    while (probes.size() + fixed > budget && probes.size() >= 2) {
        std::vector<std::array<uint32_t, 2>> pairs;
        for (uint32_t i = 0; i < probes.size(); ++i)
            for (uint32_t j = i + 1; j < probes.size(); ++j)
                pairs.push_back({i, j});
        const std::vector<float> d = metric(probes, pairs);
        size_t best = 0;
        for (size_t k = 1; k < pairs.size(); ++k)
            if (d[k] < d[best]) best = k;
        ClusterProbe& a = probes[pairs[best][0]];
        const ClusterProbe& b = probes[pairs[best][1]];
        a.region.insert(a.region.end(), b.region.begin(), b.region.end());
        std::sort(a.region.begin(), a.region.end());
        a.members.insert(a.members.end(), b.members.begin(), b.members.end());
        std::sort(a.members.begin(), a.members.end());
        const uint32_t m = medoidOf(a.region);
        a.point = int32_t(m);
        a.position = points[m];
        a.atMean = false;
        probes.erase(probes.begin() + pairs[best][1]);
        ++merges;
    }
    return merges;
}

} // namespace pp
