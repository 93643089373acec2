// The bounds every input is held to (docs/scene-format.md, "Bounds"), in one place so that the
// scene file, the command line, edits, grid.json and images all refuse the same values.
//
// Why a coordinate bound at all: Embree asserts (SIGABRT) on rays whose origin or extent
// overflows float arithmetic, and well before that the ray offsets and the grid's float
// positions lose every digit that matters: at 1e20 a run "succeeds" with one probe and error 0.
// A million metres is a thousand kilometres, far beyond any level, and leaves float positions
// a resolution of 6 cm there (0.5 mm at 4 km, where real terrains end).
#pragma once
#include <cmath>
#include <cstddef>
#include <string>

#include <glm/glm.hpp>

namespace pp {

/// Largest |coordinate| of any position, vertex or extent, in metres, after the scene's scale.
inline constexpr double kMaxCoordinate = 1e6;

/// Smallest grid spacing (a tenth of a millimetre): below it neighbouring float positions of a
/// grid at kMaxCoordinate coincide, and no level needs it.
inline constexpr double kMinSpacing = 1e-4;

/// Largest grid spacing: the width of the coordinate bound. A larger spacing leaves no room for
/// a second point inside it, and a value of 1e300 would overflow float arithmetic downstream.
inline constexpr double kMaxSpacing = 2 * kMaxCoordinate;

/// Largest image side read from a file, and the largest pixel count, checked against the
/// file's header before any pixel is allocated: a header may claim 100000x100000. The count is
/// that of the largest probe `--resolution` makes, 16384x8192 (1.5 GiB of float RGB).
inline constexpr int kMaxImageSide = 65536;
inline constexpr size_t kMaxImagePixels = size_t(16384) * 8192;
inline constexpr int kMaxImageChannels = 64;

/// True when v is finite and within ±kMaxCoordinate.
inline bool coordinateOk(double v) {
    return std::isfinite(v) && std::fabs(v) <= kMaxCoordinate;
}
inline bool coordinateOk(const glm::vec3& p) {
    return coordinateOk(p.x) && coordinateOk(p.y) && coordinateOk(p.z);
}

/// "expected finite coordinates within ±1e+06 m", for messages.
inline std::string coordinateExpectation() {
    return "expected finite coordinates within ±1e+06 m";
}

} // namespace pp
