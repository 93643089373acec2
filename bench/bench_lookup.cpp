// The box-projected evaluation (issue 10's cost target: 72,000 points with 100
// probes in ≤ 0.5 s on 2 cores): the station's valid points at density 2,
// maps of random content (the cost does not depend on it), 100 probes from the
// uniform baseline. Times the axis rays of the box fit once, then the whole
// evaluation (plain assignment, box fit, box rule, lookups, errors) with the
// box and with the plain lookup, median of the repetitions, in wall-clock and
// in process CPU seconds (all threads; on a loaded machine the CPU time is the
// steadier figure). Never fails for being slow.
//   build/bench_lookup [--probes N] [--repeat R] [--threads T]
// Each lookup model in turn: box from the 32×16 maps (the loops), box exact from 64×32 maps,
// box-fixed and plain.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <optional>
#include <thread>

#include "evaluate/baselines.hpp"
#include "evaluate/box_fit.hpp"
#include "evaluate/evaluate.hpp"
#include "grid/validity.hpp"
#include "render/embree_scene.hpp"
#include "scene/scene_loader.hpp"

using namespace pp;
using Clock = std::chrono::steady_clock;

namespace {

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

double cpuSeconds() {
    timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

struct Time {
    double wall, cpu;
};

template <class F> Time seconds(F&& f) {
    const auto t0 = Clock::now();
    const double c0 = cpuSeconds();
    f();
    return {std::chrono::duration<double>(Clock::now() - t0).count(), cpuSeconds() - c0};
}

// Map content in [0, 2) from splitmix64 (the cost does not depend on it; std::mt19937 took
// longer than the benchmark itself).
float uniform2(uint64_t& state) {
    uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    z ^= z >> 31;
    return float(z >> 40) * (2.0f / float(1 << 24));
}

} // namespace

int main(int argc, char** argv) {
    size_t nProbes = 100;
    int repeat = 3, threads = 0;
    for (int a = 1; a + 1 < argc; a += 2) {
        if (!std::strcmp(argv[a], "--probes")) nProbes = size_t(std::atoi(argv[a + 1]));
        if (!std::strcmp(argv[a], "--repeat")) repeat = std::max(1, std::atoi(argv[a + 1]));
        if (!std::strcmp(argv[a], "--threads")) threads = std::atoi(argv[a + 1]);
    }
    const Scene scene = loadEmbeddedScene("station");
    const EmbreeScene embree(scene);
    GridOptions go;
    go.densityScale = 2.0f;
    const Grid grid = buildGrid(scene, embree, go);
    std::vector<glm::vec3> points;
    for (size_t k = 0; k < grid.size(); ++k)
        if (grid.valid(k)) points.push_back(grid.position(k));
    EvalMaps maps;
    maps.resize(points.size());
    uint64_t rng = 1;
    for (size_t k = 0; k < maps.raw.size(); ++k)
        maps.raw[k] = uniform2(rng), maps.filtered[k] = uniform2(rng);
    maps.refreshNorms();
    const std::vector<uint32_t> pick = uniformBaseline(points, grid.spacing, nProbes);
    std::vector<glm::vec3> probes;
    EvalMaps probeMaps;
    probeMaps.resize(pick.size());
    for (size_t k = 0; k < pick.size(); ++k) {
        probes.push_back(points[pick[k]]);
        probeMaps.copyFrom(k, maps, pick[k]);
    }
    // The same probes with maps at 64×32 (the station's render size): the exact box order.
    EvalMaps fineMaps = probeMaps;
    fineMaps.keepFine = true, fineMaps.fineWidth = 64, fineMaps.fineHeight = 32;
    fineMaps.fine.resize(fineMaps.count * fineMaps.fineFloats());
    for (float& v : fineMaps.fine)
        v = uniform2(rng);
    std::optional<BoxFitter> fitter;
    const double rays = seconds([&] { fitter.emplace(points, &embree, threads); }).wall;
    struct Row {
        const char* name;
        LookupModel model;
        const EvalMaps* maps;
        std::vector<double> wall, cpu;
        double uncovered = 0;
    };
    std::vector<Row> rows = {
        {"box, from 32x16 maps (the loops)", LookupModel::Box, &probeMaps, {}, {}},
        {"box, exact from 64x32 maps (evaluate, probes.json)", LookupModel::Box, &fineMaps, {}, {}},
        {"box-fixed", LookupModel::BoxFixed, &probeMaps, {}, {}},
        {"plain", LookupModel::Plain, &probeMaps, {}, {}}};
    for (int r = 0; r < repeat; ++r)
        for (Row& row : rows) {
            fitter->lookup = row.model == LookupModel::Plain ? LookupModel::Box : row.model;
            const BoxFitter* f = row.model == LookupModel::Plain ? nullptr : &*fitter;
            const Time t = seconds([&] {
                row.uncovered =
                    evaluatePlacement(points, maps, probes, *row.maps, &embree, threads, RawErrors::No, f)
                        .uncoveredFraction;
            });
            row.wall.push_back(t.wall), row.cpu.push_back(t.cpu);
        }
    std::printf("# box-projected evaluation\n");
    std::printf(
        "station at density 2: %zu valid points, %zu probes from the uniform baseline; maps of random "
        "content; box fit rays %.3f s; %u hardware threads, %d used (0: all); median of %d\n\n",
        points.size(), probes.size(), rays, std::thread::hardware_concurrency(), threads, repeat);
    std::printf("| lookup | evaluation s (CPU s) | uncovered |\n|---|---|---|\n");
    for (const Row& row : rows)
        std::printf("| %s | %.3f (%.3f) | %.3f |\n", row.name, median(row.wall), median(row.cpu),
                    row.uncovered);
    return 0;
}
