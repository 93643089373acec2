// Host side of tracing: field preparation and RK2 particles on the device, and their float64 twins.
#include "trace/advect.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "probeplace/shared_types.h"

namespace pp {

static_assert(sizeof(PpGridParams) == 16, "PpGridParams must match kernels/advect.cl");
static_assert(sizeof(PpAdvectParams) == 20, "PpAdvectParams must match kernels/advect.cl");

const char* terminationName(Termination t) {
    switch (t) {
    case Termination::Stagnated:
        return "stagnated";
    case Termination::Trapped:
        return "trapped";
    case Termination::Blocked:
        return "blocked";
    case Termination::Unterminated:
        return "unterminated";
    }
    return "?";
}

int defaultMaxSteps(const FieldGrid& g, float step) {
    return int(8.0f * float(g.nx + g.ny + g.nz) / step) + 64;
}

std::array<double, 4> fieldTwin(const float* light, bool valid, double eps) {
    if (!valid) return {0, 0, 0, 0};
    const double fx = light[0], fy = light[1], fz = light[2], flux = light[3];
    const double len = std::sqrt(fx * fx + fy * fy + fz * fz); // double: no overflow below 1e150
    if (!(len > 0.0) || len <= eps * flux) return {0, 0, 0, 1};
    return {fx / len, fy / len, fz / len, 1};
}

namespace {

struct Vec {
    double x, y, z;
};
Vec operator+(Vec a, Vec b) {
    return {a.x + b.x, a.y + b.y, a.z + b.z};
}
Vec operator-(Vec a, Vec b) {
    return {a.x - b.x, a.y - b.y, a.z - b.z};
}
Vec operator*(double s, Vec a) {
    return {s * a.x, s * a.y, s * a.z};
}
double norm(Vec a) {
    return std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z);
}

struct TwinGrid {
    const FieldGrid& g;
    const std::vector<std::array<double, 4>>& field;

    size_t index(int x, int y, int z) const { return (size_t(z) * g.ny + y) * g.nx + x; }
    bool inside(Vec p) const {
        return p.x >= 0 && p.y >= 0 && p.z >= 0 && p.x <= g.nx - 1 && p.y <= g.ny - 1 && p.z <= g.nz - 1;
    }
    size_t nearest(Vec p) const {
        return index(std::clamp(int(std::floor(p.x + 0.5)), 0, g.nx - 1),
                     std::clamp(int(std::floor(p.y + 0.5)), 0, g.ny - 1),
                     std::clamp(int(std::floor(p.z + 0.5)), 0, g.nz - 1));
    }
    bool admissible(Vec p) const { return inside(p) && field[nearest(p)][3] > 0; }
    // Trilinear over the valid corners; returns the weight sum of those corners.
    double interpolate(Vec p, Vec& v) const {
        v = {0, 0, 0};
        if (!inside(p)) return 0;
        const int x0 = std::min(int(std::floor(p.x)), std::max(g.nx - 2, 0));
        const int y0 = std::min(int(std::floor(p.y)), std::max(g.ny - 2, 0));
        const int z0 = std::min(int(std::floor(p.z)), std::max(g.nz - 2, 0));
        const Vec t = p - Vec{double(x0), double(y0), double(z0)};
        double weight = 0;
        for (int c = 0; c < 8; ++c) {
            const int dx = c & 1, dy = (c >> 1) & 1, dz = c >> 2;
            const int x = x0 + dx, y = y0 + dy, z = z0 + dz;
            if (x >= g.nx || y >= g.ny || z >= g.nz) continue;
            const double w = (dx ? t.x : 1 - t.x) * (dy ? t.y : 1 - t.y) * (dz ? t.z : 1 - t.z);
            const auto& f = field[index(x, y, z)];
            if (f[3] > 0 && w > 0) {
                v = v + w * Vec{f[0], f[1], f[2]};
                weight += w;
            }
        }
        return weight;
    }
};

} // namespace

void advectTwin(const FieldGrid& grid, const std::vector<std::array<double, 4>>& field, uint32_t start,
                const AdvectSettings& s, uint32_t& endCell, uint32_t& stepsOut, Termination& reason) {
    const TwinGrid g{grid, field};
    const int maxSteps = s.maxSteps > 0 ? s.maxSteps : defaultMaxSteps(grid, s.step);
    const size_t nxy = size_t(grid.nx) * grid.ny;
    Vec p{double(start % grid.nx), double((start / grid.nx) % grid.ny), double(start / nxy)};
    Vec ring[PP_TRAP_WINDOW];
    ring[0] = p;
    int steps = 0;
    reason = Termination::Unterminated;
    while (steps < maxSteps) {
        Vec k1, k2;
        const double w1 = g.interpolate(p, k1), l1 = norm(k1);
        if (!(l1 > s.stagnationEpsilon * w1)) {
            reason = Termination::Stagnated;
            break;
        }
        const Vec mid = p + (0.5 * s.step / l1) * k1;
        const double w2 = g.interpolate(mid, k2), l2 = norm(k2);
        if (w2 == 0) {
            reason = Termination::Blocked;
            break;
        }
        if (!(l2 > s.stagnationEpsilon * w2)) {
            reason = Termination::Stagnated;
            break;
        }
        const Vec next = p + (s.step / l2) * k2;
        if (!g.admissible(next)) {
            reason = Termination::Blocked;
            break;
        }
        p = next;
        ++steps;
        const int slot = steps % PP_TRAP_WINDOW;
        if (steps >= PP_TRAP_WINDOW && norm(p - ring[slot]) < 2.0 * s.step) {
            reason = Termination::Trapped;
            break;
        }
        ring[slot] = p;
    }
    endCell = uint32_t(g.nearest(p));
    if (reason == Termination::Trapped) {
        // The centre of the closed loop: the mean of the trap window (see kernels/advect.cl).
        Vec centre{0, 0, 0};
        for (const Vec& q : ring)
            centre = centre + q;
        centre = (1.0 / PP_TRAP_WINDOW) * centre;
        if (g.admissible(centre)) endCell = uint32_t(g.nearest(centre));
    }
    stepsOut = uint32_t(steps);
}

AdvectResult advect(Device& device, const FieldGrid& grid, const std::vector<float>& light,
                    const std::vector<uint32_t>& starts, const AdvectSettings& s) {
    const size_t n = grid.size(), np = starts.size();
    if (grid.valid.size() != n || light.size() != 4 * n)
        throw std::invalid_argument("advect: expected one validity flag and 4 light floats per grid point");
    for (uint32_t st : starts)
        if (st >= n || !grid.valid[st])
            throw std::invalid_argument("advect: a particle starts off the valid points");
    AdvectResult r;
    r.endCell.resize(np);
    r.steps.resize(np);
    r.reason.resize(np);
    const int maxSteps = s.maxSteps > 0 ? s.maxSteps : defaultMaxSteps(grid, s.step);

    if (device.isReference()) {
        std::vector<std::array<double, 4>> field(n);
        for (size_t k = 0; k < n; ++k)
            field[k] = fieldTwin(&light[4 * k], grid.valid[k], s.fieldEpsilon);
        AdvectSettings t = s;
        t.maxSteps = maxSteps;
        for (size_t k = 0; k < np; ++k)
            advectTwin(grid, field, starts[k], t, r.endCell[k], r.steps[k], r.reason[k]);
    } else {
        std::vector<uint8_t> state(n);
        for (size_t k = 0; k < n; ++k)
            state[k] = grid.valid[k] ? 0 : 1;
        const Buffer<float> lightBuf = device.upload(light);
        const Buffer<uint8_t> stateBuf = device.upload(state);
        const auto fieldBuf = device.allocate<float>(n * 4);
        Kernel<Buffer<float>, Buffer<uint8_t>, pp_uint, float, Buffer<float>> prep(device, "advect.cl",
                                                                                   "field_prepare");
        prep.run({n}, lightBuf, stateBuf, pp_uint(n), s.fieldEpsilon, fieldBuf);

        const Buffer<uint32_t> startBuf = device.upload(starts);
        const auto endBuf = device.allocate<uint32_t>(np), stepBuf = device.allocate<uint32_t>(np);
        const auto reasonBuf = device.allocate<Termination>(np);
        const PpGridParams gp{grid.nx, grid.ny, grid.nz, pp_uint(n)};
        const PpAdvectParams ap{s.step, 2.0f * s.step, s.stagnationEpsilon, maxSteps, pp_uint(np)};
        Kernel<Buffer<float>, PpGridParams, PpAdvectParams, Buffer<uint32_t>, Buffer<uint32_t>,
               Buffer<uint32_t>, Buffer<Termination>>
            k(device, "advect.cl", "advect");
        // One particle per work-group on a CPU device, as for the features kernel: PoCL keeps its
        // trap window in L1 (bench_kernels: 215-248 -> 176-179 ms for 66,716 particles).
        k.run({np, device.info().isCpu ? 1u : 0u}, fieldBuf, gp, ap, startBuf, endBuf, stepBuf, reasonBuf);
        device.download(endBuf, r.endCell.data(), np);
        device.download(stepBuf, r.steps.data(), np);
        device.download(reasonBuf, r.reason.data(), np);
    }
    for (auto t : r.reason)
        ++r.counts[size_t(t)];
    return r;
}

} // namespace pp
