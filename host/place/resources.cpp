#include "place/resources.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "core/errors.hpp"
#include "evaluate/error.hpp"

namespace pp {

namespace {

// Bytes per point beyond the features and maps: positions, grid and valid indices, the field,
// the flux, the particle's end cell and the evaluation's per-point error (a few vectors of 4-12
// bytes each). An estimate, rounded up.
constexpr size_t kPerValidOverhead = 96;
// Per grid point: its state, the tracing grid's valid flag and light (16 bytes) and the
// clustering's valid index.
constexpr size_t kPerGridPoint = 24;
// Embree's BVH and the mesh arrays per triangle (Embree 3 documents 100-200 bytes per triangle
// for its default build); an estimate, rounded up.
constexpr size_t kPerTriangle = 256;
// The program, OpenCL and Embree runtime before any data: a 48-point placement peaks at 100 MiB
// on PoCL (14 MiB on the reference device), measured with /usr/bin/time; rounded up.
constexpr size_t kBase = size_t(128) << 20;

} // namespace

ResourceEstimate estimateResources(const ResourceInputs& in) {
    const FeatureSettings& f = in.features;
    const size_t featureBytes = sizeof(float) * size_t(4 + f.lumBins + f.hueBins + f.fftCount());
    const size_t mapBytes = 2 * sizeof(float) * size_t(EvalFloats) + 2 * sizeof(double);
    const size_t stride = sizeof(float) * 3 * size_t(in.width) * size_t(in.height);
    const size_t batch = in.batch ? in.batch : std::clamp<size_t>((size_t(64) << 20) / stride, 1, 1024);
    const size_t pixels = std::min(batch, std::max<size_t>(in.validPoints, 1)) * stride;

    ResourceEstimate e;
    const size_t rendered = std::min(in.renderedPoints, in.validPoints);
    const size_t perRendered = featureBytes + mapBytes;
    const size_t points = rendered * perRendered + in.validPoints * kPerValidOverhead,
                 grid = in.gridPoints * kPerGridPoint, tris = in.triangles * kPerTriangle;
    e.memoryBytes = kBase + points + grid + tris + pixels;
    e.breakdown = rendered == in.validPoints
                      ? std::to_string(in.validPoints) + " valid points x " +
                            formatBytes(perRendered + kPerValidOverhead) + " (features and evaluation maps)"
                      : std::to_string(rendered) + " rendered points x " + formatBytes(perRendered) +
                            " (features and evaluation maps) + " + std::to_string(in.validPoints) +
                            " valid points x " + std::to_string(kPerValidOverhead) + " B";
    e.breakdown += " = " + formatBytes(points) + ", " + std::to_string(in.gridPoints) + " grid points x " +
                   std::to_string(kPerGridPoint) + " B = " + formatBytes(grid) + ", probe pixels in flight " +
                   formatBytes(pixels) + ", " + std::to_string(in.triangles) + " triangles " +
                   formatBytes(tris) + ", runtime " + formatBytes(kBase);
    if (in.cache) e.cacheBytes = rendered * (featureBytes + mapBytes + 4) + in.gridPoints + 4096;
    return e;
}

ResourceInputs sceneResources(const Scene& scene, const EmbreeScene& embree, size_t batch,
                              const FeatureSettings& features) {
    ResourceInputs in;
    in.triangles = embree.triangleCount();
    in.width = scene.render.width;
    in.height = scene.render.height;
    in.batch = batch;
    in.features = features;
    return in;
}

size_t machineMemoryBytes() {
    std::ifstream f("/proc/meminfo");
    std::string key;
    size_t kib = 0;
    std::string unit;
    while (f >> key >> kib >> unit)
        if (key == "MemAvailable:") return kib * 1024;
    const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
    return pages > 0 && page > 0 ? size_t(pages) * size_t(page) : size_t(0);
}

size_t parseMemorySize(const std::string& text, const std::string& option) {
    const auto fail = [&] {
        throw InputError(option + " '" + text +
                         "': expected a size such as 8G, 512M or 2000000000 (bytes), at least 1M");
    };
    size_t used = 0;
    double v = 0;
    try {
        v = std::stod(text, &used);
    } catch (const std::exception&) {
        fail();
    }
    std::string unit = text.substr(used);
    std::transform(unit.begin(), unit.end(), unit.begin(),
                   [](unsigned char c) { return char(std::toupper(c)); });
    double scale = 1;
    if (unit == "" || unit == "B")
        scale = 1;
    else if (unit == "K" || unit == "KB" || unit == "KIB")
        scale = 1024.0;
    else if (unit == "M" || unit == "MB" || unit == "MIB")
        scale = 1024.0 * 1024;
    else if (unit == "G" || unit == "GB" || unit == "GIB")
        scale = 1024.0 * 1024 * 1024;
    else if (unit == "T" || unit == "TB" || unit == "TIB")
        scale = 1024.0 * 1024 * 1024 * 1024;
    else
        fail();
    const double bytes = v * scale;
    if (!std::isfinite(bytes) || bytes < 1024.0 * 1024 || bytes > 1e18) fail();
    return size_t(bytes);
}

std::string formatBytes(size_t bytes) {
    char buf[32];
    if (bytes >= (size_t(1) << 30))
        std::snprintf(buf, sizeof buf, "%.2f GiB", double(bytes) / double(size_t(1) << 30));
    else if (bytes >= (size_t(1) << 20))
        std::snprintf(buf, sizeof buf, "%.1f MiB", double(bytes) / double(size_t(1) << 20));
    else if (bytes >= 1024)
        std::snprintf(buf, sizeof buf, "%.1f KiB", double(bytes) / 1024.0);
    else
        std::snprintf(buf, sizeof buf, "%zu B", bytes);
    return buf;
}

size_t memoryLimit(size_t maxMemory) {
    return maxMemory > 0 ? maxMemory : machineMemoryBytes();
}

namespace {

// The lower end of the Wilson score interval of k successes in n: the true share is below it
// with odds of 3e-5 (z = 4).
double wilsonLow(size_t k, size_t n) {
    const double m = double(std::max<size_t>(n, 1)), p = double(k) / m, z = 4.0;
    return std::max(0.0, (p + z * z / (2 * m) - z * std::sqrt(p * (1 - p) / m + z * z / (4 * m * m))) /
                             (1 + z * z / m));
}

std::string percent(double share) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f %%", 100.0 * share);
    return buf;
}

} // namespace

void checkLattice(ResourceInputs in, size_t maxMemory, const std::string& where,
                  const std::function<ValiditySample(size_t)>& sample) {
    const size_t lattice = in.gridPoints, limit = memoryLimit(maxMemory);
    in.validPoints = lattice;
    // The bound that skips the sample counts every lattice point rendered, even under the
    // adaptive grid (in.renderedPoints 0): a box mostly outside the level is refused all the same.
    ResourceInputs every = in;
    every.renderedPoints = SIZE_MAX;
    const ResourceEstimate all = estimateResources(every);
    if (limit == 0 || all.memoryBytes <= limit) return;
    in.validPoints = 0;
    if (!sample) return checkMemory(estimateResources(in), maxMemory, where);
    constexpr size_t kSamples = 4096;
    const ValiditySample s = sample(kSamples);
    const std::string of = "of " + std::to_string(lattice) + " lattice points, ";
    // A grid box that is mostly empty space around the level (a box 100 km tall) would spend
    // its validity rays there: refused as the input mistake it is.
    if (const double outside = wilsonLow(s.outsideLevel, s.sampled); outside >= 0.5)
        throw InputError(
            where + ": the grid box reaches far outside the level: " + of + "at least " + percent(outside) +
            " see no geometry at all (" + std::to_string(s.outsideLevel) + " of " +
            std::to_string(s.sampled) + " sampled), and all valid they would need an estimated " +
            formatBytes(all.memoryBytes) + " of memory, beyond the " + formatBytes(limit) +
            (maxMemory ? " of --max-memory" : " this machine has available") +
            "; expected a grid box around the level (grid.min, grid.max): shrink it or raise the "
            "spacing");
    const double low = wilsonLow(s.valid, s.sampled);
    in.validPoints = size_t(std::floor(low * double(lattice)));
    ResourceEstimate e = estimateResources(in);
    e.breakdown = "before validity: " + of + std::to_string(s.valid) + " of " + std::to_string(s.sampled) +
                  " sampled pass the validity rules, so at least " + percent(low) + " are valid; " +
                  e.breakdown;
    checkMemory(e, maxMemory, where);
}

void checkGridBox(const Scene& scene, const EmbreeScene& embree, const GridOptions& options,
                  ResourceInputs in, size_t maxMemory) {
    const Grid layout = gridLayout(scene, options);
    in.gridPoints = layout.size();
    std::function<ValiditySample(size_t)> sample;
    if (scene.playerStarts.empty())
        sample = [&](size_t n) { return sampleValidity(scene, embree, layout, n); };
    checkLattice(in, maxMemory, scene.name + ": grid", sample);
}

void checkMemory(const ResourceEstimate& e, size_t maxMemory, const std::string& where) {
    const bool given = maxMemory > 0;
    const size_t limit = memoryLimit(maxMemory);
    if (limit > 0 && e.memoryBytes > limit)
        throw InputError(where + ": the run needs an estimated " + formatBytes(e.memoryBytes) +
                         " of memory (" + e.breakdown + "); " +
                         (given ? "--max-memory is " : "this machine has ") + formatBytes(limit) +
                         (given ? "" : " available") +
                         "; expected a grid that fits: raise the spacing, shrink the grid box, or pass "
                         "--max-memory");
}

bool cacheFits(const ResourceEstimate& e, const std::string& cacheDir, std::string* why) {
    if (e.cacheBytes == 0 || cacheDir.empty()) return true;
    std::error_code ec;
    std::filesystem::path p = std::filesystem::absolute(cacheDir, ec);
    while (!p.empty() && !std::filesystem::exists(p, ec) && p.has_parent_path() && p != p.parent_path())
        p = p.parent_path();
    const auto space = std::filesystem::space(p, ec);
    if (ec || e.cacheBytes <= space.available) return true;
    if (why)
        *why = "it would take an estimated " + formatBytes(e.cacheBytes) + " and " + p.string() + " has " +
               formatBytes(space.available) + " free";
    return false;
}

} // namespace pp
