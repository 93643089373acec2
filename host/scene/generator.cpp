// The level generator of `probeplace generate`. Rooms sit in the slots of a
// coarse square lattice, grown from one slot as a random spanning tree (plus a
// few loops); neighbouring rooms are joined by a corridor along the line
// between the slot centres. Walls are the faces of `room` shapes (normals
// inward), so everything outside the rooms counts as inside geometry for the
// grid; a doorway is a short `room` through the 0.2 m gap between two spaces,
// with `openings` cut in both faces it joins.
#include "scene/generator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/atomic_file.hpp"
#include "core/errors.hpp"
#include "core/texture_io.hpp"
#include "scene/gltf_writer.hpp"

namespace pp {
namespace {

using Json = nlohmann::ordered_json;

constexpr double kSlot = 15.0; ///< lattice pitch, metres
constexpr double kGap = 0.2;   ///< wall thickness between two spaces
constexpr double kDoorWidth = 1.2, kDoorHeight = 2.2;
constexpr double kCorridorWidth = 2.0, kCorridorHeight = 2.6;

/// Deterministic mappings from the 64-bit output of mt19937_64 (whose sequence the standard
/// fixes), since std::uniform_*_distribution differ between standard libraries.
struct Rng {
    std::mt19937_64 gen;
    explicit Rng(uint64_t seed) : gen(seed) {}
    /// Uniform in [0, 1) from the top 53 bits.
    double uniform() { return double(gen() >> 11) * (1.0 / 9007199254740992.0); }
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    /// Uniform integer in [0, n), by rejection, so exactly uniform.
    uint64_t below(uint64_t n) {
        uint64_t limit = UINT64_MAX - UINT64_MAX % n;
        uint64_t x;
        do
            x = gen();
        while (x >= limit);
        return x % n;
    }
    bool chance(double p) { return uniform() < p; }
};

/// Rounds to centimetres, so that the file reads cleanly and parses back to the same floats.
double cm(double v) {
    return std::round(v * 100.0) / 100.0;
}
Json vec(double x, double y, double z) {
    return Json::array({cm(x), cm(y), cm(z)});
}
Json colour(double r, double g, double b) {
    auto q = [](double v) { return std::round(v * 1000.0) / 1000.0; };
    return Json::array({q(r), q(g), q(b)});
}

struct Space {
    double x0 = 0, x1 = 0, z0 = 0, z1 = 0, h = 0; ///< floor at y = 0
    std::vector<Json> openings;
    std::vector<std::array<double, 3>> doors; ///< (wall 0:z0 1:z1 2:x0 3:x1, from, to) along the wall
    double volume() const { return (x1 - x0) * (z1 - z0) * h; }
};

Space space(double x0, double x1, double z0, double z1, double h) {
    Space s;
    s.x0 = x0, s.x1 = x1, s.z0 = z0, s.z1 = z1, s.h = h;
    return s;
}

Json openingBox(double x0, double y0, double z0, double x1, double y1, double z1) {
    return Json{{"min", vec(x0, y0, z0)}, {"max", vec(x1, y1, z1)}};
}

struct Accent {
    const char* name;
    double r, g, b;
};
constexpr Accent kAccents[] = {{"accent_red", 9.0, 1.2, 0.8},   {"accent_cyan", 0.8, 6.0, 8.0},
                               {"accent_green", 1.0, 8.0, 2.0}, {"accent_magenta", 7.0, 1.0, 7.0},
                               {"accent_amber", 9.0, 5.0, 0.8}, {"accent_blue", 1.0, 2.0, 10.0}};

/// One line, with a space after every ':' and ','.
std::string dumpFlat(const Json& j) {
    if (!j.is_structured()) return j.dump();
    std::string out = j.is_object() ? "{" : "[";
    bool firstItem = true;
    for (auto it = j.begin(); it != j.end(); ++it) {
        out += firstItem ? "" : ", ";
        firstItem = false;
        if (j.is_object()) out += Json(it.key()).dump() + ": ";
        out += dumpFlat(*it);
    }
    return out + (j.is_object() ? "}" : "]");
}

/// Multi-line where the one-line form would pass `width` columns.
std::string dumpCompact(const Json& j, int indent, int lead, int width) {
    std::string flat = dumpFlat(j);
    if (!j.is_structured() || j.empty() || lead + int(flat.size()) <= width) return flat;
    std::string pad(size_t(indent + 2), ' ');
    std::string out = j.is_object() ? "{\n" : "[\n";
    size_t n = 0;
    for (auto it = j.begin(); it != j.end(); ++it, ++n) {
        std::string key = j.is_object() ? Json(it.key()).dump() + ": " : "";
        out += pad + key + dumpCompact(*it, indent + 2, indent + 2 + int(key.size()) + 1, width);
        out += n + 1 < j.size() ? ",\n" : "\n";
    }
    return out + std::string(size_t(indent), ' ') + (j.is_object() ? "}" : "]");
}

} // namespace

std::string formatSceneJson(const std::string& text) {
    return dumpCompact(Json::parse(text), 0, 0, 110) + "\n";
}

namespace {

/// What the steps of generateLevel share: the lattice layout and the spaces built on it.
struct Layout {
    using Slot = std::pair<int, int>;
    std::vector<Slot> slots;
    std::set<std::pair<int, int>> edges; ///< (a, b) indices into slots, a < b
    std::vector<Space> rooms;            ///< one per slot, same order
    std::vector<Space> corridors;        ///< one per edge, in edge order
    std::vector<Space> doorways;         ///< two per corridor
};

/// What the scene step builds: its shapes and lights, and the walkable volume they leave.
struct SceneParts {
    Json shapes = Json::array(), lights = Json::array();
    double interiorVolume = 0.0;
};

void checkOptions(const GeneratorOptions& o) {
    if (o.rooms < 1 || o.rooms > 100000)
        throw InputError("generate: --rooms: expected an integer in [1, 100000], got " +
                         std::to_string(o.rooms));
    if (!(o.spacing > 0.0f) || !std::isfinite(o.spacing))
        throw InputError("generate: --spacing: expected a number > 0, got " + std::to_string(o.spacing));
}

/// Step 1: the layout, a random spanning tree over lattice slots, plus a few loops.
void growLayout(Layout& L, int rooms, Rng& rng) {
    using Slot = Layout::Slot;
    L.slots = {{0, 0}};
    std::map<Slot, int> index{{{0, 0}, 0}};
    const int dx[4] = {1, -1, 0, 0}, dz[4] = {0, 0, 1, -1};
    while (int(L.slots.size()) < rooms) {
        int from = int(rng.below(L.slots.size()));
        int d = int(rng.below(4));
        Slot next{L.slots[size_t(from)].first + dx[d], L.slots[size_t(from)].second + dz[d]};
        if (index.count(next)) continue;
        index[next] = int(L.slots.size());
        L.slots.push_back(next);
        L.edges.insert({from, int(L.slots.size()) - 1});
    }
    // Only the +x and +z neighbours, so that each lattice edge is offered a loop once.
    for (size_t a = 0; a < L.slots.size(); ++a) {
        for (int d : {0, 2}) {
            auto it = index.find({L.slots[a].first + dx[d], L.slots[a].second + dz[d]});
            if (it == index.end()) continue;
            std::pair<int, int> e{std::min(int(a), it->second), std::max(int(a), it->second)};
            if (!L.edges.count(e) && rng.chance(0.15)) L.edges.insert(e);
        }
    }
}

/// Step 2: rooms, each covering at least its slot centre +-2.5 m so that corridors meet it.
void placeRooms(Layout& L, Rng& rng) {
    for (auto& s : L.slots) {
        double cx = s.first * kSlot, cz = s.second * kSlot;
        double hx = cm(rng.uniform(2.5, 5.5)), hz = cm(rng.uniform(2.5, 5.5));
        double ox = cm(rng.uniform(-0.4, 0.4) * (hx - 2.5)), oz = cm(rng.uniform(-0.4, 0.4) * (hz - 2.5));
        L.rooms.push_back(space(cm(cx + ox - hx), cm(cx + ox + hx), cm(cz + oz - hz), cm(cz + oz + hz),
                                cm(rng.uniform(3.0, 4.5))));
    }
}

/// A cut 0.1 m thick through the wall at `wall`, spanning [d0, d1] across it.
Json doorCut(bool alongX, double wall, double d0, double d1) {
    return alongX ? openingBox(wall - 0.05, 0.0, d0, wall + 0.05, kDoorHeight, d1)
                  : openingBox(d0, 0.0, wall - 0.05, d1, kDoorHeight, wall + 0.05);
}

/// Step 3: corridors and doorways. A corridor runs between the facing walls of two rooms,
/// kGap short of each; a doorway room fills each gap, its end faces cut away.
void joinRooms(Layout& L, Rng& rng) {
    for (auto [a, b] : L.edges) {
        const auto& slots = L.slots;
        bool alongX = slots[size_t(a)].second == slots[size_t(b)].second;
        if (alongX && slots[size_t(a)].first > slots[size_t(b)].first) std::swap(a, b);
        if (!alongX && slots[size_t(a)].second > slots[size_t(b)].second) std::swap(a, b);
        Space& A = L.rooms[size_t(a)];
        Space& B = L.rooms[size_t(b)];
        double centre = alongX ? slots[size_t(a)].second * kSlot : slots[size_t(a)].first * kSlot;
        double c = cm(centre + rng.uniform(-1.0, 1.0));
        double w0 = cm(c - kCorridorWidth / 2), w1 = cm(c + kCorridorWidth / 2);
        double d0 = cm(c - kDoorWidth / 2), d1 = cm(c + kDoorWidth / 2);
        double s0 = alongX ? A.x1 : A.z1, s1 = alongX ? B.x0 : B.z0; // the two facing walls
        Space corridor = alongX ? space(cm(s0 + kGap), cm(s1 - kGap), w0, w1, kCorridorHeight)
                                : space(w0, w1, cm(s0 + kGap), cm(s1 - kGap), kCorridorHeight);
        for (double wall : {s0, cm(s0 + kGap), cm(s1 - kGap), s1}) {
            Json cut = doorCut(alongX, wall, d0, d1);
            if (wall == s0) A.openings.push_back(cut);
            if (wall == s1) B.openings.push_back(cut);
            if (wall != s0 && wall != s1) corridor.openings.push_back(cut);
        }
        for (auto [g0, g1] : {std::pair{s0, cm(s0 + kGap)}, std::pair{cm(s1 - kGap), s1}}) {
            Space door = alongX ? space(g0, g1, d0, d1, kDoorHeight) : space(d0, d1, g0, g1, kDoorHeight);
            door.openings.push_back(doorCut(alongX, g0, d0, d1));
            door.openings.push_back(doorCut(alongX, g1, d0, d1));
            L.doorways.push_back(door);
        }
        A.doors.push_back({alongX ? 3.0 : 1.0, d0, d1});
        B.doors.push_back({alongX ? 2.0 : 0.0, d0, d1});
        L.corridors.push_back(corridor);
    }
}

Json sceneMaterials() {
    Json materials = Json::object();
    materials["wall"] = Json{{"albedo", colour(0.62, 0.63, 0.65)}};
    materials["corridor"] = Json{{"albedo", colour(0.45, 0.47, 0.5)}};
    materials["crate"] = Json{{"albedo", colour(0.35, 0.3, 0.22)}};
    materials["lamp_housing"] = Json{{"albedo", colour(0.1, 0.1, 0.1)}};
    for (const Accent& a : kAccents)
        materials[a.name] = Json{{"emission", colour(a.r, a.g, a.b)}};
    return materials;
}

void addSpace(SceneParts& p, const Space& s, const char* material) {
    Json j{{"type", "room"},
           {"min", vec(s.x0, 0.0, s.z0)},
           {"max", vec(s.x1, s.h, s.z1)},
           {"material", material}};
    if (!s.openings.empty()) j["openings"] = s.openings;
    p.shapes.push_back(j);
    p.interiorVolume += s.volume();
}

/// Warm ceiling panels on a regular pattern, about one per 20 m^2.
void addCeilingPanels(SceneParts& p, const Space& s, Rng& rng) {
    double sx = s.x1 - s.x0, sz = s.z1 - s.z0;
    int nx = std::max(1, int(std::lround(sx / 4.5))), nz = std::max(1, int(std::lround(sz / 4.5)));
    double warm = rng.uniform(0.0, 1.0);
    for (int i = 0; i < nx; ++i) {
        for (int k = 0; k < nz; ++k) {
            double px = s.x0 + sx * (i + 0.5) / nx, pz = s.z0 + sz * (k + 0.5) / nz;
            p.lights.push_back(Json{{"type", "quad"},
                                    {"corner", vec(px - 0.5, s.h - 0.01, pz - 0.3)},
                                    {"u", vec(1.0, 0.0, 0.0)},
                                    {"v", vec(0.0, 0.0, 0.6)},
                                    {"radiance", colour(10.0, 8.8 - 1.2 * warm, 7.0 - 2.5 * warm)}});
        }
    }
}

/// Obstacles: a few crates, kept 1.5 m clear of the walls so that doors stay open, and out of
/// the player start when `hasStart`.
void addCrates(SceneParts& p, const Space& s, bool hasStart, Rng& rng) {
    double sx = s.x1 - s.x0, sz = s.z1 - s.z0;
    int crates = int(rng.below(3));
    for (int k = 0; k < crates && sx > 4.0 && sz > 4.0; ++k) {
        double w = cm(rng.uniform(0.6, 1.4)), d = cm(rng.uniform(0.6, 1.4)), h = cm(rng.uniform(0.5, 1.6));
        double x = cm(rng.uniform(s.x0 + 1.5, s.x1 - 1.5 - w)),
               z = cm(rng.uniform(s.z0 + 1.5, s.z1 - 1.5 - d));
        double mx = 0.5 * (s.x0 + s.x1), mz = 0.5 * (s.z0 + s.z1);
        if (hasStart && x < mx + 1.0 && x + w > mx - 1.0 && z < mz + 1.0 && z + d > mz - 1.0) continue;
        p.shapes.push_back(Json{
            {"type", "box"}, {"min", vec(x, 0.0, z)}, {"max", vec(x + w, h, z + d)}, {"material", "crate"}});
        p.interiorVolume -= w * d * h;
    }
}

/// An accent lamp on wall 0 (z0) or 1 (z1) at x: housing 0.4 wide, 0.3 tall, 0.12 deep; the
/// glowing face 1 cm proud of it, facing the room.
void addLampOnZWall(SceneParts& p, const Space& s, const Accent& a, int wall, double x, double y) {
    double zw = wall == 0 ? s.z0 : s.z1, inward = wall == 0 ? 1.0 : -1.0;
    double za = zw, zb = cm(zw + inward * 0.12);
    p.shapes.push_back(Json{{"type", "box"},
                            {"min", vec(x - 0.2, y, std::min(za, zb))},
                            {"max", vec(x + 0.2, y + 0.3, std::max(za, zb))},
                            {"material", "lamp_housing"}});
    double zf = cm(zb + inward * 0.01);
    // corner + u x v must face the room: u = +x, v = +y gives +z
    Json quad = inward > 0 ? Json{{"type", "quad"},
                                  {"corner", vec(x - 0.18, y + 0.02, zf)},
                                  {"u", vec(0.36, 0, 0)},
                                  {"v", vec(0, 0.26, 0)}}
                           : Json{{"type", "quad"},
                                  {"corner", vec(x - 0.18, y + 0.02, zf)},
                                  {"u", vec(0, 0.26, 0)},
                                  {"v", vec(0.36, 0, 0)}};
    quad["material"] = a.name;
    p.shapes.push_back(quad);
    p.interiorVolume -= 0.4 * 0.3 * 0.12;
}

/// As addLampOnZWall, on wall 2 (x0) or 3 (x1) at z.
void addLampOnXWall(SceneParts& p, const Space& s, const Accent& a, int wall, double y, double z) {
    double xw = wall == 2 ? s.x0 : s.x1, inward = wall == 2 ? 1.0 : -1.0;
    double xa = xw, xb = cm(xw + inward * 0.12);
    p.shapes.push_back(Json{{"type", "box"},
                            {"min", vec(std::min(xa, xb), y, z - 0.2)},
                            {"max", vec(std::max(xa, xb), y + 0.3, z + 0.2)},
                            {"material", "lamp_housing"}});
    double xf = cm(xb + inward * 0.01);
    // u = +y, v = +z gives +x
    Json quad = inward > 0 ? Json{{"type", "quad"},
                                  {"corner", vec(xf, y + 0.02, z - 0.18)},
                                  {"u", vec(0, 0.26, 0)},
                                  {"v", vec(0, 0, 0.36)}}
                           : Json{{"type", "quad"},
                                  {"corner", vec(xf, y + 0.02, z - 0.18)},
                                  {"u", vec(0, 0, 0.36)},
                                  {"v", vec(0, 0.26, 0)}};
    quad["material"] = a.name;
    p.shapes.push_back(quad);
    p.interiorVolume -= 0.4 * 0.3 * 0.12;
}

/// An occasional coloured accent lamp: an emissive face on a dark housing, on a wall, never in
/// front of a door. All its random draws come before the door check, whatever it decides.
void addAccentLamp(SceneParts& p, const Space& s, Rng& rng) {
    if (!rng.chance(0.4)) return;
    double sx = s.x1 - s.x0, sz = s.z1 - s.z0;
    const Accent& a = kAccents[rng.below(std::size(kAccents))];
    double y = cm(rng.uniform(1.4, std::min(2.4, s.h - 0.5)));
    int wall = int(rng.below(4));
    double t = cm(rng.uniform(0.25, 0.75));
    double x = cm(s.x0 + 0.5 + t * (sx - 1.0)), z = cm(s.z0 + 0.5 + t * (sz - 1.0));
    for (auto& door : s.doors)
        if (int(door[0]) == wall && (wall < 2 ? x : z) + 0.5 > door[1] && (wall < 2 ? x : z) - 0.5 < door[2])
            return;
    if (wall < 2)
        addLampOnZWall(p, s, a, wall, x, y);
    else
        addLampOnXWall(p, s, a, wall, y, z);
}

/// Cool strip lights every 4 m or so along the corridor.
void addCorridorStrips(SceneParts& p, const Space& s) {
    bool alongX = (s.x1 - s.x0) > (s.z1 - s.z0);
    double len = alongX ? s.x1 - s.x0 : s.z1 - s.z0;
    int n = std::max(1, int(std::lround(len / 4.0)));
    for (int i = 0; i < n; ++i) {
        double t = (i + 0.5) / n;
        double px = alongX ? s.x0 + t * len : 0.5 * (s.x0 + s.x1),
               pz = alongX ? 0.5 * (s.z0 + s.z1) : s.z0 + t * len;
        p.lights.push_back(Json{{"type", "quad"},
                                {"corner", vec(px - 0.2, s.h - 0.01, pz - 0.2)},
                                {"u", vec(0.4, 0.0, 0.0)},
                                {"v", vec(0.0, 0.0, 0.4)},
                                {"radiance", colour(6.0, 7.0, 8.5)}});
    }
}

/// Step 4: the scene's shapes and lights. Rooms draw from rng one after another, each in the
/// order panels, crates, accent lamp; corridors and doorways draw nothing.
SceneParts buildShapes(const Layout& L, Rng& rng) {
    SceneParts p;
    for (size_t r = 0; r < L.rooms.size(); ++r) {
        addSpace(p, L.rooms[r], "wall");
        addCeilingPanels(p, L.rooms[r], rng);
        addCrates(p, L.rooms[r], r == 0, rng);
        addAccentLamp(p, L.rooms[r], rng);
    }
    for (const Space& s : L.corridors) {
        addSpace(p, s, "corridor");
        addCorridorStrips(p, s);
    }
    for (const Space& s : L.doorways)
        addSpace(p, s, "corridor");
    return p;
}

/// Step 5: the grid over the whole layout, half a spacing inside its bounding box.
Json layoutGrid(const std::vector<Space>& rooms, double sp) {
    double bx0 = 1e30, bx1 = -1e30, bz0 = 1e30, bz1 = -1e30, by1 = 0.0;
    for (const Space& s : rooms) {
        bx0 = std::min(bx0, s.x0), bx1 = std::max(bx1, s.x1), bz0 = std::min(bz0, s.z0),
        bz1 = std::max(bz1, s.z1);
        by1 = std::max(by1, s.h);
    }
    const double half = 0.5 * sp;
    return Json{{"min", vec(bx0 + half, half, bz0 + half)},
                {"max", vec(bx1 - half, by1 - half, bz1 - half)},
                {"spacing", std::round(sp * 1e6) / 1e6},
                {"min_clearance", cm(std::min(0.1, 0.25 * sp))}};
}

/// The counts and boxes of the level, for the caller and the textured overlay.
void summarise(GeneratedLevel& level, const Layout& L, const SceneParts& p, double sp) {
    for (const Space& s : L.rooms)
        level.spaces.push_back({s.x0, s.x1, s.z0, s.z1, s.h, false, s.doors});
    for (const Space& s : L.corridors)
        level.spaces.push_back({s.x0, s.x1, s.z0, s.z1, s.h, true, s.doors});
    level.rooms = int(L.rooms.size());
    level.corridors = int(L.corridors.size());
    level.doors = int(L.doorways.size());
    level.lights = int(p.lights.size());
    level.interiorVolume = p.interiorVolume;
    level.estimatedValidPoints = level.interiorVolume / (sp * sp * sp);
}

} // namespace

GeneratedLevel generateLevel(const GeneratorOptions& o) {
    checkOptions(o);
    Rng rng(o.seed);
    Layout layout;
    growLayout(layout, o.rooms, rng);
    placeRooms(layout, rng);
    joinRooms(layout, rng);
    SceneParts parts = buildShapes(layout, rng);
    const double sp = o.spacing;
    Json grid = layoutGrid(layout.rooms, sp);
    GeneratedLevel level;
    summarise(level, layout, parts, sp);

    // A player start in the first room, so that the grid keeps only the points reachable from inside.
    const Space& first = layout.rooms.front();
    double startX = 0.5 * (first.x0 + first.x1), startZ = 0.5 * (first.z0 + first.z1);
    Json scene;
    scene["name"] = "generated_rooms" + std::to_string(o.rooms) + "_seed" + std::to_string(o.seed);
    scene["notes"] = "Written by `probeplace generate --rooms " + std::to_string(o.rooms) + " --seed " +
                     std::to_string(o.seed) + "`: " + std::to_string(level.rooms) + " rooms, " +
                     std::to_string(level.corridors) + " corridors, " + std::to_string(level.doors) +
                     " doorways; warm ceiling panels, cool corridor strips, coloured accent lamps " +
                     "(emissive quads on dark housings). About " +
                     std::to_string(int64_t(std::llround(level.estimatedValidPoints))) +
                     " valid grid points (interior volume / spacing^3).";
    scene["materials"] = sceneMaterials();
    scene["shapes"] = parts.shapes;
    scene["lights"] = parts.lights;
    scene["sky"] = Json{{"radiance", colour(0.0, 0.0, 0.0)}};
    scene["grid"] = grid;
    scene["render"] = Json{{"resolution", Json::array({128, 64})}, {"spp", 4}, {"bounces", 1}, {"seed", 1}};
    scene["player_starts"] = Json::array({vec(startX, 1.6, startZ)});
    level.json = dumpCompact(scene, 0, 0, 110) + "\n";
    return level;
}

namespace {

constexpr int kTextureSize = 256;

/// The 8-bit sRGB code of a linear value.
float srgbCode(double linear) {
    const double c = linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055;
    return float(std::round(255.0 * std::clamp(c, 0.0, 1.0)));
}

/// A procedural RGB texture, kTextureSize square, as sRGB codes; f gives linear RGB at texel (i, j).
template <typename F> std::vector<float> texture(F f) {
    std::vector<float> px(size_t(kTextureSize) * kTextureSize * 3);
    for (int j = 0; j < kTextureSize; ++j)
        for (int i = 0; i < kTextureSize; ++i) {
            const std::array<double, 3> c = f(i, j);
            for (int k = 0; k < 3; ++k)
                px[(size_t(j) * kTextureSize + i) * 3 + k] = srgbCode(c[k]);
        }
    return px;
}

/// Value noise: a seeded hash on a lattice, smoothly interpolated, four octaves, in [0, 1).
double valueNoise(uint64_t seed, double x, double y) {
    auto lattice = [&](int64_t i, int64_t j) {
        uint64_t h = seed ^ (uint64_t(i) * 0x9e3779b97f4a7c15ull) ^ (uint64_t(j) * 0xc2b2ae3d27d4eb4full);
        h = (h ^ (h >> 31)) * 0xbf58476d1ce4e5b9ull;
        h ^= h >> 29;
        return double(h >> 11) * (1.0 / 9007199254740992.0);
    };
    double sum = 0, amp = 0.5, norm = 0;
    for (int o = 0; o < 4; ++o) {
        const double fx = std::floor(x), fy = std::floor(y), tx = x - fx, ty = y - fy;
        const double sx = tx * tx * (3 - 2 * tx), sy = ty * ty * (3 - 2 * ty);
        const int64_t i = int64_t(fx), j = int64_t(fy);
        const double a = lattice(i, j) + sx * (lattice(i + 1, j) - lattice(i, j));
        const double b = lattice(i, j + 1) + sx * (lattice(i + 1, j + 1) - lattice(i, j + 1));
        sum += amp * (a + sy * (b - a));
        norm += amp;
        amp *= 0.5;
        x *= 2, y *= 2;
    }
    return sum / norm;
}

/// True when [c - w/2, c + w/2] along `wall` misses every door of the space.
bool clearOfDoors(const GeneratedLevel::SpaceBox& s, int wall, double c, double w) {
    for (const auto& d : s.doors)
        if (int(d[0]) == wall && d[1] < c + 0.5 * w && d[2] > c - 0.5 * w) return false;
    return true;
}

} // namespace

GeneratedLevel generateTexturedLevel(const GeneratorOptions& o, const std::filesystem::path& file) {
    GeneratedLevel level = generateLevel(o);
    const std::string stem = file.stem().string();
    const std::filesystem::path dir =
        file.parent_path().empty() ? std::filesystem::path(".") : file.parent_path();
    const std::string texDir = stem + "_textures";

    // Step 1: the textures, as PNG files. Periods of 8 and 16 texels keep them seamless when repeated.
    struct Named {
        const char* name;
        std::vector<float> px;
    };
    std::vector<Named> images;
    images.push_back(
        {"checker.png", texture([](int i, int j) {
             const bool light = ((i / 32) + (j / 32)) % 2 == 0;
             return light ? std::array<double, 3>{0.8, 0.78, 0.74} : std::array<double, 3>{0.06, 0.06, 0.07};
         })});
    images.push_back({"stripes.png", texture([](int i, int) {
                          return (i / 16) % 2 ? std::array<double, 3>{0.7, 0.32, 0.12}
                                              : std::array<double, 3>{0.12, 0.25, 0.6};
                      })});
    images.push_back({"noise.png", texture([&](int i, int j) {
                          const double v = 0.08 + 0.7 * valueNoise(o.seed, i / 16.0, j / 16.0);
                          return std::array<double, 3>{v, 0.9 * v, 0.8 * v};
                      })});
    images.push_back({"panel.png", texture([](int, int j) {
                          static const std::array<double, 3> bands[4] = {
                              {1.0, 0.1, 0.05}, {0.05, 1.0, 0.2}, {0.1, 0.3, 1.0}, {1.0, 0.6, 0.05}};
                          return (j / 16) % 2 ? std::array<double, 3>{0, 0, 0} : bands[(j / 32) % 4];
                      })});
    std::error_code ec;
    std::filesystem::create_directories(dir / texDir, ec);
    if (ec) throw InputError((dir / texDir).string() + ": cannot create the texture folder: " + ec.message());
    gltf::Document doc;
    for (const Named& n : images) {
        writeImage8((dir / texDir / n.name).string(), kTextureSize, kTextureSize, 3, n.px);
        doc.images.push_back({texDir + "/" + n.name, {}});
    }
    doc.materials = {{"checker_floor", glm::vec4(1.0f), {0, 0, 10497}, glm::vec3(0.0f), {}, "OPAQUE", 0.5f},
                     {"noise_floor", glm::vec4(1.0f), {2, 0, 10497}, glm::vec3(0.0f), {}, "OPAQUE", 0.5f},
                     {"striped_floor", glm::vec4(1.0f), {1, 0, 10497}, glm::vec3(0.0f), {}, "OPAQUE", 0.5f},
                     {"emissive_panel",
                      glm::vec4(0.05f, 0.05f, 0.05f, 1.0f),
                      {},
                      glm::vec3(6.0f),
                      {3, 0, 33071},
                      "OPAQUE",
                      0.5f}};

    // Step 2: the overlay: a floor just above each floor (2 m per texture repeat), a panel on a
    // wall of each room where no door is.
    int room = 0;
    for (const auto& s : level.spaces) {
        const float x0 = float(s.x0 + 0.01), x1 = float(s.x1 - 0.01), z0 = float(s.z0 + 0.01),
                    z1 = float(s.z1 - 0.01);
        const int mat = s.corridor ? 2 : room % 2;
        doc.quads.push_back(
            {{x0, 0.002f, z0}, {0, 0, z1 - z0}, {x1 - x0, 0, 0}, {(z1 - z0) / 2, (x1 - x0) / 2}, mat});
        if (s.corridor) continue;
        const double cz = 0.5 * (s.z0 + s.z1);
        if (clearOfDoors(s, 2, cz, 1.2))
            doc.quads.push_back(
                {{float(s.x0 + 0.005), 1.4f, float(cz - 0.5)}, {0, 0.6f, 0}, {0, 0, 1.0f}, {1, 1}, 3});
        else if (clearOfDoors(s, 3, cz, 1.2))
            doc.quads.push_back(
                {{float(s.x1 - 0.005), 1.4f, float(cz - 0.5)}, {0, 0, 1.0f}, {0, 0.6f, 0}, {1, 1}, 3});
        ++room;
    }
    writeFileAtomic(dir / (stem + ".gltf"), gltf::toGltf(doc));

    // Step 3: the scene names the overlay as one more mesh shape.
    Json scene = Json::parse(level.json);
    scene["name"] = scene["name"].get<std::string>() + "_textured";
    scene["notes"] = scene["notes"].get<std::string>() + " Textured (`--textured`): " + stem +
                     ".gltf lays checkered, noise and striped floors and coloured emissive panels over it.";
    scene["shapes"].push_back(Json{{"type", "mesh"}, {"file", stem + ".gltf"}});
    level.json = formatSceneJson(scene.dump());
    return level;
}

} // namespace pp
