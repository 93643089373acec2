// The plan views of the report: horizontal cuts of the scene's triangles, drawn as filled walls
// under the probes, once as SVG for the page and once into pixels for report/NNN.png.
// Cutting costs one pass over the triangles per height (60k triangles × 13 heights: a few ms).
#include "output/report_plan.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <unordered_map>

namespace pp::report {
namespace {

// --- Cutting ------------------------------------------------------------------

uint64_t pointKey(glm::vec3 p) {
    const auto q = [](float v) { return uint64_t(int64_t(std::llround(double(v) * 1e4)) & 0x1fffff); };
    return q(p.x) | q(p.y) << 21 | q(p.z) << 42;
}

/// Closed (every edge, by position, shared by exactly two triangles) with normals outwards
/// (positive signed volume): a solid whose section can be filled. A room's normals face in.
bool isSolid(const TriangleMesh& m) {
    if (m.triangles.empty()) return false;
    std::unordered_map<uint64_t, int> edges;
    double volume = 0;
    for (const glm::uvec3& t : m.triangles) {
        const glm::vec3 a = m.positions[t.x], b = m.positions[t.y], c = m.positions[t.z];
        volume += glm::dot(glm::dvec3(a), glm::cross(glm::dvec3(b), glm::dvec3(c)));
        const uint64_t k[3] = {pointKey(a), pointKey(b), pointKey(c)};
        for (int e = 0; e < 3; ++e) {
            const uint64_t u = k[e], v = k[(e + 1) % 3];
            edges[std::min(u, v) * 0x9E3779B97F4A7C15ull ^ std::max(u, v)] += 1;
        }
    }
    for (const auto& [key, n] : edges)
        if (n != 2) return false;
    return volume > 0;
}

struct Segment {
    glm::vec2 a, b, normal; ///< normal: the surface's front side, in the plane
};

/// The triangle's crossing of the plane at height y, if any.
bool cutTriangle(const TriangleMesh& m, const glm::uvec3& t, float y, Segment* s) {
    const glm::vec3 p[3] = {m.positions[t.x], m.positions[t.y], m.positions[t.z]};
    glm::vec2 hits[2];
    int n = 0;
    for (int e = 0; e < 3 && n < 2; ++e) {
        const glm::vec3 u = p[e], v = p[(e + 1) % 3];
        const float du = u.y - y, dv = v.y - y;
        if ((du >= 0) == (dv >= 0)) continue;
        const glm::vec3 h = u + (v - u) * (du / (du - dv));
        hits[n++] = {h.x, h.z};
    }
    if (n < 2) return false;
    glm::vec3 normal = glm::cross(p[1] - p[0], p[2] - p[0]);
    if (m.normals.size() == m.positions.size() &&
        glm::dot(normal, m.normals[t.x] + m.normals[t.y] + m.normals[t.z]) < 0)
        normal = -normal; // the file's normals say which side is the front
    const glm::vec2 n2(normal.x, normal.z);
    const float len = glm::length(n2);
    *s = {hits[0], hits[1], len > 1e-6f * glm::length(normal) ? n2 / len : glm::vec2(0.0f)};
    return true;
}

/// Joins the segments of one solid's section end to end into outlines.
std::vector<Polygon> chain(const std::vector<Segment>& segs) {
    const auto key = [](glm::vec2 p) { return pointKey({p.x, 0.0f, p.y}); };
    std::unordered_multimap<uint64_t, size_t> at;
    for (size_t i = 0; i < segs.size(); ++i)
        at.emplace(key(segs[i].a), i), at.emplace(key(segs[i].b), i);
    std::vector<char> used(segs.size(), 0);
    std::vector<Polygon> out;
    for (size_t s = 0; s < segs.size(); ++s) {
        if (used[s]) continue;
        used[s] = 1;
        Polygon poly{segs[s].a, segs[s].b};
        for (;;) {
            const auto range = at.equal_range(key(poly.back()));
            size_t next = segs.size();
            for (auto it = range.first; it != range.second; ++it)
                if (!used[it->second]) next = it->second;
            if (next == segs.size()) break;
            used[next] = 1;
            poly.push_back(key(segs[next].a) == key(poly.back()) ? segs[next].b : segs[next].a);
        }
        if (poly.size() >= 3) out.push_back(std::move(poly));
    }
    return out;
}

// --- Drawing helpers ---------------------------------------------------------------

constexpr double kLeft = 46, kTop = 16, kRight = 16, kBottom = 56, kMaxW = 820, kMaxH = 620;

struct Frame {
    double scale = 1, w = 0, h = 0; ///< px per metre, plot size
    glm::vec2 lo{0.0f};
    double x(double wx) const { return kLeft + (wx - lo.x) * scale; }
    double z(double wz) const { return kTop + (wz - lo.y) * scale; }
    double width() const { return kLeft + std::max(w, 470.0) + kRight; } // the legend fits
    double height() const { return kTop + h + kBottom; }
};

Frame frameOf(const PlanView& v) {
    Frame f;
    const glm::vec2 size = glm::max(v.hi - v.lo, glm::vec2(1e-3f));
    f.scale = std::min(kMaxW / size.x, kMaxH / size.y);
    f.w = size.x * f.scale;
    f.h = size.y * f.scale;
    f.lo = v.lo;
    return f;
}

std::string px(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f", std::round(v * 10) / 10);
    std::string s = b;
    if (s.size() > 2 && s.compare(s.size() - 2, 2, ".0") == 0) s.resize(s.size() - 2);
    return s == "-0" ? "0" : s;
}

std::string num(double v, int digits) {
    char b[64];
    std::snprintf(b, sizeof b, "%.*f", digits, v);
    return b;
}

std::string esc(const std::string& s) {
    std::string o;
    for (char c : s)
        o += c == '&'   ? "&amp;"
             : c == '<' ? "&lt;"
             : c == '>' ? "&gt;"
             : c == '"' ? "&quot;"
                        : std::string(1, c);
    return o;
}

std::string v3(glm::vec3 v) {
    return "(" + num(v.x, 2) + ", " + num(v.y, 2) + ", " + num(v.z, 2) + ")";
}

/// A round number of metres about a fifth of the plot wide, for the scale bar.
double scaleBarMetres(const Frame& f) {
    const double want = f.w / f.scale / 5;
    for (double m : {0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0})
        if (m >= want) return m;
    return 1000;
}

const char* kWall = "#3d3f45";

/// Each probe's colour: its mark's fill and its box's line, by id, so that neighbours (consecutive
/// ids) differ. Ten hues that stand out on the pale floor and beside the walls' dark grey: a
/// level of up to ten probes (the station has nine) has no colour twice.
constexpr unsigned char kProbeColours[10][3] = {
    {31, 119, 180}, {255, 127, 14},  {44, 160, 44}, {214, 39, 40},  {148, 103, 189},
    {23, 190, 207}, {227, 119, 194}, {140, 86, 75}, {188, 189, 34}, {57, 59, 121}};

glm::vec3 probeColour(int id) {
    const unsigned char* c = kProbeColours[unsigned(id) % 10];
    return {c[0], c[1], c[2]};
}

std::string probeColourHex(int id) {
    const glm::vec3 c = probeColour(id);
    char b[8];
    std::snprintf(b, sizeof b, "#%02x%02x%02x", int(c.x), int(c.y), int(c.z));
    return b;
}

/// Pixels a box's line is drawn inside its box: the box is fitted to the walls' surfaces, so its
/// line then runs beside a wall, on the room's side, rather than on the wall's edge.
constexpr double kBoxInset = 3;

/// Each probe's box in pixels (x0, z0, x1, z1), pulled in by kBoxInset, and by kBoxInset more for
/// each earlier probe of the view whose box has the same outline (two probes serving one room), so
/// that every box's line shows. A tiny box is pulled in by at most a quarter of its size.
std::vector<std::array<double, 4>> boxOutlines(const Frame& f, const PlanView& v) {
    std::vector<std::array<double, 4>> raw, out;
    for (const PlanProbe& p : v.probes) {
        const Box& b = p.probe.projection;
        const std::array<double, 4> r = {f.x(b.min.x), f.z(b.min.z), f.x(b.max.x), f.z(b.max.z)};
        int same = 0;
        for (const auto& q : raw)
            same += std::abs(q[0] - r[0]) < 2 && std::abs(q[1] - r[1]) < 2 && std::abs(q[2] - r[2]) < 2 &&
                    std::abs(q[3] - r[3]) < 2;
        raw.push_back(r);
        const double in = kBoxInset * (1 + same);
        const double ix = std::min(in, 0.25 * (r[2] - r[0])), iz = std::min(in, 0.25 * (r[3] - r[1]));
        out.push_back({r[0] + ix, r[1] + iz, r[2] - ix, r[3] - iz});
    }
    return out;
}

} // namespace

GeometryCut::GeometryCut(const Scene& scene) {
    for (const TriangleMesh& m : scene.meshes)
        meshes_.push_back({&m, isSolid(m)});
}

std::vector<Polygon> GeometryCut::at(float y, float wall) const {
    std::vector<Polygon> out;
    for (const Mesh& m : meshes_) {
        std::vector<Segment> section;
        for (const glm::uvec3& t : m.mesh->triangles) {
            Segment s;
            if (!cutTriangle(*m.mesh, t, y, &s)) continue;
            if (m.solid) section.push_back(s);
            if (s.normal == glm::vec2(0.0f)) continue;
            // The wall's thickness lies behind its surface: a room's walls grow outwards, into
            // the gap between rooms, so that the plan shows solid walls between the spaces.
            const glm::vec2 back = -wall * s.normal;
            out.push_back({s.a, s.b, s.b + back, s.a + back});
        }
        for (Polygon& p : chain(section))
            out.push_back(std::move(p));
    }
    return out;
}

namespace {

// Each room's probe count, labelled 1 m below the middle of its clear sites on the plan (within
// the room): a room's probe stands near its middle, and the label must not hide it.
std::vector<PlanRoom> roomLabels(const PlacementResult& r) {
    std::vector<PlanRoom> out;
    for (const Room& room : r.rooms.rooms)
        out.push_back({{room.centre.x, std::min(room.centre.z + 1.0f, room.max.z - 0.3f)}, 0});
    for (const PlacedProbe& p : r.probes)
        if (p.room >= 0 && size_t(p.room) < out.size()) ++out[p.room].probes;
    return out;
}

} // namespace

std::vector<PlanView> planViews(const PlacementResult& r, const ProbesFile& probes, const Scene* scene,
                                const std::vector<int>& levels) {
    const Grid& g = r.grid;
    const glm::vec3 gmax = g.min + g.spacing * glm::vec3(glm::max(g.dims - 1, glm::ivec3(0)));
    // The grid's footprint and one cell around it: the level beyond is not what the probes serve.
    const glm::vec2 lo = glm::vec2(g.min.x, g.min.z) - g.spacing, hi = glm::vec2(gmax.x, gmax.z) + g.spacing;
    const float wall = std::max(0.1f, 2.0f * float(std::max(hi.x - lo.x, hi.y - lo.y) / kMaxW));
    std::optional<GeometryCut> cut;
    if (scene) cut.emplace(*scene);

    // Per probe: the mean error of the points it serves, for the tooltips.
    std::vector<double> errSum(probes.probes.size(), 0);
    std::vector<size_t> errN(probes.probes.size(), 0);
    for (size_t i = 0; i < r.evaluation.assigned.size() && i < r.evaluation.error.size(); ++i) {
        const int a = r.evaluation.assigned[i];
        if (a >= 0 && size_t(a) < errSum.size()) errSum[a] += r.evaluation.error[i], ++errN[a];
    }
    const auto tooltip = [&](size_t k) {
        const ProbeRecord& p = probes.probes[k];
        std::string t = "Probe " + std::to_string(p.id) + " (" + p.source + ")\nposition " + v3(p.position) +
                        " m\n" + (p.fittedProjection ? "projection box " : "projection box (influence) ") +
                        v3(p.projection.min) + " – " + v3(p.projection.max);
        if (k < r.probes.size()) t += "\nserves " + std::to_string(r.probes[k].basinSize) + " grid points";
        if (errN[k]) t += ", mean error e " + num(errSum[k] / double(errN[k]), 3);
        return t;
    };

    std::vector<PlanView> views;
    const auto levelY = [&](int l) { return g.min.y + g.spacing * float(l); };
    std::vector<int> all = {-1};
    all.insert(all.end(), levels.begin(), levels.end());
    for (int level : all) {
        PlanView v;
        v.level = level;
        v.lo = lo, v.hi = hi;
        const float y = levelY(level);
        v.title = level < 0 ? "All levels" : "Level " + std::to_string(level) + ", y = " + num(y, 2) + " m";
        if (cut && level >= 0) v.geometry = cut->at(y, wall);
        const auto spans = [&](const Box& b) {
            return level < 0 || (b.min.y <= y + 0.5f * g.spacing && b.max.y >= y - 0.5f * g.spacing);
        };
        if (scene) {
            for (const ImportanceVolume& i : scene->importance)
                if (spans(i.box)) v.importance.push_back(i.box);
            for (const Box& b : scene->exclude)
                if (spans(b)) v.exclude.push_back(b);
        }
        for (size_t k = 0; k < probes.probes.size(); ++k) {
            const ProbeRecord& p = probes.probes[k];
            const bool here = level < 0 || std::lround((p.position.y - g.min.y) / g.spacing) == level;
            const bool near = k < r.probes.size() && r.probes[k].clearance < r.probeClearance;
            if (here || spans(p.projection)) v.probes.push_back({p, here, tooltip(k), near});
        }
        if (level < 0) v.rooms = roomLabels(r);
        views.push_back(std::move(v));
    }
    // All levels: every slice's walls overlaid, each slice cut once.
    for (size_t i = 1; i < views.size(); ++i)
        views[0].geometry.insert(views[0].geometry.end(), views[i].geometry.begin(), views[i].geometry.end());
    return views;
}

std::string planSvg(const PlanView& v, const std::string& id) {
    const Frame f = frameOf(v);
    const auto rect = [&](const Box& b, const std::string& cls) {
        return "<rect class=\"" + cls + "\" x=\"" + px(f.x(b.min.x)) + "\" y=\"" + px(f.z(b.min.z)) +
               "\" width=\"" + px((b.max.x - b.min.x) * f.scale) + "\" height=\"" +
               px((b.max.z - b.min.z) * f.scale) + "\"/>";
    };
    std::string o = "<svg class=\"plan\" id=\"" + id + "\" xmlns=\"http://www.w3.org/2000/svg\" width=\"" +
                    px(f.width()) + "\" height=\"" + px(f.height()) + "\" viewBox=\"0 0 " + px(f.width()) +
                    " " + px(f.height()) + "\">\n<defs><clipPath id=\"" + id + "-clip\"><rect x=\"" +
                    px(kLeft) + "\" y=\"" + px(kTop) + "\" width=\"" + px(f.w) + "\" height=\"" + px(f.h) +
                    "\"/></clipPath></defs>\n";
    o += "<rect class=\"floor\" x=\"" + px(kLeft) + "\" y=\"" + px(kTop) + "\" width=\"" + px(f.w) +
         "\" height=\"" + px(f.h) + "\"/>\n<g clip-path=\"url(#" + id + "-clip)\">\n";
    for (const Box& b : v.importance)
        o += rect(b, "importance") + "\n";
    for (const Box& b : v.exclude)
        o += rect(b, "exclude") + "\n";
    std::string d;
    for (const Polygon& p : v.geometry) {
        d += "M" + px(f.x(p[0].x)) + " " + px(f.z(p[0].y));
        for (size_t i = 1; i < p.size(); ++i)
            d += "L" + px(f.x(p[i].x)) + " " + px(f.z(p[i].y));
        d += "z";
    }
    if (!d.empty()) o += "<path class=\"geometry\" fill=\"" + std::string(kWall) + "\" d=\"" + d + "\"/>\n";
    o += "</g>\n";
    // Boxes under every mark, so no box hides a probe: a thin line in the probe's colour, inset so
    // that it runs beside the walls; the mark's group thickens its box on hover.
    const std::vector<std::array<double, 4>> outlines = boxOutlines(f, v);
    const auto boxRect = [&](size_t k, const std::string& cls) {
        const ProbeRecord& p = v.probes[k].probe;
        const std::array<double, 4>& r = outlines[k];
        return "<rect class=\"" + cls + "\" style=\"--c:" + probeColourHex(p.id) + "\" x=\"" + px(r[0]) +
               "\" y=\"" + px(r[1]) + "\" width=\"" + px(r[2] - r[0]) + "\" height=\"" + px(r[3] - r[1]) +
               "\"/>";
    };
    for (size_t k = 0; k < v.probes.size(); ++k)
        o += boxRect(k, "pbox") + "\n";
    for (size_t k = 0; k < v.probes.size(); ++k) {
        const PlanProbe& p = v.probes[k];
        const double cx = f.x(p.probe.position.x), cz = f.z(p.probe.position.z);
        const std::string kind = p.probe.source == "existing" ? " existing"
                                 : p.probe.source == "refine" ? " refine"
                                                              : "";
        if (p.nearSurface)
            o += "<circle class=\"near-surface\" cx=\"" + px(cx) + "\" cy=\"" + px(cz) +
                 "\" r=\"11\"><title>closer to a surface than the probe clearance</title></circle>\n";
        o += "<g class=\"probe" + kind + (p.here ? "" : " elsewhere") +
             "\" style=\"--c:" + probeColourHex(p.probe.id) + "\" data-id=\"" + std::to_string(p.probe.id) +
             "\"><title>" + esc(p.tooltip) + "</title>" + boxRect(k, "pbox-hi") +
             "<circle class=\"probe-mark\" cx=\"" + px(cx) + "\" cy=\"" + px(cz) +
             "\" r=\"7\"/><text class=\"id halo\" x=\"" + px(cx + 8) + "\" y=\"" + px(cz - 7) + "\">" +
             std::to_string(p.probe.id) + "</text></g>\n";
    }
    for (const PlanRoom& room : v.rooms)
        o += "<text class=\"room-count halo\" x=\"" + px(f.x(room.at.x)) + "\" y=\"" + px(f.z(room.at.y)) +
             "\" text-anchor=\"middle\">" + std::to_string(room.probes) +
             (room.probes == 1 ? " probe" : " probes") + "</text>\n";
    o += "<rect class=\"frame\" x=\"" + px(kLeft) + "\" y=\"" + px(kTop) + "\" width=\"" + px(f.w) +
         "\" height=\"" + px(f.h) + "\"/>\n";
    // Axes in metres and a scale bar: an artist reads distances off the plan.
    const double ya = kTop + f.h + 14, bar = scaleBarMetres(f);
    o += "<text x=\"" + px(kLeft) + "\" y=\"" + px(ya) + "\">x " + num(v.lo.x, 1) + "</text><text x=\"" +
         px(kLeft + f.w) + "\" y=\"" + px(ya) + "\" text-anchor=\"end\">" + num(v.hi.x, 1) +
         " m →</text><text x=\"" + px(kLeft - 4) + "\" y=\"" + px(kTop + 10) + "\" text-anchor=\"end\">z " +
         num(v.lo.y, 1) + "</text><text x=\"" + px(kLeft - 4) + "\" y=\"" + px(kTop + f.h) +
         "\" text-anchor=\"end\">" + num(v.hi.y, 1) + " ↓</text>\n";
    o += "<path class=\"bar\" d=\"M" + px(kLeft + f.w / 2 - bar * f.scale / 2) + " " + px(ya - 4) + "h" +
         px(bar * f.scale) + "\"/><text x=\"" + px(kLeft + f.w / 2) + "\" y=\"" + px(ya + 12) +
         "\" text-anchor=\"middle\">" + num(bar, bar < 1 ? 1 : 0) + " m</text>\n";
    const double ly = ya + 30;
    o += "<rect x=\"" + px(kLeft) + "\" y=\"" + px(ly - 9) + "\" width=\"14\" height=\"10\" fill=\"" + kWall +
         "\"/><text x=\"" + px(kLeft + 18) + "\" y=\"" + px(ly) +
         "\">walls</text><circle class=\"probe-key\" cx=\"" + px(kLeft + 70) + "\" cy=\"" + px(ly - 4) +
         "\" r=\"5\"/><text x=\"" + px(kLeft + 80) + "\" y=\"" + px(ly) +
         "\">probe and id</text><rect class=\"pbox\" style=\"--c:#444\" x=\"" + px(kLeft + 160) + "\" y=\"" +
         px(ly - 9) + "\" width=\"14\" height=\"10\"/><text x=\"" + px(kLeft + 178) + "\" y=\"" + px(ly) +
         "\">its projection box</text><rect class=\"importance\" x=\"" + px(kLeft + 300) + "\" y=\"" +
         px(ly - 9) + "\" width=\"14\" height=\"10\"/><text x=\"" + px(kLeft + 318) + "\" y=\"" + px(ly) +
         "\">importance</text><rect class=\"exclude\" x=\"" + px(kLeft + 390) + "\" y=\"" + px(ly - 9) +
         "\" width=\"14\" height=\"10\"/><text x=\"" + px(kLeft + 408) + "\" y=\"" + px(ly) +
         "\">excluded</text>\n";
    return o + "</svg>\n";
}

// --- Pixels ------------------------------------------------------------------------

namespace {

struct Canvas {
    int w, h;
    std::vector<unsigned char> rgb;
    void blend(int x, int y, glm::vec3 c, float a) {
        if (x < 0 || y < 0 || x >= w || y >= h) return;
        unsigned char* p = &rgb[(size_t(y) * w + x) * 3];
        for (int i = 0; i < 3; ++i)
            p[i] = (unsigned char)(a >= 1 ? c[i] : p[i] * (1 - a) + c[i] * a + 0.5f);
    }
    /// Even-odd scanline fill of a polygon in pixel coordinates, sampled at pixel centres.
    void fill(const std::vector<glm::dvec2>& poly, glm::vec3 c, float a = 1) {
        double y0 = 1e30, y1 = -1e30;
        for (const auto& p : poly)
            y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
        std::vector<double> xs;
        for (int y = std::max(0, int(std::floor(y0))); y <= std::min(h - 1, int(std::ceil(y1))); ++y) {
            const double sy = y + 0.5;
            xs.clear();
            for (size_t i = 0; i < poly.size(); ++i) {
                const glm::dvec2 u = poly[i], v = poly[(i + 1) % poly.size()];
                if ((u.y <= sy) != (v.y <= sy)) xs.push_back(u.x + (sy - u.y) / (v.y - u.y) * (v.x - u.x));
            }
            std::sort(xs.begin(), xs.end());
            for (size_t i = 0; i + 1 < xs.size(); i += 2)
                for (int x = std::max(0, int(std::ceil(xs[i] - 0.5)));
                     x <= std::min(w - 1, int(xs[i + 1] - 0.5)); ++x)
                    blend(x, y, c, a);
        }
    }
    void rect(double x0, double y0, double x1, double y1, glm::vec3 c, float a = 1) {
        fill({{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}, c, a);
    }
    /// A solid outline 2 px wide, centred on the rectangle's edges: the projection boxes.
    void outline(double x0, double y0, double x1, double y1, glm::vec3 c) {
        rect(x0 - 1, y0 - 1, x1 + 1, y0 + 1, c), rect(x0 - 1, y1 - 1, x1 + 1, y1 + 1, c);
        rect(x0 - 1, y0 + 1, x0 + 1, y1 - 1, c), rect(x1 - 1, y0 + 1, x1 + 1, y1 - 1, c);
    }
    void disc(double cx, double cy, double r, glm::vec3 c) {
        for (int y = int(cy - r - 1); y <= int(cy + r + 1); ++y)
            for (int x = int(cx - r - 1); x <= int(cx + r + 1); ++x)
                if (std::hypot(x + 0.5 - cx, y + 0.5 - cy) <= r) blend(x, y, c, 1);
    }
    /// Digits from a 3×5 font at `s` px per dot, with a white outline.
    void digits(const std::string& text, double x, double y, int s) {
        static const char* font[10] = {
            "111101101101111", "010110010010111", "111001111100111", "111001111001111", "101101111001001",
            "111100111001111", "111100111101111", "111001001001001", "111101111101111", "111101111001111"};
        for (int pass = 0; pass < 2; ++pass)
            for (size_t k = 0; k < text.size(); ++k) {
                if (text[k] < '0' || text[k] > '9') continue;
                const char* g = font[text[k] - '0'];
                for (int j = 0; j < 5; ++j)
                    for (int i = 0; i < 3; ++i)
                        if (g[j * 3 + i] == '1') {
                            const double gx = x + (k * 4 + i) * s, gy = y + j * s;
                            if (pass == 0)
                                rect(gx - 1, gy - 1, gx + s + 1, gy + s + 1, {255, 255, 255});
                            else
                                rect(gx, gy, gx + s, gy + s, {20, 20, 20});
                        }
            }
    }
};

} // namespace

std::vector<unsigned char> planRaster(const PlanView& v, int* width, int* height) {
    const Frame f = frameOf(v);
    Canvas c{int(std::ceil(f.width())), int(std::ceil(f.height())), {}};
    c.rgb.assign(size_t(c.w) * c.h * 3, 255);
    // The floor, row by row: most of the picture, so it gets the plain loop.
    for (int y = int(kTop); y < std::min(c.h, int(kTop + f.h)); ++y)
        for (int x = int(kLeft); x < std::min(c.w, int(kLeft + f.w)); ++x) {
            unsigned char* p = &c.rgb[(size_t(y) * c.w + x) * 3];
            p[0] = 247, p[1] = 247, p[2] = 242;
        }
    const auto box = [&](const Box& b, glm::vec3 col, float a) {
        c.rect(f.x(b.min.x), f.z(b.min.z), f.x(b.max.x), f.z(b.max.z), col, a);
    };
    for (const Box& b : v.importance)
        box(b, {89, 161, 79}, 0.25f);
    for (const Box& b : v.exclude)
        box(b, {200, 40, 40}, 0.25f);
    for (const Polygon& p : v.geometry) {
        std::vector<glm::dvec2> q;
        for (const glm::vec2& w : p)
            q.push_back({std::clamp(f.x(w.x), kLeft, kLeft + f.w), std::clamp(f.z(w.y), kTop, kTop + f.h)});
        c.fill(q, {61, 63, 69});
    }
    const std::vector<std::array<double, 4>> outlines = boxOutlines(f, v);
    for (size_t k = 0; k < v.probes.size(); ++k) {
        const std::array<double, 4>& r = outlines[k];
        c.outline(r[0], r[1], r[2], r[3], probeColour(v.probes[k].probe.id));
    }
    for (const PlanProbe& p : v.probes) {
        const double cx = f.x(p.probe.position.x), cz = f.z(p.probe.position.z);
        c.disc(cx, cz, 7, {0, 0, 0});
        c.disc(cx, cz, 5.5, p.here ? probeColour(p.probe.id) : glm::vec3(255, 255, 255));
        c.digits(std::to_string(p.probe.id), cx + 8, cz - 16, 2);
    }
    *width = c.w;
    *height = c.h;
    return c.rgb;
}

} // namespace pp::report
