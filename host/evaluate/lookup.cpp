// The box lookup of DESIGN.md §8 in float (the evaluation's hot loop) and its
// plain float64 twin. The float version works in two passes over the 512
// directions: first the corrected direction's map coordinates (branch-free, so
// the compiler vectorises it), then the bilinear taps.
#include "evaluate/lookup.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

namespace pp {

const char* lookupName(LookupModel m) {
    return m == LookupModel::Box ? "box" : "plain";
}

std::optional<LookupModel> parseLookup(const std::string& s) {
    if (s == "box") return LookupModel::Box;
    if (s == "plain") return LookupModel::Plain;
    return std::nullopt;
}

float ProjectionBox::volume() const {
    const glm::vec3 e = glm::max(max - min, glm::vec3(0.0f));
    return e.x * e.y * e.z;
}

bool ProjectionBox::contains(const glm::vec3& p) const {
    return p.x >= min.x && p.y >= min.y && p.z >= min.z && p.x <= max.x && p.y <= max.y && p.z <= max.z;
}

namespace {

#if defined(__x86_64__)
#define PP_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define PP_CLONES
#endif

// The 512 directions of the 32×16 map, as structure of arrays, with their reciprocals (none of
// the 512 has a zero component: θ and φ are at pixel centres).
struct Directions {
    alignas(64) std::array<float, EvalPixels> x, y, z, ix, iy, iz;
    Directions() {
        for (int j = 0; j < EvalHeight; ++j)
            for (int i = 0; i < EvalWidth; ++i) {
                const double th = std::numbers::pi * (j + 0.5) / EvalHeight;
                const double ph = 2 * std::numbers::pi * (i + 0.5) / EvalWidth;
                const int k = j * EvalWidth + i;
                x[k] = float(std::sin(th) * std::cos(ph));
                y[k] = float(std::cos(th));
                z[k] = float(std::sin(th) * std::sin(ph));
                ix[k] = 1.0f / x[k], iy[k] = 1.0f / y[k], iz[k] = 1.0f / z[k];
            }
    }
};

const Directions& directions() {
    static const Directions d;
    return d;
}

// atan2 from a degree-11 odd minimax polynomial of atan on [0, 1] (error about 1e-5 rad, 5e-5 of
// a map pixel): std::atan2 twice per direction was most of the lookup's time.
inline float fastAtan2(float y, float x) {
    const float ax = std::fabs(x), ay = std::fabs(y);
    const float hi = std::max(ax, ay), lo = std::min(ax, ay);
    const float z = lo / std::max(hi, 1e-30f);
    const float s = z * z;
    float r =
        z *
        (0.99997726f +
         s * (-0.33262347f + s * (0.19354346f + s * (-0.11643287f + s * (0.05265332f + s * -0.01172120f)))));
    r = ay > ax ? float(std::numbers::pi / 2) - r : r;
    r = x < 0.0f ? float(std::numbers::pi) - r : r;
    return y < 0.0f ? -r : r;
}

// Exit distance of x + tω from [lo, hi] along one axis (inverse: 1/ω, never 0 for the map's
// directions).
inline float slabExit(float x, float w, float inverse, float lo, float hi) {
    return ((w > 0.0f ? hi : lo) - x) * inverse;
}

} // namespace

PP_CLONES
void boxLookup(const float* map, const glm::vec3& P, const ProjectionBox& box, const glm::vec3& x,
               float* out) {
    const Directions& d = directions();
    alignas(64) float us[EvalPixels], vs[EvalPixels];
    // Pass 1: the corrected direction ω' of every ω, as continuous pixel coordinates (u, v).
    for (int k = 0; k < EvalPixels; ++k) {
        const float wx = d.x[k], wy = d.y[k], wz = d.z[k];
        float t = std::min(slabExit(x.x, wx, d.ix[k], box.min.x, box.max.x),
                           std::min(slabExit(x.y, wy, d.iy[k], box.min.y, box.max.y),
                                    slabExit(x.z, wz, d.iz[k], box.min.z, box.max.z)));
        t = t > 0.0f ? t : 0.0f; // x on a face or outside the box: h = x
        float hx = x.x + t * wx - P.x, hy = x.y + t * wy - P.y, hz = x.z + t * wz - P.z;
        const bool degenerate = !(hx * hx + hy * hy + hz * hz > 1e-12f) | !(t < 1e30f);
        hx = degenerate ? wx : hx;
        hy = degenerate ? wy : hy;
        hz = degenerate ? wz : hz;
        float ph = fastAtan2(hz, hx); // (−π, π]
        ph = ph < 0.0f ? ph + float(2 * std::numbers::pi) : ph;
        const float th = fastAtan2(std::sqrt(hx * hx + hz * hz), hy); // [0, π]
        us[k] = ph * float(EvalWidth / (2 * std::numbers::pi)) - 0.5f;
        vs[k] =
            std::min(std::max(th * float(EvalHeight / std::numbers::pi) - 0.5f, 0.0f), float(EvalHeight - 1));
    }
    // Pass 2: bilinear taps, wrapping in azimuth.
    for (int k = 0; k < EvalPixels; ++k) {
        const float uf = std::floor(us[k]), vf = std::floor(vs[k]);
        const float fu = us[k] - uf, fv = vs[k] - vf;
        const int i0 = (int(uf) + 2 * EvalWidth) % EvalWidth, i1 = (i0 + 1) % EvalWidth;
        const int j0 = int(vf), j1 = std::min(j0 + 1, EvalHeight - 1);
        const int a = j0 * EvalWidth + i0, b = j0 * EvalWidth + i1, c = j1 * EvalWidth + i0,
                  e = j1 * EvalWidth + i1;
        const float wa = (1 - fu) * (1 - fv), wb = fu * (1 - fv), wc = (1 - fu) * fv, we = fu * fv;
        for (int ch = 0; ch < 3; ++ch) {
            const float* m = map + ch * EvalPixels;
            out[ch * EvalPixels + k] = wa * m[a] + wb * m[b] + wc * m[c] + we * m[e];
        }
    }
}

void boxLookupReference(const float* map, const glm::dvec3& P, const glm::dvec3& lo, const glm::dvec3& hi,
                        const glm::dvec3& x, double* out) {
    for (int j = 0; j < EvalHeight; ++j)
        for (int i = 0; i < EvalWidth; ++i) {
            const double th = std::numbers::pi * (j + 0.5) / EvalHeight;
            const double ph = 2 * std::numbers::pi * (i + 0.5) / EvalWidth;
            const glm::dvec3 w(std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph));
            // The exit of the ray from the box: the nearest face ahead on each axis.
            double t = std::numeric_limits<double>::infinity();
            for (int a = 0; a < 3; ++a)
                if (std::abs(w[a]) > 1e-12) t = std::min(t, ((w[a] > 0 ? hi[a] : lo[a]) - x[a]) / w[a]);
            t = std::max(t, 0.0);
            glm::dvec3 dir = std::isfinite(t) ? x + t * w - P : w;
            if (glm::dot(dir, dir) <= 1e-12) dir = w;
            dir = glm::normalize(dir);
            double phi = std::atan2(dir.z, dir.x);
            if (phi < 0) phi += 2 * std::numbers::pi;
            const double theta = std::acos(std::clamp(dir.y, -1.0, 1.0));
            const double u = phi / (2 * std::numbers::pi) * EvalWidth - 0.5;
            const double v =
                std::clamp(theta / std::numbers::pi * EvalHeight - 0.5, 0.0, double(EvalHeight - 1));
            const double uf = std::floor(u), vf = std::floor(v);
            const int i0 = ((int(uf) % EvalWidth) + EvalWidth) % EvalWidth, i1 = (i0 + 1) % EvalWidth;
            const int j0 = int(vf), j1 = std::min(j0 + 1, EvalHeight - 1);
            const double fu = u - uf, fv = v - vf;
            for (int c = 0; c < 3; ++c) {
                const float* m = map + c * EvalPixels;
                out[c * EvalPixels + j * EvalWidth + i] =
                    (1 - fu) * (1 - fv) * m[j0 * EvalWidth + i0] + fu * (1 - fv) * m[j0 * EvalWidth + i1] +
                    (1 - fu) * fv * m[j1 * EvalWidth + i0] + fu * fv * m[j1 * EvalWidth + i1];
            }
        }
}

} // namespace pp
