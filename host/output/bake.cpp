// See bake.hpp.
#include "output/bake.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string_view>
#include <system_error>

#include <xxhash.h>

#include "core/atomic_file.hpp"
#include "core/denoiser.hpp"
#include "core/errors.hpp"
#include "core/hash.hpp"
#include "core/stage_timer.hpp"
#include "render/embree_scene.hpp"

namespace pp {
namespace {

constexpr double Pi = 3.14159265358979323846;

uint64_t positionHash(glm::vec3 p) {
    return fnv1a(std::string_view(reinterpret_cast<const char*>(&p), sizeof p));
}

constexpr size_t kSumBytes = sizeof(XXH64_hash_t);

// Streams the first `bytes` bytes of in through XXH3-64 (and into out, when given).
bool hashStream(std::istream& in, uint64_t bytes, std::ostream* out, XXH64_hash_t& sum) {
    std::unique_ptr<XXH3_state_t, decltype(&XXH3_freeState)> state(XXH3_createState(), XXH3_freeState);
    if (!state || XXH3_64bits_reset(state.get()) != XXH_OK) return false;
    std::vector<char> block(size_t(1) << 20);
    while (bytes > 0) {
        const size_t n = size_t(std::min<uint64_t>(bytes, block.size()));
        if (!in.read(block.data(), std::streamsize(n))) return false;
        XXH3_64bits_update(state.get(), block.data(), n);
        if (out && !out->write(block.data(), std::streamsize(n))) return false;
        bytes -= n;
    }
    sum = XXH3_64bits_digest(state.get());
    return true;
}

// Checks a cache file (and copies its EXR to out, when given); false with why when it fails.
bool readBake(const std::filesystem::path& cached, std::ostream* out, std::string& why) {
    std::error_code ec;
    const uintmax_t size = std::filesystem::file_size(cached, ec);
    if (ec) return why = "", false;
    if (size <= kSumBytes) return why = "shorter than its checksum", false;
    std::ifstream in(cached, std::ios::binary);
    XXH64_hash_t sum = 0, stored = 0;
    if (!in || !hashStream(in, size - kSumBytes, out, sum) ||
        !in.read(reinterpret_cast<char*>(&stored), kSumBytes))
        return why = "cannot be read", false;
    if (sum != stored) return why = "checksum mismatch", false;
    return true;
}

} // namespace

std::filesystem::path bakeCacheFile(const std::filesystem::path& cacheFolder, const std::string& sceneName,
                                    glm::vec3 p, const RenderOptions& o, bool denoised) {
    const uint64_t named =
        fnv1a(sceneName + "|renderer " + std::to_string(RendererRevision) + "|spp " + std::to_string(o.spp) +
                  "|bounces " + std::to_string(o.bounces) + "|seed " + std::to_string(o.seed) +
                  (o.sunsApart ? "|suns apart" : "") + (o.stratifyPixels ? "|stratified" : "") +
                  (o.stratifyPaths ? "|paths stratified" : "") +
                  (o.emissionSpp > 0 ? "|emission spp " + std::to_string(o.emissionSpp) : "") +
                  (denoised ? "|oidn 2" + std::string(kBakeEmissionApart ? ", emission apart" : "") : "") +
                  "|" PROBEPLACE_VERSION,
              positionHash(p));
    // ".exr.sum": an EXR with the checksum after it (earlier versions kept bare ".exr" files).
    return cacheFolder / "bake" /
           (std::to_string(o.width) + "x" + std::to_string(o.height) + "-" + hex16(named) + ".exr.sum");
}

bool bakeCacheSound(const std::filesystem::path& cached, std::string* why) {
    std::string w;
    const bool ok = readBake(cached, nullptr, w);
    if (why) *why = w;
    return ok;
}

void storeBake(const std::filesystem::path& exr, const std::filesystem::path& cached) {
    AtomicFile file(cached);
    {
        std::error_code ec;
        const uintmax_t size = std::filesystem::file_size(exr, ec);
        std::ifstream in(exr, std::ios::binary);
        std::ofstream out(file.temporary(), std::ios::binary);
        XXH64_hash_t sum = 0;
        if (ec || !in || !out || !hashStream(in, size, &out, sum) ||
            !out.write(reinterpret_cast<const char*>(&sum), kSumBytes) || !out.flush())
            throw std::runtime_error(cached.string() + ": cannot write " + exr.string());
    }
    file.commit();
}

void restoreBake(const std::filesystem::path& cached, const std::filesystem::path& target) {
    AtomicFile file(target);
    std::string why;
    {
        std::ofstream out(file.temporary(), std::ios::binary);
        if (!readBake(cached, &out, why) || !out.flush())
            throw std::runtime_error(target.string() + ": cannot copy the baked probe of the cache, " +
                                     cached.string() + (why.empty() ? "" : ": " + why));
    }
    file.commit();
}

std::array<glm::dvec3, 6> cubeFaceMeans(const PlanarImage& image) {
    const int W = image.width, H = image.height;
    std::array<glm::dvec3, 6> sum{};
    std::array<double, 6> area{};
    for (int j = 0; j < H; ++j) {
        const double t0 = Pi * j / H, t1 = Pi * (j + 1) / H, theta = Pi * (j + 0.5) / H;
        const double dOmega = 2.0 * Pi / W * (std::cos(t0) - std::cos(t1));
        for (int i = 0; i < W; ++i) {
            const double phi = 2.0 * Pi * (i + 0.5) / W;
            const glm::dvec3 d(std::sin(theta) * std::cos(phi), std::cos(theta),
                               std::sin(theta) * std::sin(phi));
            const glm::dvec3 a = glm::abs(d);
            const int axis = a.x >= a.y && a.x >= a.z ? 0 : a.y >= a.z ? 1 : 2;
            const int face = 2 * axis + (d[axis] < 0 ? 1 : 0);
            const size_t px = size_t(j) * W + i;
            sum[face] += dOmega * glm::dvec3(image.plane(0)[px], image.plane(1)[px], image.plane(2)[px]);
            area[face] += dOmega;
        }
    }
    for (int f = 0; f < 6; ++f)
        if (area[f] > 0) sum[f] /= area[f];
    return sum;
}

double relativeL2(const float* a, const float* reference, int width, int height) {
    const size_t plane = size_t(width) * height;
    double diff = 0, norm = 0;
    for (int j = 0; j < height; ++j) {
        const double dOmega =
            2.0 * Pi / width * (std::cos(Pi * j / height) - std::cos(Pi * (j + 1) / height));
        for (int c = 0; c < 3; ++c)
            for (int i = 0; i < width; ++i) {
                const size_t px = c * plane + size_t(j) * width + i;
                const double d = double(a[px]) - reference[px];
                diff += dOmega * d * d;
                norm += dOmega * double(reference[px]) * reference[px];
            }
    }
    return norm > 0 ? std::sqrt(diff / norm) : (diff > 0 ? INFINITY : 0.0);
}

const char* toString(DenoiseMode m) {
    switch (m) {
    case DenoiseMode::Auto:
        return "auto";
    case DenoiseMode::On:
        return "on";
    case DenoiseMode::Off:
        return "off";
    }
    return "auto";
}

std::optional<DenoiseMode> denoiseModeFrom(std::string_view name) {
    for (DenoiseMode m : {DenoiseMode::Auto, DenoiseMode::On, DenoiseMode::Off})
        if (name == toString(m)) return m;
    return std::nullopt;
}

BakeSettings bakeSettingsFrom(const RenderSettings& render) {
    BakeSettings b;
    b.spp = render.bakeSpp;
    b.bounces = render.bakeBounces.value_or(render.bounces);
    b.seed = render.seed;
    return b;
}

const Denoiser* bakeDenoiser(DenoiseMode mode, std::vector<Skipped>& skipped) {
    if (mode == DenoiseMode::Off) {
        skipped.push_back({"denoising", "--denoise off"});
        return nullptr;
    }
    std::string why;
    const Denoiser* d = Denoiser::get(&why);
    if (d) return d;
    if (mode == DenoiseMode::On)
        throw InputError("--denoise on: " + why + "; " + denoiserInstallHint() + " (or use --denoise auto)");
    skipped.push_back(
        {"denoising", why + "; the probes are baked without it (" + denoiserInstallHint() + ")"});
    return nullptr;
}

uint64_t bakeProbeId(glm::vec3 p) {
    const uint64_t h = positionHash(p);
    return uint64_t(1) << 40 | (h & ((uint64_t(1) << 40) - 1)); // above every grid index
}

namespace {

// One pass of keepLowFrequencies: the cells' ratios, read bilinearly.
void scaleToCellSums(PlanarImage& denoised, const PlanarImage& noisy, int rows) {
    const int W = denoised.width, H = denoised.height;
    rows = std::clamp(rows, 1, H);
    const int cols = std::max(1, rows * W / H);
    const size_t plane = size_t(W) * H;
    // Step 1: per cell and channel, the ΔΩ-weighted sums of both (cell (ci, cj) holds the pixels
    // whose centres fall in it).
    std::vector<double> sumNoisy(size_t(3) * rows * cols, 0.0), sumDenoised(sumNoisy.size(), 0.0);
    for (int j = 0; j < H; ++j) {
        const double dOmega = std::cos(Pi * j / H) - std::cos(Pi * (j + 1) / H);
        const int cj = j * rows / H;
        for (int i = 0; i < W; ++i) {
            const size_t cell = size_t(cj) * cols + size_t(i) * cols / W;
            for (int c = 0; c < 3; ++c) {
                const size_t px = c * plane + size_t(j) * W + i;
                sumNoisy[c * rows * cols + cell] += dOmega * noisy.pixels[px];
                sumDenoised[c * rows * cols + cell] += dOmega * denoised.pixels[px];
            }
        }
    }
    // Step 2: the ratio per cell, bounded so that a cell the filter made black, or one firefly in
    // a dark cell, cannot scale a whole region by orders of magnitude.
    std::vector<float> ratio(sumNoisy.size(), 1.0f);
    for (size_t k = 0; k < ratio.size(); ++k)
        if (sumDenoised[k] > 0) ratio[k] = float(std::clamp(sumNoisy[k] / sumDenoised[k], 0.25, 4.0));
    // Step 3: the ratio read bilinearly between cell centres (wrapping in φ, clamped at the poles).
    for (int j = 0; j < H; ++j) {
        const float y = std::clamp((j + 0.5f) * rows / H - 0.5f, 0.0f, float(rows - 1));
        const int y0 = int(y), y1 = std::min(rows - 1, y0 + 1);
        const float fy = y - float(y0);
        for (int i = 0; i < W; ++i) {
            const float x = (i + 0.5f) * cols / W - 0.5f;
            const int xf = int(std::floor(x));
            const float fx = x - float(xf);
            const int x0 = (xf % cols + cols) % cols, x1 = (x0 + 1) % cols;
            for (int c = 0; c < 3; ++c) {
                const float* r = ratio.data() + size_t(c) * rows * cols;
                const float top = r[y0 * cols + x0] * (1 - fx) + r[y0 * cols + x1] * fx;
                const float bottom = r[y1 * cols + x0] * (1 - fx) + r[y1 * cols + x1] * fx;
                denoised.pixels[c * plane + size_t(j) * W + i] *= top * (1 - fy) + bottom * fy;
            }
        }
    }
}

} // namespace

void keepLowFrequencies(PlanarImage& denoised, const PlanarImage& noisy, int rows) {
    // Read bilinearly, one pass leaves a cell's sum off by what its neighbours' ratios pull it;
    // a few passes bring the cells, and so the cube's faces, to the render's sums.
    for (int pass = 0; pass < kLowFrequencyPasses; ++pass)
        scaleToCellSums(denoised, noisy, rows);
}

PlanarImage denoiseBake(const Denoiser& denoiser, const PlanarImage& noisy, const ProbeRenderer::Aux& aux,
                        bool emissionApart, DenoiseQuality quality, bool lowFrequencies) {
    const bool apart = emissionApart && aux.emission.pixels.size() == noisy.pixels.size();
    PlanarImage rest = noisy;
    if (apart)
        for (size_t k = 0; k < rest.pixels.size(); ++k)
            rest.pixels[k] = std::max(0.0f, noisy.pixels[k] - aux.emission.pixels[k]);
    PlanarImage image = rest;
    denoiser.denoise(image, &aux.albedo, &aux.normal, 16, quality);
    if (lowFrequencies) keepLowFrequencies(image, rest, kLowFrequencyRows);
    if (apart)
        for (size_t k = 0; k < image.pixels.size(); ++k)
            image.pixels[k] += aux.emission.pixels[k];
    return image;
}

PlanarImage bakeOne(const ProbeRenderer& renderer, const RenderOptions& options, const Denoiser* denoiser,
                    glm::vec3 p, RenderStats* stats) {
    const uint64_t id = bakeProbeId(p);
    if (!denoiser) return renderer.renderOne(p, id, options, stats);
    ProbeRenderer::Aux aux;
    const PlanarImage noisy = renderer.renderWithAux(p, id, options, aux, stats);
    return denoiseBake(*denoiser, noisy, aux);
}

std::vector<BakedProbe> bakeProbes(const ProbeRenderer& renderer, const RenderOptions& options,
                                   const Denoiser* denoiser, const std::vector<glm::vec3>& positions,
                                   const std::string& sceneName, const std::filesystem::path& cacheFolder,
                                   size_t& fromCache, std::vector<Skipped>& skipped) {
    std::vector<BakedProbe> baked;
    fromCache = 0;
    for (const glm::vec3 p : positions) {
        BakedProbe b;
        if (!cacheFolder.empty()) {
            const std::filesystem::path file =
                bakeCacheFile(cacheFolder, sceneName, p, options, denoiser != nullptr);
            b.cached = file.string();
            // A hit is a whole file under its checksum (written atomically); a damaged one is
            // baked again, and the output writer then replaces it.
            std::string why;
            if (bakeCacheSound(file, &why)) {
                ++fromCache;
                baked.push_back(std::move(b));
                continue;
            }
            if (!why.empty())
                skipped.push_back(
                    {"bake cache file", file.filename().string() + ": " + why + "; baked again"});
        }
        b.image = bakeOne(renderer, options, denoiser, p);
        baked.push_back(std::move(b));
    }
    return baked;
}

RenderOptions bakeRenderOptions(const BakeSettings& settings) {
    RenderOptions o;
    o.width = settings.resolution.x;
    o.height = settings.resolution.y;
    o.spp = settings.spp;
    o.bounces = settings.bounces;
    o.seed = settings.seed;
    o.sunsApart = kBakeSunsApart;
    o.stratifyPixels = kBakeStratifyPixels;
    o.stratifyPaths = kBakeStratifyPaths;
    o.emissionSpp = kBakeEmissionSpp;
    o.progress = settings.progress;
    return o;
}

void bakeStage(const Scene& scene, const BakeSettings& settings, PlacementResult& r) {
    if (settings.resolution.x <= 0 || settings.resolution.y <= 0) {
        r.skipped.push_back({"bake", "--bake-resolution 0"});
        return;
    }
    StageTimer timer(r.times);
    const Denoiser* denoiser = bakeDenoiser(settings.denoise, r.skipped);
    const RenderOptions o = bakeRenderOptions(settings);
    r.parameters["bake_resolution"] = std::to_string(o.width) + "x" + std::to_string(o.height);
    r.parameters["bake_spp"] = std::to_string(o.spp);
    r.parameters["bake_bounces"] = std::to_string(o.bounces);
    r.parameters["denoise"] = toString(settings.denoise);
    r.parameters["denoiser"] = denoiser ? denoiser->name() : "none";
    std::vector<glm::vec3> positions;
    for (const auto& p : r.probes)
        positions.push_back(p.position);
    if (positions.empty()) return;
    const EmbreeScene embree(scene);
    const ProbeRenderer renderer(scene, embree);
    size_t fromCache = 0;
    r.baked = bakeProbes(renderer, o, denoiser, positions, scene.name, r.cacheFolder, fromCache, r.skipped);
    r.counts.bakedFromCache = fromCache;
    r.counts.bakedRendered = r.probes.size() - fromCache;
    timer.lap("bake");
}

} // namespace pp
