// The baselines of docs/design.md#error. Everything here is deterministic: the
// random draws come from splitmix64 streams mapped to doubles by their top
// 53 bits, so the picks do not depend on the standard library.
#include "evaluate/baselines.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "core/errors.hpp"
#include "core/parallel.hpp"
#include "evaluate/box_fit.hpp"
#include "evaluate/evaluate.hpp"

namespace pp {
namespace {

struct SplitMix64 {
    uint64_t state;
    uint64_t next() {
        uint64_t z = (state += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return z ^ (z >> 31);
    }
    double uniform() { return double(next() >> 11) * 0x1.0p-53; } ///< [0, 1)
    size_t below(size_t n) { return std::min(n - 1, size_t(uniform() * double(n))); }
};

std::vector<uint32_t> allIndices(size_t m) {
    std::vector<uint32_t> all(m);
    std::iota(all.begin(), all.end(), 0u);
    return all;
}

double dist2(const glm::dvec3& a, const glm::dvec3& b) {
    const glm::dvec3 d = a - b;
    return glm::dot(d, d);
}

// Index of the draw r in [0, total) over running sums of w (the first entry whose sum exceeds r).
size_t drawWeighted(const std::vector<double>& w, double r) {
    double acc = 0;
    size_t last = 0;
    for (size_t i = 0; i < w.size(); ++i) {
        if (w[i] <= 0) continue;
        acc += w[i];
        last = i;
        if (r < acc) return i;
    }
    return last;
}

} // namespace

std::vector<uint32_t> uniformBaseline(const std::vector<glm::vec3>& points, float spacing, size_t n) {
    const size_t m = points.size();
    if (n >= m) return allIndices(m);
    if (n == 0) return {};
    if (!(spacing > 0))
        throw InputError("uniform baseline: spacing " + std::to_string(spacing) + ": expected > 0");
    // Integer coordinates from the lowest valid point.
    glm::vec3 lo = points[0];
    for (const auto& p : points)
        lo = glm::min(lo, p);
    std::vector<glm::ivec3> c(m);
    glm::ivec3 hi(0);
    for (size_t i = 0; i < m; ++i) {
        c[i] = glm::ivec3(glm::round((points[i] - lo) / spacing));
        hi = glm::max(hi, c[i]);
    }
    auto onSubGrid = [&](size_t i, int s) {
        for (int a = 0; a < 3; ++a) {
            const int o = (hi[a] % s) / 2; // centres the sub-grid in the bounding box
            if (c[i][a] < o || (c[i][a] - o) % s != 0) return false;
        }
        return true;
    };
    // The stride whose count is closest to n; ties: the larger count, then the smaller stride.
    const int maxStride = std::max({hi.x, hi.y, hi.z}) + 1;
    int best = 1;
    size_t bestCount = m;
    for (int s = 2; s <= maxStride; ++s) {
        size_t count = 0;
        for (size_t i = 0; i < m; ++i)
            count += onSubGrid(i, s);
        const auto diff = [&](size_t k) { return k > n ? k - n : n - k; };
        if (diff(count) < diff(bestCount) || (diff(count) == diff(bestCount) && count > bestCount))
            best = s, bestCount = count;
    }
    std::vector<uint32_t> picked;
    for (size_t i = 0; i < m; ++i)
        if (onSubGrid(i, best)) picked.push_back(uint32_t(i));
    if (picked.size() > n) {
        // Trim: an even stride through the picked points in index order.
        std::vector<uint32_t> kept(n);
        for (size_t k = 0; k < n; ++k)
            kept[k] = picked[k * picked.size() / n];
        picked = std::move(kept);
    } else if (picked.size() < n) {
        // Pad: farthest-point insertion, ties the lowest index.
        std::vector<double> d(m, std::numeric_limits<double>::infinity());
        std::vector<char> taken(m, 0);
        auto take = [&](uint32_t k) {
            taken[k] = 1;
            picked.push_back(k);
            for (size_t i = 0; i < m; ++i)
                d[i] = std::min(d[i], dist2(points[i], points[k]));
        };
        const std::vector<uint32_t> start = picked;
        picked.clear();
        for (uint32_t k : start)
            take(k);
        while (picked.size() < n) {
            size_t far = SIZE_MAX;
            for (size_t i = 0; i < m; ++i)
                if (!taken[i] && (far == SIZE_MAX || d[i] > d[far])) far = i;
            take(uint32_t(far));
        }
    }
    std::sort(picked.begin(), picked.end());
    return picked;
}

std::vector<uint32_t> kmeansBaseline(const std::vector<glm::vec3>& points, size_t n, uint64_t seed,
                                     int iterations) {
    const size_t m = points.size();
    if (n >= m) return allIndices(m);
    if (n == 0) return {};
    SplitMix64 rng{seed};
    std::vector<glm::dvec3> p(points.begin(), points.end());

    // Seeding: k-means++ (each next centre drawn in proportion to the squared distance).
    std::vector<glm::dvec3> centre;
    std::vector<double> d(m, std::numeric_limits<double>::infinity());
    auto addCentre = [&](size_t k) {
        centre.push_back(p[k]);
        for (size_t i = 0; i < m; ++i)
            d[i] = std::min(d[i], dist2(p[i], p[k]));
    };
    addCentre(rng.below(m));
    while (centre.size() < n) {
        const double total = std::accumulate(d.begin(), d.end(), 0.0);
        if (total <= 0) { // only coincident points left: the lowest index not yet a centre
            size_t k = 0;
            while (k < m && d[k] <= 0)
                ++k;
            addCentre(k < m ? k : 0);
            continue;
        }
        addCentre(drawWeighted(d, rng.uniform() * total));
    }

    // Lloyd rounds until no assignment changes.
    std::vector<uint32_t> assign(m, UINT32_MAX);
    for (int it = 0; it < iterations; ++it) {
        bool changed = false;
        for (size_t i = 0; i < m; ++i) {
            uint32_t b = 0;
            double bd = dist2(p[i], centre[0]);
            for (size_t k = 1; k < n; ++k) {
                const double dk = dist2(p[i], centre[k]);
                if (dk < bd) bd = dk, b = uint32_t(k);
            }
            if (assign[i] != b) assign[i] = b, changed = true;
        }
        if (!changed) break;
        std::vector<glm::dvec3> sum(n, glm::dvec3(0.0));
        std::vector<size_t> count(n, 0);
        for (size_t i = 0; i < m; ++i)
            sum[assign[i]] += p[i], ++count[assign[i]];
        for (size_t k = 0; k < n; ++k)
            if (count[k]) centre[k] = sum[k] / double(count[k]);
        for (size_t k = 0; k < n; ++k) {
            if (count[k]) continue;
            // An empty cluster restarts at the point farthest from its own centre.
            size_t far = 0;
            double fd = -1;
            for (size_t i = 0; i < m; ++i) {
                const double di = dist2(p[i], centre[assign[i]]);
                if (di > fd) fd = di, far = i;
            }
            centre[k] = p[far];
            --count[assign[far]];
            assign[far] = uint32_t(k);
            count[k] = 1;
        }
    }

    // Snap each centre to the nearest point not yet taken.
    std::vector<char> taken(m, 0);
    std::vector<uint32_t> out;
    for (size_t k = 0; k < n; ++k) {
        size_t b = SIZE_MAX;
        double bd = std::numeric_limits<double>::infinity();
        for (size_t i = 0; i < m; ++i) {
            if (taken[i]) continue;
            const double di = dist2(p[i], centre[k]);
            if (di < bd) bd = di, b = i;
        }
        taken[b] = 1;
        out.push_back(uint32_t(b));
    }
    return out;
}

std::vector<uint32_t> greedyBaseline(const std::vector<glm::vec3>& points, const EvalMaps& maps, size_t n,
                                     const std::vector<uint32_t>& key, size_t candidatesPerStep,
                                     uint64_t seed, int threads, const BoxFitter* boxes, size_t reference) {
    const size_t m = points.size();
    n = std::min(n, m);
    if (n == 0) return {};
    if (maps.count < m || key.size() < m)
        throw InputError("greedy baseline: " + std::to_string(m) + " points but " +
                         std::to_string(maps.count) + " maps and " + std::to_string(key.size()) +
                         " keys; expected one of each per point");
    candidatesPerStep = std::max<size_t>(1, candidatesPerStep);

    // Each point keeps its nearest probe's squared distance and its error with it, so the gain of
    // a candidate is a sum over the points that would switch to it.
    std::vector<float> near(m);
    std::vector<double> cur(m);
    std::vector<char> chosen(m, 0);
    std::vector<uint32_t> out;
    // The points that would switch to c among `among` (all of them for the first probe).
    auto switchers = [&](uint32_t c, const std::vector<uint32_t>& among) {
        std::vector<uint32_t> s;
        for (uint32_t i : among) {
            const glm::vec3 d = points[c] - points[i];
            if (out.empty() || glm::dot(d, d) < near[i]) s.push_back(i);
        }
        return s;
    };
    // Point i's error from probe c: plain, or read through c's box (fitted around the points it
    // takes) where the box holds i, as the box rule's fallback does elsewhere.
    // `lookup` is c's map laid out once for the many points read through it.
    auto errorFrom = [&](uint32_t i, uint32_t c, const ProjectionBox* box, const ProbeLookup* lookup) {
        if (box && box->contains(points[i])) return boxError(maps, i, points[i], *lookup, points[c], *box);
        return mapError(maps.filteredOf(i), maps.filteredOf(c));
    };
    const std::vector<uint32_t> all = allIndices(m);
    auto add = [&](uint32_t c) {
        const std::vector<uint32_t> taken = switchers(c, all);
        ProjectionBox box;
        if (boxes) box = boxes->fit(taken, points[c]);
        const ProbeLookup lookup =
            prepareLookup(maps, c, boxes ? boxes->lookup : LookupModel::BoxFixed, false);
        chosen[c] = 1;
        out.push_back(c);
        parallelFor(taken.size(), threads, [&](size_t b, size_t e) {
            for (size_t k = b; k < e; ++k) {
                const uint32_t i = taken[k];
                const glm::vec3 d = points[c] - points[i];
                near[i] = glm::dot(d, d);
                cur[i] = errorFrom(i, c, boxes ? &box : nullptr, &lookup);
            }
        });
    };
    if (boxes)
        add(boxMedoid(maps, all, key, points, boxes->fit(all, points[0]), boxes->lookup));
    else
        add(medoid(maps, all, key));
    // With boxes the gains are measured on a stride sample of the points (each costs a lookup).
    const std::vector<uint32_t> ref = boxes && m > reference ? strideSample(all, key, reference) : all;

    for (size_t step = 1; step < n; ++step) {
        // Step 1: the candidates.
        std::vector<uint32_t> open;
        for (size_t i = 0; i < m; ++i)
            if (!chosen[i]) open.push_back(uint32_t(i));
        std::vector<uint32_t> cand;
        if (open.size() <= candidatesPerStep) {
            cand = open;
        } else {
            SplitMix64 rng{seed ^ (0xd1b54a32d192ed03ull * (step + 1))};
            std::vector<char> picked(m, 0);
            auto pick = [&](uint32_t i) {
                if (!picked[i]) picked[i] = 1, cand.push_back(i);
            };
            const size_t uniformHalf = candidatesPerStep / 2;
            for (size_t tries = 0; cand.size() < uniformHalf && tries < 16 * candidatesPerStep; ++tries)
                pick(open[rng.below(open.size())]);
            std::vector<double> w(open.size());
            for (size_t k = 0; k < open.size(); ++k)
                w[k] = cur[open[k]];
            const double total = std::accumulate(w.begin(), w.end(), 0.0);
            for (size_t tries = 0;
                 total > 0 && cand.size() < candidatesPerStep && tries < 16 * candidatesPerStep; ++tries)
                pick(open[drawWeighted(w, rng.uniform() * total)]);
            for (size_t k = 0; cand.size() < candidatesPerStep && k < open.size(); ++k)
                pick(open[k]);
            std::sort(cand.begin(), cand.end());
        }

        // Step 2: the gain of each candidate, Σ over the points it would take of (old − new error);
        // with boxes, through the box fitted around the sample's points it would take (the boxes
        // of the probes that lose them are not refitted: the final evaluation does that).
        std::vector<double> gain(cand.size(), 0.0);
        parallelFor(cand.size(), threads, [&](size_t begin, size_t end) {
            for (size_t k = begin; k < end; ++k) {
                const uint32_t c = cand[k];
                const std::vector<uint32_t> taken = switchers(c, ref);
                ProjectionBox box;
                if (boxes) box = boxes->fit(taken, points[c]);
                const ProbeLookup lookup =
                    prepareLookup(maps, c, boxes ? boxes->lookup : LookupModel::BoxFixed, false);
                double g = 0;
                for (uint32_t i : taken)
                    g += cur[i] - errorFrom(i, c, boxes ? &box : nullptr, &lookup);
                gain[k] = g;
            }
        });

        // Step 3: the best one (ties: the lowest index, candidates are in index order).
        size_t best = 0;
        for (size_t k = 1; k < cand.size(); ++k)
            if (gain[k] > gain[best]) best = k;
        add(cand[best]);
    }
    return out;
}

const std::vector<std::string>& baselineNames() {
    static const std::vector<std::string> names{"uniform", "kmeans", "greedy"};
    return names;
}

std::vector<uint32_t> runBaseline(const std::string& name, const std::vector<glm::vec3>& points,
                                  float spacing, const EvalMaps& maps, const std::vector<uint32_t>& key,
                                  size_t n, const BoxFitter* boxes) {
    if (name == "uniform") return uniformBaseline(points, spacing, n);
    if (name == "kmeans") return kmeansBaseline(points, n);
    if (name == "greedy") return greedyBaseline(points, maps, n, key, 64, 1, 0, boxes);
    throw InputError("--baseline '" + name + "': expected uniform, kmeans or greedy");
}

} // namespace pp
