// The level's rooms, found on the grid: the spaces a player walks between doorways. A room is a
// connected group (6-neighbourhood) of clear sites, the valid points at least the probe clearance
// from every surface; a doorway narrower than twice the clearance holds none, so it parts the
// rooms on its two sides. Every other valid point joins the room whose clear site it reaches
// first through valid points (breadth first, ties to the lower room id). The stability figures
// (probes per room across seeds), the report's top view and probes.json count probes per room.
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include <glm/glm.hpp>

#include "grid/grid.hpp"

namespace pp {

struct Room {
    glm::vec3 min{0.0f}, max{0.0f}; ///< bounds of its grid points
    glm::vec3 centre{0.0f};         ///< mean position of its clear sites
    size_t points = 0, sites = 0;
};

struct Rooms {
    std::vector<int32_t> of; ///< per grid point: its room, or -1 (invalid, or reaches no room)
    std::vector<Room> rooms; ///< in the order of their lowest grid index
    /// The room of a position: that of the grid point nearest it, -1 outside the grid.
    int32_t at(const Grid& grid, const glm::vec3& p) const;
};

/// The candidate sites of the rooms' parts (place/room_probes.hpp roomLattice).
struct RoomLattice {
    std::vector<std::vector<uint32_t>> sites; ///< per part: grid indices
    std::vector<int> stride;                  ///< per part: every stride-th grid column
    std::vector<uint32_t> all() const;        ///< every part's, ascending
};

/// Metres from every surface for a clear site of the room segmentation: doorways up to 1.2 m wide
/// part rooms, at any grid spacing (at 0.6 the middle of a 1.2 m doorway, which a 0.25 m grid
/// hits, was clear: the station at density 2 was three rooms). Fixed, so that the rooms do not
/// change with any placement setting.
constexpr float RoomClearance = 0.61f;

/// The rooms of a grid; clear(g) says whether valid point g is a clear site. Groups of fewer than
/// minSites clear sites are not rooms: their points join a neighbouring room.
Rooms findRooms(const Grid& grid, const std::function<bool(uint32_t)>& clear, size_t minSites = 8);

} // namespace pp
