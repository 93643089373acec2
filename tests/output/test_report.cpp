// report.html (docs/report.md): names of the baked files, a page that stands
// alone (no external reference), one SVG per picture, escaped scene names,
// every count and probe on it, and a bounded size for a dense grid.
#include <cmath>
#include <string>

#include <catch2/catch.hpp>

#include "output/report.hpp"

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
    // 3 levels + the top view, each with glyphs, probes, luminance distance and error.
    CHECK(occurrences(page, "<svg") == 4 * 4);
    CHECK(occurrences(page, "<svg") == occurrences(page, "</svg>"));
    CHECK(occurrences(page, "<details") == 3);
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
    CHECK(page.find("<script") == std::string::npos);
    std::string rest = page;
    for (size_t at; (at = rest.find("http://www.w3.org/2000/svg")) != std::string::npos;)
        rest.erase(at, 26);
    CHECK(rest.find("http://") == std::string::npos);
    CHECK(rest.find("https://") == std::string::npos);
    CHECK(rest.find("src=") == std::string::npos);
}

TEST_CASE("levels beyond twelve are subsampled and said so", "[output]") {
    const std::string page = report::html(synthetic({4, 30, 3}));
    CHECK(occurrences(page, "<svg") == 4 * (12 + 1));
    CHECK(page.find("30 levels; 12, evenly spaced") != std::string::npos);
    CHECK(page.find("Level 0,") != std::string::npos);
    CHECK(page.find("Level 29,") != std::string::npos);
}

TEST_CASE("the report of an 80,000-point grid stays below 8 MB", "[output]") {
    const std::string page = report::html(synthetic({200, 10, 40}));
    CHECK(occurrences(page, "<svg") == 4 * (10 + 1));
    CHECK(page.size() < 8u * 1024 * 1024);
    INFO("page size " << page.size());
    CHECK(page.size() > 100u * 1024); // the pictures are there
}
