// bench_render [SCENE.json ...]: probe rendering throughput (probes/s, Mrays/s)
// at 128x64, 1 spp, 1 bounce, against a bare Embree loop (rtcIntersect1 on as
// many camera-like random rays from the same probe positions, same threading),
// so the table shows what shading and sampling cost on top of the rays.
// With no scene: scenes/station.json, else a procedural multi-room level.
// "procedural" as a scene name picks that level. A scene with textured materials is measured
// twice: as it is and with every texture taken off (same geometry and factors, "no tex"), the
// two renderers taking turns, one repetition each, so that the textured/plain ratio is measured
// under the same load. Options: --threads=N (default all cores),
// --reps=N (default 5); --lookups=TEXTURE measures ns per texture lookup instead.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "core/texture_io.hpp"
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

/// One renderer being measured: its scene, Embree scene, renderer and timings.
struct Subject {
    std::string label;
    const Scene* scene;
    std::unique_ptr<EmbreeScene> embree;
    std::unique_ptr<ProbeRenderer> renderer;
    double buildS = 0.0;
    uint64_t rays = 0;
    std::vector<double> wall, cpu;
};

void printRow(const Subject& s, const GridCounts& counts, double gridS, int threads, size_t probes, int reps,
              double bareWall, double bareCpu, double bareRaysPerS) {
    const double tr = median(s.wall), cr = median(s.cpu);
    std::printf("| %-20s | %9zu | %7zu/%-7zu | %4.2f/%4.2f | %3d | %6zu | %4d | %8.4f | %8.1f | %6.2f | "
                "%6.2f | %7.1f %% | %7.1f %% | %5.2f |\n",
                s.label.c_str(), s.embree->triangleCount(), counts.valid, counts.total, s.buildS, gridS,
                threads, probes, reps, tr, probes / tr, s.rays / tr * 1e-6, bareRaysPerS * 1e-6,
                100.0 * (tr / bareWall - 1.0), 100.0 * (cr / bareCpu - 1.0),
                double(s.rays) / (probes * 128 * 64));
}

/// Renders the probes of `scene` (and, when `plain` is given, of the same geometry without its
/// textures), alternating with the bare loop, one repetition of each in turn, so that a machine
/// shared with others slows them alike; prints one row per renderer and the textured/plain ratio.
void benchScene(const std::string& label, const Scene& scene, const Scene* plain, int threads, int reps,
                size_t maxProbes) {
    // Step 1: geometry and grid (of the scene as it is; the plain twin renders the same positions).
    std::vector<Subject> subjects;
    subjects.emplace_back();
    subjects.back().label = label;
    subjects.back().scene = &scene;
    if (plain) {
        subjects.emplace_back();
        subjects.back().label = label + " (no tex)";
        subjects.back().scene = plain;
    }
    for (Subject& s : subjects) {
        const auto t0 = Clock::now();
        s.embree = std::make_unique<EmbreeScene>(*s.scene);
        s.buildS = seconds(t0);
        s.renderer = std::make_unique<ProbeRenderer>(*s.scene, *s.embree);
    }
    auto t0 = Clock::now();
    const Grid grid = buildGrid(scene, *subjects[0].embree);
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

    // Step 2: the renderers and the bare loop (with the first renderer's ray count), in turn.
    RenderOptions o;
    o.width = 128;
    o.height = 64;
    o.spp = 1;
    o.bounces = 1;
    o.seed = 1;
    o.threads = threads;
    std::vector<float> out(pos.size() * 3 * o.width * o.height);
    for (Subject& s : subjects) {
        RenderStats warm;
        s.renderer->render(pos, ids, o, out.data(), &warm); // warm-up, and the ray count of one repetition
        s.rays = warm.rays;
    }
    const uint64_t raysPerProbe = subjects[0].rays / pos.size();
    std::vector<double> bareTimes, bareCpu, ratios;
    for (int r = 0; r < reps; ++r) {
        for (Subject& s : subjects) {
            RenderStats st;
            const double c0 = cpuSeconds();
            s.renderer->render(pos, ids, o, out.data(), &st);
            s.cpu.push_back(cpuSeconds() - c0);
            s.wall.push_back(st.seconds);
        }
        if (subjects.size() == 2) ratios.push_back(subjects[0].wall.back() / subjects[1].wall.back());
        t0 = Clock::now();
        const double c0 = cpuSeconds();
        bareLoop(*subjects[0].embree, pos, raysPerProbe, threads);
        bareCpu.push_back(cpuSeconds() - c0);
        bareTimes.push_back(seconds(t0));
    }
    const double tb = median(bareTimes), cb = median(bareCpu);
    for (const Subject& s : subjects)
        printRow(s, counts, gridS, threads, pos.size(), reps, tb, cb, double(raysPerProbe) * pos.size() / tb);
    if (subjects.size() == 2) {
        std::printf("\n%s: textured / no tex, per repetition (wall):", label.c_str());
        for (double q : ratios)
            std::printf(" %.3f", q);
        std::printf("; median %.3f wall, %.3f CPU (medians)\n\n", median(ratios),
                    median(subjects[0].cpu) / median(subjects[1].cpu));
    }
}

/// ns per texture lookup at random uv, one thread: the in-memory levels (TextureLookup) against
/// OpenImageIO's TextureSystem through the image module (TextureSystemLookup), bilinear on the
/// finest level and trilinear at a footprint of 1.5 texels, each three times in turn.
void benchLookups(const std::string& file) {
    TextureLookup mine;
    TextureSystemLookup oiio;
    const int a = mine.add(file, nullptr), b = oiio.add(file, nullptr);
    const size_t n = 1000000;
    std::vector<glm::vec2> uv(n);
    for (size_t k = 0; k < n; ++k) {
        const uint64_t z = mix(k);
        uv[k] = glm::vec2(float(z >> 40) * 0x1p-24f, float((z >> 16) & 0xffffff) * 0x1p-24f);
    }
    const ImageHeader h = readImageHeader(file, nullptr);
    const float footprint = 1.5f / float(std::max(h.width, h.height));
    float sink = 0.0f;
    auto time = [&](auto&& lookup) {
        const auto t0 = Clock::now();
        for (size_t k = 0; k < n; ++k)
            sink += lookup(uv[k]).x;
        return seconds(t0) / double(n) * 1e9;
    };
    std::printf("texture lookups, %s (%dx%d), ns per lookup, three rounds:\n", file.c_str(), h.width,
                h.height);
    for (int round = 0; round < 3; ++round) {
        const double m0 = time([&](glm::vec2 p) { return mine.sample(a, p, 0.0f, 0, 0); });
        const double o0 = time([&](glm::vec2 p) { return oiio.sample(b, p, 0.0f, 0, 0); });
        const double m1 = time([&](glm::vec2 p) { return mine.sample(a, p, footprint, 0, 0); });
        const double o1 = time([&](glm::vec2 p) { return oiio.sample(b, p, footprint, 0, 0); });
        std::printf(
            "  bilinear: in memory %.1f, TextureSystem %.1f; trilinear: in memory %.1f, TextureSystem %.1f\n",
            m0, o0, m1, o1);
    }
    std::printf("  (sink %g)\n", double(sink));
}

/// The scene with every material's textures and cut-outs taken off: its factors only.
Scene untextured(Scene s) {
    for (Material& m : s.materials) {
        m.baseColor = m.emissive = m.opacity = TextureSlot{};
        m.alphaMode = AlphaMode::Opaque;
    }
    return s;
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
        else if (arg.rfind("--lookups=", 0) == 0) {
            benchLookups(arg.substr(10));
            return 0;
        } else if (arg.rfind("--reps=", 0) == 0)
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
            benchScene("procedural 8 rooms", shapes::proceduralLevel(8), nullptr, threads, reps, maxProbes);
        for (const auto& f : files) {
            if (f == "procedural")
                benchScene("procedural 8 rooms", shapes::proceduralLevel(8), nullptr, threads, reps,
                           maxProbes);
            else {
                const Scene scene = loadScene(f);
                const std::string name = std::filesystem::path(f).filename().string();
                bool textured = false;
                for (const Material& m : scene.materials)
                    textured = textured || m.textured() || m.alphaMode != AlphaMode::Opaque;
                const Scene plain = textured ? untextured(scene) : Scene{};
                benchScene(name, scene, textured ? &plain : nullptr, threads, reps, maxProbes);
            }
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
