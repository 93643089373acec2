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
#include <map>
#include <memory>
#include <mutex>
#include <numbers>

namespace pp {

const char* lookupName(LookupModel m) {
    switch (m) {
    case LookupModel::Box:
        return "box";
    case LookupModel::BoxFixed:
        return "box-fixed";
    case LookupModel::Plain:
        return "plain";
    }
    return "plain";
}

std::optional<LookupModel> parseLookup(const std::string& s) {
    if (s == "box") return LookupModel::Box;
    if (s == "box-fixed") return LookupModel::BoxFixed;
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

// The directions of a W×H map at its pixel centres, as structure of arrays, with their reciprocals
// (none has a zero component: θ and φ are at pixel centres).
struct Directions {
    std::vector<float> x, y, z, ix, iy, iz;
    Directions(int w, int h) {
        for (int j = 0; j < h; ++j)
            for (int i = 0; i < w; ++i) {
                const double th = std::numbers::pi * (j + 0.5) / h;
                const double ph = 2 * std::numbers::pi * (i + 0.5) / w;
                x.push_back(float(std::sin(th) * std::cos(ph)));
                y.push_back(float(std::cos(th)));
                z.push_back(float(std::sin(th) * std::sin(ph)));
                ix.push_back(1.0f / x.back()), iy.push_back(1.0f / y.back()), iz.push_back(1.0f / z.back());
            }
    }
};

const Directions& directions() {
    static const Directions d(EvalWidth, EvalHeight);
    return d;
}

// The directions of another size (the exact order gathers at the probe map's resolution), made
// once per size.
const Directions& directionsFor(int w, int h) {
    if (w == EvalWidth && h == EvalHeight) return directions();
    static std::mutex mutex;
    static std::map<std::pair<int, int>, std::unique_ptr<Directions>> made;
    std::lock_guard<std::mutex> lock(mutex);
    auto& d = made[{w, h}];
    if (!d) d = std::make_unique<Directions>(w, h);
    return *d;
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
// The map read has width W and height H: u in [−0.5, W − 0.5), v clamped to [0, H − 1].
__attribute__((always_inline)) inline void correctedCoordinates(const Directions& d, int count, int W, int H,
                                                                const glm::vec3& P, const ProjectionBox& box,
                                                                const glm::vec3& x, float* __restrict us,
                                                                float* __restrict vs) {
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
    const float uScale = float(W / (2 * std::numbers::pi)), vScale = float(H / std::numbers::pi),
                vMax = float(H - 1);
    constexpr float twoPi = float(2 * std::numbers::pi);
    for (int k = 0; k < count; ++k) {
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
        vs[k] = std::min(std::max(th * vScale - 0.5f, 0.0f), vMax);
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
    correctedCoordinates(directions(), EvalPixels, EvalWidth, EvalHeight, P, box, x, us, vs);
    for (int k = 0; k < EvalPixels; ++k) {
        const Rgbx v = bilinearTap(map, us[k], vs[k]);
        out[k] = v[0], out[EvalPixels + k] = v[1], out[2 * EvalPixels + k] = v[2];
    }
}

// The same taps on a fine map of any size (u wraps by adding W below 0).
__attribute__((always_inline)) inline Rgbx fineTap(const FineLookupMap& p, float u, float v) {
    const float uf = std::floor(u), vf = std::floor(v);
    const float fu = u - uf, fv = v - vf;
    const int i0 = int(uf) + (uf < 0.0f ? p.width : 0), j0 = int(vf);
    const int stride = p.width + 1;
    const float* t = p.texel.data() + 4 * (size_t(j0) * stride + i0);
    Rgbx a, b, c, e;
    std::memcpy(&a, t, sizeof a);
    std::memcpy(&b, t + 4, sizeof b);
    std::memcpy(&c, t + 4 * stride, sizeof c);
    std::memcpy(&e, t + 4 * stride + 4, sizeof e);
    return (1 - fv) * ((1 - fu) * a + fu * b) + fv * ((1 - fu) * c + fu * e);
}

// The exact order's gather: the fine map read at its own W×H directions at x, planar into out.
__attribute__((always_inline)) inline void fineLookupBody(const FineLookupMap& map, const glm::vec3& P,
                                                          const ProjectionBox& box, const glm::vec3& x,
                                                          float* out) {
    const int n = map.width * map.height;
    thread_local std::vector<float> us, vs;
    us.resize(n), vs.resize(n);
    correctedCoordinates(directionsFor(map.width, map.height), n, map.width, map.height, P, box, x, us.data(),
                         vs.data());
    for (int k = 0; k < n; ++k) {
        const Rgbx v = fineTap(map, us[k], vs[k]);
        out[k] = v[0], out[n + k] = v[1], out[2 * n + k] = v[2];
    }
}

// The error against the point's map a as the taps come: per row, Σ (a − v)² and Σ v² in four
// interleaved RGB accumulators (so that additions do not wait on each other), then times the
// row's ΔΩ, in double.
__attribute__((always_inline)) inline double lookupErrorBody(const float* a, double normA,
                                                             const LookupMap& map, const glm::vec3& P,
                                                             const ProjectionBox& box, const glm::vec3& x) {
    alignas(64) float us[EvalPixels], vs[EvalPixels];
    correctedCoordinates(directions(), EvalPixels, EvalWidth, EvalHeight, P, box, x, us, vs);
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

PP_VERSIONS(void fineLookupKernel(const FineLookupMap& map, const glm::vec3& P, const ProjectionBox& box,
                                  const glm::vec3& x, float* out),
            { fineLookupBody(map, P, box, x, out); })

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

FineLookupMap::FineLookupMap(const float* map, int w, int h) : width(w), height(h) {
    const size_t n = size_t(w) * h;
    texel.assign(4 * size_t(w + 1) * (h + 1), 0.0f);
    for (int j = 0; j <= h; ++j)
        for (int i = 0; i <= w; ++i) {
            const size_t src = size_t(std::min(j, h - 1)) * w + i % w;
            float* t = texel.data() + 4 * (size_t(j) * (w + 1) + i);
            t[0] = map[src], t[1] = map[n + src], t[2] = map[2 * n + src];
        }
}

void boxLookup(const LookupMap& map, const glm::vec3& P, const ProjectionBox& box, const glm::vec3& x,
               float* out) {
    lookupKernel(map, P, box, x, out);
}

void boxExactLookup(const FineLookupMap& map, const glm::vec3& P, const ProjectionBox& box,
                    const glm::vec3& x, bool prefilter, float* out) {
    thread_local std::vector<float> gathered;
    gathered.resize(3 * size_t(map.width) * map.height);
    fineLookupKernel(map, P, box, x, gathered.data());
    if (!prefilter) return reduceProbe(gathered.data(), map.width, map.height, out);
    float reduced[EvalFloats];
    reduceProbe(gathered.data(), map.width, map.height, reduced);
    prefilterMap(reduced, out);
}

ProbeLookup prepareLookup(const EvalMaps& maps, size_t k, LookupModel model, bool raw) {
    ProbeLookup p{model,
                  raw,
                  LookupMap(model == LookupModel::BoxFixed && !raw ? maps.filteredOf(k) : maps.rawOf(k)),
                  {}};
    if (model == LookupModel::Box && maps.hasFine())
        p.fine = FineLookupMap(maps.fineOf(k), maps.fineWidth, maps.fineHeight);
    return p;
}

double boxLookupError(const float* pointMap, double pointNorm, const ProbeLookup& probe, const glm::vec3& P,
                      const ProjectionBox& box, const glm::vec3& x) {
    if (probe.model == LookupModel::Box && !probe.fine.empty()) {
        float looked[EvalFloats];
        boxExactLookup(probe.fine, P, box, x, !probe.raw, looked);
        return mapError(pointMap, pointNorm, looked);
    }
    if (probe.model == LookupModel::Box && !probe.raw) {
        // The loops' order: the unfiltered 32×16 map looked up, then prefiltered at x.
        float looked[EvalFloats], filtered[EvalFloats];
        lookupKernel(probe.map, P, box, x, looked);
        prefilterMap(looked, filtered);
        return mapError(pointMap, pointNorm, filtered);
    }
    return lookupErrorKernel(pointMap, pointNorm, probe.map, P, box, x);
}

void boxLookup(const float* map, const glm::vec3& P, const ProjectionBox& box, const glm::vec3& x,
               float* out) {
    lookupKernel(LookupMap(map), P, box, x, out);
}

double boxLookupError(const float* pointMap, double pointNorm, const LookupMap& probeMap,
                      const glm::vec3& probe, const ProjectionBox& box, const glm::vec3& x) {
    return lookupErrorKernel(pointMap, pointNorm, probeMap, probe, box, x);
}

namespace {

// ΔΩ of a pixel of row j of a W×H map, and the direction of pixel (j, i): DESIGN.md §2.
double pixelSolidAngle(int j, int w, int h) {
    return 2 * std::numbers::pi / w *
           (std::cos(std::numbers::pi * j / h) - std::cos(std::numbers::pi * (j + 1) / h));
}

glm::dvec3 pixelDirection(int j, int i, int w, int h) {
    const double th = std::numbers::pi * (j + 0.5) / h, ph = 2 * std::numbers::pi * (i + 0.5) / w;
    return {std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph)};
}

// P's map (planar, W×H) read bilinearly at the corrected direction of ω from x (RGB).
glm::dvec3 correctedRead(const float* map, int w, int h, const glm::dvec3& P, const glm::dvec3& lo,
                         const glm::dvec3& hi, const glm::dvec3& x, const glm::dvec3& omega) {
    double t = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a)
        if (std::abs(omega[a]) > 1e-12) t = std::min(t, ((omega[a] > 0 ? hi[a] : lo[a]) - x[a]) / omega[a]);
    t = std::max(t, 0.0);
    glm::dvec3 dir = std::isfinite(t) ? x + t * omega - P : omega;
    if (glm::dot(dir, dir) <= 1e-12) dir = omega;
    dir = glm::normalize(dir);
    double phi = std::atan2(dir.z, dir.x);
    if (phi < 0) phi += 2 * std::numbers::pi;
    const double theta = std::acos(std::clamp(dir.y, -1.0, 1.0));
    const double u = phi / (2 * std::numbers::pi) * w - 0.5;
    const double v = std::clamp(theta / std::numbers::pi * h - 0.5, 0.0, double(h - 1));
    const double uf = std::floor(u), vf = std::floor(v);
    const int i0 = ((int(uf) % w) + w) % w, i1 = (i0 + 1) % w;
    const int j0 = int(vf), j1 = std::min(j0 + 1, h - 1);
    const double fu = u - uf, fv = v - vf;
    glm::dvec3 out;
    for (int c = 0; c < 3; ++c) {
        const float* m = map + size_t(c) * w * h;
        out[c] = (1 - fu) * (1 - fv) * m[j0 * w + i0] + fu * (1 - fv) * m[j0 * w + i1] +
                 (1 - fu) * fv * m[j1 * w + i0] + fu * fv * m[j1 * w + i1];
    }
    return out;
}

} // namespace

void boxLookupReference(const float* map, const glm::dvec3& P, const glm::dvec3& lo, const glm::dvec3& hi,
                        const glm::dvec3& x, double* out) {
    for (int j = 0; j < EvalHeight; ++j)
        for (int i = 0; i < EvalWidth; ++i) {
            const glm::dvec3 L = correctedRead(map, EvalWidth, EvalHeight, P, lo, hi, x,
                                               pixelDirection(j, i, EvalWidth, EvalHeight));
            for (int c = 0; c < 3; ++c)
                out[c * EvalPixels + j * EvalWidth + i] = L[c];
        }
}

void boxExactReference(const float* map, int w, int h, const glm::dvec3& P, const glm::dvec3& lo,
                       const glm::dvec3& hi, const glm::dvec3& x, bool prefilter, double* out) {
    // Look up at x's W×H directions and reduce to 32×16: each pixel into the target its centre
    // falls in, weighted by its ΔΩ.
    std::vector<double> sum(EvalFloats, 0.0), weight(EvalPixels, 0.0);
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
            const glm::dvec3 L = correctedRead(map, w, h, P, lo, hi, x, pixelDirection(j, i, w, h));
            const int o = std::min(EvalHeight - 1, int((j + 0.5) * EvalHeight / h)) * EvalWidth +
                          std::min(EvalWidth - 1, int((i + 0.5) * EvalWidth / w));
            const double dOmega = pixelSolidAngle(j, w, h);
            weight[o] += dOmega;
            for (int c = 0; c < 3; ++c)
                sum[c * EvalPixels + o] += dOmega * L[c];
        }
    std::vector<double> reduced(EvalFloats);
    for (int k = 0; k < EvalFloats; ++k)
        reduced[k] = sum[k] / weight[k % EvalPixels];
    if (!prefilter) return void(std::copy(reduced.begin(), reduced.end(), out));
    // The normalised cos^8 lobe over the 32×16 pixels, taps below 1e-4 of its peak left out.
    for (int jo = 0; jo < EvalHeight; ++jo)
        for (int io = 0; io < EvalWidth; ++io) {
            const glm::dvec3 d = pixelDirection(jo, io, EvalWidth, EvalHeight);
            double total = 0, acc[3] = {0, 0, 0};
            for (int j = 0; j < EvalHeight; ++j)
                for (int i = 0; i < EvalWidth; ++i) {
                    const double c = glm::dot(d, pixelDirection(j, i, EvalWidth, EvalHeight));
                    if (c <= 0 || std::pow(c, 8.0) < 1e-4) continue;
                    const double wgt = std::pow(c, 8.0) * pixelSolidAngle(j, EvalWidth, EvalHeight);
                    total += wgt;
                    for (int ch = 0; ch < 3; ++ch)
                        acc[ch] += wgt * reduced[ch * EvalPixels + j * EvalWidth + i];
                }
            for (int ch = 0; ch < 3; ++ch)
                out[ch * EvalPixels + jo * EvalWidth + io] = acc[ch] / total;
        }
}

} // namespace pp
