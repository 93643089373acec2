// The option groups every subcommand shares (render, grid, match, device, cache): each adds its
// flags to a subcommand, validates them against core/ranges.hpp (the scene loader's ranges) and
// applies them to the settings it overrides, so a flag means the same in every command.
#pragma once
#include <optional>
#include <string>

#include <CLI/CLI.hpp>
#include <glm/glm.hpp>

#include "core/errors.hpp"
#include "core/hash.hpp"
#include "core/ranges.hpp"
#include "features/features.hpp"
#include "grid/adaptive.hpp"
#include "grid/validity.hpp"
#include "match/distances.hpp"
#include "scene/scene.hpp"

namespace pp::cli {

/// "WxH" with both in ranges::resolution; allowZero also takes "0x0" (meaning: none).
glm::ivec2 parseResolution(const std::string& s, const std::string& option, bool allowZero = false);

/// Throws InputError "OPTION VALUE: expected ..." unless the value is in the range.
void checkOption(const std::string& option, int64_t value, const IntRange& range);
void checkOption(const std::string& option, double value, const RealRange& range);

/// FNV-1a of a text, as 16 hex digits: the scene hash of probes.json.
inline std::string textHash(const std::string& text) {
    return hex16(fnv1a(text));
}

/// --device: cpu, gpu, reference, an index or part of a name.
struct DeviceGroup {
    std::string device;
    void add(CLI::App& app);
    std::string selector() const { return device; } ///< "": PROBEPLACE_DEVICE, else the default
};

/// A render seed given as text (a negative one is refused, not wrapped); throws InputError naming
/// the option.
uint64_t parseSeed(const std::string& text, const std::string& option);

/// --resolution, --spp, --bounces, --seed (each overrides the scene), --strict-textures and --batch.
struct RenderGroup {
    std::string resolution, seed; ///< seed as text: a negative one is refused, not wrapped
    std::optional<int64_t> spp, bounces;
    int64_t batch = 0;
    bool strictTextures = false; ///< a missing or unreadable texture is an error, not a warning
    void add(CLI::App& app, bool withBatch = true);
    void validate() const;
    void apply(RenderSettings& settings) const;
    size_t batchProbes() const { return size_t(batch); } ///< 0: automatic
};

/// --spacing, --density-scale.
struct GridGroup {
    std::optional<double> spacing;
    double densityScale = 1.0;
    void add(CLI::App& app);
    void validate() const;
    GridOptions options(bool progress) const;
};

/// The adaptive grid (docs/adaptive.md), for place and evaluate: --no-adaptive,
/// --coarse-spacing, --refine-turn, --max-above-floor (overrides the scene's grid.max_above_floor).
struct AdaptiveGroup {
    bool noAdaptive = false;
    double coarseSpacing = AdaptiveSettings{}.coarseSpacing, turnDegrees = AdaptiveSettings{}.turnDegrees;
    std::optional<double> maxAboveFloor;
    void add(CLI::App& app);
    void validate() const;
};

/// The features and the matching distances: --lum-bins, --hue-bins, --fft-order, --tau-lum,
/// --tau-hue, --tau-fft, --fft-weight-base, --aggressiveness (overrides the scene's).
struct MatchGroup {
    FeatureSettings features;
    MatchSettings match;
    std::optional<double> aggressiveness;
    void add(CLI::App& app);
    void validate() const;
    /// The match settings with the aggressiveness given, or defaultAggressiveness.
    MatchSettings settings(float defaultAggressiveness = 1.0f) const;
};

/// --cache DIR, --no-cache.
struct CacheGroup {
    std::string dir = "out/.cache";
    bool off = false;
    void add(CLI::App& app);
    std::string folder() const { return off ? "" : dir; } ///< "": no cache
};

} // namespace pp::cli
