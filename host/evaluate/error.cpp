// Reduction, prefiltering and the map error of docs/design.md#error.
#include "evaluate/error.hpp"
#include "evaluate/error_parts.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <numeric>

namespace pp {
namespace {

// On x86-64 the hot loops are compiled three times and the loader picks one per machine; other
// targets compile them once.
#if defined(__x86_64__)
#define PP_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define PP_CLONES
#endif

// Eight floats in GCC's vector extension: a map row is four of them. The functions that use it
// are compiled for AVX-512, AVX2 and the baseline (target_clones), and the loader picks one.
// Eight, not sixteen: a 64-byte vector on an AVX2 clone is lowered through the stack, which made
// the prefilter 12× slower (152 µs a map against 12.7 µs, bit for bit the same sums).
typedef float Lanes __attribute__((vector_size(32)));
// The helpers below are always inlined and never cross a call boundary, so GCC's note that a
// 32-byte vector changes the baseline's ABI does not apply to this file.
#pragma GCC diagnostic ignored "-Wpsabi"
constexpr int LaneCount = 8, RowVectors = 4;
static_assert(EvalWidth == LaneCount * RowVectors, "a row is four vectors of 8 floats");

// Eight floats from p (any alignment) and one float in every lane, as expressions, not
// functions: clang rejects a call that returns a 32-byte vector in the baseline clone even when
// it is inlined (the libFuzzer build of tools/fuzz compiles this file with clang).
typedef float UnalignedLanes __attribute__((vector_size(32), aligned(4), may_alias));
#define PP_LOAD_LANES(p) (*reinterpret_cast<const UnalignedLanes*>(p))
#define PP_BROADCAST(x) (Lanes{} + (x))

double solidAngle(int j, int w, int h) {
    const double t0 = std::numbers::pi * j / h, t1 = std::numbers::pi * (j + 1) / h;
    return 2.0 * std::numbers::pi / w * (std::cos(t0) - std::cos(t1));
}

glm::dvec3 direction(int j, int i, int w, int h) {
    const double th = std::numbers::pi * (j + 0.5) / h, ph = 2 * std::numbers::pi * (i + 0.5) / w;
    return {std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph)};
}

// The cos^8 lobe as a sparse operator: for each output pixel, the input pixels whose weight
// is above 1e-4 of the lobe's peak, normalised to sum 1 (ΔΩ included). The lobe is the same
// for every pixel of an output row, turned about +Y, so it is kept once per row, from the
// row's first pixel: input row j at azimuth offset delta (pixels, mod 32) has weight w.
struct Lobe {
    struct Tap {
        int j, delta;
        float w;
    };
    std::vector<uint32_t> start; // EvalHeight + 1
    std::vector<Tap> taps;
    Lobe() {
        start.push_back(0);
        for (int jo = 0; jo < EvalHeight; ++jo) {
            const glm::dvec3 d = direction(jo, 0, EvalWidth, EvalHeight);
            std::vector<Tap> row;
            std::vector<double> weights;
            double total = 0;
            for (int j = 0; j < EvalHeight; ++j)
                for (int i = 0; i < EvalWidth; ++i) {
                    const double c = glm::dot(d, direction(j, i, EvalWidth, EvalHeight));
                    if (c <= 0 || std::pow(c, 8.0) < 1e-4) continue;
                    const double w = std::pow(c, 8.0) * solidAngle(j, EvalWidth, EvalHeight);
                    row.push_back({j, i, 0.0f});
                    weights.push_back(w);
                    total += w;
                }
            for (size_t t = 0; t < row.size(); ++t) {
                row[t].w = float(weights[t] / total);
                taps.push_back(row[t]);
            }
            start.push_back(uint32_t(taps.size()));
        }
    }
};

const Lobe& lobe() {
    static const Lobe l;
    return l;
}

} // namespace

const float* evalRowSolidAngles() {
    static const std::array<float, EvalHeight> w = [] {
        std::array<float, EvalHeight> v;
        for (int j = 0; j < EvalHeight; ++j)
            v[j] = float(solidAngle(j, EvalWidth, EvalHeight));
        return v;
    }();
    return w.data();
}

PP_CLONES
void reduceProbe(const float* image, int W, int H, float* out) {
    if (W == EvalWidth && H == EvalHeight) {
        // Each target pixel is its one source pixel: ΔΩ·x/ΔΩ rounds back to x in float.
        std::copy_n(image, EvalFloats, out);
        return;
    }
    // A target pixel's weight is (ΔΩ of its source rows) × (number of its source columns), so
    // each source row is first summed into the 32 target columns, then added with its ΔΩ.
    std::vector<int> column(W);
    std::array<double, EvalWidth> columns{};
    for (int i = 0; i < W; ++i) {
        column[i] = std::min(EvalWidth - 1, int((i + 0.5) * EvalWidth / W));
        columns[column[i]] += 1;
    }
    std::array<double, EvalFloats> sum{};
    std::array<double, EvalHeight> rows{};
    std::array<double, EvalWidth> rowSum;
    for (int j = 0; j < H; ++j) {
        const int jo = std::min(EvalHeight - 1, int((j + 0.5) * EvalHeight / H));
        const double dOmega = solidAngle(j, W, H);
        rows[jo] += dOmega;
        for (int c = 0; c < 3; ++c) {
            const float* px = image + size_t(c) * W * H + size_t(j) * W;
            if (W == 2 * EvalWidth) {
                // The station's 64-wide probes: pairs, which vectorise.
                for (int io = 0; io < EvalWidth; ++io)
                    rowSum[io] = double(px[2 * io] + px[2 * io + 1]);
            } else if (W % EvalWidth == 0) {
                // Other multiples (128, 512 wide): W / 32 neighbours per target column.
                const int g = W / EvalWidth;
                for (int io = 0; io < EvalWidth; ++io) {
                    float t = 0;
                    for (int k = 0; k < g; ++k)
                        t += px[io * g + k];
                    rowSum[io] = t;
                }
            } else {
                rowSum.fill(0.0);
                for (int i = 0; i < W; ++i)
                    rowSum[column[i]] += px[i];
            }
            double* to = sum.data() + c * EvalPixels + jo * EvalWidth;
            for (int io = 0; io < EvalWidth; ++io)
                to[io] += dOmega * rowSum[io];
        }
    }
    // A target pixel no source pixel fell in (a source smaller than 32×16) takes its nearest source.
    for (int o = 0; o < EvalPixels; ++o) {
        const double weight = rows[o / EvalWidth] * columns[o % EvalWidth];
        if (weight > 0) {
            for (int c = 0; c < 3; ++c)
                out[c * EvalPixels + o] = float(sum[c * EvalPixels + o] / weight);
        } else {
            const int j = std::min(H - 1, int((o / EvalWidth + 0.5) * H / EvalHeight));
            const int i = std::min(W - 1, int((o % EvalWidth + 0.5) * W / EvalWidth));
            for (int c = 0; c < 3; ++c)
                out[c * EvalPixels + o] = image[size_t(c) * W * H + size_t(j) * W + i];
        }
    }
}

// Each tap adds w times input row j, turned by delta, to the whole output row: 32 lanes of
// multiply-add over a row stored twice over, so the turn is an offset. Compiled for AVX-512,
// AVX2 and the baseline like the map error.
PP_CLONES
void prefilterMap(const float* in, float* out) {
    const Lobe& l = lobe();
    float twice[3][EvalHeight][2 * EvalWidth];
    for (int c = 0; c < 3; ++c)
        for (int j = 0; j < EvalHeight; ++j) {
            const float* row = in + c * EvalPixels + j * EvalWidth;
            std::copy_n(row, EvalWidth, twice[c][j]);
            std::copy_n(row, EvalWidth, twice[c][j] + EvalWidth);
        }
    for (int jo = 0; jo < EvalHeight; ++jo) {
        Lanes acc[3][RowVectors] = {};
        for (uint32_t t = l.start[jo]; t < l.start[jo + 1]; ++t) {
            const Lobe::Tap tap = l.taps[t];
            const Lanes w = PP_BROADCAST(tap.w);
            for (int c = 0; c < 3; ++c) {
                const float* src = twice[c][tap.j] + tap.delta;
                for (int q = 0; q < RowVectors; ++q)
                    acc[c][q] += w * PP_LOAD_LANES(src + LaneCount * q);
            }
        }
        for (int c = 0; c < 3; ++c)
            std::memcpy(out + c * EvalPixels + jo * EvalWidth, acc[c], sizeof acc[c]);
    }
}

namespace {

// Σ over RGB and rows of ΔΩ_row · Σ_i (a[n] − b)², for N maps a[n] against one map b. Each
// pair's arithmetic is the same whatever N is (a row's 32 squared differences in 16 sums, times
// ΔΩ_row, summed over rows per lane in float, the lanes in double), so mapError and the tiled
// medoid agree to the bit. N > 1 reads b once for N pairs: the medoid's inner loop is bound by
// reading maps from L2, and four candidates (24 KB) stay in L1 while the references stream by.
// GCC's vector extension, compiled for AVX-512, AVX2 and the baseline (target_clones): the
// loader picks one per machine, which keeps the binary portable.

template <int N>
__attribute__((always_inline)) inline void squaredDistancesTo(const float* const* a, const float* b,
                                                              double* out) {
    const float* w = evalRowSolidAngles();
    // Sixteen partial sums per pair, as two vectors: sum l (l < 16) adds the squares of columns
    // l and l + 16, so half h holds columns 8h.. and 16 + 8h.. of every row.
    Lanes acc[N][2];
    for (int n = 0; n < N; ++n)
        acc[n][0] = acc[n][1] = Lanes{};
    for (int r = 0; r < 3 * EvalHeight; ++r) {
        const float wr = w[r % EvalHeight];
        const float* br = b + r * EvalWidth;
        const Lanes b0 = PP_LOAD_LANES(br), b1 = PP_LOAD_LANES(br + 8), b2 = PP_LOAD_LANES(br + 16),
                    b3 = PP_LOAD_LANES(br + 24);
        for (int n = 0; n < N; ++n) {
            const float* ar = a[n] + r * EvalWidth;
            const Lanes d0 = PP_LOAD_LANES(ar) - b0, d1 = PP_LOAD_LANES(ar + 8) - b1;
            const Lanes d2 = PP_LOAD_LANES(ar + 16) - b2, d3 = PP_LOAD_LANES(ar + 24) - b3;
            acc[n][0] += wr * (d0 * d0 + d2 * d2);
            acc[n][1] += wr * (d1 * d1 + d3 * d3);
        }
    }
    for (int n = 0; n < N; ++n) {
        double total = 0;
        for (int h = 0; h < 2; ++h)
            for (int l = 0; l < LaneCount; ++l)
                total += double(acc[n][h][l]);
        out[n] = total;
    }
}

PP_CLONES
void squaredDistances(const float* const* a, int n, const float* b, double* out) {
    for (; n >= 4; n -= 4, a += 4, out += 4)
        squaredDistancesTo<4>(a, b, out);
    for (; n > 0; --n, ++a, ++out)
        squaredDistancesTo<1>(a, b, out);
}

// Σ ΔΩ (a − b)² and Σ ΔΩ b² in one pass over both maps, each with the very arithmetic of
// squaredDistancesTo<1> (b − 0 is b), so the pair equals weightedSquaredDistance(a, b) and
// mapNorm(b)² to the bit: the box lookup's error reads its looked-up map once.
PP_CLONES
void squaredDistanceAndNorm(const float* a, const float* b, double& dd, double& bb) {
    const float* w = evalRowSolidAngles();
    Lanes accD[2] = {}, accB[2] = {};
    for (int r = 0; r < 3 * EvalHeight; ++r) {
        const float wr = w[r % EvalHeight];
        const float* ar = a + r * EvalWidth;
        const float* br = b + r * EvalWidth;
        for (int h = 0; h < 2; ++h) {
            const Lanes bl = PP_LOAD_LANES(br + 8 * h), bh = PP_LOAD_LANES(br + 16 + 8 * h);
            const Lanes dl = PP_LOAD_LANES(ar + 8 * h) - bl, dh = PP_LOAD_LANES(ar + 16 + 8 * h) - bh;
            const Lanes zl = bl - Lanes{}, zh = bh - Lanes{};
            accD[h] += wr * (dl * dl + dh * dh);
            accB[h] += wr * (zl * zl + zh * zh);
        }
    }
    dd = 0, bb = 0;
    for (int h = 0; h < 2; ++h)
        for (int l = 0; l < LaneCount; ++l)
            dd += double(accD[h][l]), bb += double(accB[h][l]);
}

double weightedSquaredDistance(const float* a, const float* b) {
    double d;
    squaredDistances(&a, 1, b, &d);
    return d;
}

} // namespace

double errorOfSums(double dd, double na, double nb) {
    const double den = na + nb;
    return den > 0 ? std::sqrt(dd) / den : 0.0;
}

double mapNorm(const float* a) {
    static const std::vector<float> zero(EvalFloats, 0.0f);
    return std::sqrt(weightedSquaredDistance(a, zero.data()));
}

double mapError(const float* a, const float* b) {
    return errorOfSums(weightedSquaredDistance(a, b), mapNorm(a), mapNorm(b));
}

double mapError(const float* a, double normA, const float* b) {
    double dd, bb;
    squaredDistanceAndNorm(a, b, dd, bb);
    return errorOfSums(dd, normA, std::sqrt(bb));
}

double mapError(const EvalMaps& a, size_t i, const EvalMaps& b, size_t j, bool raw) {
    if (raw) return errorOfSums(weightedSquaredDistance(a.rawOf(i), b.rawOf(j)), a.rawNorm[i], b.rawNorm[j]);
    return errorOfSums(weightedSquaredDistance(a.filteredOf(i), b.filteredOf(j)), a.filteredNorm[i],
                       b.filteredNorm[j]);
}

void EvalMaps::add(const float* images, size_t n, int width, int height, size_t first) {
    const size_t stride = size_t(3) * width * height;
    for (size_t k = 0; k < n; ++k) {
        float* r = raw.data() + (first + k) * EvalFloats;
        float* f = filtered.data() + (first + k) * EvalFloats;
        reduceProbe(images + k * stride, width, height, r);
        prefilterMap(r, f);
        rawNorm[first + k] = mapNorm(r);
        filteredNorm[first + k] = mapNorm(f);
        if (keepFine && width == fineWidth && height == fineHeight)
            std::copy_n(images + k * stride, stride, fine.begin() + (first + k) * stride);
    }
}

void EvalMaps::refreshNorms() {
    for (size_t k = 0; k < count; ++k) {
        rawNorm[k] = mapNorm(rawOf(k));
        filteredNorm[k] = mapNorm(filteredOf(k));
    }
}

void EvalMaps::copyFrom(size_t k, const EvalMaps& other, size_t j) {
    std::copy_n(other.rawOf(j), EvalFloats, raw.begin() + k * EvalFloats);
    std::copy_n(other.filteredOf(j), EvalFloats, filtered.begin() + k * EvalFloats);
    rawNorm[k] = other.rawNorm[j];
    filteredNorm[k] = other.filteredNorm[j];
    if (keepFine && other.hasFine() && other.fineFloats() == fineFloats())
        std::copy_n(other.fineOf(j), fineFloats(), fine.begin() + k * fineFloats());
}

ErrorStats summarize(std::vector<double> e) {
    ErrorStats s;
    if (e.empty()) return s;
    double sum = 0;
    for (double v : e)
        sum += v;
    s.mean = sum / e.size();
    std::sort(e.begin(), e.end());
    s.p95 = e[std::min(e.size() - 1, size_t(std::ceil(0.95 * e.size())) - 1)];
    s.max = e.back();
    return s;
}

ErrorStats summarize(const std::vector<double>& e, const std::vector<float>& w) {
    if (w.empty() || w.size() != e.size()) return summarize(e);
    ErrorStats s;
    std::vector<size_t> order(e.size());
    double total = 0, sum = 0;
    for (size_t k = 0; k < e.size(); ++k) {
        order[k] = k;
        total += w[k];
        sum += w[k] * e[k];
    }
    if (total <= 0) return summarize(e);
    s.mean = sum / total;
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return e[a] < e[b]; });
    double below = 0;
    s.p95 = e[order.back()];
    for (size_t k : order) {
        below += w[k];
        if (below >= 0.95 * total) {
            s.p95 = e[k];
            break;
        }
    }
    s.max = e[order.back()];
    return s;
}

namespace {

void sortByKey(std::vector<uint32_t>& items, const std::vector<uint32_t>& key) {
    std::sort(items.begin(), items.end(), [&](uint32_t a, uint32_t b) { return key[a] < key[b]; });
}

// The points 0..count-1 in key order.
std::vector<uint32_t> sortedByKey(size_t count, const std::vector<uint32_t>& key) {
    std::vector<uint32_t> all(count);
    std::iota(all.begin(), all.end(), 0u);
    sortByKey(all, key);
    return all;
}

std::vector<uint32_t> strideOfSorted(const std::vector<uint32_t>& sorted, size_t n) {
    if (sorted.size() <= n) return sorted;
    std::vector<uint32_t> picks;
    for (size_t k = 0; k < n; ++k)
        picks.push_back(sorted[k * sorted.size() / n]);
    return picks;
}

} // namespace

std::vector<uint32_t> strideSample(std::vector<uint32_t> items, const std::vector<uint32_t>& key, size_t n) {
    sortByKey(items, key);
    return strideOfSorted(items, n);
}

std::vector<uint32_t> strideSample(size_t count, const std::vector<uint32_t>& key, size_t n) {
    return strideOfSorted(sortedByKey(count, key), n);
}

WeightedSample weightedSample(size_t count, const std::vector<uint32_t>& key,
                              const std::vector<float>& weight, size_t n) {
    WeightedSample out;
    const bool weighted = weight.size() == count;
    double total = 0;
    for (size_t p = 0; weighted && p < count; ++p)
        total += std::max(0.0f, weight[p]);
    if (!weighted || !(total > 0) || count <= n) {
        out.items = strideSample(count, key, n);
        for (uint32_t p : out.items)
            out.share.push_back(weighted && total > 0 ? std::max(0.0f, weight[p]) / total
                                                      : 1.0 / double(out.items.size()));
        return out;
    }
    const std::vector<uint32_t> sorted = sortedByKey(count, key);
    // Draw k falls where the running weight passes (k + 1/2) · total / n.
    const double step = total / double(n);
    double below = 0, next = 0.5 * step;
    size_t drawn = 0;
    for (uint32_t p : sorted) {
        below += std::max(0.0f, weight[p]);
        size_t d = 0;
        for (; drawn < n && next < below; ++drawn, ++d)
            next += step;
        if (d == 0) continue;
        out.items.push_back(p);
        out.share.push_back(double(d));
    }
    for (double& s : out.share)
        s /= double(drawn);
    return out;
}

std::vector<uint32_t> sitesOf(const EvalMaps& maps, const std::vector<uint32_t>& items) {
    if (maps.site.empty()) return items;
    std::vector<uint32_t> sites;
    for (uint32_t m : items)
        if (maps.site[m]) sites.push_back(m);
    return sites.empty() ? items : sites;
}

MedoidSamples medoidSamples(const EvalMaps& maps, const std::vector<uint32_t>& members,
                            const std::vector<uint32_t>& key, size_t candidates, size_t reference) {
    std::vector<uint32_t> sorted = members;
    sortByKey(sorted, key); // once for both samples
    MedoidSamples out{strideOfSorted(sitesOf(maps, sorted), candidates), strideOfSorted(sorted, reference)};
    // The clearest members are always tried, so that the tie-break of pickMedoid can reach the
    // middle of a room the stride passed over.
    if (!maps.clearance.empty() && sorted.size() > out.tried.size()) {
        std::vector<uint32_t> clearest = sorted;
        const size_t n = std::min<size_t>(ClearestTried, clearest.size());
        std::partial_sort(
            clearest.begin(), clearest.begin() + n, clearest.end(), [&](uint32_t a, uint32_t b) {
                return maps.clearance[a] != maps.clearance[b] ? maps.clearance[a] > maps.clearance[b]
                                                              : key[a] < key[b];
            });
        for (size_t k = 0; k < n; ++k)
            if (std::find(out.tried.begin(), out.tried.end(), clearest[k]) == out.tried.end())
                out.tried.push_back(clearest[k]);
    }
    return out;
}

uint32_t medoid(const EvalMaps& maps, const std::vector<uint32_t>& members, const std::vector<uint32_t>& key,
                size_t candidates, size_t reference) {
    if (members.size() <= 1) return members.empty() ? 0 : members[0];
    const auto [tried, against] = medoidSamples(maps, members, key, candidates, reference);
    // Costs in blocks of four candidates, each reference read once per block (see
    // squaredDistances); every cost sums its errors in the order of `against`.
    std::vector<double> cost(tried.size(), 0.0);
    for (size_t t0 = 0; t0 < tried.size(); t0 += 4) {
        const int nb = int(std::min<size_t>(4, tried.size() - t0));
        const float* block[4];
        for (int k = 0; k < nb; ++k)
            block[k] = maps.filteredOf(tried[t0 + k]);
        double dd[4];
        for (uint32_t m : against) {
            squaredDistances(block, nb, maps.filteredOf(m), dd);
            // Each member counts for the volume it stands for (the adaptive grid; 1 without).
            const double w = maps.weight.empty() ? 1.0 : maps.weight[m];
            for (int k = 0; k < nb; ++k)
                cost[t0 + k] +=
                    w * errorOfSums(dd[k], maps.filteredNorm[tried[t0 + k]], maps.filteredNorm[m]);
        }
    }
    return pickMedoid(maps, tried, cost);
}

uint32_t pickMedoid(const EvalMaps& maps, const std::vector<uint32_t>& tried,
                    const std::vector<double>& cost) {
    size_t best = 0;
    for (size_t t = 1; t < tried.size(); ++t)
        if (cost[t] < cost[best]) best = t;
    if (maps.clearance.empty()) return tried[best];
    const double within = cost[best] * (1 + MedoidTolerance);
    size_t pick = best;
    for (size_t t = 0; t < tried.size(); ++t) {
        if (cost[t] > within) continue;
        const float ct = maps.clearance[tried[t]], cp = maps.clearance[tried[pick]];
        if (ct > cp || (ct == cp && cost[t] < cost[pick])) pick = t;
    }
    return tried[pick];
}

} // namespace pp
