// Helpers of the renderer's tests: pixel directions and solid angles of the
// equirect mapping (docs/design.md#conventions), and small sums over a probe.
#pragma once
#include <cmath>
#include <functional>

#include <glm/glm.hpp>

#include "core/image.hpp"

namespace pp::test {

constexpr double Pi = 3.14159265358979323846;

inline glm::dvec3 pixelDirection(int i, int j, int W, int H, double di = 0.5, double dj = 0.5) {
    const double th = Pi * (j + dj) / H, ph = 2 * Pi * (i + di) / W;
    return {std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph)};
}

inline double pixelSolidAngle(int j, int W, int H) {
    return 2 * Pi / W * (std::cos(Pi * j / H) - std::cos(Pi * (j + 1) / H));
}

/// Σ weight(d) · value(c) · ΔΩ over all pixels, for channel c.
inline double weightedSum(const PlanarImage& img, int c,
                          const std::function<double(const glm::dvec3&)>& weight) {
    double s = 0;
    for (int j = 0; j < img.height; ++j)
        for (int i = 0; i < img.width; ++i)
            s += weight(pixelDirection(i, j, img.width, img.height)) * img.plane(c)[j * img.width + i] *
                 pixelSolidAngle(j, img.width, img.height);
    return s;
}

/// The average of f over pixel (i,j), uniform in solid angle (as the renderer jitters), n x n points.
inline double pixelAverage(int i, int j, int W, int H, const std::function<double(const glm::dvec3&)>& f,
                           int n = 8) {
    const double c0 = std::cos(Pi * j / H), c1 = std::cos(Pi * (j + 1) / H);
    double s = 0;
    for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b) {
            const double ct = c0 + (b + 0.5) / n * (c1 - c0), st = std::sqrt(std::max(0.0, 1 - ct * ct));
            const double ph = 2 * Pi * (i + (a + 0.5) / n) / W;
            s += f({st * std::cos(ph), ct, st * std::sin(ph)});
        }
    return s / (n * n);
}

/// Form factor from a differential area to a parallel a x b rectangle whose corner is straight
/// above it at height h (the textbook closed form).
inline double formFactorCorner(double a, double b, double h) {
    const double A = a / h, B = b / h;
    return 1 / (2 * Pi) *
           (A / std::sqrt(1 + A * A) * std::atan(B / std::sqrt(1 + A * A)) +
            B / std::sqrt(1 + B * B) * std::atan(A / std::sqrt(1 + B * B)));
}

} // namespace pp::test
