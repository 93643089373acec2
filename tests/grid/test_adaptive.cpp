// The adaptive grid (host/grid/adaptive.*) on analytic fields: which cells
// refine and why, that coarse points get the trilinear light of their cell,
// and that the volume weights add up to the valid volume.
#include <catch2/catch.hpp>

#include <cmath>
#include <set>

#include "grid/adaptive.hpp"

using namespace pp;

namespace {

Grid openGrid(glm::ivec3 dims, float spacing = 0.5f) {
    Grid g;
    g.dims = dims;
    g.spacing = spacing;
    g.state.assign(g.size(), PointState::Valid);
    return g;
}

// A fake renderer: each rendered point's light comes from an analytic field of its position.
struct Field {
    const Grid& grid;
    std::function<glm::vec4(glm::vec3)> f;
    std::vector<float> light; ///< 4 per slot
    std::vector<uint32_t> order;
    AdaptiveHooks hooks() {
        AdaptiveHooks h;
        h.render = [this](const std::vector<uint32_t>& pts) {
            for (uint32_t g : pts) {
                const glm::vec4 v = f(grid.position(g));
                light.insert(light.end(), {v.x, v.y, v.z, v.w});
                order.push_back(g);
            }
        };
        h.light = [this](uint32_t s) { return &light[4 * size_t(s)]; };
        return h;
    }
};

double weightSum(const AdaptiveGrid& a) {
    double s = 0;
    for (float w : a.weight)
        s += w;
    return s;
}

} // namespace

TEST_CASE("adaptive: coarse levels follow the coarse spacing in metres", "[grid][adaptive]") {
    CHECK(coarseLevels(0.5f, 2.0f) == 2);
    CHECK(coarseLevels(0.25f, 2.0f) == 3);
    CHECK(coarseLevels(0.125f, 2.0f) == 4);
    CHECK(coarseLevels(0.5f, 0.5f) == 0);
    CHECK(coarseLevels(0.5f, 0.1f) == 0);
    CHECK(coarseLevels(0.5f, 1.5f) == 2); // log2 3 = 1.58 rounds to 2
}

TEST_CASE("adaptive: a cell of smooth light is not refined", "[grid][adaptive]") {
    // 9 x 5 x 9 points, coarse level 2 (cells of 4 spacings): light from far away along +x.
    const Grid g = openGrid({9, 5, 9});
    Field field{g, [](glm::vec3) { return glm::vec4(1, 0, 0, 2); }};
    AdaptiveHooks h = field.hooks();
    size_t pairsAsked = 0;
    h.distance = [&](const std::vector<std::array<uint32_t, 2>>& pairs) {
        pairsAsked += pairs.size();
        return std::vector<float>(pairs.size(), 0.5f);
    };
    h.blocked = [](glm::vec3, glm::vec3) { return false; };
    const AdaptiveGrid a = refineAdaptive(g, AdaptiveSettings{}, h);
    CHECK(a.levels == 2);
    // Only the coarse lattice: 3 x 2 x 3 corners of 2 x 1 x 2 cells (y clipped at 4).
    CHECK(a.rendered.size() == 3 * 2 * 3);
    CHECK(pairsAsked > 0);
    for (size_t r = 0; r < RefineReasonCount; ++r)
        CHECK(a.refined[r] == 0);
    CHECK(a.leaves.size() == 4);
    CHECK(a.interpolated == g.size() - a.rendered.size());
}

TEST_CASE("adaptive: a cell a wall passes through is refined, the others are not", "[grid][adaptive]") {
    // A thin wall at x = 1.1 m (between fine points 2 and 3) makes no invalid point: only the
    // occlusion of the cells' edges sees it.
    const Grid g = openGrid({17, 5, 9});
    Field field{g, [](glm::vec3) { return glm::vec4(0, 1, 0, 1); }};
    AdaptiveHooks h = field.hooks();
    h.blocked = [](glm::vec3 a, glm::vec3 b) { return (a.x - 1.1f) * (b.x - 1.1f) < 0; };
    const AdaptiveGrid a = refineAdaptive(g, AdaptiveSettings{}, h);
    CHECK(a.refined[int(RefineReason::Geometry)] > 0);
    // Every fine point of the first coarse column (x 0..4, with the wall inside) is rendered
    // or lies in a leaf the wall does not cross; the cells beyond x = 4 stay coarse.
    for (const AdaptiveCell& c : a.leaves) {
        const float x0 = g.spacing * c.lo.x, x1 = g.spacing * c.hi.x;
        CHECK_FALSE((x0 < 1.1f && x1 > 1.1f));
    }
    size_t firstColumn = 0, beyond = 0;
    for (uint32_t p : a.rendered)
        (g.coords(p).x <= 4 ? firstColumn : beyond)++;
    CHECK(firstColumn > 2 * 2 * 3); // more than the coarse lattice's corners there
    CHECK(beyond == 3 * 2 * 3);     // the coarse lattice's planes at x = 8, 12, 16 only
    // The points at x 2 and 3 (either side of the wall) are rendered, not interpolated across it.
    for (int y = 0; y < 5; ++y)
        for (int z = 0; z < 9; ++z) {
            CHECK(a.slotOf[g.index(2, y, z)] >= 0);
            CHECK(a.slotOf[g.index(3, y, z)] >= 0);
        }
    // A pillar inside a cell blocks some of its points from its corners: refined too. Invalid
    // points themselves are never rendered.
    Grid holed = openGrid({9, 5, 9});
    const glm::vec3 pillar = holed.position(holed.index(6, 2, 6));
    for (int y = 0; y < 5; ++y)
        holed.state[holed.index(6, y, 6)] = PointState::InsideGeometry;
    Field f2{holed, [](glm::vec3) { return glm::vec4(0, 1, 0, 1); }};
    AdaptiveHooks h2 = f2.hooks();
    h2.blocked = [&](glm::vec3 a, glm::vec3 b) {
        // A vertical pillar of radius 0.2 m: the segment's closest approach to its axis.
        const glm::vec2 p(a.x - pillar.x, a.z - pillar.z), d(b.x - a.x, b.z - a.z);
        const float t = glm::clamp(-glm::dot(p, d) / std::max(1e-9f, glm::dot(d, d)), 0.0f, 1.0f);
        return glm::length(p + t * d) < 0.2f;
    };
    const AdaptiveGrid b = refineAdaptive(holed, AdaptiveSettings{}, h2);
    CHECK(b.refined[int(RefineReason::Geometry)] >= 1);
    CHECK(b.slotOf[holed.index(6, 2, 6)] == -1);
    // No coarse point is interpolated from a corner it cannot see.
    size_t seen = 0;
    for (size_t p = 0; p < holed.size(); ++p) {
        if (b.leafOf[p] < 0) continue;
        const AdaptiveCell& cell = b.leaves[b.leafOf[p]];
        for (int k = 0; k < 8; ++k) {
            const glm::ivec3 q = cellCorner(cell, k);
            const size_t g = holed.index(q.x, q.y, q.z);
            if (!holed.valid(g)) continue;
            CHECK_FALSE(h2.blocked(holed.position(p), holed.position(g)));
            ++seen;
        }
    }
    CHECK(seen > 0);
    // Without the rays the same cell stays coarse: its valid corners interpolate it.
    const AdaptiveGrid c = refineAdaptive(holed, AdaptiveSettings{}, Field{holed, f2.f}.hooks());
    CHECK(c.refined[int(RefineReason::Geometry)] == 0);
}

TEST_CASE("adaptive: light that turns, and corners that do not match, refine", "[grid][adaptive]") {
    const Grid g = openGrid({9, 5, 9});
    // A lamp at the middle of the grid: the light vector turns all round it.
    const glm::vec3 lamp = g.position(g.index(4, 2, 4)) + glm::vec3(0.1f, 0.1f, 0.1f);
    Field turning{g, [&](glm::vec3 p) { return glm::vec4(glm::normalize(lamp - p), 1); }};
    const AdaptiveGrid a = refineAdaptive(g, AdaptiveSettings{}, turning.hooks());
    CHECK(a.refined[int(RefineReason::Turn)] > 0);
    CHECK(a.refined[int(RefineReason::Mismatch)] == 0);

    Field smooth{g, [](glm::vec3) { return glm::vec4(1, 0, 0, 1); }};
    AdaptiveHooks h = smooth.hooks();
    // Corners on either side of x = 1 m do not match.
    h.distance = [&](const std::vector<std::array<uint32_t, 2>>& pairs) {
        std::vector<float> D;
        for (auto [i, j] : pairs)
            D.push_back((g.position(smooth.order[i]).x < 1.0f) != (g.position(smooth.order[j]).x < 1.0f)
                            ? 2.0f
                            : 0.1f);
        return D;
    };
    const AdaptiveGrid b = refineAdaptive(g, AdaptiveSettings{}, h);
    CHECK(b.refined[int(RefineReason::Mismatch)] > 0);
    CHECK(b.refined[int(RefineReason::Turn)] == 0);
}

TEST_CASE("adaptive: coarse points get the trilinear light of their cell's corners", "[grid][adaptive]") {
    const Grid g = openGrid({9, 5, 9});
    // A field that is not linear (so a wrong weight shows), smooth enough not to refine.
    auto f = [](glm::vec3 p) {
        return glm::vec4(1.0f + 0.01f * p.x * p.z, 0.02f * p.y * p.y, 0.01f * p.z, 3.0f + p.x * p.y);
    };
    Field field{g, f};
    const AdaptiveGrid a = refineAdaptive(g, AdaptiveSettings{}, field.hooks());
    REQUIRE(a.interpolated > 0);
    size_t checked = 0;
    for (size_t p = 0; p < g.size(); ++p) {
        if (a.slotOf[p] >= 0) {
            const glm::vec4 own = f(g.position(p));
            CHECK(a.light[4 * p] == Approx(own.x));
            continue;
        }
        REQUIRE(a.leafOf[p] >= 0);
        const AdaptiveCell& c = a.leaves[a.leafOf[p]];
        const glm::ivec3 q = g.coords(p);
        // Trilinear interpolation written out from its definition.
        glm::vec4 expect(0.0f);
        for (int k = 0; k < 8; ++k) {
            const glm::ivec3 corner = cellCorner(c, k);
            float w = 1;
            for (int ax = 0; ax < 3; ++ax) {
                const float t = c.hi[ax] > c.lo[ax] ? float(q[ax] - c.lo[ax]) / (c.hi[ax] - c.lo[ax]) : 0;
                w *= (corner[ax] == c.hi[ax] && c.hi[ax] != c.lo[ax]) ? t : 1 - t;
            }
            expect += w * f(g.position(g.index(corner.x, corner.y, corner.z)));
        }
        for (int i = 0; i < 4; ++i)
            CHECK(a.light[4 * p + i] == Approx(expect[i]).epsilon(1e-5));
        ++checked;
    }
    CHECK(checked == a.interpolated);
    // The representative of a coarse point is a rendered corner of its cell.
    const uint32_t mid = uint32_t(g.index(1, 1, 1));
    REQUIRE(a.slotOf[mid] == -1);
    CHECK(a.representative(g, mid) == g.index(0, 0, 0));
}

TEST_CASE("adaptive: the volume weights sum to the valid volume", "[grid][adaptive]") {
    Grid g = openGrid({13, 7, 11});
    // Invalid points in one corner (geometry there), and a turning field.
    size_t valid = 0;
    for (size_t p = 0; p < g.size(); ++p) {
        const glm::ivec3 q = g.coords(p);
        if (q.x > 9 && q.z < 3) g.state[p] = PointState::InsideGeometry;
        valid += g.valid(p);
    }
    const glm::vec3 lamp(1.3f, 1.1f, 4.2f);
    Field field{g, [&](glm::vec3 p) { return glm::vec4(glm::normalize(lamp - p), 1); }};
    for (float coarse : {1.0f, 2.0f, 4.0f}) {
        field.light.clear();
        field.order.clear();
        AdaptiveSettings s;
        s.coarseSpacing = coarse;
        const AdaptiveGrid a = refineAdaptive(g, s, field.hooks());
        CHECK(weightSum(a) == Approx(double(valid)).epsilon(1e-5));
        CHECK(a.rendered.size() + a.interpolated == valid);
        CHECK(a.rendered.size() < valid);
        for (uint32_t p : a.rendered)
            CHECK(g.valid(p));
    }
    const AdaptiveGrid full = fullGrid(g, Field{g, field.f}.hooks());
    CHECK(full.rendered.size() == valid);
    CHECK(weightSum(full) == Approx(double(valid)));
}

TEST_CASE("adaptive: a particle that ends in a coarse cell refines it to that point", "[grid][adaptive]") {
    const Grid g = openGrid({9, 5, 9});
    Field field{g, [](glm::vec3) { return glm::vec4(1, 0, 0, 1); }};
    AdaptiveHooks h = field.hooks();
    const uint32_t sink = uint32_t(g.index(6, 1, 3)); // inside a coarse cell
    int traces = 0;
    h.trace = [&](const std::vector<float>& light) {
        ++traces;
        CHECK(light.size() == 4 * g.size());
        return std::vector<uint32_t>(field.order.size(), sink);
    };
    const AdaptiveGrid a = refineAdaptive(g, AdaptiveSettings{}, h);
    CHECK(a.slotOf[sink] >= 0);
    CHECK(a.particleRounds == 1);
    CHECK(traces == 2); // the second trace found every end rendered
    CHECK(a.refined[int(RefineReason::Particle)] >= 2);
}

TEST_CASE("adaptive: required points are rendered whatever the refinement decides", "[grid][adaptive]") {
    // Smooth light leaves every cell coarse; the required points (interior ones, and a corner
    // that is rendered anyway) are rendered once each, keep their own light, and the weights
    // still sum to the valid volume.
    const Grid g = openGrid({9, 5, 9});
    Field field{g, [](glm::vec3) { return glm::vec4(1, 0, 0, 2); }};
    AdaptiveHooks h = field.hooks();
    h.blocked = [](glm::vec3, glm::vec3) { return false; };
    const uint32_t inner = uint32_t(g.index(2, 1, 3)), other = uint32_t(g.index(5, 2, 6)),
                   corner = uint32_t(g.index(0, 0, 0));
    h.required = {other, inner, corner};
    const AdaptiveGrid a = refineAdaptive(g, AdaptiveSettings{}, h);
    CHECK(a.rendered.size() == 3 * 2 * 3 + 2);
    for (uint32_t p : {inner, other, corner})
        CHECK(a.slotOf[p] >= 0);
    CHECK(std::set<uint32_t>(a.rendered.begin(), a.rendered.end()).size() == a.rendered.size());
    CHECK(a.interpolated == g.size() - a.rendered.size());
    CHECK(weightSum(a) == Approx(double(g.size())).epsilon(1e-5));
}
