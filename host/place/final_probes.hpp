// After the stages: what the outputs need of the final probes. Their evaluation as `evaluate`
// reports it (the exact box order), their basins, influence and projection boxes, their rooms and
// clearances, each candidate's final cluster and the report's luminance-distance picture.
#pragma once
#include <vector>

#include "evaluate/box_fit.hpp"
#include "evaluate/evaluate.hpp"
#include "match/distances.hpp"
#include "place/pipeline.hpp"
#include "place/probe_list.hpp"
#include "place/representatives.hpp"
#include "render/path_tracer.hpp"

namespace pp {

class EmbreeScene;

/// Basins and influence boxes follow the evaluation's assignment; basinSize counts valid points,
/// each point with a probe by the volume it stands for.
void assignBasins(std::vector<PlacedProbe>& probes, const Evaluation& ev,
                  const std::vector<glm::vec3>& points, const std::vector<float>& weight);

/// The existing probes whose projection box the scene file gives keep it (BoxFitter::fix).
BoxFitter& fixExistingBoxes(const Scene& scene, BoxFitter& fitter);

/// The projection boxes: the evaluation's, or with the plain lookup fitted the same way around
/// the points each probe serves.
void fitProjections(std::vector<PlacedProbe>& probes, const Evaluation& ev,
                    const std::vector<glm::vec3>& points, const EmbreeScene& embree, const Scene& scene);

/// The evaluation of the final probes as `evaluate` reports it: under the box lookup the exact
/// order, from each probe's map at the rendered resolution (rendered again under the id it was
/// rendered with where it stands at a grid point, so the same map), with the raw-map error;
/// otherwise ev with its raw-map error added.
Evaluation finalEvaluation(const ProbeRenderer& renderer, const RenderOptions& ro, const PlaceOptions& o,
                           const ValidPoints& at, const EmbreeScene& embree, const BoxFitter* boxes,
                           const ProbeList& list, size_t gridSize, Evaluation ev);

/// The level's rooms (grid/rooms.hpp): where a representative without a clear site in its region
/// goes, what the report and probes.json count probes by.
Rooms levelRooms(const Grid& grid, const EmbreeScene& embree);

/// Each final probe's room (r.rooms) and its distance to the nearest surface: what the report
/// marks and what stability across seeds is counted by.
void locateProbes(PlacementResult& r, const EmbreeScene& embree, float clearance);

/// The final cluster of each candidate: the cluster of the automatic probe that kept it, else -1.
std::vector<int> candidateClusters(const std::vector<PlacedProbe>& probes, const ClusterResult& clusters,
                                   size_t candidates);

/// The luminance distance around the probe with the largest basin (the paper's figure 11).
void lumDistancePicture(const DistanceEngine& engine, PlacementResult& r);

} // namespace pp
