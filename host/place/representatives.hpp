// Stage 7: one probe per cluster. The region medoid (the default), or the paper's mean
// position of the cluster's candidates, which is rendered and kept only when it looks like the
// cluster (D to the candidates' medoid at most 1); otherwise the region medoid stands in.
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

#include <glm/glm.hpp>

#include "cluster/control.hpp"
#include "evaluate/error.hpp"

namespace pp {

/// The valid points a stage sees: positions, evaluation maps and grid indices (the tie-break key).
struct ValidPoints {
    const std::vector<glm::vec3>& points;
    const EvalMaps& maps;
    const std::vector<uint32_t>& validGrid;
    const std::vector<int32_t>& room; ///< per point: its room (grid/rooms.hpp), -1 none; may be empty
    /// Medoid of a region (of its own medoid when the region is empty), at a clear site: a region
    /// with none (a few points under a ceiling lamp) takes the clear site of its medoid's room
    /// nearest the medoid.
    uint32_t medoidOf(const std::vector<uint32_t>& region, uint32_t fallback) const;
};

/// One probe per cluster, in cluster order; with atMean, at the candidates' mean position (point -1).
std::vector<ClusterProbe> clusterProbes(const ClusterResult& clusters, const Candidates& candidates,
                                        const ValidPoints& at, bool atMean);

/// distance(probe c's rendered mean position, candidate medoid m) > 1 sends probe c back to its
/// region medoid. Probes are in cluster order (as clusterProbes returns them).
void checkMeans(std::vector<ClusterProbe>& probes, const ClusterResult& clusters, const ValidPoints& at,
                const std::function<float(size_t cluster, uint32_t medoid)>& distance);

} // namespace pp
