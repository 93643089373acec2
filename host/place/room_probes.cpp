// See room_probes.hpp. Per room (or part): a weighted sample of its points, a lattice of its clear sites,
// every site's error on every sample point once (a column each), then the forward selection on
// those columns, which costs nothing more than minima and sums.
#include "place/room_probes.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

#include "core/parallel.hpp"
#include "evaluate/box_fit.hpp"
#include "evaluate/evaluate.hpp"

namespace pp {
namespace {

constexpr double Unserved = std::numeric_limits<double>::infinity();

// The points a room's errors are measured on: a weighted sample of its valid points in grid
// order, each with its share of the room's mean times its importance weight.
struct RoomSample {
    std::vector<uint32_t> points;
    std::vector<double> w;
};

RoomSample roomSample(const std::vector<uint32_t>& members, const ValidPoints& at,
                      const std::vector<float>& weight, size_t n) {
    std::vector<uint32_t> key(members.size());
    std::vector<float> volume;
    for (size_t i = 0; i < members.size(); ++i) {
        key[i] = at.validGrid[members[i]];
        if (!at.maps.weight.empty()) volume.push_back(at.maps.weight[members[i]]);
    }
    const WeightedSample drawn = weightedSample(members.size(), key, volume, n);
    RoomSample s;
    for (size_t i = 0; i < drawn.items.size(); ++i) {
        const uint32_t p = members[drawn.items[i]];
        s.points.push_back(p);
        s.w.push_back(drawn.share[i] * (weight.empty() ? 1.0 : double(weight[p])));
    }
    return s;
}

// What a probe shows the sample's points: through the room's box where it holds the point (the
// run's box order), else plainly.
struct Column {
    const EvalMaps& maps;
    size_t index;
    glm::vec3 position;
};

std::vector<double> columnErrors(const Column& c, const RoomSample& s, const ValidPoints& at,
                                 const BoxFitter* boxes, const ProjectionBox& box) {
    std::vector<double> e(s.points.size());
    std::optional<ProbeLookup> lookup;
    if (boxes) lookup.emplace(prepareLookup(c.maps, c.index, boxes->lookup, false));
    for (size_t i = 0; i < s.points.size(); ++i) {
        const uint32_t p = s.points[i];
        const glm::vec3 x = at.points[p];
        e[i] = boxes && box.contains(x) ? boxError(at.maps, p, x, *lookup, c.position, box)
                                        : mapError(at.maps, p, c.maps, c.index);
    }
    return e;
}

double meanOf(const std::vector<double>& best, const std::vector<double>& col, const RoomSample& s) {
    double m = 0;
    for (size_t i = 0; i < best.size(); ++i)
        m += s.w[i] * std::min(best[i], col[i]);
    return m;
}

// The least error so far at each point of a room's sample and of the whole room.
struct Served {
    std::vector<double> sample, all;
    void add(const std::vector<double>& colSample, const std::vector<double>& colAll) {
        for (size_t i = 0; i < sample.size(); ++i)
            sample[i] = std::min(sample[i], colSample[i]);
        for (size_t i = 0; i < all.size(); ++i)
            all[i] = std::min(all[i], colAll[i]);
    }
};

// A room's sites with their neighbourhoods on the lattice (each site's own included): a pick
// judges a site by the mean over its neighbourhood and a decision the error of a probe about
// there, so that one site's noisy map (2 spp) moves no probe and buys none. Measured on the
// station, seeds 1–5 (docs/decisions.md "Probes per room"): one site's own error put a room's
// second-probe gain 0.04 apart between seeds and its probe up to 1 m; the neighbourhood's, 0.01.
struct Lattice {
    std::vector<uint32_t> sites;
    std::vector<glm::vec3> position;
    std::vector<std::vector<size_t>> around;

    Lattice(std::vector<uint32_t> s, const ValidPoints& at, float reach) : sites(std::move(s)) {
        for (uint32_t v : sites)
            position.push_back(at.points[v]);
        around.resize(sites.size());
        for (size_t k = 0; k < sites.size(); ++k)
            for (size_t j = 0; j < sites.size(); ++j)
                if (glm::distance(position[k], position[j]) <= reach) around[k].push_back(j);
    }
    /// Site k's neighbours not yet taken (k itself among them while it is not).
    std::vector<size_t> hood(size_t k, const std::vector<uint8_t>& taken) const {
        std::vector<size_t> h;
        for (size_t j : around[k])
            if (!taken[j]) h.push_back(j);
        return h;
    }
    /// Per site not taken, the mean of cost over its neighbourhood; taken sites Unserved.
    std::vector<double> smoothed(const std::vector<double>& cost, const std::vector<uint8_t>& taken) const {
        std::vector<double> out(sites.size(), Unserved);
        for (size_t k = 0; k < sites.size(); ++k) {
            if (taken[k]) continue;
            double sum = 0;
            const std::vector<size_t> h = hood(k, taken);
            for (size_t j : h)
                sum += cost[j];
            out[k] = sum / double(h.size());
        }
        return out;
    }
};

std::vector<size_t> indices(size_t n) {
    std::vector<size_t> k(n);
    for (size_t i = 0; i < n; ++i)
        k[i] = i;
    return k;
}

// Per point, the mean of the columns of a neighbourhood.
std::vector<double> meanColumn(const std::vector<std::vector<double>>& cols,
                               const std::vector<size_t>& hood) {
    std::vector<double> m(cols[hood[0]].size(), 0.0);
    for (size_t j : hood)
        for (size_t i = 0; i < m.size(); ++i)
            m[i] += cols[j][i] / double(hood.size());
    return m;
}

// Every site's error on every point of a sample, a column per site.
std::vector<std::vector<double>> latticeColumns(const Lattice& l, const std::vector<size_t>& which,
                                                const RoomSample& s, const ValidPoints& at,
                                                const BoxFitter* boxes, const ProjectionBox& box) {
    std::vector<std::vector<double>> cols(which.size());
    parallelFor(which.size(), 0, [&](size_t b, size_t e) {
        for (size_t k = b; k < e; ++k)
            cols[k] = columnErrors({at.maps, l.sites[which[k]], l.position[which[k]]}, s, at, boxes, box);
    });
    return cols;
}

// One room: its fixed probes first, then the forward selection over its sites. Each step picks
// on the sample's errors (every site against the sample) and decides on the whole room's (the
// picked neighbourhood against every point, or settings.decideOn of a larger room's): the sample
// is what makes trying every site affordable, and its noise must not decide whether a room gets
// another probe (a 256-point sample split 4 of the station's 8 rooms between seeds).
struct RoomChoice {
    std::vector<uint32_t> sites; ///< the probes chosen, valid indices
    double mean = Unserved;      ///< the room's mean error with them, on `decided`
    RoomSample decided;          ///< the points the room's decisions were measured on
};

RoomChoice selectInRoom(const std::vector<uint32_t>& members, const ValidPoints& at, const Grid& grid,
                        const BoxFitter* boxes, const std::vector<float>& weight, const FixedProbes& fixed,
                        const RoomSettings& settings, const std::vector<size_t>& fixedHere,
                        const glm::vec3& centre, std::vector<uint32_t> sites, int stride) {
    const RoomSample s = roomSample(members, at, weight, settings.sample);
    const RoomSample all = roomSample(members, at, weight, std::min(members.size(), settings.decideOn));
    const Lattice l(std::move(sites), at, 1.01f * grid.spacing * float(stride));
    if (s.points.empty() || l.sites.empty()) return {};
    // One box for every site (the room's sample; only a fixed box depends on the probe).
    const ProjectionBox box = boxes ? boxes->fit(s.points, centre) : ProjectionBox{};
    Served served{std::vector<double>(s.points.size(), Unserved),
                  std::vector<double>(all.points.size(), Unserved)};
    for (size_t e : fixedHere) {
        const ProjectionBox own = boxes ? boxes->fit(s.points, fixed.positions[e]) : ProjectionBox{};
        const Column c{fixed.maps, fixed.first + e, fixed.positions[e]};
        served.add(columnErrors(c, s, at, boxes, own), columnErrors(c, all, at, boxes, own));
    }
    const std::vector<std::vector<double>> cols =
        latticeColumns(l, indices(l.sites.size()), s, at, boxes, box);
    std::vector<uint32_t> chosen;
    std::vector<uint8_t> taken(l.sites.size(), 0);
    double current = fixedHere.empty() ? Unserved : meanOf(served.all, served.all, all);
    while (chosen.size() < settings.maxPerRoom && chosen.size() < l.sites.size()) {
        std::vector<double> cost(l.sites.size(), Unserved);
        for (size_t k = 0; k < l.sites.size(); ++k)
            if (!taken[k]) cost[k] = meanOf(served.sample, cols[k], s);
        cost = l.smoothed(cost, taken);
        // The first probe of a room without an artist's: of the sites within RoomTolerance of the
        // least error, the one nearest the room's middle; a later one: of those that buy at least
        // 1 - FurtherTolerance of the best site's gain, the one nearest their middle.
        const bool first = current == Unserved;
        const double least = *std::min_element(cost.begin(), cost.end());
        const double sampleGain = meanOf(served.sample, served.sample, s) - least;
        // The best site's gain on the sample is the optimistic one (the best of many noisy
        // estimates): below half the gain, the room's points would not buy the probe either.
        if (!first && sampleGain < 0.5 * settings.gain) break;
        const double within = first ? least + RoomTolerance * least : least + FurtherTolerance * sampleGain;
        const size_t k = pickRoomSite(cost, within, l.position, first ? &centre : nullptr);
        const std::vector<size_t> hood = l.hood(k, taken);
        const std::vector<double> colAll =
            meanColumn(latticeColumns(l, hood, all, at, boxes, box), indices(hood.size()));
        const double next = meanOf(served.all, colAll, all);
        // Placed where it lowers the room's mean by the gain (the first of a room always), and only
        // while the room has pointsPerProbe points for each: on a few dozen points the best of 64
        // sites lowers the mean by the noise alone.
        const bool roomFor =
            members.size() >= settings.pointsPerProbe * (chosen.size() + fixedHere.size() + 1);
        if (current != Unserved && !(current - next >= settings.gain && roomFor)) break;
        chosen.push_back(l.sites[k]);
        taken[k] = 1;
        served.add(meanColumn(cols, hood), colAll);
        current = next;
    }
    return {chosen, current, all};
}

// A small room's mean error on its decision sample without a probe of its own: each point takes
// the best plain lookup of the three probes nearest it among `others` (valid indices), as a point
// in no box takes a probe.
double meanServedBy(const std::vector<uint32_t>& others, const RoomSample& all, const ValidPoints& at) {
    double m = 0;
    for (size_t i = 0; i < all.points.size(); ++i) {
        const glm::vec3 x = at.points[all.points[i]];
        std::vector<std::pair<float, uint32_t>> near;
        for (uint32_t o : others)
            near.emplace_back(glm::distance(x, at.points[o]), o);
        const size_t n = std::min<size_t>(3, near.size());
        std::partial_sort(near.begin(), near.begin() + ptrdiff_t(n), near.end());
        double best = Unserved;
        for (size_t k = 0; k < n; ++k)
            best = std::min(best, mapError(at.maps, all.points[i], at.maps, near[k].second));
        m += all.w[i] * best;
    }
    return m;
}

// Which cluster a probe at valid point v serves: the one whose region holds v, else the nearest
// cluster probe in its room, else none.
int clusterFor(uint32_t v, int32_t room, const std::vector<ClusterProbe>& reps,
               const std::map<uint32_t, size_t>& regionOf, const ValidPoints& at,
               const std::vector<int32_t>& repRoom) {
    if (auto it = regionOf.find(v); it != regionOf.end()) return int(it->second);
    int best = -1;
    float bd = std::numeric_limits<float>::infinity();
    for (size_t k = 0; k < reps.size(); ++k)
        if (repRoom[k] == room && glm::distance(reps[k].position, at.points[v]) < bd)
            bd = glm::distance(reps[k].position, at.points[v]), best = int(k);
    return best;
}

} // namespace

size_t pickRoomSite(const std::vector<double>& cost, double within, const std::vector<glm::vec3>& position,
                    const glm::vec3* anchor) {
    std::vector<size_t> near;
    glm::vec3 mean(0.0f);
    for (size_t k = 0; k < cost.size(); ++k)
        if (cost[k] <= within) {
            near.push_back(k);
            mean += position[k];
        }
    const glm::vec3 to = anchor ? *anchor : mean / float(near.size());
    size_t pick = near[0];
    for (size_t k : near)
        if (glm::distance(position[k], to) < glm::distance(position[pick], to)) pick = k;
    return pick;
}

namespace {

// Parts about `span` long on an axis: a 24 m corridor in three at 8 m, an 8 × 12 m room whole.
int partsAlong(float length, float span) {
    return std::max(1, int(std::lround(length / span)));
}

// Open ground: a room of more parts than settings.openParts (pandora's 70 × 40 m hall), which
// the clusters' probes serve.
bool openGround(const Room& room, const RoomSettings& settings) {
    const glm::vec3 ext = room.max - room.min;
    return size_t(partsAlong(ext.x, settings.span) * partsAlong(ext.z, settings.span)) > settings.openParts;
}

// What the rooms' selections serve, from the grid's rooms alone (so that the parts are the same
// whatever was rendered): every room but open ground, a corridor (narrower than the span) in
// equal parts along its length, each with the middle its first probe is drawn to and its
// lattice's origin: the grid room's own centre (the mean of its clear sites over the whole grid),
// moved to the middle of the part along a corridor's length.
struct PartLayout {
    std::vector<size_t> first;     ///< per room: its first part
    std::vector<glm::ivec2> split; ///< per room: parts along x and z; 0 × 0 on open ground
    std::vector<int32_t> room;     ///< per part
    std::vector<glm::vec3> centre; ///< per part
    const Rooms& rooms;

    PartLayout(const Rooms& rs, const RoomSettings& settings) : rooms(rs) {
        for (size_t r = 0; r < rooms.rooms.size(); ++r) {
            const Room& rm = rooms.rooms[r];
            const glm::vec3 ext = rm.max - rm.min;
            glm::ivec2 n(1);
            if (openGround(rm, settings))
                n = glm::ivec2(0);
            else if (std::min(ext.x, ext.z) < settings.span)
                n = ext.x >= ext.z ? glm::ivec2(partsAlong(ext.x, settings.span), 1)
                                   : glm::ivec2(1, partsAlong(ext.z, settings.span));
            first.push_back(room.size());
            split.push_back(n);
            for (int k = 0; k < n.x * n.y; ++k) {
                glm::vec3 c = rm.centre;
                if (n.x > 1) c.x = rm.min.x + ext.x * (float(k % n.x) + 0.5f) / float(n.x);
                if (n.y > 1) c.z = rm.min.z + ext.z * (float(k / n.x) + 0.5f) / float(n.y);
                room.push_back(int32_t(r));
                centre.push_back(c);
            }
        }
    }
    size_t size() const { return room.size(); }
    bool served(int32_t r) const { return r >= 0 && split[size_t(r)].x > 0; }
    /// The part of room r (served) that holds x.
    size_t of(int32_t r, const glm::vec3& x) const {
        const Room& rm = rooms.rooms[size_t(r)];
        const glm::ivec2 n = split[size_t(r)];
        auto along = [](float v, float lo, float hi, int parts) {
            return hi > lo ? std::clamp(int((v - lo) / (hi - lo) * float(parts)), 0, parts - 1) : 0;
        };
        return first[size_t(r)] +
               size_t(along(x.z, rm.min.z, rm.max.z, n.y) * n.x + along(x.x, rm.min.x, rm.max.x, n.x));
    }
};

// A part's lattice: its clear sites on every s-th grid column (x and z) counted from the column
// of its middle, s doubling until at most `cap` remain (where none is left, every k-th of them).
// Through the middle, so that a room's first probe can stand there.
std::vector<uint32_t> onLattice(const Grid& grid, const std::vector<uint32_t>& clear, size_t cap,
                                const glm::vec3& centre, int& stride) {
    const glm::ivec3 mid(glm::round((centre - grid.min) / grid.spacing));
    auto on = [](int c, int m, int s) { return ((c - m) % s + s) % s == 0; };
    for (int s = 1;; s *= 2) {
        std::vector<uint32_t> kept;
        for (uint32_t g : clear) {
            const glm::ivec3 c = grid.coords(g);
            if (on(c.x, mid.x, s) && on(c.z, mid.z, s)) kept.push_back(g);
        }
        stride = s;
        if (kept.size() <= cap && !kept.empty()) return kept;
        if (kept.empty()) {
            stride = 1;
            return strideSample(clear, clear, cap);
        }
    }
}

// A part of a room: what one selection serves.
struct Part {
    int32_t room = -1;
    std::vector<uint32_t> members, sites; ///< valid indices: its rendered points, its lattice's
    std::vector<size_t> fixed;
    glm::vec3 centre{0.0f};
    int stride = 1;
};

std::vector<Part> roomParts(const ValidPoints& at, const Grid& grid, const Rooms& rooms,
                            const RoomLattice& lattice, const FixedProbes& fixed,
                            const RoomSettings& settings) {
    const PartLayout layout(rooms, settings);
    std::vector<Part> parts(layout.size());
    std::vector<int32_t> validOf(grid.size(), -1);
    for (size_t v = 0; v < at.validGrid.size(); ++v)
        validOf[at.validGrid[v]] = int32_t(v);
    for (size_t i = 0; i < parts.size(); ++i) {
        parts[i].room = layout.room[i];
        parts[i].centre = layout.centre[i];
        if (i >= lattice.sites.size()) continue;
        parts[i].stride = lattice.stride[i];
        for (uint32_t g : lattice.sites[i]) // every one rendered, unless a cache lacks it
            if (validOf[g] >= 0) parts[i].sites.push_back(uint32_t(validOf[g]));
    }
    for (uint32_t v = 0; v < at.points.size(); ++v)
        if (layout.served(at.room[v])) parts[layout.of(at.room[v], at.points[v])].members.push_back(v);
    for (size_t e = 0; e < fixed.positions.size(); ++e)
        if (const int32_t r = rooms.at(grid, fixed.positions[e]); layout.served(r))
            parts[layout.of(r, fixed.positions[e])].fixed.push_back(e);
    for (Part& p : parts) // a part without a clear site: its rendered points
        if (p.sites.empty())
            p.sites = strideSample(sitesOf(at.maps, p.members), at.validGrid, settings.candidates);
    return parts;
}

} // namespace

RoomLattice roomLattice(const Grid& grid, const Rooms& rooms, const RoomSettings& settings,
                        const std::function<bool(uint32_t)>& site) {
    const PartLayout layout(rooms, settings);
    std::vector<std::vector<uint32_t>> clear(layout.size());
    for (uint32_t g = 0; g < grid.size(); ++g) {
        const int32_t r = g < rooms.of.size() ? rooms.of[g] : -1;
        if (grid.valid(g) && layout.served(r) && site(g)) clear[layout.of(r, grid.position(g))].push_back(g);
    }
    RoomLattice out;
    out.sites.resize(layout.size());
    out.stride.assign(layout.size(), 1);
    for (size_t i = 0; i < layout.size(); ++i)
        out.sites[i] = onLattice(grid, clear[i], settings.candidates, layout.centre[i], out.stride[i]);
    return out;
}

std::vector<ClusterProbe> roomProbes(const std::vector<ClusterProbe>& reps, const ValidPoints& at,
                                     const Grid& grid, const Rooms& rooms, const RoomLattice& lattice,
                                     const BoxFitter* boxes, const std::vector<float>& weight,
                                     const FixedProbes& fixed, const RoomSettings& settings) {
    std::vector<int32_t> repRoom(reps.size());
    std::map<uint32_t, size_t> regionOf;
    for (size_t k = 0; k < reps.size(); ++k) {
        repRoom[k] = rooms.at(grid, reps[k].position);
        for (uint32_t v : reps[k].region)
            regionOf.emplace(v, k);
    }
    // Probes in no room or on open ground: the clusters', first.
    std::vector<ClusterProbe> out;
    for (size_t k = 0; k < reps.size(); ++k)
        if (repRoom[k] < 0 || openGround(rooms.rooms[size_t(repRoom[k])], settings)) out.push_back(reps[k]);
    // Rooms of at least pointsPerProbe points first, each served by probes of its own; then the
    // smaller ones (closets, and the pieces a coarse grid cuts off a room), each keeping its probe
    // only where it lowers its mean error by the gain over the probes around it, the larger rooms'
    // and the clusters' (never another small room's, so the order does not matter): a closet lit
    // by its own lamp keeps one, a piece lit as the room beside it is served from there.
    const std::vector<Part> parts = roomParts(at, grid, rooms, lattice, fixed, settings);
    std::vector<uint32_t> placed;
    for (const ClusterProbe& p : out)
        if (p.point >= 0) placed.push_back(uint32_t(p.point));
    std::vector<std::vector<uint32_t>> chosen(parts.size()); // per part, in the parts' order
    for (bool small : {false, true}) {
        const std::vector<uint32_t> others = placed;
        for (size_t i = 0; i < parts.size(); ++i) {
            const Part& part = parts[i];
            if ((part.members.size() < settings.pointsPerProbe) != small) continue;
            RoomChoice c = selectInRoom(part.members, at, grid, boxes, weight, fixed, settings, part.fixed,
                                        part.centre, part.sites, part.stride);
            if (small && part.fixed.empty() && !others.empty() && !c.sites.empty() &&
                meanServedBy(others, c.decided, at) - c.mean < settings.gain)
                continue;
            placed.insert(placed.end(), c.sites.begin(), c.sites.end());
            chosen[i] = std::move(c.sites);
        }
    }
    for (size_t i = 0; i < parts.size(); ++i) {
        for (uint32_t v : chosen[i]) {
            ClusterProbe p;
            p.point = int32_t(v);
            p.position = at.points[v];
            p.byRoom = true;
            if (const int k = clusterFor(v, parts[i].room, reps, regionOf, at, repRoom); k >= 0) {
                p.cluster = reps[k].cluster;
                p.members = reps[k].members;
                p.region = reps[k].region;
            }
            out.push_back(std::move(p));
        }
    }
    return out;
}

} // namespace pp
