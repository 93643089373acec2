// report.html (docs/report.md): names of the baked files, a page that stands
// alone (no external reference), one SVG per picture, escaped scene names,
// every count and probe on it, and a bounded size for a dense grid.
#include <cmath>
#include <string>

#include <catch2/catch.hpp>

#include <filesystem>
#include <unistd.h>

#include "core/image.hpp"
#include "output/report.hpp"
#include "output/report_plan.hpp"
#include "scene/shapes.hpp"

using namespace pp;

namespace {

size_t occurrences(const std::string& s, const std::string& what) {
    size_t n = 0;
    for (size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + what.size()))
        ++n;
    return n;
}

/// All points valid, light pointing to the corner (nx-1, ny-1, nz-1), two probes, a few candidates.
PlacementResult synthetic(glm::ivec3 dims, std::string name = "two probes") {
    PlacementResult r;
    r.sceneName = std::move(name);
    r.device = "reference";
    r.grid.min = {0.25f, 0.25f, 0.25f};
    r.grid.spacing = 0.5f;
    r.grid.dims = dims;
    r.grid.state.assign(r.grid.size(), PointState::Valid);
    const size_t n = r.grid.size();
    const glm::vec3 corner = r.grid.position(n - 1);
    for (uint32_t g = 0; g < n; ++g) {
        r.validGrid.push_back(g);
        const glm::vec3 d = corner - r.grid.position(g);
        const glm::vec3 u =
            glm::length(d) > 0 ? glm::normalize(d) : glm::vec3(0.0f); // the corner is isotropic
        r.field.insert(r.field.end(), {u.x, u.y, u.z});
        r.flux.push_back(1.0f / (1.0f + glm::dot(d, d)));
    }
    for (uint32_t c : {uint32_t(n - 1), uint32_t(n - 2), uint32_t(0)}) {
        r.candidates.point.push_back(c);
        r.candidates.particles.push_back(3);
    }
    r.candidateCluster = {0, 0, -1};
    PlacedProbe a, b;
    a.position = r.grid.position(n - 1);
    a.point = int32_t(n - 1);
    a.cluster = 0;
    b.position = r.grid.position(0);
    b.source = ProbeSource::Existing;
    b.representative = Representative::Existing;
    b.point = 0;
    a.room = b.room = 0;
    a.clearance = 1.0f, b.clearance = 0.2f; // b nearer a surface than the clearance
    r.probeClearance = 0.5f;
    r.evaluation.stats = {0.1, 0.3, 0.5};
    r.evaluation.statsRaw = {0.2, 0.4, 0.6};
    for (uint32_t v = 0; v < n; ++v) {
        const glm::vec3 p = r.grid.position(v);
        const bool toA = glm::distance(p, a.position) < glm::distance(p, b.position);
        PlacedProbe& q = toA ? a : b;
        r.evaluation.assigned.push_back(toA ? 0 : 1);
        r.evaluation.error.push_back(0.5 * glm::distance(p, q.position) / glm::length(corner - r.grid.min));
        q.influenceMin = q.basinSize ? glm::min(q.influenceMin, p) : p;
        q.influenceMax = q.basinSize ? glm::max(q.influenceMax, p) : p;
        ++q.basinSize;
        r.lumDistance.push_back(0.1f * glm::distance(p, a.position));
    }
    r.probes = {a, b};
    r.lumDistanceProbe = 0;
    r.counts.gridPoints = r.counts.valid = r.counts.rendered = n;
    r.counts.candidates = 3;
    r.counts.initialClusters = 2;
    r.counts.finalProbes = 2;
    r.counts.particles[size_t(Termination::Trapped)] = 17;
    r.counts.existingProbes = 1;
    r.times = {{"render", 12.5}, {"tracing", 0.25}, {"clustering", 0.5}};
    r.skipped = {{"hue", "the scene has no colour"}};
    r.parameters = {{"spacing", "0.5"}, {"aggressiveness", "1"}};
    r.errorBeforeLloyd = 0.12;
    r.lloydRounds = 3;
    return r;
}

} // namespace

TEST_CASE("baked probes are named probes/NNN.exr, more digits past 999", "[output]") {
    CHECK(report::bakedName(0) == "probes/000.exr");
    CHECK(report::bakedName(7) == "probes/007.exr");
    CHECK(report::bakedName(999) == "probes/999.exr");
    CHECK(report::bakedName(1234) == "probes/1234.exr");
}

TEST_CASE("the report is one page with four pictures per view and every table", "[output]") {
    PlacementResult r = synthetic({6, 3, 5});
    const std::string page = report::html(r);
    REQUIRE(page.rfind("<!DOCTYPE html>", 0) == 0);
    CHECK(page.find("</html>") != std::string::npos);
    // 3 levels + all levels, each with the plan, glyphs, probes, luminance distance and error.
    CHECK(occurrences(page, "<svg") == 4 * 5);
    CHECK(occurrences(page, "<svg") == occurrences(page, "</svg>"));
    CHECK(occurrences(page, "<section class=\"view\"") == 4);
    CHECK(occurrences(page, "<button type=\"button\">") == 4);
    // The picture leads, the tables follow.
    CHECK(page.find("id=\"plan-all\"") < page.find("<table"));
    // The paper's Table 1 and the counts: 3 candidates of 90 points are 3.3 %.
    CHECK(page.find("<td>90</td>") != std::string::npos);
    CHECK(page.find("3 (3.3%)") != std::string::npos);
    CHECK(page.find("<td>0.75</td>") != std::string::npos);  // tracing + clustering
    CHECK(page.find("<td>12.50</td>") != std::string::npos); // rendering
    const nlohmann::json counts = toJson(r.counts);
    for (const auto& [key, value] : counts.items()) {
        CHECK(page.find("<td>" + key + "</td><td>" + std::to_string(value.get<size_t>()) + "</td>") !=
              std::string::npos);
    }
    CHECK(page.find("the scene has no colour") != std::string::npos);
    CHECK(page.find("<td>aggressiveness</td><td>1</td>") != std::string::npos);
    CHECK(page.find("0.1200 before") != std::string::npos);
    // Every probe in the list and on the pictures, and no link to bakes that do not exist.
    CHECK(page.find("<tr><td>0</td>") != std::string::npos);
    CHECK(page.find("<tr><td>1</td>") != std::string::npos);
    CHECK(page.find(">0</text>") != std::string::npos);
    CHECK(page.find(">1</text>") != std::string::npos);
    CHECK(page.find("probes/000.exr") == std::string::npos);
    // probes.json carries every probe's fitted projection box, so no row falls back to the influence box.
    CHECK(occurrences(page, " (the influence box)</td>") == 0);
    r.baked.resize(2);
    const std::string bakedPage = report::html(r);
    CHECK(bakedPage.find("<a href=\"probes/000.exr\">") != std::string::npos);
    CHECK(bakedPage.find("<a href=\"probes/001.exr\">") != std::string::npos);
}

TEST_CASE("the report escapes the scene name and refers to nothing outside", "[output]") {
    PlacementResult r = synthetic({6, 3, 5}, "a<b&\"c\"");
    r.parameters["scene"] = "<script>alert(1)</script>";
    const std::string page = report::html(r);
    CHECK(page.find("<b&") == std::string::npos);
    CHECK(page.find("a&lt;b&amp;&quot;c&quot;") != std::string::npos);
    CHECK(occurrences(page, "<script") == 1); // the page's own tab switcher, nothing injected
    CHECK(page.find("<script>alert") == std::string::npos);
    std::string rest = page;
    for (size_t at; (at = rest.find("http://www.w3.org/2000/svg")) != std::string::npos;)
        rest.erase(at, 26);
    CHECK(rest.find("http://") == std::string::npos);
    CHECK(rest.find("https://") == std::string::npos);
    CHECK(rest.find("src=") == std::string::npos);
}

TEST_CASE("levels beyond twelve are subsampled and said so", "[output]") {
    const std::string page = report::html(synthetic({4, 30, 3}));
    CHECK(occurrences(page, "<svg") == 5 * (12 + 1));
    CHECK(page.find("30 levels; 12, evenly spaced") != std::string::npos);
    CHECK(page.find("Level 0,") != std::string::npos);
    CHECK(page.find("Level 29,") != std::string::npos);
}

TEST_CASE("the report of an 80,000-point grid stays below 8 MB", "[output]") {
    const std::string page = report::html(synthetic({200, 10, 40}));
    CHECK(occurrences(page, "<svg") == 5 * (10 + 1));
    CHECK(page.size() < 8u * 1024 * 1024);
    INFO("page size " << page.size());
    CHECK(page.size() > 100u * 1024); // the pictures are there
}

namespace {

double area(const report::Polygon& p) {
    double a = 0;
    for (size_t i = 0; i < p.size(); ++i)
        a += double(p[i].x) * p[(i + 1) % p.size()].y - double(p[(i + 1) % p.size()].x) * p[i].y;
    return std::abs(a) / 2;
}

/// The synthetic result's footprint (x, z 0.25 … 2.75 and 0.25 … 2.25) as a room, with a pillar.
Scene roomWithPillar() {
    Scene s;
    const uint32_t m = shapes::addMaterial(s, "wall", glm::vec3(0.5f));
    shapes::addBox(s, {0, 0, 0}, {3, 1.5f, 2.5f}, m, true);
    shapes::addBox(s, {1, 0, 1}, {1.5f, 1.5f, 2}, m, false);
    return s;
}

} // namespace

TEST_CASE("a horizontal cut fills a solid's section and puts a room's walls behind its surfaces",
          "[output]") {
    Scene room;
    const uint32_t m = shapes::addMaterial(room, "wall", glm::vec3(0.5f));
    shapes::addBox(room, {0, 0, 0}, {4, 3, 2}, m, true);
    const auto walls = report::GeometryCut(room).at(1.0f, 0.1f);
    // Four walls, two triangles each: eight bands of 0.1 m, all outside the room, total
    // 0.1 × perimeter 12 m; no filled section (a room is not a solid).
    REQUIRE(walls.size() == 8);
    double total = 0;
    for (const auto& p : walls) {
        total += area(p);
        for (const glm::vec2& v : p) {
            const bool inside = v.x > 1e-4f && v.x < 4 - 1e-4f && v.y > 1e-4f && v.y < 2 - 1e-4f;
            CHECK_FALSE(inside);
        }
    }
    CHECK(total == Approx(0.1 * 12).epsilon(1e-4));

    Scene pillar;
    shapes::addBox(pillar, {1, 0, 1}, {1.5f, 2, 3}, shapes::addMaterial(pillar, "w", glm::vec3(0.5f)), false);
    const auto cut = report::GeometryCut(pillar).at(1.0f, 0.05f);
    // Eight bands inside the pillar plus its whole section, 0.5 × 2 m², as one outline.
    REQUIRE(cut.size() == 9);
    CHECK(area(cut.back()) == Approx(1.0).epsilon(1e-5));
    CHECK(report::GeometryCut(pillar).at(2.5f, 0.05f).empty()); // above it: nothing
}

TEST_CASE("the plan views draw the walls, every probe once and its box, as SVG and as pixels", "[output]") {
    const PlacementResult r = synthetic({6, 3, 5});
    const Scene scene = roomWithPillar();
    ProbesFile f;
    f.spacing = r.grid.spacing;
    for (size_t k = 0; k < r.probes.size(); ++k) {
        ProbeRecord p;
        p.id = int(k);
        p.position = r.probes[k].position;
        p.influence = p.projection = {r.probes[k].influenceMin, r.probes[k].influenceMax};
        f.probes.push_back(p);
    }
    const auto views = report::planViews(r, f, &scene, {0, 1, 2});
    REQUIRE(views.size() == 4);
    const std::string all = report::planSvg(views[0], "plan-all");
    CHECK(occurrences(all, "class=\"probe-mark\"") == r.probes.size());
    CHECK(occurrences(all, "class=\"geometry\"") == 1);
    CHECK(occurrences(all, "<title>Probe ") == r.probes.size());      // hovering shows the numbers
    CHECK(occurrences(all, "class=\"pbox\"") == r.probes.size() + 1); // + the legend's

    int w = 0, h = 0;
    const std::vector<unsigned char> rgb = report::planRaster(views[1], &w, &h);
    REQUIRE(rgb.size() == size_t(w) * h * 3);
    // Inside the pillar (1 … 1.5, 1 … 2) is wall colour; the room's centre-left floor is not.
    const auto pixel = [&](float wx, float wz) {
        const float scale =
            std::min(820.0f / (views[1].hi.x - views[1].lo.x), 620.0f / (views[1].hi.y - views[1].lo.y));
        const int x = int(46 + (wx - views[1].lo.x) * scale), y = int(16 + (wz - views[1].lo.y) * scale);
        return glm::ivec3(rgb[(size_t(y) * w + x) * 3], rgb[(size_t(y) * w + x) * 3 + 1],
                          rgb[(size_t(y) * w + x) * 3 + 2]);
    };
    CHECK(pixel(1.1f, 1.6f) == glm::ivec3(61, 63, 69));
    CHECK(pixel(0.6f, 0.6f) != glm::ivec3(61, 63, 69));
    // Each probe's box is a line in its mark's colour, a few pixels inside the box's edge (so that
    // it runs beside a wall there, not on it): looked for along the row through the box's middle.
    const float scale =
        std::min(820.0f / (views[1].hi.x - views[1].lo.x), 620.0f / (views[1].hi.y - views[1].lo.y));
    size_t lines = 0;
    for (const report::PlanProbe& p : views[1].probes) {
        if (!p.here) continue;
        const glm::ivec3 mark = pixel(p.probe.position.x, p.probe.position.z);
        CHECK(mark != glm::ivec3(61, 63, 69));
        CHECK(mark != glm::ivec3(247, 247, 242));
        const int edge = int(46 + (p.probe.projection.min.x - views[1].lo.x) * scale);
        const int row =
            int(16 + (0.5f * (p.probe.projection.min.z + p.probe.projection.max.z) - views[1].lo.y) * scale);
        int found = -1;
        for (int x = edge; x <= edge + 8 && found < 0; ++x) {
            const unsigned char* c = &rgb[(size_t(row) * w + x) * 3];
            if (glm::ivec3(c[0], c[1], c[2]) == mark) found = x - edge;
        }
        INFO("probe " << p.probe.id);
        CHECK(found >= 1); // inside the box, not on its edge
        lines += found >= 1;
    }
    CHECK(lines >= 1);
}

TEST_CASE("report::write leaves report.html and one PNG per view that an image reader opens", "[output]") {
    const PlacementResult r = synthetic({6, 3, 5});
    const Scene scene = roomWithPillar();
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("pp_report_png_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    report::write(dir, r, &scene);
    CHECK(std::filesystem::exists(dir / "report.html"));
    for (size_t v = 0; v < 4; ++v) {
        const PlanarImage img = readImage(dir / report::pngName(v));
        CHECK(img.width > 300);
        CHECK(img.height > 100);
    }
    CHECK_FALSE(std::filesystem::exists(dir / report::pngName(4)));
    std::filesystem::remove_all(dir);
}

TEST_CASE("the report leads with the top view, then the probe table, the pictures, the run last",
          "[output]") {
    const PlacementResult r = synthetic({6, 3, 5});
    const Scene scene = roomWithPillar();
    const std::string page = report::html(r, &scene);
    const size_t plan = page.find("id=\"plan-all\""), probes = page.find("<h2>Probes</h2>"),
                 pictures = page.find("<section class=\"view-pics\""), run = page.find("<h2>The run</h2>"),
                 timings = page.find("<h2>Timings</h2>"), counts = page.find("<h2>Counts</h2>");
    REQUIRE(plan != std::string::npos);
    REQUIRE(probes != std::string::npos);
    REQUIRE(pictures != std::string::npos);
    REQUIRE(run != std::string::npos);
    CHECK(plan < probes);
    CHECK(probes < pictures);
    CHECK(pictures < run);
    CHECK(run < timings);
    CHECK(run < counts);
    // One picture block per view, switched with the plans.
    CHECK(occurrences(page, "<section class=\"view-pics\"") == occurrences(page, "<section class=\"view\""));
    // The table: the room that holds each probe, the error over the points it serves, why it is there.
    const std::string table = page.substr(probes, pictures - probes);
    CHECK(occurrences(table, "<td>room 0, (") == 1);
    CHECK(occurrences(table, "<td>room 0, 0.20 m from a surface (nearer than the clearance), (") == 1);
    CHECK(table.find("your existing probe") != std::string::npos);
    CHECK(table.find("cluster 0: ") != std::string::npos);
    double sum[2] = {0, 0};
    size_t n[2] = {0, 0};
    for (size_t i = 0; i < r.evaluation.assigned.size(); ++i)
        sum[r.evaluation.assigned[i]] += r.evaluation.error[i], ++n[r.evaluation.assigned[i]];
    for (int k = 0; k < 2; ++k) {
        char served[64];
        std::snprintf(served, sizeof served, "<td>%.3f over %zu points</td>", sum[k] / double(n[k]), n[k]);
        CHECK(table.find(served) != std::string::npos);
    }
}
