// Greedy decimation under the box-projected error (host/evaluate/decimate.hpp).
// The rises are measured on a stride sample of the points, with each point's
// nearest sixteen probes and their line of sight found once; a trial removal
// only re-reads the points whose probe or box it changes.
#include "evaluate/decimate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <numeric>

#include "core/parallel.hpp"
#include "evaluate/box_fit.hpp"
#include "evaluate/evaluate.hpp"
#include "render/embree_scene.hpp"

namespace pp {
namespace {

constexpr size_t Near = 16;
// A group of sample points only one probe's box holds counts as a room of its own from this many
// (a 3×3×3 m room is about 80 of the station's 4,096).
constexpr size_t GroupPoints = 16;

struct Removal {
    double rise = 0;      // of the sample's mean
    double groupRise = 0; // of the mean over the points only this probe's box holds
};

struct State {
    std::vector<uint8_t> active;               // per probe
    std::vector<ProjectionBox> boxes;          // per probe
    std::vector<std::vector<uint32_t>> served; // per probe: point indices plainly served (sample only)
    std::vector<uint32_t> plain;               // per sample point
    std::vector<int64_t> owner;                // per sample point: box owner, -1 uncovered
    std::vector<double> err;                   // per sample point
};

// The box errors already measured, per sample point: trial removals of neighbouring probes, and
// the lazy greedy's re-measures, read the same point through the same probe and box again and
// again (on the station at density 2, five times in six). Shared by the trials that run in
// parallel, so guarded by a stripe of locks.
class ErrorMemo {
  public:
    explicit ErrorMemo(size_t points) : entries_(points) {}
    bool find(size_t s, uint32_t owner, const ProjectionBox& b, double& e) const {
        std::lock_guard<std::mutex> lock(stripes_[s % Stripes]);
        for (const Entry& x : entries_[s])
            if (x.owner == owner && x.box == b) {
                e = x.error;
                return true;
            }
        return false;
    }
    void add(size_t s, uint32_t owner, const ProjectionBox& b, double e) {
        std::lock_guard<std::mutex> lock(stripes_[s % Stripes]);
        entries_[s].push_back({owner, b, e});
    }

  private:
    struct Entry {
        uint32_t owner;
        ProjectionBox box;
        double error;
    };
    static constexpr size_t Stripes = 64;
    std::vector<std::vector<Entry>> entries_;
    mutable std::mutex stripes_[Stripes];
};

struct Decimator {
    const std::vector<glm::vec3>& points;
    const EvalMaps& pointMaps;
    const std::vector<glm::vec3>& probes;
    const EvalMaps& probeMaps;
    const EmbreeScene* embree;
    const BoxFitter* fitter;
    std::vector<ProbeLookup> lookup; // per probe, when boxes are fitted
    std::vector<uint32_t> sample;    // point indices
    std::vector<double> w;           // per sample point: its weight over the sample's size
    std::vector<uint32_t> near;      // Near per sample point (probe indices, by distance)
    std::vector<uint8_t> seen;       // Near per sample point
    std::vector<uint8_t> count;      // valid entries of near per sample point
    State st;
    std::unique_ptr<ErrorMemo> memo;

    void init(int threads) {
        const size_t K = probes.size(), S = sample.size();
        memo = std::make_unique<ErrorMemo>(S);
        near.assign(S * Near, 0);
        seen.assign(S * Near, 0);
        count.assign(S, 0);
        parallelFor(S, threads, [&](size_t b, size_t e) {
            std::vector<uint32_t> order(K);
            for (size_t s = b; s < e; ++s) {
                const glm::vec3 x = points[sample[s]];
                std::iota(order.begin(), order.end(), 0u);
                const size_t m = std::min(Near, K);
                std::partial_sort(order.begin(), order.begin() + m, order.end(), [&](uint32_t a, uint32_t c) {
                    const float da = glm::distance(x, probes[a]), dc = glm::distance(x, probes[c]);
                    return da != dc ? da < dc : a < c;
                });
                count[s] = uint8_t(m);
                for (size_t r = 0; r < m; ++r) {
                    near[s * Near + r] = order[r];
                    const glm::vec3 P = probes[order[r]];
                    seen[s * Near + r] = !embree || embree->sees(x, P);
                }
            }
        });
        st.active.assign(K, 1);
        st.plain.resize(S);
        for (size_t s = 0; s < S; ++s)
            st.plain[s] = plainOf(s, st.active);
        st.served.assign(K, {});
        for (size_t s = 0; s < S; ++s)
            st.served[st.plain[s]].push_back(sample[s]);
        st.boxes.resize(K);
        if (fitter)
            for (size_t k = 0; k < K; ++k)
                st.boxes[k] = fitter->fit(st.served[k], probes[k]);
        st.owner.assign(S, -1);
        st.err.assign(S, 0.0);
        parallelFor(S, threads, [&](size_t b, size_t e) {
            for (size_t s = b; s < e; ++s) {
                st.owner[s] = ownerOf(s, st.boxes, st.plain[s], st.active);
                st.err[s] = errorOf(s, st.owner[s], st.plain[s], st.boxes);
            }
        });
    }

    // The plain owner among active probes: the nearest seen of the nearest sixteen, else the
    // nearest of them, else the nearest active probe.
    uint32_t plainOf(size_t s, const std::vector<uint8_t>& active) const {
        int64_t firstActive = -1;
        for (size_t r = 0; r < count[s]; ++r) {
            const uint32_t k = near[s * Near + r];
            if (!active[k]) continue;
            if (seen[s * Near + r]) return k;
            if (firstActive < 0) firstActive = k;
        }
        if (firstActive >= 0) return uint32_t(firstActive);
        const glm::vec3 x = points[sample[s]];
        uint32_t best = 0;
        float bd = std::numeric_limits<float>::infinity();
        for (size_t k = 0; k < probes.size(); ++k)
            if (active[k] && glm::distance(x, probes[k]) < bd)
                bd = glm::distance(x, probes[k]), best = uint32_t(k);
        return best;
    }

    int64_t ownerOf(size_t s, const std::vector<ProjectionBox>& boxes, uint32_t plain,
                    const std::vector<uint8_t>& active) const {
        if (!fitter) return -1;
        return boxOwner(points[sample[s]], probes, boxes, plain, embree, active);
    }

    double errorOf(size_t s, int64_t owner, uint32_t plain, const std::vector<ProjectionBox>& boxes) const {
        const uint32_t p = sample[s];
        if (owner < 0) return mapError(pointMaps, p, probeMaps, plain);
        double e;
        if (memo->find(s, uint32_t(owner), boxes[owner], e)) return e;
        e = boxError(pointMaps, p, points[p], lookup[owner], probes[owner], boxes[owner]);
        memo->add(s, uint32_t(owner), boxes[owner], e);
        return e;
    }

    // The rise of the sample's mean error when probe k goes; with `apply`, the state takes it.
    // Whether sample point s is held by k's box and by no other active probe's.
    bool onlyIn(size_t s, uint32_t k) const {
        if (!fitter || st.owner[s] != int64_t(k)) return false;
        const glm::vec3 x = points[sample[s]];
        for (size_t g = 0; g < probes.size(); ++g)
            if (g != k && st.active[g] && st.boxes[g].contains(x)) return false;
        return true;
    }

    // The rise of the mean if probe k goes, and the rise on the points only k's box holds (their
    // own mean; 0 when they are fewer than GroupPoints): the room guard of decimate().
    Removal removal(uint32_t k, bool apply) {
        const size_t S = sample.size();
        std::vector<uint8_t> active = st.active;
        active[k] = 0;
        // Step 1: k's plain points go to their next probe; the probes that gain them refit.
        std::vector<uint32_t> plain = st.plain;
        std::vector<std::vector<uint32_t>> gained(probes.size());
        std::vector<uint32_t> moved;
        for (size_t s = 0; s < S; ++s)
            if (st.plain[s] == k) {
                plain[s] = plainOf(s, active);
                gained[plain[s]].push_back(sample[s]);
                moved.push_back(uint32_t(s));
            }
        std::vector<ProjectionBox> boxes = st.boxes;
        std::vector<uint32_t> changed{k};
        for (size_t g = 0; g < probes.size(); ++g) {
            if (gained[g].empty() || !fitter) continue;
            std::vector<uint32_t> served = st.served[g];
            served.insert(served.end(), gained[g].begin(), gained[g].end());
            boxes[g] = fitter->fit(served, probes[g]);
            if (boxes[g] != st.boxes[g]) changed.push_back(uint32_t(g));
        }
        // Step 2: the points whose probe or box may change, read again.
        double rise = 0, groupRise = 0, groupWeight = 0;
        size_t groupPoints = 0;
        std::vector<std::pair<uint32_t, double>> newErr;
        std::vector<int64_t> newOwner;
        for (size_t s = 0; s < S; ++s) {
            const glm::vec3 x = points[sample[s]];
            bool touched = st.plain[s] != plain[s] || st.owner[s] == int64_t(k);
            for (size_t c = 0; c < changed.size() && !touched; ++c)
                touched = (fitter && (st.boxes[changed[c]].contains(x) || boxes[changed[c]].contains(x)));
            if (!touched) continue;
            const int64_t o = ownerOf(s, boxes, plain[s], active);
            const bool boxMoved = o >= 0 && boxes[o] != st.boxes[o];
            double e = st.err[s];
            if (o != st.owner[s] || boxMoved || (o < 0 && plain[s] != st.plain[s]))
                e = errorOf(s, o, plain[s], boxes);
            rise += w[s] * (e - st.err[s]);
            if (onlyIn(s, k)) {
                groupRise += w[s] * (e - st.err[s]);
                groupWeight += w[s];
                ++groupPoints;
            }
            if (apply) {
                st.owner[s] = o;
                st.err[s] = e;
            }
        }
        if (apply) {
            st.active = std::move(active);
            st.plain = std::move(plain);
            st.boxes = std::move(boxes);
            for (size_t g = 0; g < probes.size(); ++g)
                st.served[g].insert(st.served[g].end(), gained[g].begin(), gained[g].end());
            st.served[k].clear();
        }
        return {rise, groupPoints >= GroupPoints && groupWeight > 0 ? groupRise / groupWeight : 0.0};
    }

    double mean() const {
        double m = 0;
        for (size_t s = 0; s < st.err.size(); ++s)
            m += w[s] * st.err[s];
        return m;
    }
};

} // namespace

DecimateResult decimate(const std::vector<glm::vec3>& points, const EvalMaps& pointMaps,
                        const std::vector<glm::vec3>& probes, const EvalMaps& probeMaps, size_t removable,
                        const EmbreeScene* embree, const BoxFitter* fitter, const std::vector<uint32_t>& key,
                        const DecimateSettings& settings, size_t budget, const std::vector<float>& weight) {
    DecimateResult out;
    if (probes.size() <= 1 || removable == 0 || points.empty()) return out;
    Decimator d{points, pointMaps, probes, probeMaps, embree, fitter, {}, {}, {}, {}, {}, {}, {}, {}};
    if (fitter) d.lookup = lookupMaps(probeMaps, fitter->lookup);
    // A sample in key order, so that the answer does not depend on how points are numbered, drawn
    // by the volume each point stands for (the adaptive grid's weights, in pointMaps.weight), so
    // that the sample's mean estimates the full grid's: without it a corner of a coarse cell, which
    // stands for up to 64 fine points at density 2, counted as much as a fine point next to a
    // wall, and a room lit evenly (coarse) was cheap to lose. A point of importance w counts w
    // times more (an importance volume raises the rise of removing a probe inside it).
    const WeightedSample drawn = weightedSample(points.size(), key, pointMaps.weight, settings.sample);
    d.sample = drawn.items;
    for (size_t s = 0; s < d.sample.size(); ++s)
        d.w.push_back((weight.empty() ? 1.0 : double(weight[d.sample[s]])) * drawn.share[s]);
    d.init(0);
    out.meanBefore = d.mean();
    // Lazy greedy: every rise is measured once, then only the smallest stale rises are measured
    // again (two at a time, one per core of the machine this was tuned on); one that is still the
    // smallest after that is taken. Removing a probe rarely lowers its neighbours' rises, so the
    // stale values are lower bounds in practice, and a full pass per removal cost 50 s on the
    // station.
    // The room guard: a probe whose removal raises the error of the points only its box holds by
    // mergeError or more (a small room is a small share of the mean; it is judged by its own
    // points too) is not removed by the threshold, and a budget removes it after all others.
    std::vector<double> rise(removable, 0.0);
    std::vector<uint8_t> fresh(removable, 1), guarded(removable, 0);
    auto measure = [&](uint32_t k) {
        const Removal m = d.removal(k, false);
        rise[k] = m.rise;
        guarded[k] = m.groupRise >= settings.mergeError && settings.mergeError >= 0;
        fresh[k] = 1;
    };
    parallelFor(removable, 0, [&](size_t b, size_t e) {
        for (size_t k = b; k < e; ++k)
            measure(uint32_t(k));
    });
    size_t alive = probes.size(), left = removable;
    while (alive > 1 && left > 0) {
        std::vector<uint32_t> order;
        for (uint32_t k = 0; k < removable; ++k)
            if (d.st.active[k]) order.push_back(k);
        std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
            if (guarded[a] != guarded[b]) return guarded[a] < guarded[b];
            return rise[a] != rise[b] ? rise[a] < rise[b] : a < b;
        });
        if (!fresh[order[0]]) {
            const size_t m = std::min<size_t>(2, order.size());
            parallelFor(m, 0, [&](size_t b, size_t e) {
                for (size_t t = b; t < e; ++t)
                    if (!fresh[order[t]]) measure(order[t]);
            });
            continue;
        }
        const uint32_t best = order[0];
        // The threshold bounds the total rise since the first removal, not each step's: in a
        // level of 36 rooms one room's probe is under 1/36 of the mean, and a per-step bound let
        // decimation take the rooms one at a time down to a single probe.
        const bool over = !(d.mean() + rise[best] - out.meanBefore < settings.mergeError);
        if (alive <= budget && (guarded[best] || over)) break;
        d.removal(best, true);
        out.removed.push_back(best);
        out.rise.push_back(rise[best]);
        --alive, --left;
        std::fill(fresh.begin(), fresh.end(), 0);
    }
    out.meanAfter = d.mean();
    return out;
}

} // namespace pp
