// The box-projected evaluation (issue 10's cost target: 72,000 points with 100
// probes in ≤ 0.5 s on 2 cores): the station's valid points at density 2,
// maps of random content (the cost does not depend on it), 100 probes from the
// uniform baseline. Times the axis rays of the box fit once, then the whole
// evaluation (plain assignment, box fit, box rule, lookups, errors) with the
// box and with the plain lookup, median of the repetitions. Never fails for
// being slow.
//   build/bench_lookup [--probes N] [--repeat R] [--threads T]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <optional>
#include <random>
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

template <class F> double seconds(F&& f) {
    const auto t0 = Clock::now();
    f();
    return std::chrono::duration<double>(Clock::now() - t0).count();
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
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> u(0.0f, 2.0f);
    for (size_t k = 0; k < maps.raw.size(); ++k)
        maps.raw[k] = u(rng), maps.filtered[k] = u(rng);
    maps.refreshNorms();
    const std::vector<uint32_t> pick = uniformBaseline(points, grid.spacing, nProbes);
    std::vector<glm::vec3> probes;
    EvalMaps probeMaps;
    probeMaps.resize(pick.size());
    for (size_t k = 0; k < pick.size(); ++k) {
        probes.push_back(points[pick[k]]);
        probeMaps.copyFrom(k, maps, pick[k]);
    }
    std::optional<BoxFitter> fitter;
    const double rays = seconds([&] { fitter.emplace(points, &embree, threads); });
    std::vector<double> box, plain;
    double uncovered = 0;
    for (int r = 0; r < repeat; ++r) {
        box.push_back(seconds([&] {
            uncovered =
                evaluatePlacement(points, maps, probes, probeMaps, &embree, threads, RawErrors::No, &*fitter)
                    .uncoveredFraction;
        }));
        plain.push_back(seconds(
            [&] { evaluatePlacement(points, maps, probes, probeMaps, &embree, threads, RawErrors::No); }));
    }
    std::printf("# box-projected evaluation\n");
    std::printf("station at density 2; maps of random content; probes from the uniform baseline; %u hardware "
                "threads, %d used (0: all); median of %d\n\n",
                std::thread::hardware_concurrency(), threads, repeat);
    std::printf(
        "| valid points | probes | box fit rays s | box evaluation s | plain evaluation s | uncovered |\n"
        "|---|---|---|---|---|---|\n");
    std::printf("| %zu | %zu | %.3f | %.3f | %.3f | %.3f |\n", points.size(), probes.size(), rays,
                median(box), median(plain), uncovered);
    return 0;
}
