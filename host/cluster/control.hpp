// Cluster control after split and merge (docs/design.md#clusters-representatives-control): the scene's
// existing probes suppress the automatic clusters that match them, and the budget (max_probes) merges the
// closest pair of clusters under D until the probes fit. Works on each cluster's representative; the
// distances and the medoid come from the caller (the device's batched distances and the evaluation maps), so
// this file holds only the rules.
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

#include <glm/glm.hpp>

#include "cluster/clusters.hpp"

namespace pp {

/// A cluster's probe while the clusters are still being controlled.
struct ClusterProbe {
    int cluster = -1;              ///< index into ClusterResult::clusters
    int32_t point = -1;            ///< valid index of the probe, -1 at an off-grid mean position
    glm::vec3 position{0.0f};      ///< points[point], or the mean position
    bool atMean = false;           ///< at the candidates' mean position (the paper's representative)
    bool byRoom = false;           ///< chosen by its room's selection (place/room_probes.hpp)
    std::vector<uint32_t> members; ///< grid indices of the cluster's candidates, ascending
    std::vector<uint32_t> region;  ///< valid points whose particles ran into it, ascending
};

/// True when existing probe e matches probe p (close enough and alike under D).
using ExistingMatch = std::function<bool(const ClusterProbe& p, size_t e)>;

/// Drops every probe that some existing probe matches; returns how many were dropped.
size_t suppressByExisting(std::vector<ClusterProbe>& probes, size_t existingCount,
                          const ExistingMatch& matches);

/// D between the probes of each pair of indices into probes.
using ProbePairMetric = std::function<std::vector<float>(const std::vector<ClusterProbe>&,
                                                         const std::vector<std::array<uint32_t, 2>>&)>;
/// The valid index of the medoid of a region.
using RegionMedoid = std::function<uint32_t(const std::vector<uint32_t>& region)>;

/// While probes plus fixed exceed budget and two probes are left, merges the pair closest under
/// D (first pair on ties): regions and members united, the probe moved to the region's medoid
/// (points: positions of the valid points). Returns the number of merges.
size_t mergeToBudget(std::vector<ClusterProbe>& probes, size_t fixed, size_t budget,
                     const ProbePairMetric& metric, const RegionMedoid& medoidOf,
                     const std::vector<glm::vec3>& points);

} // namespace pp
