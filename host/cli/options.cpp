// See options.hpp. Messages name the option, the value and what was expected.
#include "cli/options.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>

namespace pp::cli {
namespace {

std::string show(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

} // namespace

glm::ivec2 parseResolution(const std::string& s, const std::string& option, bool allowZero) {
    int w = 0, h = 0;
    char tail = 0;
    const bool ok = std::sscanf(s.c_str(), "%dx%d%c", &w, &h, &tail) == 2 &&
                    ((ranges::resolution.contains(w) && ranges::resolution.contains(h)) ||
                     (allowZero && w == 0 && h == 0));
    if (!ok)
        throw InputError(option + " '" + s + "': expected WxH, each " + ranges::resolution.expected() +
                         ", e.g. 128x64" + (allowZero ? " (0x0: none)" : ""));
    return {w, h};
}

void checkOption(const std::string& option, int64_t value, const IntRange& range) {
    if (!range.contains(value))
        throw InputError(option + " " + std::to_string(value) + ": expected " + range.expected());
}

void checkOption(const std::string& option, double value, const RealRange& range) {
    if (!range.contains(value))
        throw InputError(option + " " + show(value) + ": expected " + range.expected());
}

void DeviceGroup::add(CLI::App& app) {
    app.add_option("--device", device,
                   "cpu, gpu, reference (float64 C++, no OpenCL), an index or part of a name; "
                   "default PROBEPLACE_DEVICE, else the first GPU, else the first device");
}

uint64_t parseSeed(const std::string& text, const std::string& option) {
    char* end = nullptr;
    errno = 0;
    const bool ok = !text.empty() && text.find_first_not_of("0123456789") == std::string::npos &&
                    (std::strtoull(text.c_str(), &end, 10), errno == 0);
    if (!ok) throw InputError(option + " " + text + ": expected a non-negative integer");
    return std::strtoull(text.c_str(), nullptr, 10);
}

void RenderGroup::add(CLI::App& app, bool withBatch) {
    app.add_option("--resolution", resolution, "probe resolution WxH (overrides the scene)");
    app.add_option("--spp", spp, "samples per pixel (overrides the scene)");
    app.add_option("--bounces", bounces,
                   "diffuse bounces after the first hit, 0 = direct only (overrides the scene)");
    app.add_option("--seed", seed, "render seed, a non-negative integer (overrides the scene)");
    app.add_flag("--strict-textures", strictTextures,
                 "a texture that is missing or unreadable is an error (exit 2), not a warning");
    if (withBatch)
        app.add_option(
               "--batch", batch,
               "probes rendered at once (bounds memory); 0: as many as 64 MiB of pixels hold, at most 1,024")
            ->capture_default_str();
}

void RenderGroup::validate() const {
    if (!resolution.empty()) parseResolution(resolution, "--resolution");
    if (spp) checkOption("--spp", *spp, ranges::spp);
    if (bounces) checkOption("--bounces", *bounces, ranges::bounces);
    if (!seed.empty()) parseSeed(seed, "--seed");
    checkOption("--batch", batch, ranges::batch);
}

void RenderGroup::apply(RenderSettings& s) const {
    validate();
    if (!resolution.empty()) {
        const glm::ivec2 r = parseResolution(resolution, "--resolution");
        s.width = r.x, s.height = r.y;
    }
    if (spp) s.spp = int(*spp);
    if (bounces) s.bounces = int(*bounces);
    if (!seed.empty()) s.seed = parseSeed(seed, "--seed");
}

void GridGroup::add(CLI::App& app) {
    app.add_option("--spacing", spacing, "grid spacing in metres (overrides the scene)");
    app.add_option("--density-scale", densityScale, "K times the grid points per axis")
        ->capture_default_str();
}

void GridGroup::validate() const {
    if (spacing) checkOption("--spacing", *spacing, ranges::spacing);
    checkOption("--density-scale", densityScale, ranges::densityScale);
}

GridOptions GridGroup::options(bool progress) const {
    validate();
    GridOptions o;
    if (spacing) o.spacing = float(*spacing);
    o.densityScale = float(densityScale);
    o.progress = progress;
    return o;
}

void AdaptiveGroup::add(CLI::App& app) {
    app.add_flag("--no-adaptive", noAdaptive,
                 "render every valid point (default: coarse to fine, docs/adaptive.md)");
    app.add_option("--coarse-spacing", coarseSpacing, "metres between the adaptive grid's coarse points")
        ->capture_default_str();
    app.add_option("--refine-turn", turnDegrees,
                   "degrees the light vector may turn along a coarse cell's edge")
        ->capture_default_str();
    app.add_option("--max-above-floor", maxAboveFloor,
                   "metres: points higher over the surface below are not rendered (overrides the scene)");
}

void AdaptiveGroup::validate() const {
    if (!(coarseSpacing > 0 && coarseSpacing <= 1000))
        throw InputError("--coarse-spacing " + std::to_string(coarseSpacing) +
                         ": expected metres in (0, 1000]");
    if (!(turnDegrees >= 0 && turnDegrees <= 180))
        throw InputError("--refine-turn " + std::to_string(turnDegrees) + ": expected degrees in [0, 180]");
    if (maxAboveFloor && !(*maxAboveFloor > 0))
        throw InputError("--max-above-floor: expected a positive number of metres");
}

void MatchGroup::add(CLI::App& app) {
    app.add_option("--lum-bins", features.lumBins, "luminance histogram bins")->capture_default_str();
    app.add_option("--hue-bins", features.hueBins, "hue histogram bins")->capture_default_str();
    app.add_option("--fft-order", features.fftOrder, "K: keep |kx|+|ky| <= K")->capture_default_str();
    app.add_option("--tau-lum", match.tauLum, "luminance threshold, stops")->capture_default_str();
    app.add_option("--tau-hue", match.tauHue, "hue threshold, degrees")->capture_default_str();
    app.add_option("--tau-fft", match.tauFft, "FFT threshold")->capture_default_str();
    app.add_option("--fft-weight-base", match.fftWeightBase, "c of the c^M weights")->capture_default_str();
    app.add_option("--aggressiveness", aggressiveness,
                   "multiplies all matching thresholds (overrides the scene)");
}

void MatchGroup::validate() const {
    checkOption("--lum-bins", features.lumBins, ranges::lumBins);
    checkOption("--hue-bins", features.hueBins, ranges::hueBins);
    checkOption("--fft-order", features.fftOrder, ranges::fftOrder);
    checkOption("--tau-lum", match.tauLum, ranges::tau);
    checkOption("--tau-hue", match.tauHue, ranges::tau);
    checkOption("--tau-fft", match.tauFft, ranges::tau);
    checkOption("--fft-weight-base", match.fftWeightBase, ranges::fftWeightBase);
    if (aggressiveness) checkOption("--aggressiveness", *aggressiveness, ranges::aggressiveness);
}

MatchSettings MatchGroup::settings(float defaultAggressiveness) const {
    validate();
    MatchSettings m = match;
    m.aggressiveness = aggressiveness ? float(*aggressiveness) : defaultAggressiveness;
    return m;
}

void CacheGroup::add(CLI::App& app) {
    app.add_option("--cache", dir, "feature cache folder (features and maps of rendered probes)")
        ->capture_default_str();
    app.add_flag("--no-cache", off, "neither read nor write the feature cache");
}

} // namespace pp::cli
