// Candidates from the particles' end cells (cluster/clusters.hpp).
#include <catch2/catch.hpp>

#include "cluster/clusters.hpp"

namespace {

// A 6×1×1 row of grid points; those in `probed` have a probe (a valid index), the rest were
// interpolated by the adaptive grid.
pp::ClusterGrid row(const std::vector<uint32_t>& probed) {
    pp::ClusterGrid g;
    g.dims = {6, 1, 1};
    g.validIndex.assign(6, -1);
    for (uint32_t p : probed) {
        g.validIndex[p] = int32_t(g.gridIndex.size());
        g.gridIndex.push_back(p);
    }
    return g;
}

} // namespace

TEST_CASE("a particle that ends at a point without a probe joins the nearest candidate", "[cluster]") {
    const pp::ClusterGrid g = row({0, 2, 5});
    // Three particles end at grid point 1 (interpolated), three at 5; the particle of point 0 too.
    const pp::Candidates c = pp::findCandidates(g, {1, 1, 5}, 1);
    REQUIRE(c.point.size() == 1); // point 1 has no probe: it cannot stand for a cluster
    CHECK(g.gridIndex[c.point[0]] == 5);
    CHECK(c.basin == std::vector<uint32_t>{0, 0, 0});
    for (uint32_t p : c.point)
        CHECK(p < g.gridIndex.size());
}

TEST_CASE("when every particle ends at a point without a probe, the nearest point with one is the "
          "candidate",
          "[cluster]") {
    const pp::ClusterGrid g = row({0, 4, 5});
    const pp::Candidates c = pp::findCandidates(g, {3, 3, 3}, 2);
    REQUIRE(c.point.size() == 1);
    CHECK(g.gridIndex[c.point[0]] == 4);
    CHECK(c.basin == std::vector<uint32_t>{0, 0, 0});
}
