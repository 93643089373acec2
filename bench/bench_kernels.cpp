// Throughput of the engine-core kernels against their single-threaded float64
// twins, in one run (issue "engine core", item 7). Prints a table with the
// conditions; never fails for being slow.
//   build/bench_kernels [--device SEL|all] [--repeats N] [--only features|advection]
// --device all: one table per OpenCL device found, the twins' times with the first (for Intel's CPU
// runtime beside PoCL, run it with OCL_ICD_VENDORS=build/opencl-vendors and
// LD_LIBRARY_PATH=build/opencl-vendors/lib, docs/opencl.md).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "core/page_aligned.hpp"
#include "device/device.hpp"
#include "features/features.hpp"
#include "match/distances.hpp"
#include "trace/advect.hpp"

using namespace pp;
using Clock = std::chrono::steady_clock;

namespace {

volatile double twinSink; // keeps the twins' results, so that their work is not optimised away

double medianSeconds(int repeats, const std::function<void()>& f) {
    std::vector<double> t;
    for (int r = 0; r < repeats; ++r) {
        auto t0 = Clock::now();
        f();
        t.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
}

// A probe-like image: dim walls, one bright lamp, some colour.
void fillProbe(std::mt19937_64& rng, float* px, int w, int h) {
    std::uniform_real_distribution<float> u(0, 1);
    const int li = int(u(rng) * w), lj = int(u(rng) * h);
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
            const float lamp = (std::abs(i - li) < 3 && std::abs(j - lj) < 2) ? 50.0f : 0.0f;
            const float base = 0.05f + 0.3f * u(rng) * float(j) / h;
            for (int c = 0; c < 3; ++c)
                px[size_t(c) * w * h + size_t(j) * w + i] = lamp + base * (0.6f + 0.4f * c * u(rng));
        }
}

// The twin's two cells: its time and the speed-up ("" twice where the twins were not timed).
std::string twinCells(double value, const char* unit, double speedUp) {
    char b[96];
    std::snprintf(b, sizeof b, "%.1f %s | %.0fx", value, unit, speedUp);
    return b;
}

const char* pathName(const DeviceInfo& d) {
    return featurePath(d) == FeaturePath::WorkGroup ? "work-group" : "per item";
}

// One device's table; the twins' columns only where twins is set (they do not depend on the device).
void benchDevice(const DevicePtr& dev, const DevicePtr& ref, const std::string& only, int repeats,
                 bool twins) {
    const int W = 128, H = 64;
    // The paper's AlphalabsHD grid size: 67,980 = 103 x 11 x 60 points, all valid.
    const int nx = 103, ny = 11, nz = 60;
    std::mt19937_64 rng(7);

    std::printf("# probeplace kernel benchmark\n");
    std::printf("device: %s (features path by default: %s); twin: single-threaded float64 C++; %d repeats, "
                "median; probes %dx%d; grid "
                "%dx%dx%d = %d points\n\n",
                dev->description().c_str(), pathName(dev->info()), repeats, W, H, nx, ny, nz, nx * ny * nz);
    std::printf("| kernel | items | OpenCL | float64 twin | speed-up |\n|---|---|---|---|---|\n");

    if (only != "advection") {
        // Features: a batch of probes (the pipeline feeds batches of this order).
        const int nProbe = 4096, nTwin = 64;
        PixelBuffer images(size_t(nProbe) * 3 * W * H); // aligned as the pipeline's batches are
        for (int k = 0; k < nProbe; ++k)
            fillProbe(rng, images.data() + size_t(k) * 3 * W * H, W, H);
        FeatureSet fs, ft;
        fs.resize(nProbe);
        ft.resize(nTwin);
        computeFeatures(*dev, images.data(), 64, W, H, fs); // warm-up: builds the program
        const double tf =
            medianSeconds(repeats, [&] { computeFeatures(*dev, images.data(), nProbe, W, H, fs); });
        const double tft = only == "features" || !twins ? 0.0 : medianSeconds(std::max(1, repeats / 2), [&] {
            for (int k = 0; k < nTwin; ++k) // on one thread (the reference device spreads probes over all)
                twinSink = featuresTwin(images.data() + size_t(k) * 3 * W * H, W, H, ft.settings).light[3];
        });
        std::printf(
            "| features, streaming from memory | %d probes | %.1f us/probe (%.2f s for 67,980) | %s |\n",
            nProbe, 1e6 * tf / nProbe, tf / nProbe * 67980,
            tft > 0 ? twinCells(1e6 * tft / nTwin, "us/probe", (tft / nTwin) / (tf / nProbe)).c_str() : " |");
        // The pipeline computes features right after each render batch, while its pixels are in cache.
        const int hot = 32;
        const double th = medianSeconds(repeats,
                                        [&] {
                                            for (int r = 0; r < 32; ++r)
                                                computeFeatures(*dev, images.data(), hot, W, H, fs);
                                        }) /
                          (32 * hot);
        std::printf(
            "| features, batch of %d in cache | %d probes | %.1f us/probe (%.2f s for 67,980) | | |\n", hot,
            32 * hot, 1e6 * th, th * 67980);

        // Each path forced, on fewer probes (the work-group path is slow on a CPU).
        const int nPath = 256;
        for (const char* path : {"item", "workgroup"}) {
            ::setenv("PROBEPLACE_FEATURES_KERNEL", path, 1);
            computeFeatures(*dev, images.data(), 16, W, H, fs);
            const double tp =
                medianSeconds(repeats, [&] { computeFeatures(*dev, images.data() + 0, nPath, W, H, fs); });
            std::printf("| features, %s path forced | %d probes | %.1f us/probe | | |\n", path, nPath,
                        1e6 * tp / nPath);
        }
        ::unsetenv("PROBEPLACE_FEATURES_KERNEL");

        if (only == "features") return;
    }
    // Advection on a field with a few attracting lights and two walls with doors.
    FieldGrid g;
    g.nx = nx, g.ny = ny, g.nz = nz;
    g.valid.assign(g.size(), 1);
    std::vector<float> light(4 * g.size());
    const float sinks[4][3] = {{10, 8, 10}, {50, 9, 30}, {90, 7, 12}, {70, 8, 50}};
    for (size_t k = 0; k < g.size(); ++k) {
        const float x = float(k % nx), y = float((k / nx) % ny), z = float(k / (nx * ny));
        if ((int(x) == 34 || int(x) == 68) && !(z > 25 && z < 30 && y < 7)) g.valid[k] = 0;
        float f[3] = {0, 0, 0};
        for (auto& s : sinks) {
            const float d[3] = {s[0] - x, s[1] - y, s[2] - z};
            const float r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2] + 1.0f;
            for (int c = 0; c < 3; ++c)
                f[c] += d[c] / (r2 * std::sqrt(r2));
        }
        for (int c = 0; c < 3; ++c)
            light[4 * k + c] = f[c];
        light[4 * k + 3] = 10.0f * std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    }
    std::vector<uint32_t> starts;
    for (size_t k = 0; k < g.size(); ++k)
        if (g.valid[k]) starts.push_back(uint32_t(k));
    AdvectResult ar = advect(*dev, g, light, starts);
    size_t totalSteps = 0;
    for (auto s : ar.steps)
        totalSteps += s;
    const double ta = medianSeconds(repeats, [&] { advect(*dev, g, light, starts); });
    const double tat = twins ? medianSeconds(1, [&] { advect(*ref, g, light, starts); }) : 0.0;
    std::printf("| advection | %zu particles, %zu steps | %.1f ms (%.1f M steps/s) | %s |\n", starts.size(),
                totalSteps, 1e3 * ta, totalSteps / ta / 1e6,
                twins ? twinCells(1e3 * tat, "ms", tat / ta).c_str() : " |");
    if (only == "advection") return;
    // Distances over random pairs of random unit-mass-ish histograms.
    std::mt19937_64 rngD(3);
    std::uniform_real_distribution<float> uD(0, 1);
    const int nProbe = 4096;
    FeatureSet fs;
    fs.resize(nProbe);
    for (size_t k = 0; k < fs.lum.size(); ++k)
        fs.lum[k] = uD(rngD) / 32;
    for (size_t k = 0; k < fs.hue.size(); ++k)
        fs.hue[k] = uD(rngD) / 18;
    for (size_t k = 0; k < fs.fft.size(); ++k)
        fs.fft[k] = uD(rngD);

    // Distances over random pairs of real features.
    std::vector<IndexPair> pairs;
    std::uniform_int_distribution<uint32_t> pick(0, nProbe - 1);
    for (int k = 0; k < 1000000; ++k)
        pairs.push_back({pick(rng), pick(rng)});
    std::vector<IndexPair> twinPairs(pairs.begin(), pairs.begin() + 20000);
    MatchSettings ms;
    DistanceEngine de(dev, fs, ms), dr(ref, fs, ms);
    de.compute(twinPairs, true);
    const double td = medianSeconds(repeats, [&] { de.compute(pairs, true); });
    const double tdt = twins ? medianSeconds(1, [&] { dr.compute(twinPairs, true); }) : 0.0;
    std::printf("| linear + circular EMD + FFT distance | %zu pairs | %.1f ns/pair | %s |\n", pairs.size(),
                1e9 * td / pairs.size(),
                twins ? twinCells(1e9 * tdt / twinPairs.size(), "ns/pair",
                                  (tdt / twinPairs.size()) / (td / pairs.size()))
                            .c_str()
                      : " |");
    const double tNoHue = medianSeconds(repeats, [&] { de.compute(pairs, false); });
    std::printf("| linear EMD + FFT distance (no hue) | %zu pairs | %.1f ns/pair | | |\n", pairs.size(),
                1e9 * tNoHue / pairs.size());
    std::printf("| circular EMD alone (difference of the two rows above) | | %.1f ns/pair | | |\n",
                1e9 * (td - tNoHue) / pairs.size());
}

} // namespace

int main(int argc, char** argv) {
    std::string selector;
    std::string only;
    int repeats = 5;
    for (int a = 1; a + 1 < argc; a += 2) {
        if (!std::strcmp(argv[a], "--device")) selector = argv[a + 1];
        if (!std::strcmp(argv[a], "--only")) only = argv[a + 1];
        if (!std::strcmp(argv[a], "--repeats")) repeats = std::max(1, std::atoi(argv[a + 1]));
    }
    auto ref = Device::open("reference");
    if (selector != "all") {
        benchDevice(Device::open(selector.empty() ? "cpu" : selector), ref, only, repeats, true);
        return 0;
    }
    // Every device; the twins (the same on each) with the first.
    for (const DeviceInfo& d : listDevices()) {
        benchDevice(Device::open(std::to_string(d.index)), ref, only, repeats, d.index == 0);
        std::printf("\n");
    }
    return 0;
}
