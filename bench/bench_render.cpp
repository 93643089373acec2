// bench_render [SCENE.json ...]: probe rendering throughput (probes/s, Mrays/s)
// at 128x64, 1 spp, 1 bounce, against a bare Embree loop (rtcIntersect1 on as
// many camera-like random rays from the same probe positions, same threading),
// so the table shows what shading and sampling cost on top of the rays.
// With no scene: scenes/station.json, else a procedural multi-room level.
// "procedural" as a scene name picks that level. Options: --threads=N (default all cores),
// --reps=N (default 5).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "grid/validity.hpp"
#include "render/embree_scene.hpp"
#include "render/path_tracer.hpp"
#include "scene/scene_loader.hpp"
#include "scene/shapes.hpp"

using namespace pp;
using Clock = std::chrono::steady_clock;

namespace {

double seconds(Clock::time_point a) {
    return std::chrono::duration<double>(Clock::now() - a).count();
}

// CPU seconds of the whole process: unlike wall time, barely moved by other jobs on a shared machine.
double cpuSeconds() {
    timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

uint64_t mix(uint64_t z) {
    z += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

// rtcIntersect1 on raysPerProbe random directions from each probe position, probes spread over
// the threads by an atomic counter as the renderer does; returns the hit count to keep it honest.
uint64_t bareLoop(const EmbreeScene& e, const std::vector<glm::vec3>& pos, uint64_t raysPerProbe,
                  int threads) {
    std::atomic<size_t> next{0};
    std::atomic<uint64_t> hits{0};
    auto worker = [&] {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        uint64_t h = 0;
        for (size_t k; (k = next.fetch_add(1)) < pos.size();) {
            for (uint64_t r = 0; r < raysPerProbe; ++r) {
                const uint64_t z = mix(k * 0x100000000ull + r);
                const float u1 = float(z >> 40) * 0x1p-24f, u2 = float(z & 0xffffff) * 0x1p-24f;
                const float ct = 1 - 2 * u1, st = std::sqrt(std::max(0.0f, 1 - ct * ct)),
                            ph = 6.2831853f * u2;
                RTCRayHit rh;
                rh.ray.org_x = pos[k].x;
                rh.ray.org_y = pos[k].y;
                rh.ray.org_z = pos[k].z;
                rh.ray.dir_x = st * std::cos(ph);
                rh.ray.dir_y = ct;
                rh.ray.dir_z = st * std::sin(ph);
                rh.ray.tnear = 0;
                rh.ray.tfar = std::numeric_limits<float>::infinity();
                rh.ray.time = 0;
                rh.ray.mask = MaskAll;
                rh.ray.id = 0;
                rh.ray.flags = 0;
                rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
                rtcIntersect1(e.handle(), &ctx, &rh);
                h += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
            }
        }
        hits += h;
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t)
        pool.emplace_back(worker);
    worker();
    for (auto& t : pool)
        t.join();
    return hits;
}

void benchScene(const std::string& label, const Scene& scene, int threads, int reps, size_t maxProbes) {
    // Step 1: geometry and grid.
    auto t0 = Clock::now();
    const EmbreeScene embree(scene);
    const double buildS = seconds(t0);
    t0 = Clock::now();
    const Grid grid = buildGrid(scene, embree);
    const double gridS = seconds(t0);
    const GridCounts counts = countStates(grid);
    std::vector<glm::vec3> pos;
    std::vector<uint64_t> ids;
    std::vector<size_t> valid;
    for (size_t i = 0; i < grid.size(); ++i)
        if (grid.valid(i)) valid.push_back(i);
    const size_t n = std::min(maxProbes, valid.size());
    for (size_t k = 0; k < n; ++k) {
        const size_t i = valid[k * valid.size() / n]; // evenly over the valid points
        pos.push_back(grid.position(i));
        ids.push_back(i);
    }
    if (pos.empty()) {
        std::printf("%s: no valid grid points, skipped\n", label.c_str());
        return;
    }

    // Step 2: the renderer, repeated; then the bare loop with the renderer's ray count.
    RenderOptions o;
    o.width = 128;
    o.height = 64;
    o.spp = 1;
    o.bounces = 1;
    o.seed = 1;
    o.threads = threads;
    const ProbeRenderer renderer(scene, embree);
    std::vector<float> out(pos.size() * 3 * o.width * o.height);
    std::vector<double> renderTimes, bareTimes, renderCpu, bareCpu;
    uint64_t rays = 0;
    RenderStats warm;
    renderer.render(pos, ids, o, out.data(), &warm); // warm-up, and the ray count of one repetition
    rays = warm.rays;
    const uint64_t raysPerProbe = rays / pos.size();
    // Renderer and bare loop alternate, so that a machine shared with others slows both alike.
    for (int r = 0; r < reps; ++r) {
        RenderStats st;
        double c0 = cpuSeconds();
        renderer.render(pos, ids, o, out.data(), &st);
        renderCpu.push_back(cpuSeconds() - c0);
        renderTimes.push_back(st.seconds);
        t0 = Clock::now();
        c0 = cpuSeconds();
        bareLoop(embree, pos, raysPerProbe, threads);
        bareCpu.push_back(cpuSeconds() - c0);
        bareTimes.push_back(seconds(t0));
    }
    const double tr = median(renderTimes), tb = median(bareTimes);
    const double probesPerS = pos.size() / tr;
    const double mraysR = rays / tr * 1e-6, mraysB = double(raysPerProbe) * pos.size() / tb * 1e-6;
    const double cr = median(renderCpu), cb = median(bareCpu);
    std::printf("| %-20s | %9zu | %7zu/%-7zu | %4.2f/%4.2f | %3d | %6zu | %4d | %8.4f | %8.1f | %6.2f | "
                "%6.2f | %7.1f %% | %7.1f %% | %5.2f |\n",
                label.c_str(), embree.triangleCount(), counts.valid, counts.total, buildS, gridS, threads,
                pos.size(), reps, tr, probesPerS, mraysR, mraysB, 100.0 * (tr / tb - 1.0),
                100.0 * (cr / cb - 1.0), double(rays) / (pos.size() * 128 * 64));
}

} // namespace

int main(int argc, char** argv) {
    int threads = int(std::max(1u, std::thread::hardware_concurrency()));
    int reps = 5;
    std::vector<std::string> files;
    for (int a = 1; a < argc; ++a) {
        const std::string arg = argv[a];
        if (arg.rfind("--threads=", 0) == 0)
            threads = std::max(1, std::atoi(arg.c_str() + 10));
        else if (arg.rfind("--reps=", 0) == 0)
            reps = std::max(1, std::atoi(arg.c_str() + 7));
        else
            files.push_back(arg);
    }
    const size_t maxProbes = 256;
    std::printf(
        "bench_render: 128x64, 1 spp, 1 bounce, %d threads, median of %d repetitions (renderer and bare loop "
        "alternating) after one "
        "warm-up, up to %zu probes evenly over the valid grid points; bare = rtcIntersect1 on the same "
        "number of uniformly random rays from the same probe positions, same threading\n\n",
        threads, reps, maxProbes);
    std::printf("| %-20s | %9s | %15s | %9s | %3s | %6s | %4s | %8s | %8s | %6s | %6s | %9s | %9s | %5s |\n",
                "scene", "triangles", "valid/points", "bvh/grid", "thr", "probes", "reps", "median s",
                "probes/s", "Mray/s", "bare", "overhead", "cpu ovh", "ray/px");
    std::printf("|%s|%s|%s|%s|%s|%s|%s|%s|%s|%s|%s|%s|%s|%s|\n", "----------------------", "-----------",
                "-----------------", "-----------", "-----", "--------", "------", "----------", "----------",
                "--------", "--------", "-----------", "-----------", "-------");
    if (files.empty()) {
        const std::filesystem::path station =
            std::filesystem::path(PROBEPLACE_SOURCE_DIR) / "scenes" / "station.json";
        if (std::filesystem::exists(station)) files.push_back(station.string());
    }
    try {
        if (files.empty())
            benchScene("procedural 8 rooms", shapes::proceduralLevel(8), threads, reps, maxProbes);
        for (const auto& f : files) {
            if (f == "procedural")
                benchScene("procedural 8 rooms", shapes::proceduralLevel(8), threads, reps, maxProbes);
            else
                benchScene(std::filesystem::path(f).filename().string(), loadScene(f), threads, reps,
                           maxProbes);
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_render: %s\n", e.what());
        return 1;
    }
    std::printf(
        "\nbvh/grid: seconds to build the Embree scene and the grid with validity. overhead = renderer wall "
        "time / bare-loop wall time - 1 for the same number of rays; cpu ovh the same with process CPU "
        "time, which other jobs on a shared machine move less (the renderer's shadow rays are occlusion "
        "queries and its camera rays 16-wide packets, cheaper than the bare loop's rays)\n");
    return 0;
}
