// The accepted range of every number a user gives, in one place: the scene loader checks its
// fields and the command line its options against the same ranges, so `render.spp` and
// `--spp` accept the same values and say the same thing when they refuse one.
#pragma once
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>

#include "core/bounds.hpp"

namespace pp {

/// An integer range [lo, hi].
struct IntRange {
    int64_t lo, hi;
    bool contains(int64_t v) const { return v >= lo && v <= hi; }
    /// "an integer in [1, 64]", or "an integer >= 1" when hi is the type's maximum.
    std::string expected() const;
};

/// A range of finite numbers from lo to hi, each end open or closed.
struct RealRange {
    double lo, hi;
    bool openLo = false, openHi = false;
    bool contains(double v) const {
        return std::isfinite(v) && (openLo ? v > lo : v >= lo) && (openHi ? v < hi : v <= hi);
    }
    /// "a number > 0" or "a number in (0, 1]".
    std::string expected() const;
};

namespace ranges {
constexpr double inf = std::numeric_limits<double>::infinity();
constexpr int64_t intMax = std::numeric_limits<int>::max();

// The scene file's render, grid and placement fields and their options.
constexpr IntRange resolution{1, 16384}; ///< width and height of a probe
constexpr IntRange spp{1, 1 << 20};
constexpr IntRange bounces{0, 64};
constexpr RealRange spacing{kMinSpacing, kMaxSpacing}; ///< metres (after the scene's scale)
constexpr RealRange aggressiveness{0, inf, true};      ///< multiplies every threshold
constexpr IntRange maxProbes{1, intMax};
// Options with no scene field.
constexpr RealRange densityScale{0, 64, true};
constexpr IntRange batch{0, 1 << 20}; ///< 0: automatic
constexpr IntRange lumBins{2, 256};
constexpr IntRange hueBins{2, 360};
constexpr IntRange fftOrder{0, 16};
constexpr RealRange tau{0, inf, true};         ///< every matching threshold
constexpr RealRange fftWeightBase{0, 1, true}; ///< c of the c^M weights
constexpr RealRange step{0, 64, true};         ///< RK2 step, grid cells
constexpr IntRange minParticles{1, intMax};
constexpr RealRange mergeRadius{0, inf}; ///< grid cells
constexpr RealRange refineThreshold{0, inf, true};
constexpr RealRange probeClearance{0, 100}; ///< metres
constexpr RealRange roomGain{0, 1};         ///< of a room's mean e
constexpr IntRange threads{0, 4096};        ///< 0: all cores
} // namespace ranges

inline std::string IntRange::expected() const {
    if (hi == std::numeric_limits<int>::max() || hi == std::numeric_limits<int64_t>::max())
        return "an integer >= " + std::to_string(lo);
    return "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
}

inline std::string RealRange::expected() const {
    auto fmt = [](double v) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%g", v);
        return std::string(buf);
    };
    if (hi == ranges::inf) return std::string("a number ") + (openLo ? "> " : ">= ") + fmt(lo);
    return std::string("a number in ") + (openLo ? "(" : "[") + fmt(lo) + ", " + fmt(hi) +
           (openHi ? ")" : "]");
}

} // namespace pp
