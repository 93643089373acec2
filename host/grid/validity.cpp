// Grid layout and validity (docs/design.md#validity); see validity.hpp.
#include "grid/validity.hpp"

#include <algorithm>
#include <cmath>
#include <queue>

#include "core/errors.hpp"
#include "core/parallel.hpp"
#include "core/progress.hpp"

namespace pp {

std::vector<glm::vec3> fibonacciDirections(int n) {
    std::vector<glm::vec3> d(size_t(std::max(n, 0)));
    const double golden = 3.14159265358979323846 * (3.0 - std::sqrt(5.0));
    for (int k = 0; k < n; ++k) {
        const double y = 1.0 - (2.0 * k + 1.0) / n;
        const double r = std::sqrt(std::max(0.0, 1.0 - y * y));
        const double phi = golden * k;
        d[size_t(k)] = glm::vec3(float(r * std::cos(phi)), float(y), float(r * std::sin(phi)));
    }
    return d;
}

std::vector<uint8_t> clearSites(const EmbreeScene& embree, const std::vector<glm::vec3>& points,
                                float radius) {
    if (!(radius > 0.0f)) return {};
    std::vector<uint8_t> clear(points.size());
    parallelFor(points.size(), 0, [&](size_t begin, size_t end) {
        for (size_t k = begin; k < end; ++k)
            clear[k] = !embree.surfaceWithin(points[k], radius);
    });
    return clear;
}

std::vector<float> surfaceDistances(const EmbreeScene& embree, const std::vector<glm::vec3>& points,
                                    float cap) {
    std::vector<float> out(points.size());
    parallelFor(points.size(), 0, [&](size_t begin, size_t end) {
        for (size_t k = begin; k < end; ++k)
            out[k] = std::min(cap, embree.closestSurfaceDistance(points[k], cap));
    });
    return out;
}

const char* stateName(PointState s) {
    switch (s) {
    case PointState::Valid:
        return "valid";
    case PointState::InsideGeometry:
        return "inside_geometry";
    case PointState::TooClose:
        return "too_close";
    case PointState::Excluded:
        return "excluded";
    case PointState::OutsideImportance:
        return "outside_importance";
    case PointState::Unreachable:
        return "unreachable";
    case PointState::AboveFloor:
        return "above_floor";
    case PointState::OutsideLevel:
        return "outside_level";
    }
    return "unknown";
}

GridCounts countStates(const Grid& g) {
    GridCounts c;
    c.total = g.state.size();
    for (PointState s : g.state) {
        switch (s) {
        case PointState::Valid:
            ++c.valid;
            break;
        case PointState::InsideGeometry:
            ++c.insideGeometry;
            break;
        case PointState::TooClose:
            ++c.tooClose;
            break;
        case PointState::Excluded:
            ++c.excluded;
            break;
        case PointState::OutsideImportance:
            ++c.outsideImportance;
            break;
        case PointState::Unreachable:
            ++c.unreachable;
            break;
        case PointState::AboveFloor:
            ++c.aboveFloor;
            break;
        case PointState::OutsideLevel:
            ++c.outsideLevel;
            break;
        }
    }
    return c;
}

Grid gridLayout(const Scene& scene, const GridOptions& options) {
    const GridSpec& spec = scene.grid;
    const glm::vec3 extent = spec.max - spec.min;
    for (int a = 0; a < 3; ++a)
        if (!(extent[a] >= 0.0f))
            throw InputError("grid: max must not be below min on any axis (axis " + std::string(1, "xyz"[a]) +
                             ")");
    if (!(options.densityScale > 0.0f) || !std::isfinite(options.densityScale))
        throw InputError("--density-scale: expected a positive number");

    Grid g;
    const bool useDims = !options.spacing && !spec.spacing && spec.dims;
    if (useDims && options.densityScale == 1.0f) {
        // The scene's dims, as given; the spacing is the widest of the axes' spacings.
        const glm::ivec3 d = *spec.dims;
        if (d.x < 1 || d.y < 1 || d.z < 1) throw InputError("grid.dims: expected at least 1 point per axis");
        float s = 0.0f;
        for (int a = 0; a < 3; ++a)
            if (d[a] > 1) s = std::max(s, extent[a] / float(d[a] - 1));
        g.spacing = s > 0.0f ? s : 1.0f;
        g.dims = d;
    } else {
        float s;
        if (options.spacing)
            s = *options.spacing;
        else if (spec.spacing)
            s = *spec.spacing;
        else if (spec.dims) {
            const glm::ivec3 d = *spec.dims;
            s = 0.0f;
            for (int a = 0; a < 3; ++a)
                if (d[a] > 1) s = std::max(s, extent[a] / float(d[a] - 1));
            if (!(s > 0.0f)) s = std::max(extent.x, std::max(extent.y, extent.z));
        } else
            throw InputError("grid: expected spacing or dims");
        if (!(s > 0.0f) || !std::isfinite(s))
            throw InputError(std::string(options.spacing ? "--spacing" : "grid.spacing") +
                             ": expected a positive number of metres");
        s /= options.densityScale;
        g.spacing = s;
        for (int a = 0; a < 3; ++a) {
            const double n = std::floor(double(extent[a]) / s + 1e-4) + 1.0;
            if (n > 1e6)
                throw InputError("grid: more than a million points along one axis; raise the spacing");
            g.dims[a] = int(n);
        }
    }
    const double total = double(g.dims.x) * g.dims.y * g.dims.z;
    if (total > 2e8)
        throw InputError("grid: " + std::to_string(size_t(total)) +
                         " points; at most 200 million, raise the spacing");
    // Centre the points in [min, max]: what does not divide evenly is split between both ends.
    g.min = spec.min + 0.5f * (extent - g.spacing * glm::vec3(g.dims - 1));
    g.state.assign(g.size(), PointState::Valid);
    return g;
}

namespace {

bool insideAny(const std::vector<Box>& boxes, const glm::vec3& p) {
    for (const Box& b : boxes)
        if (b.contains(p)) return true;
    return false;
}

// Most of the rays that hit something hit a back face: the point is inside a solid (or outside
// a room). Rays that escape vote for nothing, so an open sky does not make a point invalid; but
// when every ray escapes, the point sees no level at all (a grid far above or beside it).
PointState insideTest(const EmbreeScene& embree, const glm::vec3& p, const std::vector<glm::vec3>& dirs) {
    int front = 0, back = 0;
    Ray16Input rays;
    Hit hits[16];
    for (size_t b = 0; b < dirs.size(); b += 16) {
        const size_t n = std::min<size_t>(16, dirs.size() - b);
        for (size_t k = 0; k < 16; ++k) {
            const glm::vec3& d = dirs[b + std::min(k, n - 1)];
            rays.valid[k] = k < n ? -1 : 0;
            rays.ox[k] = p.x;
            rays.oy[k] = p.y;
            rays.oz[k] = p.z;
            rays.dx[k] = d.x;
            rays.dy[k] = d.y;
            rays.dz[k] = d.z;
            rays.tnear[k] = 0.0f;
            rays.tfar[k] = std::numeric_limits<float>::infinity();
        }
        embree.intersect16(rays, hits, false, MaskSurfaces);
        for (size_t k = 0; k < n; ++k) {
            if (!hits[k].valid()) continue;
            if (glm::dot(dirs[b + k], embree.normal(hits[k].prim)) > 0.0f)
                ++back;
            else
                ++front;
        }
    }
    if (front + back == 0 && embree.triangleCount() > 0) return PointState::OutsideLevel;
    return back > front ? PointState::InsideGeometry : PointState::Valid;
}

PointState pointRules(const Scene& scene, const EmbreeScene& embree, const glm::vec3& p,
                      const std::vector<glm::vec3>& dirs, float clearance) {
    if (insideAny(scene.exclude, p)) return PointState::Excluded;
    if (scene.onlyImportance && std::none_of(scene.importance.begin(), scene.importance.end(),
                                             [&](const ImportanceVolume& v) { return v.box.contains(p); }))
        return PointState::OutsideImportance;
    if (const PointState inside = insideTest(embree, p, dirs); inside != PointState::Valid) return inside;
    if (clearance > 0.0f && embree.surfaceWithin(p, clearance)) return PointState::TooClose;
    // Open sky (issue 13): nothing is shaded high above the floor, and a probe there serves no
    // one. The floor is the first surface straight down; none at all counts as infinitely far.
    if (const auto& limit = scene.grid.maxAboveFloor) {
        Ray16Input down;
        Hit hit[16];
        for (int k = 0; k < 16; ++k) {
            down.valid[k] = k == 0 ? -1 : 0;
            down.ox[k] = p.x, down.oy[k] = p.y, down.oz[k] = p.z;
            down.dx[k] = 0, down.dy[k] = -1, down.dz[k] = 0;
            down.tnear[k] = 0.0f;
            down.tfar[k] = *limit;
        }
        embree.intersect16(down, hit, false, MaskSurfaces);
        if (!hit[0].valid()) return PointState::AboveFloor;
    }
    return PointState::Valid;
}

} // namespace

PointState pointState(const Scene& scene, const EmbreeScene& embree, const glm::vec3& p) {
    static const std::vector<glm::vec3> dirs = fibonacciDirections(InsideTestRays);
    return pointRules(scene, embree, p, dirs, scene.grid.minClearance);
}

ValiditySample sampleValidity(const Scene& scene, const EmbreeScene& embree, const Grid& layout,
                              size_t samples, int threads) {
    const size_t N = layout.size();
    std::vector<size_t> at;
    if (samples >= N) {
        at.resize(N);
        for (size_t k = 0; k < N; ++k)
            at[k] = k;
    } else {
        // splitmix64 of a fixed seed: the same points every run, and no stride that could fall
        // in step with a row of the lattice.
        uint64_t x = 0x9e3779b97f4a7c15ull;
        at.resize(samples);
        for (size_t& i : at) {
            uint64_t z = (x += 0x9e3779b97f4a7c15ull);
            z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
            z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
            i = size_t((z ^ (z >> 31)) % N);
        }
    }
    const auto dirs = fibonacciDirections(InsideTestRays);
    std::vector<PointState> state(at.size());
    parallelForDynamic(at.size(), 64, threads, [&](size_t c0, size_t c1) {
        for (size_t k = c0; k < c1; ++k)
            state[k] = pointRules(scene, embree, layout.position(at[k]), dirs, scene.grid.minClearance);
    });
    ValiditySample out;
    out.sampled = at.size();
    out.valid = size_t(std::count(state.begin(), state.end(), PointState::Valid));
    out.outsideLevel = size_t(std::count(state.begin(), state.end(), PointState::OutsideLevel));
    return out;
}

Grid buildGrid(const Scene& scene, const EmbreeScene& embree, const GridOptions& options) {
    Grid g = gridLayout(scene, options);
    const size_t N = g.size();
    const auto dirs = fibonacciDirections(InsideTestRays);
    const float clearance = scene.grid.minClearance;

    // Step 1: the per-point rules, in parallel over dynamic chunks of points (a point deep in a
    // wall costs one ray, one in a room dozens).
    constexpr size_t Chunk = 256;
    Progress progress("grid", N, options.progress);
    parallelForDynamic(N, Chunk, options.threads, [&](size_t c0, size_t c1) {
        for (size_t i = c0; i < c1; ++i)
            g.state[i] = pointRules(scene, embree, g.position(i), dirs, clearance);
        progress.advance(c1 - c0);
    });
    progress.finish();

    // Step 2: reachability from the player starts: a 6-neighbourhood flood fill through valid
    // points and points that are only too close to a surface (a doorway's middle point is within
    // min_clearance of both jambs, yet a player walks through it), where a step also needs a clear
    // line between the two points, so that a wall thinner than the spacing does not join the
    // rooms on its two sides. The lines are tested in parallel first: bit a of open[i] says the
    // step from i to its +a neighbour is clear.
    if (!scene.playerStarts.empty()) {
        const auto passable = [&](size_t i) {
            return g.state[i] == PointState::Valid || g.state[i] == PointState::TooClose;
        };
        std::vector<uint8_t> open(N, 0);
        parallelForDynamic(N, Chunk, options.threads, [&](size_t c0, size_t c1) {
            for (size_t i = c0; i < c1; ++i) {
                if (!passable(i)) continue;
                const glm::ivec3 c = g.coords(i);
                const glm::vec3 p = g.position(i);
                for (int a = 0; a < 3; ++a) {
                    glm::ivec3 q = c;
                    ++q[a];
                    if (q[a] >= g.dims[a] || !passable(g.index(q.x, q.y, q.z))) continue;
                    glm::vec3 d(0.0f);
                    d[a] = g.spacing;
                    if (!embree.occluded(p, d, 0.0f, 1.0f, MaskSurfaces)) open[i] |= uint8_t(1u << a);
                }
            }
        });

        std::vector<uint8_t> reached(N, 0);
        std::queue<size_t> queue;
        for (const glm::vec3& start : scene.playerStarts) {
            size_t best = N;
            float bestD = std::numeric_limits<float>::infinity();
            for (size_t i = 0; i < N; ++i) {
                if (!g.valid(i)) continue;
                const glm::vec3 d = g.position(i) - start;
                const float d2 = glm::dot(d, d);
                if (d2 < bestD) { // strict: ties keep the lowest index
                    bestD = d2;
                    best = i;
                }
            }
            if (best < N && !reached[best]) {
                reached[best] = 1;
                queue.push(best);
            }
        }
        while (!queue.empty()) {
            const size_t i = queue.front();
            queue.pop();
            const glm::ivec3 c = g.coords(i);
            for (int a = 0; a < 3; ++a) {
                for (int sgn : {1, -1}) {
                    glm::ivec3 q = c;
                    q[a] += sgn;
                    if (q[a] < 0 || q[a] >= g.dims[a]) continue;
                    const size_t j = g.index(q.x, q.y, q.z);
                    const bool clear = sgn > 0 ? (open[i] >> a) & 1u : (open[j] >> a) & 1u;
                    if (reached[j] || !clear) continue;
                    reached[j] = 1;
                    queue.push(j);
                }
            }
        }
        for (size_t i = 0; i < N; ++i)
            if (g.valid(i) && !reached[i]) g.state[i] = PointState::Unreachable;
    }
    return g;
}

} // namespace pp
