// The probe sets a preview reads: the placement's (probes.json and its baked maps) and the
// baselines of the same count (evaluate/baselines.hpp: uniform, k-means, greedy; boxes fitted as
// for every baseline), each turned into an EngineLookup with its maps at the bake's resolution and
// their box-fixed prefilters.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "core/denoiser.hpp"
#include "output/probes_file.hpp"
#include "preview/lookup.hpp"
#include "render/path_tracer.hpp"

namespace pp {

/// Where the probes of a set stand and what the engine gets for each.
struct ProbeSetSpec {
    std::string name; ///< "auto", "uniform"
    std::vector<glm::vec3> positions;
    std::vector<ProjectionBox> boxes;
    std::vector<float> blendDistances;
    std::vector<std::filesystem::path> baked; ///< per probe: its EXR, or "" to render it
};

/// The placement of a probes.json: positions, projection boxes, Godot's blend distances
/// (output/export.hpp) and the baked EXRs beside it.
ProbeSetSpec placementSet(const ProbesFile& file);

/// A baseline (one of baselineNames(), evaluate/baselines.hpp) of `count` probes among the scene's valid grid
/// points (evaluate/baselines.hpp: a uniform sub-grid, k-means on positions, or greedy insertion under the
/// box error, which renders every valid point's probe at the scene's render settings first, as `evaluate
/// --baseline greedy` does); each valid point is served by its nearest probe and each box fitted around the
/// points it serves (BoxFitter), as for every baseline.
ProbeSetSpec baselineSet(const Scene& scene, const EmbreeScene& embree, const ProbeRenderer& renderer,
                         const std::string& baseline, size_t count);

/// How the maps of a set are made.
struct MapSettings {
    /// How a probe without its EXR (every baseline's) is baked: as place bakes its probes
    /// (output/bake.hpp, bakeOne with bakeRenderOptions), so that every set's maps carry the same
    /// noise and the same denoiser.
    RenderOptions bake;
    const Denoiser* denoiser = nullptr; ///< null: not denoised
    std::vector<float> roughness;
    int prefilterSamples = 32; ///< lobe samples per texel of the box-fixed maps
    int threads = 0;
};

/// Reads (or renders) every map of the set and prefilters it per roughness. rendered counts the
/// probes that had no EXR and were rendered.
EngineLookup buildLookup(const ProbeSetSpec& set, const ProbeRenderer& renderer, const EmbreeScene& embree,
                         const MapSettings& settings, size_t* rendered = nullptr);

} // namespace pp
