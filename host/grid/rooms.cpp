// See rooms.hpp.
#include "grid/rooms.hpp"

#include <algorithm>
#include <cmath>
#include <deque>

namespace pp {
namespace {

constexpr int Steps[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};

// Calls f(h) for each valid 6-neighbour h of grid point g.
template <class F> void forNeighbours(const Grid& grid, size_t g, F&& f) {
    const glm::ivec3 c = grid.coords(g);
    for (const auto& s : Steps) {
        const glm::ivec3 q = c + glm::ivec3(s[0], s[1], s[2]);
        if (glm::any(glm::lessThan(q, glm::ivec3(0))) || glm::any(glm::greaterThanEqual(q, grid.dims)))
            continue;
        const size_t h = grid.index(q.x, q.y, q.z);
        if (grid.valid(h)) f(h);
    }
}

} // namespace

int32_t Rooms::at(const Grid& grid, const glm::vec3& p) const {
    const glm::vec3 r = glm::round((p - grid.min) / grid.spacing);
    const glm::ivec3 q = glm::clamp(glm::ivec3(r), glm::ivec3(0), grid.dims - 1);
    if (glm::length(grid.position(grid.index(q.x, q.y, q.z)) - p) > 2.0f * grid.spacing) return -1;
    return of[grid.index(q.x, q.y, q.z)];
}

Rooms findRooms(const Grid& grid, const std::function<bool(uint32_t)>& clear, size_t minSites) {
    const size_t n = grid.size();
    std::vector<uint8_t> site(n, 0);
    for (size_t g = 0; g < n; ++g)
        site[g] = grid.valid(g) && clear(uint32_t(g));
    // Step 1: connected groups of clear sites, in grid order; small ones are left out.
    Rooms out;
    out.of.assign(n, -1);
    std::vector<int32_t> group(n, -1);
    std::vector<size_t> members;
    for (size_t g = 0; g < n; ++g) {
        if (!site[g] || group[g] >= 0) continue;
        members.clear();
        std::deque<size_t> queue{g};
        group[g] = 0;
        while (!queue.empty()) {
            const size_t a = queue.front();
            queue.pop_front();
            members.push_back(a);
            forNeighbours(grid, a, [&](size_t h) {
                if (site[h] && group[h] < 0) group[h] = 0, queue.push_back(h);
            });
        }
        if (members.size() < minSites) continue;
        const int32_t id = int32_t(out.rooms.size());
        Room room;
        for (size_t a : members) {
            out.of[a] = id;
            room.centre += grid.position(a);
        }
        room.sites = members.size();
        room.centre /= float(members.size());
        out.rooms.push_back(room);
    }
    // Step 2: every other valid point joins the room it reaches first (one breadth-first pass
    // from all rooms at once; the queue holds lower ids first at each distance).
    std::deque<size_t> queue;
    for (size_t g = 0; g < n; ++g)
        if (out.of[g] >= 0) queue.push_back(g);
    std::stable_sort(queue.begin(), queue.end(), [&](size_t a, size_t b) { return out.of[a] < out.of[b]; });
    while (!queue.empty()) {
        const size_t a = queue.front();
        queue.pop_front();
        forNeighbours(grid, a, [&](size_t h) {
            if (out.of[h] < 0) out.of[h] = out.of[a], queue.push_back(h);
        });
    }
    // Step 3: bounds and counts.
    std::vector<uint8_t> seen(out.rooms.size(), 0);
    for (size_t g = 0; g < n; ++g) {
        const int32_t id = out.of[g];
        if (id < 0) continue;
        Room& r = out.rooms[id];
        const glm::vec3 p = grid.position(g);
        r.min = seen[id] ? glm::min(r.min, p) : p;
        r.max = seen[id] ? glm::max(r.max, p) : p;
        seen[id] = 1;
        ++r.points;
    }
    return out;
}

std::vector<uint32_t> RoomLattice::all() const {
    std::vector<uint32_t> g;
    for (const auto& s : sites)
        g.insert(g.end(), s.begin(), s.end());
    std::sort(g.begin(), g.end());
    return g;
}

} // namespace pp
