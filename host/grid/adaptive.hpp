// The adaptive grid of DESIGN.md §12 (issue 13): a coarse lattice is rendered
// first, and only cells that need it are subdivided, level by level, down to
// the requested spacing. A cell is refined where geometry passes through it
// (an invalid point in it, or a blocked edge or diagonal), where its corners'
// light vectors turn by more than a set angle, where its rendered corners do
// not match (D > 1), or where a particle ends in it. The valid points of a
// cell left coarse are not rendered: their light vector is the trilinear
// interpolation of the cell's corners, so tracing runs on the fine grid, and
// each rendered point carries the volume it stands for, so that a mean over
// rendered points estimates the mean over the full grid.
//
// This stage knows nothing of Embree, OpenCL or the feature cache: the
// pipeline hands it what to call (AdaptiveHooks), and tests hand it analytic
// fields.
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include <glm/glm.hpp>

#include "grid/grid.hpp"

namespace pp {

struct AdaptiveSettings {
    /// Metres. The coarse level's spacing is the fine spacing times the power of two nearest to
    /// this (at least the fine spacing): the same coarse lattice at every density scale.
    float coarseSpacing = 2.0f;
    /// Corners along an edge whose light vectors differ by more refine their cell: beyond 90° they
    /// face each other, a sink or a watershed of the field lies between. 150° rendered 31.9 % of
    /// the station at density 2 against 36.0 % at 120°, at no loss (docs/adaptive.md).
    float turnDegrees = 150.0f;
    int particleRounds = 3; ///< trace-and-refine rounds for particles that end in coarse cells
};

/// Why a cell was refined; the first that applies, in this order.
enum class RefineReason : uint8_t { Particle = 0, Geometry = 1, Turn = 2, Mismatch = 3 };
constexpr int RefineReasonCount = 4;
const char* refineReasonName(RefineReason r); ///< "particle", "geometry", "turn", "mismatch"

/// A cell of the hierarchy in fine-grid coordinates: its low and high corners (clipped at the
/// grid's far faces) and its level (side 2^level fine cells where not clipped).
struct AdaptiveCell {
    glm::ivec3 lo{0}, hi{0};
    int level = 0;
};

/// What the refinement asks of its caller. Rendered points are numbered (slots) in the order in
/// which they were handed to render.
struct AdaptiveHooks {
    /// Renders these valid, not yet rendered grid points; they take the next slots.
    std::function<void(const std::vector<uint32_t>& gridPoints)> render;
    /// The light vector f and flux Σ Y ΔΩ (4 floats, as FeatureSet::light) of a slot.
    std::function<const float*(uint32_t slot)> light;
    /// D of pairs of slots, all already rendered (null: corners always match).
    std::function<std::vector<float>(const std::vector<std::array<uint32_t, 2>>& pairs)> distance;
    /// Whether geometry lies between two positions (null: never).
    std::function<bool(glm::vec3 a, glm::vec3 b)> blocked;
    /// One particle per slot through the fine field (4 floats per grid point); returns the grid
    /// point each ends at (null: no particle rounds).
    std::function<std::vector<uint32_t>(const std::vector<float>& light)> trace;
    /// Whether a probe may stand at a valid grid point (place's --probe-clearance; null: every
    /// point may). A leaf with no such point among its rendered ones renders the one nearest its
    /// middle, so that a room the grid leaves coarse still offers sites off its walls.
    std::function<bool(uint32_t gridPoint)> site;
    /// Valid grid points rendered whatever the refinement decides, with the coarse lattice (the
    /// rooms' candidate sites, place/room_probes.hpp roomLattice).
    std::vector<uint32_t> required;
};

struct AdaptiveGrid {
    int levels = 0;                   ///< the coarse level: 2^levels fine spacings
    std::vector<uint32_t> rendered;   ///< grid index per slot, in render order
    std::vector<int32_t> slotOf;      ///< per grid point: its slot, or -1
    std::vector<int32_t> leafOf;      ///< per grid point: the coarse leaf it is interpolated in, or -1
    std::vector<float> light;         ///< per grid point, 4 floats: own, interpolated, or 0 (invalid)
    std::vector<float> weight;        ///< per slot: the valid fine points it stands for (itself too)
    std::vector<AdaptiveCell> leaves; ///< cells left coarse (with points inside)
    std::array<size_t, RefineReasonCount> refined{}; ///< cells refined, per RefineReason
    int particleRounds = 0;                          ///< rounds that refined something
    size_t interpolated = 0;                         ///< valid points not rendered
    size_t leafSites = 0;                            ///< points rendered as a leaf's site

    /// The rendered point that stands for a valid grid point: itself, or the corner of its leaf
    /// with the largest trilinear weight (ties: the lowest grid index).
    uint32_t representative(const Grid& grid, uint32_t gridPoint) const;
};

/// The coarse level for a fine spacing: round(log2(coarse / fine)), at least 0.
int coarseLevels(float fineSpacing, float coarseSpacing);

/// Renders the coarse lattice, refines, interpolates and weighs (the file comment).
AdaptiveGrid refineAdaptive(const Grid& grid, const AdaptiveSettings& settings, const AdaptiveHooks& hooks);

/// Every valid point rendered: the hierarchy of --no-adaptive, in grid order, weights 1.
AdaptiveGrid fullGrid(const Grid& grid, const AdaptiveHooks& hooks);

/// Trilinear weights of fine point p in cell c over its corners, corner bit 1: x at hi, 2: y at
/// hi, 4: z at hi. Along an axis where the cell is flat (lo = hi) all weight is on lo.
std::array<float, 8> trilinearWeights(const AdaptiveCell& c, glm::ivec3 p);

/// The grid coordinates of corner k of a cell (bits as trilinearWeights).
inline glm::ivec3 cellCorner(const AdaptiveCell& c, int k) {
    return {k & 1 ? c.hi.x : c.lo.x, k & 2 ? c.hi.y : c.lo.y, k & 4 ? c.hi.z : c.lo.z};
}

} // namespace pp
