// The dense grid of candidate probe positions and its validity (docs/design.md).
#pragma once
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace pp {

/// Why a grid point is not rendered; Valid points are.
enum class PointState : uint8_t {
    Valid = 0,
    InsideGeometry,
    TooClose,
    Excluded,
    OutsideImportance,
    Unreachable,
    AboveFloor,  ///< higher than grid.max_above_floor over the first surface below it
    OutsideLevel ///< (the last state: the feature cache range-checks against it) no ray of the inside test
                 ///< hits anything: open sky, or a grid beside the level
};

/// A regular grid, x fastest, then y, then z. Point (x,y,z) sits at min + spacing * (x,y,z).
struct Grid {
    glm::vec3 min{0.0f};
    float spacing = 1.0f;
    glm::ivec3 dims{0};
    std::vector<PointState> state; ///< one per point

    size_t size() const { return size_t(dims.x) * dims.y * dims.z; }
    size_t index(int x, int y, int z) const { return (size_t(z) * dims.y + y) * dims.x + x; }
    glm::ivec3 coords(size_t i) const {
        return {int(i % dims.x), int((i / dims.x) % dims.y), int(i / (size_t(dims.x) * dims.y))};
    }
    glm::vec3 position(size_t i) const { return min + spacing * glm::vec3(coords(i)); }
    bool valid(size_t i) const { return state[i] == PointState::Valid; }
    size_t validCount() const {
        size_t n = 0;
        for (auto s : state)
            n += s == PointState::Valid;
        return n;
    }
    /// The grid point at p (within a thousandth of a spacing on every axis), if p is on one: a
    /// probe there renders as that point's probe (its id and seed are the grid index).
    std::optional<size_t> pointAt(const glm::vec3& p) const {
        const glm::vec3 c = (p - min) / spacing;
        const glm::ivec3 r(glm::round(c));
        if (glm::all(glm::lessThan(glm::abs(c - glm::vec3(r)), glm::vec3(1e-3f))) &&
            glm::all(glm::greaterThanEqual(r, glm::ivec3(0))) && glm::all(glm::lessThan(r, dims)))
            return index(r.x, r.y, r.z);
        return std::nullopt;
    }
};

} // namespace pp
