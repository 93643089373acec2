// Stages 5–6 of docs/design.md#data-flow: end cells become candidates and basins, the
// candidates form initial clusters (26-connected components), each is split
// by complete-linkage agglomeration under the normalised distance D, and
// nearby clusters whose medoids match are merged, again complete-linkage
// (docs/design.md#clusters-representatives-control). Every choice breaks ties by the lowest grid index, so
// nothing depends on the order in which points or candidates arrive.
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include <glm/glm.hpp>

namespace pp {

/// D for a list of (a, b) pairs of valid-point indices, thresholds already scaled by
/// aggressiveness and by the importance weight of the pair. The pipeline binds it to the
/// device's batched distances.
using PairMetric = std::function<std::vector<float>(const std::vector<std::array<uint32_t, 2>>&)>;

/// The points the clustering sees: valid points with their grid index and coordinates.
struct ClusterGrid {
    glm::ivec3 dims{0};
    std::vector<uint32_t> gridIndex; ///< per valid point
    std::vector<int32_t> validIndex; ///< per grid point: its valid index, or -1
    glm::ivec3 coords(uint32_t grid) const {
        return {int(grid % dims.x), int((grid / dims.x) % dims.y), int(grid / (uint32_t(dims.x) * dims.y))};
    }
};

struct Candidates {
    std::vector<uint32_t> point;     ///< valid index of each candidate, ascending grid index
    std::vector<uint32_t> particles; ///< particles that ended there
    std::vector<uint32_t> basin;     ///< per valid point: the candidate its particle reached
};

/// Candidates are the end cells with a probe (validIndex >= 0) where at least minParticles
/// particles end. A particle whose end cell is not a candidate joins the candidate nearest that
/// cell (ties: lowest grid index). When no cell qualifies, the cell with the most particles (or
/// the point with a probe nearest it) is the one candidate.
Candidates findCandidates(const ClusterGrid& grid, const std::vector<uint32_t>& endCellGrid,
                          int minParticles);

/// A line-of-sight test between two valid points (the pipeline asks Embree).
using Visibility = std::function<bool(uint32_t, uint32_t)>;

/// 26-connected components of the candidates; returns the component of each candidate, numbered
/// in order of their lowest grid index. With visible, two neighbours connect only when they see
/// each other: grid neighbours on either side of a wall thinner than the spacing stay apart.
std::vector<uint32_t> connectedComponents(const ClusterGrid& grid, const Candidates& c, int& count,
                                          const Visibility& visible = nullptr);

/// Complete-linkage agglomeration of m items under a symmetric distance matrix (row-major m×m,
/// +inf where two items may never share a group): merges the closest pair of groups while their
/// link is <= 1. order[i] is the tie-break key of item i (its grid index). Returns the group of
/// each item, groups numbered by their lowest key.
std::vector<uint32_t> completeLinkage(const std::vector<float>& dist, const std::vector<uint32_t>& order,
                                      int& groups);

struct ClusterSettings {
    int minParticles = 2;
    float mergeRadius = 4.0f; ///< grid cells, between the medoids of two clusters
};

/// One cluster after split and merge.
struct Cluster {
    std::vector<uint32_t> candidates; ///< indices into Candidates, ascending
    uint32_t medoid = 0;              ///< valid index of the candidate medoid under D
    std::vector<uint32_t> region;     ///< valid points whose particles ran into it, ascending
    uint32_t initial = 0;             ///< the initial cluster it came from (the first, when merged)
};

struct ClusterResult {
    int initialCount = 0, splitCount = 0;
    std::vector<uint32_t> initialOf; ///< per candidate
    std::vector<Cluster> clusters;   ///< final, ordered by their lowest candidate grid index
};

/// Split and merge. radiusScale(valid index) multiplies the merge radius near a point (cluster
/// scale over importance weight); the radius between two medoids uses the mean of theirs.
/// visible(a, b), when given, must also hold for two candidates to connect and for two medoids
/// to merge: a closed wall between two rooms is thinner than the merge radius, and mirror-image
/// rooms would otherwise share a probe through it.
ClusterResult splitAndMerge(const ClusterGrid& grid, const Candidates& cands, const PairMetric& metric,
                            const ClusterSettings& settings,
                            const std::function<float(uint32_t)>& radiusScale = nullptr,
                            const Visibility& visible = nullptr);

} // namespace pp
