// The dense grid of candidate probe positions and which of its points are
// rendered (docs/design.md#validity). docs/renderer.md lists the rules and their choices.
#pragma once
#include <cstddef>
#include <optional>
#include <string>

#include "grid/grid.hpp"
#include "render/embree_scene.hpp"
#include "scene/scene.hpp"

namespace pp {

struct GridOptions {
    std::optional<float> spacing; ///< --spacing: metres, overrides the scene's spacing or dims
    float densityScale = 1.0f;    ///< --density-scale K: divides the spacing, K times the points per axis
    int threads = 0;              ///< 0: all hardware threads
    bool progress = false;        ///< a progress bar on stderr (when it is a terminal)
};

/// How many points of a grid are in each state.
struct GridCounts {
    size_t total = 0, valid = 0, insideGeometry = 0, tooClose = 0, excluded = 0, outsideImportance = 0,
           unreachable = 0, aboveFloor = 0, outsideLevel = 0;
};

/// The grid of the scene (spacing from the options, else the scene's spacing or dims, divided by
/// the density scale; the points centred in [grid.min, grid.max]) and the state of every point.
/// Throws InputError for a grid that is empty, inverted or too large.
Grid buildGrid(const Scene& scene, const EmbreeScene& embree, const GridOptions& options = {});

/// Only the layout (min, spacing, dims) of buildGrid, every point Valid; no rays.
Grid gridLayout(const Scene& scene, const GridOptions& options = {});

GridCounts countStates(const Grid& grid);

/// How many of a sample of lattice points pass the per-point rules of buildGrid.
struct ValiditySample {
    size_t sampled = 0, valid = 0;
    size_t outsideLevel = 0; ///< of the sampled points, those that see no level at all
};

/// The per-point rules of buildGrid (not reachability, which needs the whole grid) at `samples`
/// points of layout drawn with a fixed seed (every point when the lattice has no more), so that
/// the resource check can bound the valid points before the validity rays of a huge grid run.
ValiditySample sampleValidity(const Scene& scene, const EmbreeScene& embree, const Grid& layout,
                              size_t samples, int threads = 0);

/// The per-point rules of buildGrid (exclude, only_importance, inside geometry, min_clearance) at
/// any position, e.g. a representative off the grid. Reachability needs the grid and is not
/// checked: the answer is Valid or one of the other four states.
PointState pointState(const Scene& scene, const EmbreeScene& embree, const glm::vec3& p);

/// Per point: 1 where no surface lies within radius metres (EmbreeScene::surfaceWithin), 0 else;
/// empty when radius is 0. The sites where place may stand a probe (--probe-clearance).
std::vector<uint8_t> clearSites(const EmbreeScene& embree, const std::vector<glm::vec3>& points,
                                float radius);

/// Per point: metres to the nearest surface, capped at cap (EmbreeScene::closestSurfaceDistance).
std::vector<float> surfaceDistances(const EmbreeScene& embree, const std::vector<glm::vec3>& points,
                                    float cap);

/// "inside_geometry" etc., for messages and JSON.
const char* stateName(PointState s);

/// The fixed ray directions of the inside test: a spherical Fibonacci set of n unit vectors.
std::vector<glm::vec3> fibonacciDirections(int n);

/// Number of rays of the inside test.
constexpr int InsideTestRays = 48;

/// Bumped whenever a rule changes which points are valid, so that a feature cache of a grid
/// built by the old rules is not reused (place/pipeline.cpp keys the cache with it).
constexpr int ValidityRevision = 2;

} // namespace pp
