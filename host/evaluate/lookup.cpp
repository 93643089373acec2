// The box lookup of DESIGN.md §8 in float (the evaluation's hot loop) and its
// plain float64 twin. The float version works in two passes over the 512
// directions: first the corrected direction's map coordinates (vectorised),
// then the bilinear taps from the probe's LookupMap (each texel's RGB in one
// 16-byte load, the four taps at fixed offsets), either written out
// (boxLookup) or summed into e against the point's map as they come
// (boxLookupError).
#include "evaluate/lookup.hpp"
#include "evaluate/error_parts.hpp"
#include "evaluate/lookup_map.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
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

// Pass 1: the corrected direction ω' of each of the 512 directions ω, as continuous pixel
// coordinates (u, v) of the probe's map. Written so that GCC vectorises it (8 directions per
// AVX2 instruction): every comparison is unconditional and selects instead of branching, and no
// library call is left (the file is compiled with -fno-math-errno and -fno-trapping-math, see
// CMakeLists.txt: sqrt is an instruction, and selects may be computed on both sides).
// q = x − P; the face ahead on each axis is a select on the sign of ω (no ω component is zero).
__attribute__((always_inline)) inline void correctedCoordinates(const glm::vec3& P, const ProjectionBox& box,
                                                                const glm::vec3& x, float* __restrict us,
                                                                float* __restrict vs) {
    const Directions& d = directions();
    const float* __restrict dx = d.x.data();
    const float* __restrict dy = d.y.data();
    const float* __restrict dz = d.z.data();
    const float* __restrict ix = d.ix.data();
    const float* __restrict iy = d.iy.data();
    const float* __restrict iz = d.iz.data();
    // Distances from x to the faces, and x relative to P: per point, not per direction.
    const float loX = box.min.x - x.x, hiX = box.max.x - x.x, loY = box.min.y - x.y, hiY = box.max.y - x.y,
                loZ = box.min.z - x.z, hiZ = box.max.z - x.z;
    const float qx = x.x - P.x, qy = x.y - P.y, qz = x.z - P.z;
    constexpr float uScale = float(EvalWidth / (2 * std::numbers::pi)),
                    vScale = float(EvalHeight / std::numbers::pi), twoPi = float(2 * std::numbers::pi);
    for (int k = 0; k < EvalPixels; ++k) {
        const float wx = dx[k], wy = dy[k], wz = dz[k];
        const float tx = (wx > 0.0f ? hiX : loX) * ix[k], ty = (wy > 0.0f ? hiY : loY) * iy[k],
                    tz = (wz > 0.0f ? hiZ : loZ) * iz[k];
        const float t = std::max(std::min(tx, std::min(ty, tz)), 0.0f); // x on a face or outside: h = x
        float hx = qx + t * wx, hy = qy + t * wy, hz = qz + t * wz;
        // h at P (or a box so large that t overflows): read along ω itself. (One comparison of a
        // min: GCC does not vectorise the & of two comparisons.)
        const float n2 = hx * hx + hy * hy + hz * hz;
        const bool usable = std::min(n2 - 1e-12f, 1e30f - t) > 0.0f;
        hx = usable ? hx : wx;
        hy = usable ? hy : wy;
        hz = usable ? hz : wz;
        float ph = fastAtan2(hz, hx); // (−π, π]
        ph = ph < 0.0f ? ph + twoPi : ph;
        const float th = fastAtan2(std::sqrt(hx * hx + hz * hz), hy); // [0, π]
        us[k] = ph * uScale - 0.5f;
        vs[k] = std::min(std::max(th * vScale - 0.5f, 0.0f), float(EvalHeight - 1));
    }
}

// Pass 2: the bilinear taps of direction k, each texel's RGB at once (GCC's vector extension:
// one 16-byte load and multiply-add per tap, from LookupMap's layout).
typedef float Rgbx __attribute__((vector_size(16)));

__attribute__((always_inline)) inline Rgbx bilinearTap(const LookupMap& p, float u, float v) {
    const float uf = std::floor(u), vf = std::floor(v);
    const float fu = u - uf, fv = v - vf;
    // u ≥ −0.5, so uf ≥ −1: & 31 wraps −1 to 31 (two's complement), like a modulo.
    const int i0 = int(uf) & (EvalWidth - 1), j0 = int(vf);
    const float* t = p.texel[j0 * LookupMap::Width + i0];
    Rgbx a, b, c, e;
    std::memcpy(&a, t, sizeof a);
    std::memcpy(&b, t + 4, sizeof b);
    std::memcpy(&c, t + 4 * LookupMap::Width, sizeof c);
    std::memcpy(&e, t + 4 * LookupMap::Width + 4, sizeof e);
    return (1 - fv) * ((1 - fu) * a + fu * b) + fv * ((1 - fu) * c + fu * e);
}

__attribute__((always_inline)) inline void lookupBody(const LookupMap& map, const glm::vec3& P,
                                                      const ProjectionBox& box, const glm::vec3& x,
                                                      float* out) {
    alignas(64) float us[EvalPixels], vs[EvalPixels];
    correctedCoordinates(P, box, x, us, vs);
    for (int k = 0; k < EvalPixels; ++k) {
        const Rgbx v = bilinearTap(map, us[k], vs[k]);
        out[k] = v[0], out[EvalPixels + k] = v[1], out[2 * EvalPixels + k] = v[2];
    }
}

// The error against the point's map a as the taps come: per row, Σ (a − v)² and Σ v² in four
// interleaved RGB accumulators (so that additions do not wait on each other), then times the
// row's ΔΩ, in double.
__attribute__((always_inline)) inline double lookupErrorBody(const float* a, double normA,
                                                             const LookupMap& map, const glm::vec3& P,
                                                             const ProjectionBox& box, const glm::vec3& x) {
    alignas(64) float us[EvalPixels], vs[EvalPixels];
    correctedCoordinates(P, box, x, us, vs);
    const float* rowWeight = evalRowSolidAngles();
    double dd = 0, bb = 0;
    for (int j = 0; j < EvalHeight; ++j) {
        Rgbx accD[4] = {}, accB[4] = {};
        for (int i = 0; i < EvalWidth; ++i) {
            const int k = j * EvalWidth + i;
            const Rgbx v = bilinearTap(map, us[k], vs[k]);
            const Rgbx own = {a[k], a[EvalPixels + k], a[2 * EvalPixels + k], 0.0f};
            const Rgbx d = own - v;
            accD[i & 3] += d * d;
            accB[i & 3] += v * v;
        }
        const Rgbx sd = (accD[0] + accD[1]) + (accD[2] + accD[3]),
                   sb = (accB[0] + accB[1]) + (accB[2] + accB[3]);
        dd += double(rowWeight[j]) * (double(sd[0]) + double(sd[1]) + double(sd[2]));
        bb += double(rowWeight[j]) * (double(sb[0]) + double(sb[1]) + double(sb[2]));
    }
    return errorOfSums(dd, normA, std::sqrt(bb));
}

// Compiled for AVX-512, AVX2 and the baseline; the loader picks one per machine. (Function
// multiversioning by `target`: GCC 12 does not vectorise pass 1 inside `target_clones`.)
#if defined(__x86_64__)
#define PP_VERSION(isa) __attribute__((target(isa)))
#define PP_VERSIONS(declaration, body)                                                                       \
    PP_VERSION("arch=x86-64-v4")                                                                             \
    declaration body PP_VERSION("arch=x86-64-v3") declaration body PP_VERSION("default") declaration body
#else
#define PP_VERSIONS(declaration, body) declaration body
#endif

PP_VERSIONS(void lookupKernel(const LookupMap& map, const glm::vec3& P, const ProjectionBox& box,
                              const glm::vec3& x, float* out),
            { lookupBody(map, P, box, x, out); })

PP_VERSIONS(double lookupErrorKernel(const float* a, double normA, const LookupMap& map, const glm::vec3& P,
                                     const ProjectionBox& box, const glm::vec3& x),
            { return lookupErrorBody(a, normA, map, P, box, x); })

} // namespace

LookupMap::LookupMap(const float* map) {
    for (int j = 0; j < Rows; ++j)
        for (int i = 0; i < Width; ++i) {
            const int src = std::min(j, EvalHeight - 1) * EvalWidth + i % EvalWidth;
            float* t = texel[j * Width + i];
            t[0] = map[src], t[1] = map[EvalPixels + src], t[2] = map[2 * EvalPixels + src], t[3] = 0.0f;
        }
}

void boxLookup(const LookupMap& map, const glm::vec3& P, const ProjectionBox& box, const glm::vec3& x,
               float* out) {
    lookupKernel(map, P, box, x, out);
}

void boxLookup(const float* map, const glm::vec3& P, const ProjectionBox& box, const glm::vec3& x,
               float* out) {
    lookupKernel(LookupMap(map), P, box, x, out);
}

double boxLookupError(const float* pointMap, double pointNorm, const LookupMap& probeMap,
                      const glm::vec3& probe, const ProjectionBox& box, const glm::vec3& x) {
    return lookupErrorKernel(pointMap, pointNorm, probeMap, probe, box, x);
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
