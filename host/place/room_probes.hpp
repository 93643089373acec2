// Stage 8b: the fewest probes, room by room (docs/design.md "Probes per room"). Clustering says
// where the light changes; the count and the positions an artist takes come from each room on its
// own: a forward selection over the room's clear sites under the run's lookup. A room's first
// probe is always placed (every room is served), except in a room of fewer than pointsPerProbe
// points, which keeps it only where it lowers the room's mean error by `gain` over the probes of
// the larger rooms (a closet with its own lamp keeps one; a piece a coarse grid cuts off a room
// does not); each further probe only where it lowers the room's own mean error by at least `gain`
// (--room-gain). A corridor (narrower than `span`, longer than it) is served as equal parts along
// its length, each a room of its own here; open ground (larger than openParts squares of span)
// keeps the clusters' probes. Each pick is, of the sites within RoomTolerance (FurtherTolerance) of the best,
// the one nearest the room's middle (the first probe) or their middle, each site judged by the mean over its
// lattice neighbours and each decision by the error of a probe about there: the error of one site against its
// neighbours is flat under the box lookup and noisy at 2 spp, the geometry is neither, so seeds agree far
// more often than the least error would. Rooms of pointsPerProbe points or more never share a decision (a
// small room only looks at theirs), so a change in one room moves no probe in another that does not see it.
// Lloyd does not run after it (it would move probes by the level's mean, across doorways).
#pragma once
#include <cstddef>
#include <functional>
#include <vector>

#include <glm/glm.hpp>

#include "cluster/control.hpp"
#include "grid/grid.hpp"
#include "grid/rooms.hpp"
#include "place/representatives.hpp"

namespace pp {

class BoxFitter;

struct RoomSettings {
    double gain = 0.10;     ///< a room's second and later probes lower its mean e by at least this
    float span = 8.0f;      ///< metres: a longer room is served as equal parts about this long
    size_t sample = 192;    ///< points of a room the picks are measured on (weighted sample)
    size_t decideOn = 2048; ///< points a room's decisions are measured on (every point of a smaller room)
    size_t candidates = 64; ///< clear sites tried per room at most (every 2nd, 4th… on each axis)
    size_t maxPerRoom = 12; ///< the most probes one room gets
    size_t pointsPerProbe = 128; ///< a further probe only where the room has this many points for each
    /// A room larger than this many span × span squares (about 20 × 20 m) is open ground, not a
    /// room an artist gives a probe of its own: the clusters' probes serve it, as where no room is.
    size_t openParts = 6;
};

/// The sites each part of a room tries (its lattice: clear sites on every s-th grid column through
/// the part's middle, at most settings.candidates), from the geometry alone: site(g) says whether a
/// probe may stand at grid point g. The adaptive grid renders every one (AdaptiveHooks::required),
/// so that what it renders elsewhere, which the seed and a lamp in another room change, changes no
/// room's sites. Parts in the order roomProbes serves them.
RoomLattice roomLattice(const Grid& grid, const Rooms& rooms, const RoomSettings& settings,
                        const std::function<bool(uint32_t)>& site);

/// Probes the artist placed: they stand first in their room's selection and are never replaced.
struct FixedProbes {
    const std::vector<glm::vec3>& positions;
    const EvalMaps& maps; ///< probe e's map at index first + e
    size_t first = 0;
};

/// The automatic probes, room by room: probes in a room are replaced by that room's selection
/// (each takes the cluster whose region holds its site, else the room's nearest cluster probe, so
/// the report still says which light it serves; byRoom set); probes in no room or on open ground
/// are kept as they are, and come first. weight: per point, the importance weight (empty: 1).
/// boxes null: the plain lookup.
std::vector<ClusterProbe> roomProbes(const std::vector<ClusterProbe>& reps, const ValidPoints& at,
                                     const Grid& grid, const Rooms& rooms, const RoomLattice& lattice,
                                     const BoxFitter* boxes, const std::vector<float>& weight,
                                     const FixedProbes& fixed, const RoomSettings& settings);

/// Relative: sites this close to the best count as equally good in a room's selection (for a
/// room's first probe, of the least error; for a later one, of the best site's gain). Measured on
/// the station, seeds 1–5: 0.10 matched 48 % of the probes across seeds within a grid spacing,
/// 0.20 about 80 %, at about the same mean error.
constexpr double RoomTolerance = 0.20;
/// For a room's later probes: the sites that buy at least 1 - this of the best site's gain count
/// as equally good. At 0.20 the station's room 7 took its second probe on 1 seed of 5 (the set
/// held 12 to 24 of 46 sites, and its middle moved with it); at 0.30, on none (24 to 28 sites).
constexpr double FurtherTolerance = 0.30;

/// The index a room's selection takes among sites with these costs: of those whose cost is at most
/// `within`, the one nearest `anchor` (null: nearest their mean position), ties to the earlier.
/// Exposed for the tests.
size_t pickRoomSite(const std::vector<double>& cost, double within, const std::vector<glm::vec3>& position,
                    const glm::vec3* anchor = nullptr);

} // namespace pp
