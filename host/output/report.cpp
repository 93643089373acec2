// report.html (docs/report.md), in the order an artist reads it: the level seen from above
// (report_plan.cpp: walls cut from the scene, probes, boxes, volumes; one view per level button),
// the table of probes (where, box, error served, why), then per view four SVG pictures of the grid
// (gradient glyphs, candidates and probes, the luminance distance of figure 11, the error of
// docs/design.md#error), the run's numbers last. Each section is one function, called in order by
// page(). Every picture draws at most kMaxCells blocks of grid columns and groups its cells by
// colour step into one <path> each, so the page stays a few MB even for dense grids. One inline
// script switches the views; no external reference: it opens from the folder.
#include "output/report.hpp"

#include "core/atomic_file.hpp"
#include "core/image.hpp"
#include "core/parallel.hpp"
#include "output/outputs.hpp"
#include "output/report_bake.hpp"
#include "output/report_plan.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string_view>

namespace pp::report {
namespace {

constexpr int kMaxLevels = 12;     ///< slices shown; more levels are subsampled evenly
constexpr size_t kMaxCells = 2500; ///< blocks per picture (50×50)
constexpr int kSteps = 24;         ///< colour steps of every scale
constexpr double kPlotPx = 400;    ///< side of a picture's plot area
constexpr double kMaxCellPx = 40;  ///< cell size of a small grid
constexpr double kLeft = 46, kTop = 16, kRight = 20, kBottom = 72;

// --- Text --------------------------------------------------------------------

std::string esc(std::string_view s) {
    std::string o;
    for (char c : s) {
        switch (c) {
        case '&':
            o += "&amp;";
            break;
        case '<':
            o += "&lt;";
            break;
        case '>':
            o += "&gt;";
            break;
        case '"':
            o += "&quot;";
            break;
        case '\'':
            o += "&#39;";
            break;
        default:
            o += c;
        }
    }
    return o;
}

std::string num(double v, int digits) {
    char b[64];
    std::snprintf(b, sizeof b, "%.*f", digits, v);
    return b;
}

/// SVG coordinates: one decimal, "12" rather than "12.0".
std::string px(double v) {
    std::string s = num(std::round(v * 10) / 10, 1);
    if (s.size() > 2 && s.compare(s.size() - 2, 2, ".0") == 0) s.resize(s.size() - 2);
    return s == "-0" ? "0" : s;
}

std::string vec3(glm::vec3 v) {
    return "(" + num(v.x, 2) + ", " + num(v.y, 2) + ", " + num(v.z, 2) + ")";
}

/// Cells are HTML already; the caller escapes what came from outside.
std::string table(const std::vector<std::string>& head, const std::vector<std::vector<std::string>>& rows) {
    std::string o = "<table><tr>";
    for (const auto& h : head)
        o += "<th>" + h + "</th>";
    o += "</tr>\n";
    for (const auto& row : rows) {
        o += "<tr>";
        for (const auto& c : row)
            o += "<td>" + c + "</td>";
        o += "</tr>\n";
    }
    return o + "</table>\n";
}

std::string svgText(double x, double y, const std::string& html, const std::string& attrs = "") {
    return "<text x=\"" + px(x) + "\" y=\"" + px(y) + "\"" + (attrs.empty() ? "" : " " + attrs) + ">" + html +
           "</text>\n";
}

// --- Colour scales -----------------------------------------------------------

struct Rgb {
    double r, g, b;
};

/// Piecewise linear through a few samples of matplotlib's perceptual maps.
Rgb ramp(const std::vector<Rgb>& stops, double t) {
    t = std::clamp(t, 0.0, 1.0) * double(stops.size() - 1);
    const size_t i = std::min(size_t(t), stops.size() - 2);
    const double f = t - double(i);
    const Rgb &a = stops[i], &b = stops[i + 1];
    return {a.r + (b.r - a.r) * f, a.g + (b.g - a.g) * f, a.b + (b.b - a.b) * f};
}
const std::vector<Rgb> kInferno = {{0, 0, 4},     {40, 11, 84},   {101, 21, 110}, {159, 42, 99},
                                   {212, 72, 66}, {245, 125, 21}, {250, 193, 39}, {252, 255, 164}};
const std::vector<Rgb> kViridis = {{68, 1, 84},    {70, 50, 127},  {54, 92, 141},  {39, 127, 142},
                                   {31, 161, 135}, {74, 194, 109}, {159, 218, 58}, {253, 231, 37}};

struct Scale {
    double lo = 0, hi = 0;
    const std::vector<Rgb>* map = &kViridis;
    std::string label; ///< HTML

    int step(double v) const {
        if (!std::isfinite(v) || hi <= lo) return 0;
        return std::clamp(int((v - lo) / (hi - lo) * kSteps), 0, kSteps - 1);
    }
    std::string colour(int step) const {
        const Rgb c = ramp(*map, (step + 0.5) / kSteps);
        char b[8];
        std::snprintf(b, sizeof b, "#%02x%02x%02x", int(c.r + 0.5), int(c.g + 0.5), int(c.b + 0.5));
        return b;
    }
};

Scale scaleOf(const std::vector<double>& values, const std::vector<Rgb>& map, std::string label) {
    Scale s{0, 0, &map, std::move(label)};
    bool any = false;
    for (double v : values)
        if (std::isfinite(v))
            s.lo = any ? std::min(s.lo, v) : v, s.hi = any ? std::max(s.hi, v) : v, any = true;
    return s;
}

// --- Views: which valid points each block of a picture covers ----------------

struct View {
    std::string title; ///< HTML
    int level = -1;    ///< grid y, -1 for the top view
    int stride = 1, bx = 0, bz = 0;
    std::vector<std::vector<uint32_t>> blocks; ///< valid indices per block, bz rows of bx
};

View makeView(const PlacementResult& r, int level) {
    View v;
    v.level = level;
    const glm::ivec3 d = r.grid.dims;
    while (size_t((d.x + v.stride - 1) / v.stride) * size_t((d.z + v.stride - 1) / v.stride) > kMaxCells)
        ++v.stride;
    v.bx = (d.x + v.stride - 1) / v.stride;
    v.bz = (d.z + v.stride - 1) / v.stride;
    v.blocks.resize(size_t(v.bx) * v.bz);
    for (uint32_t i = 0; i < r.validGrid.size(); ++i) {
        const glm::ivec3 c = r.grid.coords(r.validGrid[i]);
        if (level < 0 || c.y == level) v.blocks[size_t(c.z / v.stride) * v.bx + c.x / v.stride].push_back(i);
    }
    v.title = level < 0 ? std::string("Top view (all levels)")
                        : "Level " + std::to_string(level) +
                              ", y = " + num(r.grid.min.y + r.grid.spacing * level, 2) + " m";
    return v;
}

// --- One picture of one view -------------------------------------------------

class Picture {
  public:
    Picture(const PlacementResult& r, const View& v) : r_(r), v_(v) {
        // About kPlotPx square; a long thin level may stretch to twice that.
        const glm::ivec3 d = glm::max(r.grid.dims, glm::ivec3(1));
        cell_ = std::min({2 * kPlotPx / std::max(d.x, d.z), kPlotPx / std::min(d.x, d.z), kMaxCellPx});
        w_ = r.grid.dims.x * cell_;
        h_ = r.grid.dims.z * cell_;
    }
    /// World x/z to picture pixels; grid point i sits at the centre of its cell.
    double x(double wx) const { return kLeft + ((wx - r_.grid.min.x) / r_.grid.spacing + 0.5) * cell_; }
    double z(double wz) const { return kTop + ((wz - r_.grid.min.z) / r_.grid.spacing + 0.5) * cell_; }
    double cell() const { return cell_; }
    bool inView(glm::vec3 p) const {
        return v_.level < 0 || std::lround((p.y - r_.grid.min.y) / r_.grid.spacing) == v_.level;
    }

    /// Calls f(block points, x0, z0, width, height) for every non-empty block.
    template <class F> void forBlocks(F f) const {
        const double s = v_.stride * cell_;
        for (int j = 0; j < v_.bz; ++j)
            for (int i = 0; i < v_.bx; ++i) {
                const auto& pts = v_.blocks[size_t(j) * v_.bx + i];
                if (pts.empty()) continue;
                const double x0 = kLeft + i * s, z0 = kTop + j * s;
                f(pts, x0, z0, std::min(s, kLeft + w_ - x0), std::min(s, kTop + h_ - z0));
            }
    }
    /// Rounds the corners, not the sides, so that neighbouring cells leave no seam.
    static std::string rectPath(double x0, double z0, double w, double h) {
        const auto r = [](double v) { return std::round(v * 10) / 10; };
        const double rw = r(x0 + w) - r(x0), rh = r(z0 + h) - r(z0);
        return "M" + px(x0) + " " + px(z0) + "h" + px(rw) + "v" + px(rh) + "h" + px(-rw) + "z";
    }
    /// Cells coloured by a scale, one path per colour step.
    void cells(const Scale& s, const std::function<double(const std::vector<uint32_t>&)>& value) {
        std::vector<std::string> d(kSteps);
        forBlocks([&](const auto& pts, double x0, double z0, double w, double h) {
            d[s.step(value(pts))] += rectPath(x0, z0, w, h);
        });
        for (int k = 0; k < kSteps; ++k)
            if (!d[k].empty())
                body += "<path class=\"cells\" fill=\"" + s.colour(k) + "\" d=\"" + d[k] + "\"/>\n";
    }
    void background(const char* fill) {
        std::string d;
        forBlocks(
            [&](const auto&, double x0, double z0, double w, double h) { d += rectPath(x0, z0, w, h); });
        if (!d.empty())
            body += std::string("<path class=\"cells\" fill=\"") + fill + "\" d=\"" + d + "\"/>\n";
    }
    void note(const std::string& html) { body += svgText(kLeft + 6, kTop + 16, html, "class=\"note\""); }

    /// Frame, axes in metres, the legend of one scale (or none), and the <svg> around it all.
    std::string finish(const Scale* legend, const std::string& caption) const {
        // Wide enough for the legend even when the grid is narrow.
        const double W = kLeft + std::max(w_, 330.0) + kRight, H = kTop + h_ + kBottom;
        const Grid& g = r_.grid;
        const double x1 = g.min.x + g.spacing * (g.dims.x - 1), z1 = g.min.z + g.spacing * (g.dims.z - 1);
        std::string o = "<figure><svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + px(W) +
                        "\" height=\"" + px(H) + "\" viewBox=\"0 0 " + px(W) + " " + px(H) + "\">\n" + body;
        o += "<rect class=\"frame\" x=\"" + px(kLeft) + "\" y=\"" + px(kTop) + "\" width=\"" + px(w_) +
             "\" height=\"" + px(h_) + "\"/>\n";
        const double ya = kTop + h_ + 14;
        const std::string end = "text-anchor=\"end\"";
        o += svgText(x(g.min.x), ya, num(g.min.x, 2)) + svgText(x(x1), ya, num(x1, 2), end) +
             svgText(kLeft + w_ / 2, ya + 13, "x (m) →", "text-anchor=\"middle\"");
        o += svgText(kLeft - 4, z(g.min.z) + 4, num(g.min.z, 2), end) +
             svgText(kLeft - 4, z(z1) + 4, num(z1, 2), end) +
             svgText(kLeft - 4, kTop + h_ / 2, "z (m)", end) +
             svgText(kLeft - 14, kTop + h_ / 2 + 14, "↓", end);
        if (legend) {
            const double ly = ya + 22, lw = 240.0 / kSteps;
            for (int k = 0; k < kSteps; ++k)
                o += "<rect x=\"" + px(kLeft + k * lw) + "\" y=\"" + px(ly) + "\" width=\"" + px(lw + 0.3) +
                     "\" height=\"10\" fill=\"" + legend->colour(k) + "\"/>";
            o += "\n" + svgText(kLeft, ly + 24, num(legend->lo, 2)) +
                 svgText(kLeft + 240, ly + 24, num(legend->hi, 2), end) +
                 svgText(kLeft + 246, ly + 9, legend->label);
        }
        return o + "</svg><figcaption>" + caption + "</figcaption></figure>\n";
    }

    std::string body;

  private:
    const PlacementResult& r_;
    const View& v_;
    double cell_ = 1, w_ = 0, h_ = 0;
};

/// Index of the block point with the most flux: what the glyph of a block shows.
uint32_t brightest(const PlacementResult& r, const std::vector<uint32_t>& pts) {
    uint32_t best = pts.front();
    for (uint32_t p : pts)
        if (r.flux[p] > r.flux[best]) best = p;
    return best;
}

// (a) gradient glyphs: a wedge pointing along g projected onto x–z, coloured by log2 flux.
std::string glyphPicture(const PlacementResult& r, const View& v, const Scale& flux) {
    Picture pic(r, v);
    pic.background("#8a8a8a");
    const bool haveField = r.field.size() == 3 * r.validGrid.size() && r.flux.size() == r.validGrid.size();
    if (!haveField) pic.note("no light field in this run");
    std::vector<std::string> d(kSteps);
    if (haveField)
        pic.forBlocks([&](const auto& pts, double x0, double z0, double w, double h) {
            const uint32_t p = brightest(r, pts);
            const double gx = r.field[3 * p], gy = r.field[3 * p + 1], gz = r.field[3 * p + 2];
            const double cx = x0 + w / 2, cz = z0 + h / 2;
            const double len = std::hypot(gx, gz), s = std::min(w, h);
            std::string& path = d[flux.step(r.flux[p] > 0 ? std::log2(r.flux[p]) : flux.lo)];
            if (gx == 0 && gy == 0 && gz == 0) {
                path +=
                    Picture::rectPath(cx - s * 0.12, cz - s * 0.12, s * 0.24, s * 0.24); // isotropic: a dot
                return;
            }
            // Mostly vertical light still gets a visible wedge, in the horizontal direction it has.
            const double ux = len > 1e-6 ? gx / len : 1, uz = len > 1e-6 ? gz / len : 0;
            const double half = 0.45 * s * std::max(len, 0.25), wide = 0.16 * s;
            path += "M" + px(cx - ux * half - uz * wide) + " " + px(cz - uz * half + ux * wide) + "L" +
                    px(cx + ux * half) + " " + px(cz + uz * half) + "L" + px(cx - ux * half + uz * wide) +
                    " " + px(cz - uz * half - ux * wide) + "z";
        });
    for (int k = 0; k < kSteps; ++k)
        if (!d[k].empty()) pic.body += "<path fill=\"" + flux.colour(k) + "\" d=\"" + d[k] + "\"/>\n";
    return pic.finish(&flux,
                      "(a) light direction g (wedges point towards the light), colour: log<sub>2</sub> flux");
}

// (b) candidates (small squares; hollow when dropped) and final probes with their influence boxes.
std::string probePicture(const PlacementResult& r, const View& v) {
    Picture pic(r, v);
    pic.background("#e6e6e6");
    const Grid& g = r.grid;
    const double y = g.min.y + g.spacing * v.level, m = std::clamp(pic.cell() * 0.5, 2.0, 6.0);
    for (const PlacedProbe& p : r.probes)
        if (v.level < 0 ||
            (p.influenceMin.y <= y + 0.01f * g.spacing && p.influenceMax.y >= y - 0.01f * g.spacing))
            pic.body += "<rect class=\"" +
                        std::string(p.source == ProbeSource::Existing ? "infl existing" : "infl") +
                        "\" x=\"" + px(pic.x(p.influenceMin.x)) + "\" y=\"" + px(pic.z(p.influenceMin.z)) +
                        "\" width=\"" + px((p.influenceMax.x - p.influenceMin.x) / g.spacing * pic.cell()) +
                        "\" height=\"" + px((p.influenceMax.z - p.influenceMin.z) / g.spacing * pic.cell()) +
                        "\"/>\n";
    std::string kept, dropped;
    const size_t n = r.candidates.point.size(), every = n / (2 * kMaxCells) + 1;
    for (size_t c = 0; c < n; c += every) {
        const glm::vec3 p = g.position(r.validGrid[r.candidates.point[c]]);
        if (!pic.inView(p)) continue;
        const bool drop = c < r.candidateCluster.size() && r.candidateCluster[c] < 0;
        (drop ? dropped : kept) += Picture::rectPath(pic.x(p.x) - m / 2, pic.z(p.z) - m / 2, m, m);
    }
    if (!kept.empty()) pic.body += "<path class=\"cand\" d=\"" + kept + "\"/>\n";
    if (!dropped.empty()) pic.body += "<path class=\"cand dropped\" d=\"" + dropped + "\"/>\n";
    if (every > 1) pic.note("1 in " + std::to_string(every) + " candidates shown");
    for (size_t k = 0; k < r.probes.size(); ++k) {
        const PlacedProbe& p = r.probes[k];
        if (!pic.inView(p.position)) continue;
        const double cx = pic.x(p.position.x), cz = pic.z(p.position.z);
        pic.body += "<circle class=\"" +
                    std::string(p.source == ProbeSource::Existing ? "probe existing"
                                : p.source == ProbeSource::Refine ? "probe refine"
                                                                  : "probe") +
                    "\" cx=\"" + px(cx) + "\" cy=\"" + px(cz) + "\" r=\"6\"/>";
        pic.body += svgText(cx + 7, cz - 6, std::to_string(k), "class=\"id\"");
    }
    return pic.finish(nullptr, "(b) candidates (■ kept, □ dropped), probes (● auto, ◯ existing) with id and "
                               "influence box");
}

// (c), (d): one value per valid point, a block shows the mean (d_L) or the max (e).
std::string fieldPicture(const PlacementResult& r, const View& v, const std::vector<double>& values,
                         const Scale& s, bool worst, int mark, const std::string& caption) {
    Picture pic(r, v);
    if (values.size() != r.validGrid.size() || values.empty()) {
        pic.background("#f2f2f2");
        pic.note("not computed in this run");
        return pic.finish(nullptr, caption);
    }
    pic.cells(s, [&](const std::vector<uint32_t>& pts) {
        double acc = worst ? values[pts.front()] : 0;
        for (uint32_t p : pts)
            acc = worst ? std::max(acc, values[p]) : acc + values[p];
        return worst ? acc : acc / double(pts.size());
    });
    for (size_t k = 0; k < r.probes.size(); ++k) {
        if (!pic.inView(r.probes[k].position) && int(k) != mark) continue;
        const double cx = pic.x(r.probes[k].position.x), cz = pic.z(r.probes[k].position.z);
        pic.body += "<circle class=\"" + std::string(int(k) == mark ? "mark" : "small") + "\" cx=\"" +
                    px(cx) + "\" cy=\"" + px(cz) + "\" r=\"" + (int(k) == mark ? "7" : "3.5") + "\"/>";
        if (int(k) == mark) pic.body += svgText(cx + 8, cz - 7, std::to_string(k), "class=\"id halo\"");
    }
    return pic.finish(&s, caption);
}

// --- Page sections -----------------------------------------------------------

// A count of the stages, or (a result put together by hand, with no counts) the fallback.
size_t count(size_t value, size_t fallback) {
    return value ? value : fallback;
}

std::string summary(const PlacementResult& r) {
    const size_t grid = count(r.counts.gridPoints, r.grid.size()),
                 cands = count(r.counts.candidates, r.candidates.point.size());
    const double pct = grid ? 100.0 * double(cands) / double(grid) : 0;
    return table(
        {"Scene", "# grid", "# valid", "# candidates", "# final", "t tracing + clustering (s)",
         "t rendering (s)"},
        {{esc(r.sceneName), std::to_string(grid), std::to_string(count(r.counts.valid, r.validGrid.size())),
          std::to_string(cands) + " (" + num(pct, 1) + "%)",
          std::to_string(count(r.counts.finalProbes, r.probes.size())),
          num(r.seconds("tracing") + r.seconds("clustering"), 2), num(r.seconds("render"), 2)}});
}

std::string timings(const PlacementResult& r) {
    double total = 0;
    for (const auto& t : r.times)
        total += t.seconds;
    std::vector<std::vector<std::string>> rows;
    for (const auto& t : r.times)
        rows.push_back(
            {esc(t.stage), num(t.seconds, 3), total > 0 ? num(100 * t.seconds / total, 1) + "%" : "–"});
    rows.push_back({"<b>total</b>", "<b>" + num(total, 3) + "</b>", ""});
    return table({"stage", "seconds", "share"}, rows);
}

std::string errors(const PlacementResult& r) {
    const auto row = [](const char* name, const ErrorStats& s) {
        return std::vector<std::string>{name, num(s.mean, 4), num(s.p95, 4), num(s.max, 4)};
    };
    std::string o = table({"e(x)", "mean", "p95", "max"},
                          {row("prefiltered (cosine lobe, exponent 8)", r.evaluation.stats),
                           row("raw maps", r.evaluation.statsRaw)});
    if (r.errorBeforeLloyd < 0) return o + "<p>Lloyd refinement did not run.</p>\n";
    return o + "<p>Lloyd refinement: mean e " + num(r.errorBeforeLloyd, 4) + " before, " +
           num(r.evaluation.stats.mean, 4) + " after, " + std::to_string(r.lloydRounds) + " rounds.</p>\n";
}

const char* kStyle = R"(<style>
body{font:14px/1.4 system-ui,sans-serif;margin:1.5em;color:#222}
table{border-collapse:collapse;margin:.5em 0 1em}th,td{border:1px solid #ccc;padding:2px 8px;text-align:left}
th{background:#f0f0f0}.pics{display:flex;flex-wrap:wrap;gap:12px}figure{margin:0}
figcaption{max-width:440px;font-size:12px}svg text{font:11px sans-serif;fill:#222}
.frame{fill:none;stroke:#444}.cells{shape-rendering:crispEdges}.note{fill:#a00}.cand{fill:#1f5fbf}.dropped{fill:none;stroke:#777}
.probe{fill:#f28e2b;stroke:#000;stroke-width:1.5}.probe.existing{fill:#fff;stroke:#7b3294;stroke-dasharray:3 2}.probe.refine{fill:#59a14f}
.infl{fill:none;stroke:#f28e2b;stroke-dasharray:4 3}.infl.existing{stroke:#7b3294}
.mark{fill:none;stroke:#fff;stroke-width:3}.small{fill:none;stroke:#fff;stroke-width:1}
svg text.id{font-weight:bold}.halo{paint-order:stroke;stroke:#fff;stroke-width:3}
details{margin:.5em 0}summary{font-weight:bold;cursor:pointer}
.tabs{display:flex;flex-wrap:wrap;gap:4px;margin:.5em 0}.tabs button{font:inherit;padding:3px 10px;border:1px solid #bbb;background:#f4f4f4;cursor:pointer;border-radius:3px}
.tabs button.on{background:#2f4b7c;color:#fff;border-color:#2f4b7c}.view>h2,.view-pics>h3{margin:.3em 0}
svg.plan .floor{fill:#f7f7f2}svg.plan .geometry{fill-rule:nonzero}svg.plan .importance{fill:#59a14f;fill-opacity:.25;stroke:#59a14f}
svg.plan .exclude{fill:#c82828;fill-opacity:.25;stroke:#c82828}svg.plan .pbox{fill:none;stroke:var(--c);stroke-width:2}
svg.plan .pbox-hi{fill:none;stroke:none;pointer-events:none}svg.plan g.probe:hover .pbox-hi{stroke:var(--c);stroke-width:4}
svg.plan .probe-mark{fill:var(--c);stroke:#000;stroke-width:1.5;cursor:help}svg.plan .existing .probe-mark{stroke:#7b3294;stroke-width:3;stroke-dasharray:3 2}
svg.plan .near-surface{fill:none;stroke:#d00;stroke-width:3;stroke-dasharray:4 2}svg.plan .room-count{font-size:13px;fill:#333;font-style:italic}
svg.plan .refine .probe-mark{stroke:#2a7a2a;stroke-width:3}svg.plan .elsewhere .probe-mark{fill:#fff;stroke-dasharray:2 2}
svg.plan .probe-key{fill:#1f77b4;stroke:#000}svg.plan .bar{stroke:#222;stroke-width:2}svg.plan text.id{font-size:13px}
</style>)";

// Switches the views (all levels, each slice); records script errors and console.error calls into
// the page (data-errors on <html>) so that a headless browser test can see them.
const char* kScript = R"(<script>
window.ppErrors=[];function ppError(m){window.ppErrors.push(String(m));
document.documentElement.setAttribute('data-errors',window.ppErrors.join(' | '));}
window.addEventListener('error',function(e){ppError(e.message);});
var ppConsoleError=console.error;console.error=function(){ppError(Array.prototype.join.call(arguments,' '));
ppConsoleError.apply(console,arguments);};
function ppShow(i){['.view','.view-pics'].forEach(function(c){document.querySelectorAll(c).forEach(function(v,k){v.hidden=k!==i;});});
document.querySelectorAll('.tabs button').forEach(function(b,k){b.classList.toggle('on',k===i);});}
document.addEventListener('DOMContentLoaded',function(){document.querySelectorAll('.tabs button').forEach(function(b,k){
b.addEventListener('click',function(){ppShow(k);});});ppShow(0);document.documentElement.setAttribute('data-ready','1');});
</script>)";

} // namespace

std::string bakedName(size_t k) {
    char b[32];
    std::snprintf(b, sizeof b, "probes/%03zu.exr", k);
    return b;
}

namespace {

/// The slices shown: every level, or kMaxLevels of them evenly spaced.
std::vector<int> shownLevels(const PlacementResult& r) {
    const int ny = r.grid.dims.y, shown = std::min(ny, kMaxLevels);
    std::vector<int> levels;
    for (int i = 0; i < shown; ++i)
        levels.push_back(shown == 1 ? 0 : int(std::lround(double(i) * (ny - 1) / (shown - 1))));
    return levels;
}

/// probes.json read back: the report shows the boxes an export writes (projection, else influence).
ProbesFile probeRecords(const PlacementResult& r) {
    return parseProbesFile(probesJson(r, ""), "probes.json");
}

// --- The page, section by section (docs/report.md): page() calls them in this order ---------------

/// The heading and one line of what came out, then the level buttons.
std::string headSection(const PlacementResult& r, const std::vector<PlanView>& plans) {
    std::string o = "<h1>Probe placement: " + esc(r.sceneName) + "</h1>\n<p>" +
                    std::to_string(r.probes.size()) +
                    " probes; error e (0: the probe shows what the point sees, 1: nothing alike): mean " +
                    num(r.evaluation.stats.mean, 3) + ", p95 " + num(r.evaluation.stats.p95, 3) +
                    ". Seen from above: x to the right, z down. Hover a probe for its numbers; the buttons "
                    "switch levels.";
    o += " See docs/report.md.</p>\n<nav class=\"tabs\">";
    for (const PlanView& v : plans)
        o += "<button type=\"button\">" + esc(v.title) + "</button>";
    return o + "</nav>\n";
}

/// The level seen from above, one view per button (class "view"; the script shows one).
std::string topViewSection(const PlacementResult& r, const std::vector<PlanView>& plans) {
    std::string o;
    const int ny = r.grid.dims.y;
    for (size_t i = 0; i < plans.size(); ++i) {
        o += "<section class=\"view\" id=\"view-" + std::to_string(i) + "\"><h2>" + esc(plans[i].title) +
             "</h2>\n" + planSvg(plans[i], i == 0 ? "plan-all" : "plan-" + std::to_string(i)) +
             "<p>Walls: the scene cut at " +
             (plans[i].level < 0 ? std::string("every level shown") : "this height") +
             ". Each probe's projection box (the box an engine projects onto) is a thin line in the probe's "
             "colour, drawn just inside the box so that it runs beside the walls. Also as " +
             pngName(i) + ".";
        if (i == 0 && int(plans.size()) - 1 < ny)
            o += " The grid has " + std::to_string(ny) + " levels; " + std::to_string(plans.size() - 1) +
                 ", evenly spaced, are shown.";
        o += "</p>\n</section>\n";
    }
    return o;
}

/// Why probe p stands where it does, in an artist's words.
std::string whyPlaced(const PlacedProbe& p) {
    const std::string cluster = "cluster " + std::to_string(p.cluster);
    switch (p.representative) {
    case Representative::Medoid:
        return cluster +
               ": the point whose view best matches its region (the points whose light flows there)";
    case Representative::Mean:
        return cluster + ": the mean position of the region's sinks";
    case Representative::Lloyd:
        return cluster + ", moved to the point that best matches the points it serves";
    case Representative::Room:
        return "room " + std::to_string(p.room) +
               "'s probe: of the sites that serve the room nearly best, the one nearest its middle (a "
               "further probe stands only where it lowers the room's error by the room gain)" +
               (p.cluster >= 0 ? "; in " + cluster + "'s region" : "");
    case Representative::Refine:
        return "added where the error stayed above the refinement threshold";
    case Representative::Existing:
        return "your existing probe (scene file)";
    case Representative::Artist:
        return "your edit (edits file)";
    }
    return toString(p.source);
}

/// What an artist needs of each probe: where, its box, how well it serves, why it is there.
/// `records`: probes.json read back, for the projection box an export writes.
std::string probeTableSection(const PlacementResult& r, const ProbesFile& records) {
    std::vector<double> errSum(r.probes.size(), 0);
    std::vector<size_t> errN(r.probes.size(), 0);
    for (size_t i = 0; i < r.evaluation.assigned.size() && i < r.evaluation.error.size(); ++i) {
        const uint32_t a = r.evaluation.assigned[i];
        if (a < errSum.size()) errSum[a] += r.evaluation.error[i], ++errN[a];
    }
    std::vector<std::vector<std::string>> rows;
    for (size_t k = 0; k < r.probes.size(); ++k) {
        const PlacedProbe& p = r.probes[k];
        std::string room = p.room >= 0 ? "room " + std::to_string(p.room) : "";
        if (p.clearance < r.probeClearance)
            room += (room.empty() ? "" : ", ") + num(p.clearance, 2) +
                    " m from a surface (nearer than the clearance)";
        std::string box = "–";
        if (k < records.probes.size()) {
            const ProbeRecord& q = records.probes[k];
            box = vec3(q.projection.min) + " – " + vec3(q.projection.max) +
                  (q.fittedProjection ? "" : " (the influence box)");
        }
        const std::string served =
            errN[k] ? num(errSum[k] / double(errN[k]), 3) + " over " + std::to_string(errN[k]) + " points"
                    : "–";
        const std::string baked = bakedCell(r, k);
        rows.push_back({std::to_string(k), (room.empty() ? "" : esc(room) + ", ") + vec3(p.position), box,
                        served, esc(whyPlaced(p)), baked});
    }
    return "<h2>Probes</h2>\n" + table({"id", "room, position (m)", "projection box (m)",
                                        "error served (mean e)", "why it is here", "baked"},
                                       rows);
}

/// Under the table, per view, the four pictures of the grid (class "view-pics", switched with the
/// views above).
std::string picturesSection(const PlacementResult& r, const std::vector<PlanView>& plans) {
    // The scales, shared by every view so that slices compare.
    std::vector<double> logFlux, lum(r.lumDistance.begin(), r.lumDistance.end());
    for (float f : r.flux)
        logFlux.push_back(f > 0 ? std::log2(double(f)) : NAN);
    const Scale flux = scaleOf(logFlux, kInferno, "log₂ flux");
    Scale dl = scaleOf(lum, kViridis, "d<tspan font-style=\"italic\">L</tspan> (stops)");
    Scale err = scaleOf(r.evaluation.error, kInferno, "e(x)");
    dl.lo = err.lo = 0;
    const int mark = r.lumDistanceProbe;
    const std::string dlCaption = "(c) luminance distance to probe " +
                                  (mark >= 0 ? std::to_string(mark) : "–") +
                                  " (figure 11 of the paper), block mean";
    std::string o = "<h2>The grid: light, candidates, distance, error</h2>\n";
    for (size_t i = 0; i < plans.size(); ++i) {
        const View v = makeView(r, plans[i].level);
        o += "<section class=\"view-pics\"><h3>" + esc(plans[i].title) + "</h3>\n";
        if (v.stride > 1)
            o += "<p>The pictures draw blocks of " + std::to_string(v.stride) + "×" +
                 std::to_string(v.stride) + " grid columns.</p>\n";
        o += "<div class=\"pics\">\n" + glyphPicture(r, v, flux) + probePicture(r, v);
        o += fieldPicture(r, v, lum, dl, false, mark, dlCaption);
        o += fieldPicture(r, v, r.evaluation.error, err, true, -1,
                          "(d) error e(x), block max; circles: probes");
        o += "</div>\n</section>\n";
    }
    return o + "<p>All levels: per column the brightest point for (a), all points of the column for (b), the "
               "mean d<i>L</i> for (c), the largest e for (d).</p>\n";
}

/// Last: the run's device, the paper's Table 1, counts, timings, the error, what was skipped, the
/// parameters.
std::string runSection(const PlacementResult& r) {
    std::string o = "<h2>The run</h2>\n<p>Device: " + esc(r.device) + ".";
    if (r.peakRssBytes > 0)
        o += " Peak memory " + num(double(r.peakRssBytes) / (1 << 20), 1) + " MiB, probe pixels at most " +
             num(double(r.peakPixelBytes) / (1 << 20), 1) + " MiB at once.";
    o += "</p>\n";
    o += "<h2>Error</h2>\n" + errors(r);
    o += "<h2>Summary</h2>\n" + summary(r);
    o += "<h2>Timings</h2>\n" + timings(r);
    std::vector<std::vector<std::string>> counts;
    const nlohmann::json countsJson = toJson(r.counts);
    for (const auto& [k, v] : countsJson.items())
        counts.push_back({esc(k), std::to_string(v.get<size_t>())});
    o += "<h2>Counts</h2>\n" + table({"what", "count"}, counts);
    std::vector<std::vector<std::string>> skipped;
    for (const auto& s : r.skipped)
        skipped.push_back({esc(s.what), esc(s.why)});
    o += "<h2>Skipped</h2>\n" +
         (skipped.empty() ? "<p>Nothing was skipped.</p>\n" : table({"what", "why"}, skipped));
    std::vector<std::vector<std::string>> params;
    for (const auto& [k, v] : r.parameters)
        params.push_back({esc(k), esc(v)});
    return o + "<h2>Parameters</h2>\n" + table({"parameter", "value"}, params);
}

/// The page: what an artist needs first (the top view, the probes), the pictures of the grid, the
/// run's numbers last.
std::string page(const PlacementResult& r, const ProbesFile& records, const std::vector<PlanView>& plans) {
    std::string o = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>probeplace: " +
                    esc(r.sceneName) + "</title>\n" + kStyle + kScript + "</head><body>\n";
    o += headSection(r, plans);
    o += topViewSection(r, plans);
    o += probeTableSection(r, records);
    o += picturesSection(r, plans);
    o += runSection(r);
    return o + "</body></html>\n";
}

} // namespace

std::string html(const PlacementResult& r, const Scene* scene) {
    const ProbesFile records = probeRecords(r);
    return page(r, records, planViews(r, records, scene, shownLevels(r)));
}

std::string pngName(size_t view) {
    char b[32];
    std::snprintf(b, sizeof b, "report/%03zu.png", view);
    return b;
}

void write(const std::filesystem::path& dir, const PlacementResult& r, const Scene* scene) {
    const ProbesFile records = probeRecords(r);
    const std::vector<PlanView> plans = planViews(r, records, scene, shownLevels(r));
    std::filesystem::create_directories(dir / "report");
    parallelFor(plans.size(), 0, [&](size_t begin, size_t end) {
        for (size_t i = begin; i < end; ++i) {
            int w = 0, h = 0;
            const std::vector<unsigned char> rgb = planRaster(plans[i], &w, &h);
            writeRgb8(dir / pngName(i), w, h, rgb);
        }
    });
    writeBakedPictures(dir, r);
    writeFileAtomic(dir / "report.html", page(r, records, plans));
}

} // namespace pp::report
