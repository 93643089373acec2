// Stage 4 of docs/design.md#data-flow: the light vectors become a unit field, and one
// particle per valid grid point follows it with RK2 until it stagnates, is
// trapped, is blocked or hits the step cap (docs/design.md#tracing). Runs kernels/advect.cl, or
// the float64 twins on the reference device.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "device/device.hpp"

namespace pp {

enum class Termination : uint8_t { Stagnated = 0, Trapped = 1, Blocked = 2, Unterminated = 3 };
const char* terminationName(Termination t);

struct AdvectSettings {
    float step = 0.5f;               ///< h, in grid cells
    float fieldEpsilon = 1e-6f;      ///< g = 0 where |f| <= eps Σ Y ΔΩ of the same probe
    float stagnationEpsilon = 1e-6f; ///< interpolated |g| below this stagnates
    int maxSteps = 0;                ///< 0: 8 (nx + ny + nz) / h + 64
};

/// The grid the particles move in: dims and a validity flag per point (x fastest).
struct FieldGrid {
    int nx = 1, ny = 1, nz = 1;
    std::vector<uint8_t> valid; ///< 1 = valid
    size_t size() const { return size_t(nx) * ny * nz; }
};

struct AdvectResult {
    std::vector<uint32_t> endCell; ///< per particle, a valid grid index
    std::vector<uint32_t> steps;
    std::vector<Termination> reason;
    std::array<size_t, 4> counts{}; ///< particles per Termination
};

/// light: 4 floats (fx, fy, fz, Σ Y ΔΩ) per grid point (ignored at invalid points);
/// starts: the grid index of each particle (valid points).
AdvectResult advect(Device& device, const FieldGrid& grid, const std::vector<float>& light,
                    const std::vector<uint32_t>& starts, const AdvectSettings& settings = {});

/// The float64 twins, per item as in the kernel.
std::array<double, 4> fieldTwin(const float* light, bool valid, double eps);
void advectTwin(const FieldGrid& grid, const std::vector<std::array<double, 4>>& field, uint32_t start,
                const AdvectSettings& settings, uint32_t& endCell, uint32_t& steps, Termination& reason);

int defaultMaxSteps(const FieldGrid& grid, float step);

} // namespace pp
