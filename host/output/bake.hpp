// The bake, an output stage: every final probe that place() hands over, rendered at the engine's
// resolution with settings of its own (`--bake-spp`, `--bake-bounces`; the features' small maps
// keep theirs) and denoised with Intel Open Image Denoise where it loads (core/denoiser.hpp),
// with albedo and normal images of the first hit from the same pass. Its seed and its file in
// the feature cache's bake folder follow the position and the settings, not the probe's index,
// so a probe that stays where it was bakes to the same bits and, with the cache, is not rendered
// again.
//
// A cache file holds the probe's EXR bytes followed by the XXH3-64 of them, like every other
// cache file (features/feature_cache.hpp): a file that fails the check is a miss (the probe is
// baked again and the file rewritten) with a note under `skipped`, never a wrong output.
#pragma once
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

#include "core/denoiser.hpp"
#include "place/result.hpp"
#include "render/path_tracer.hpp"
#include "scene/scene.hpp"

namespace pp {

/// `--denoise`: auto denoises where the library loads (else bakes without it and says why under
/// `skipped`), on requires it, off never denoises.
enum class DenoiseMode { Auto, On, Off };
const char* toString(DenoiseMode m);
std::optional<DenoiseMode> denoiseModeFrom(std::string_view name);

struct BakeSettings {
    glm::ivec2 resolution{512, 256}; ///< {0,0}: no bake
    int spp = RenderSettings::kDefaultBakeSpp;
    int bounces = 1;
    uint64_t seed = 1;
    DenoiseMode denoise = DenoiseMode::Auto;
    bool progress = false;
};

/// The scene's bake settings (render.bake_spp, render.bake_bounces, else render.bounces; its seed).
BakeSettings bakeSettingsFrom(const RenderSettings& render);

/// The denoiser the mode asks for: null for off, and for auto without the library (the reason
/// goes to skipped). `on` without the library throws InputError naming the library's path, what
/// dlopen said and how to install it.
const Denoiser* bakeDenoiser(DenoiseMode mode, std::vector<Skipped>& skipped);

/// The probe id a baked probe at p renders under (its seed is probeSeed(seed, id)): from the
/// position, so that a probe that stays where it was bakes to the same bits.
uint64_t bakeProbeId(glm::vec3 p);

/// The denoiser's bias kept out of the low frequencies: the filter treats a bright sample of a
/// few-spp render as noise and takes its energy away (on the station at 4 spp a cube face's mean
/// fell by up to 4.6 %), while the render itself is unbiased. So the denoised image is scaled, per
/// channel, by the ratio of the noisy to the denoised ΔΩ-weighted sums over cells of a
/// rows × (2·rows) grid (bounded to [1/4, 4]), read bilinearly between the cells' centres: the
/// filter keeps what it does well, the detail, and the render keeps the means.
void keepLowFrequencies(PlanarImage& denoised, const PlanarImage& noisy, int rows);
/// The bake's sampling and filter settings (docs/benchmarks.md, "The bake", chose them).
inline constexpr bool kBakeSunsApart = true;
inline constexpr bool kBakeStratifyPixels = true;
inline constexpr bool kBakeStratifyPaths = false;
inline constexpr int kBakeEmissionSpp = 16;
inline constexpr bool kBakeEmissionApart = true;
inline constexpr DenoiseQuality kBakeDenoiseQuality = DenoiseQuality::High;

inline constexpr int kLowFrequencyRows = 8;    // cells of 32x32 pixels at 512x256
inline constexpr int kLowFrequencyPasses = 10; // the bilinear scaling repeated until the cells' sums hold

/// The bake's filter on one render with its auxiliary images: the colour denoised and its low
/// frequencies given back (keepLowFrequencies). With emissionApart, what the camera rays see
/// emitted (aux.emission: the lights, noise-free but for their edges, which the bake's
/// kBakeEmissionSpp rays of their own make smooth) is taken out first and added back after, so
/// that the filter and the cells' scaling, which would round and rescale it, leave it alone.
/// lowFrequencies false: the filter alone (bench/bench_bake.cpp's "OIDN only" row).
PlanarImage denoiseBake(const Denoiser& denoiser, const PlanarImage& noisy, const ProbeRenderer::Aux& aux,
                        bool emissionApart = kBakeEmissionApart, DenoiseQuality quality = kBakeDenoiseQuality,
                        bool lowFrequencies = true);

/// The renderer's options of a bake with these settings (its sampling: kBakeSunsApart,
/// kBakeStratifyPixels, kBakeStratifyPaths, kBakeEmissionSpp), for bakeOne.
RenderOptions bakeRenderOptions(const BakeSettings& settings);

/// One probe baked: rendered with its first hit's albedo and normal, then, when denoiser is not
/// null, denoised and its low frequencies given back (keepLowFrequencies). options carry the
/// bake's resolution, spp, bounces and seed.
PlanarImage bakeOne(const ProbeRenderer& renderer, const RenderOptions& options, const Denoiser* denoiser,
                    glm::vec3 p, RenderStats* stats = nullptr);

/// The output stage: every probe of r baked (r.baked, r.counts.baked*, r.times "bake",
/// r.skipped, r.parameters bake_*), from the bake folder of r.cacheFolder where it holds them.
/// Builds the scene's rays itself: place() has returned and holds none. Nothing with a
/// resolution of 0x0 (noted under skipped).
void bakeStage(const Scene& scene, const BakeSettings& settings, PlacementResult& r);

/// The bake's checks on an image (tests, bench/bench_bake.cpp). Mean radiance per face of the
/// cube: the directions whose largest |component| is +X, −X, +Y, −Y, +Z, −Z, in that order,
/// ΔΩ-weighted per channel (the pixel's centre direction picks its face).
std::array<glm::dvec3, 6> cubeFaceMeans(const PlanarImage& image);

/// ‖a − reference‖ / ‖reference‖ of two planar equirects of width × height, ΔΩ-weighted over RGB
/// (0 for a reference that is black everywhere and a equal to it).
double relativeL2(const float* a, const float* reference, int width, int height);

/// The cache's file of a probe at position p of that scene, baked with options (resolution,
/// spp, bounces, seed) and denoised or not.
std::filesystem::path bakeCacheFile(const std::filesystem::path& cacheFolder, const std::string& sceneName,
                                    glm::vec3 p, const RenderOptions& options, bool denoised);

/// One BakedProbe per position: found in cacheFolder's bake folder (when cacheFolder is not
/// empty and holds it whole) or baked with bakeOne. fromCache counts the first kind; a cache
/// file that fails its checksum is rendered again and noted in skipped.
std::vector<BakedProbe> bakeProbes(const ProbeRenderer& renderer, const RenderOptions& options,
                                   const Denoiser* denoiser, const std::vector<glm::vec3>& positions,
                                   const std::string& sceneName, const std::filesystem::path& cacheFolder,
                                   size_t& fromCache, std::vector<Skipped>& skipped);

/// Whether the cache file holds an EXR under a sound checksum; false with *why when it is
/// present but damaged ("" when it is absent).
bool bakeCacheSound(const std::filesystem::path& cached, std::string* why = nullptr);

/// Writes the EXR file exr into the cache as cached, with its checksum (atomically).
void storeBake(const std::filesystem::path& exr, const std::filesystem::path& cached);

/// Writes the EXR that the cache file holds to target (atomically); throws std::runtime_error
/// when its checksum fails, so that a file damaged after bakeProbes looked is never copied.
void restoreBake(const std::filesystem::path& cached, const std::filesystem::path& target);

} // namespace pp
