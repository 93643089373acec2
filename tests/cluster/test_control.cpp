// Cluster control on hand-made probes: the budget merges the closest pair first and unites
// regions and members; an existing probe drops exactly the probes it matches.
#include <catch2/catch.hpp>

#include "cluster/control.hpp"

using namespace pp;

namespace {

// Probe k at x = xs[k] on a line, its region the valid points {k}, D the distance along x.
std::vector<ClusterProbe> lineProbes(const std::vector<float>& xs, std::vector<glm::vec3>& points) {
    std::vector<ClusterProbe> probes;
    for (size_t k = 0; k < xs.size(); ++k) {
        points.push_back({xs[k], 0, 0});
        ClusterProbe p;
        p.cluster = int(k);
        p.point = int32_t(k);
        p.position = points.back();
        p.region = {uint32_t(k)};
        p.members = {uint32_t(100 + k)};
        probes.push_back(p);
    }
    return probes;
}

} // namespace

TEST_CASE("the budget merges the closest pair until the probes fit", "[cluster]") {
    std::vector<glm::vec3> points;
    std::vector<ClusterProbe> probes = lineProbes({0.0f, 10.0f, 10.5f, 30.0f}, points);
    const ProbePairMetric byDistance = [](const std::vector<ClusterProbe>& ps,
                                          const std::vector<std::array<uint32_t, 2>>& pairs) {
        std::vector<float> d;
        for (const auto& [i, j] : pairs)
            d.push_back(glm::distance(ps[i].position, ps[j].position));
        return d;
    };
    // The region's medoid: its last point, so a merge visibly moves the probe.
    const RegionMedoid last = [](const std::vector<uint32_t>& region) { return region.back(); };
    // One fixed (existing) probe and a budget of 3: two automatic probes stay, after 2 merges.
    CHECK(mergeToBudget(probes, 1, 3, byDistance, last, points) == 2);
    REQUIRE(probes.size() == 2);
    // 10 and 10.5 merged first (0.5 apart), then the nearest pair of what was left: 0 and 10.5.
    CHECK(probes[0].region == std::vector<uint32_t>{0, 1, 2});
    CHECK(probes[0].members == std::vector<uint32_t>{100, 101, 102});
    CHECK(probes[0].point == 2);
    CHECK(probes[0].position == points[2]);
    CHECK(probes[1].region == std::vector<uint32_t>{3});
    // Nothing to do within the budget; never below one probe.
    CHECK(mergeToBudget(probes, 0, 5, byDistance, last, points) == 0);
    CHECK(mergeToBudget(probes, 4, 1, byDistance, last, points) == 1);
    CHECK(probes.size() == 1);
}

TEST_CASE("an existing probe drops the probes it matches and keeps the others in order", "[cluster]") {
    std::vector<glm::vec3> points;
    std::vector<ClusterProbe> probes = lineProbes({0.0f, 5.0f, 9.0f, 20.0f}, points);
    const std::vector<glm::vec3> existing{{4.0f, 0, 0}, {19.5f, 0, 0}};
    const size_t dropped = suppressByExisting(probes, existing.size(), [&](const ClusterProbe& p, size_t e) {
        return glm::distance(p.position, existing[e]) <= 1.0f;
    });
    CHECK(dropped == 2);
    REQUIRE(probes.size() == 2);
    CHECK(probes[0].cluster == 0);
    CHECK(probes[1].cluster == 2);
}
