// RK2 advection (docs/design.md#tracing): analytic fields, obstacles, extremes, and the
// kernel against its float64 twin.
#include <cmath>
#include <random>

#include <glm/glm.hpp>

#include "../fixture.hpp"
#include "trace/advect.hpp"

using namespace pp;

namespace {

struct Field {
    FieldGrid grid;
    std::vector<float> light; // 4 per point

    Field(int nx, int ny, int nz) {
        grid.nx = nx, grid.ny = ny, grid.nz = nz;
        grid.valid.assign(grid.size(), 1);
        light.assign(4 * grid.size(), 0.0f);
    }
    glm::vec3 pos(size_t k) const {
        return {float(k % grid.nx), float((k / grid.nx) % grid.ny), float(k / (size_t(grid.nx) * grid.ny))};
    }
    size_t index(int x, int y, int z) const { return (size_t(z) * grid.ny + y) * grid.nx + x; }
    // f = magnitude * unit(dir); the flux is 2|f| so the light is clearly directional.
    void set(size_t k, glm::dvec3 dir, double magnitude = 1.0) {
        const double len = glm::length(dir);
        if (len == 0) {
            for (int c = 0; c < 4; ++c)
                light[4 * k + c] = 0;
            light[4 * k + 3] = float(magnitude);
            return;
        }
        for (int c = 0; c < 3; ++c)
            light[4 * k + c] = float(dir[c] / len * magnitude);
        light[4 * k + 3] = float(2 * magnitude);
    }
    std::vector<uint32_t> starts() const {
        std::vector<uint32_t> s;
        for (size_t k = 0; k < grid.size(); ++k)
            if (grid.valid[k]) s.push_back(uint32_t(k));
        return s;
    }
    AdvectResult run(const AdvectSettings& s = {}) const {
        return advect(test::device(), grid, light, starts(), s);
    }
};

Field radialSink(int nx, int ny, int nz, glm::ivec3 sink, std::mt19937_64* magnitudes = nullptr) {
    Field f(nx, ny, nz);
    std::uniform_real_distribution<double> e(-30, 30);
    for (size_t k = 0; k < f.grid.size(); ++k)
        f.set(k, glm::dvec3(glm::vec3(sink) - f.pos(k)), magnitudes ? std::pow(10.0, e(*magnitudes)) : 1.0);
    return f;
}

} // namespace

TEST_CASE("a radial sink field sends every particle to the sink cell", "[kernel][trace][device]") {
    Field f = radialSink(15, 9, 11, {7, 4, 5});
    AdvectResult r = f.run();
    const size_t sink = f.index(7, 4, 5);
    for (size_t k = 0; k < r.endCell.size(); ++k) {
        INFO("particle " << k);
        REQUIRE(r.endCell[k] == sink);
    }
    CHECK(r.counts[size_t(Termination::Unterminated)] == 0);
}

TEST_CASE("two sinks split the grid at the plane between them", "[kernel][trace][device]") {
    Field f(20, 5, 6);
    const glm::vec3 a(3, 2, 3),
        b(15, 2, 3); // midplane x = 9: no grid point on it? x = 9 is; use the 2-sink field
    for (size_t k = 0; k < f.grid.size(); ++k) {
        const glm::vec3 p = f.pos(k);
        f.set(k, glm::dvec3((glm::distance(p, a) < glm::distance(p, b) ? a : b) - p));
    }
    AdvectResult r = f.run();
    const auto starts = f.starts();
    for (size_t k = 0; k < starts.size(); ++k) {
        const glm::vec3 p = f.pos(starts[k]);
        if (p.x == 9.0f) continue; // on the plane itself the nearer sink ties
        INFO("start x " << p.x);
        CHECK(r.endCell[k] == (p.x < 9.0f ? f.index(3, 2, 3) : f.index(15, 2, 3)));
    }
}

TEST_CASE("particles never enter a masked obstacle", "[kernel][trace][device]") {
    // A wall of invalid points at x = 8 between the particles and a sink at x = 14.
    Field f = radialSink(18, 7, 7, {14, 3, 3});
    for (int z = 0; z < 7; ++z)
        for (int y = 0; y < 7; ++y)
            f.grid.valid[f.index(8, y, z)] = 0;
    AdvectResult r = f.run();
    const auto starts = f.starts();
    for (size_t k = 0; k < starts.size(); ++k) {
        const glm::vec3 p = f.pos(starts[k]), e = f.pos(r.endCell[k]);
        REQUIRE(f.grid.valid[r.endCell[k]]);
        INFO("start " << p.x << "," << p.y << "," << p.z << " end " << e.x << "," << e.y << "," << e.z);
        if (p.x < 8) {
            CHECK(e.x < 8);
            CHECK(r.reason[k] == Termination::Blocked);
        } else {
            CHECK(r.endCell[k] == f.index(14, 3, 3));
        }
    }
}

TEST_CASE("an inward spiral ends as trapped", "[kernel][trace][device]") {
    // A vortex round (10.5, z, 10.5) with a weak inward pull: particles circle the core.
    Field f(22, 1, 22);
    const glm::dvec3 c(10.5, 0, 10.5);
    for (size_t k = 0; k < f.grid.size(); ++k) {
        const glm::dvec3 r = glm::dvec3(f.pos(k)) - c;
        const glm::dvec3 tangent(-r.z, 0, r.x);
        f.set(k, glm::normalize(tangent) - 0.15 * glm::normalize(r));
    }
    AdvectResult r = f.run();
    const auto starts = f.starts();
    size_t inner = 0;
    for (size_t k = 0; k < starts.size(); ++k) {
        // Particles that start beyond the inscribed circle may spiral out of the grid first.
        if (glm::length(glm::dvec3(f.pos(starts[k])) - c) > 9.0) continue;
        ++inner;
        INFO("start " << f.pos(starts[k]).x << "," << f.pos(starts[k]).z << " steps " << r.steps[k]);
        CHECK(r.reason[k] == Termination::Trapped);
        CHECK(glm::length(glm::dvec3(f.pos(r.endCell[k])) - c) < 2.0);
    }
    CHECK(inner > 200);
}

TEST_CASE("field magnitudes from 1e-30 to 1e30 in one grid trace like a unit field",
          "[trace][extreme][device]") {
    std::mt19937_64 rng(test::freshSeed());
    INFO("seed " << test::freshSeed());
    Field unit = radialSink(13, 7, 9, {4, 3, 6});
    Field wild = radialSink(13, 7, 9, {4, 3, 6}, &rng);
    AdvectResult a = unit.run(), b = wild.run();
    CHECK(a.endCell == b.endCell);
    // Steps may differ by a trap window: the float32 light vectors differ in their last bits.
    CHECK(b.counts[size_t(Termination::Unterminated)] == 0);
}

TEST_CASE("an all-zero field: every particle stagnates where it starts", "[trace][extreme][device]") {
    Field f(6, 5, 4);
    AdvectResult r = f.run();
    const auto starts = f.starts();
    CHECK(r.endCell == starts);
    CHECK(r.counts[size_t(Termination::Stagnated)] == starts.size());
}

TEST_CASE("degenerate grids: one valid point, 1x1xN and Nx1x1", "[trace][extreme][device]") {
    SECTION("a single valid point") {
        Field f = radialSink(5, 5, 5, {0, 0, 0});
        std::fill(f.grid.valid.begin(), f.grid.valid.end(), 0);
        f.grid.valid[f.index(2, 2, 2)] = 1;
        AdvectResult r = f.run();
        REQUIRE(r.endCell.size() == 1);
        CHECK(r.endCell[0] == f.index(2, 2, 2));
        CHECK(r.reason[0] != Termination::Unterminated);
    }
    SECTION("1x1x1") {
        Field f(1, 1, 1);
        f.set(0, {1, 0, 0});
        AdvectResult r = f.run();
        CHECK(r.endCell[0] == 0);
        CHECK(r.reason[0] == Termination::Blocked);
    }
    for (glm::ivec3 dims : {glm::ivec3(1, 1, 40), glm::ivec3(40, 1, 1), glm::ivec3(1, 40, 1)}) {
        DYNAMIC_SECTION("grid " << dims.x << "x" << dims.y << "x" << dims.z) {
            const glm::ivec3 sink = dims / 3;
            Field f = radialSink(dims.x, dims.y, dims.z, sink);
            AdvectResult r = f.run();
            for (auto e : r.endCell)
                CHECK(e == f.index(sink.x, sink.y, sink.z));
            CHECK(r.counts[size_t(Termination::Unterminated)] == 0);
        }
    }
}

TEST_CASE("advection kernel agrees with its float64 twin", "[kernel][trace][device]") {
    PP_REQUIRE_OPENCL();
    const uint64_t seed = test::freshSeed();
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    // A smooth field of three attractors plus noise, with random holes.
    Field f(24, 10, 18);
    const glm::dvec3 sinks[3] = {{4, 3, 4}, {18, 6, 12}, {9, 2, 15}};
    for (size_t k = 0; k < f.grid.size(); ++k) {
        glm::dvec3 p(f.pos(k)), g(0);
        for (auto s : sinks)
            g += (s - p) / std::pow(glm::length(s - p) + 1.0, 2.0);
        g += 0.05 * glm::dvec3(u(rng), u(rng), u(rng));
        f.set(k, g, std::pow(10.0, 6 * u(rng)));
        if (u(rng) > 0.85) f.grid.valid[k] = 0;
    }
    const auto starts = f.starts();
    AdvectResult dev = f.run();
    std::vector<std::array<double, 4>> field(f.grid.size());
    for (size_t k = 0; k < field.size(); ++k)
        field[k] = fieldTwin(&f.light[4 * k], f.grid.valid[k], 1e-6);
    size_t same = 0, sameReason = 0;
    for (size_t k = 0; k < starts.size(); ++k) {
        uint32_t end, steps;
        Termination why;
        AdvectSettings s;
        s.maxSteps = defaultMaxSteps(f.grid, s.step);
        advectTwin(f.grid, field, starts[k], s, end, steps, why);
        same += end == dev.endCell[k];
        sameReason += why == dev.reason[k];
    }
    const double share = double(same) / starts.size();
    WARN("advection: " << same << " of " << starts.size() << " particles (" << 100 * share
                       << " %) end in the same cell in float32 and float64; " << sameReason
                       << " with the same reason");
    // Trajectories that graze a cell boundary or a hole can part ways in float32.
    CHECK(share >= 0.98);
    CHECK(dev.counts[size_t(Termination::Unterminated)] == 0);
}
