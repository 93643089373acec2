// The whole method of DESIGN.md §1, stage by stage: grid and validity, probes
// rendered in bounded batches, features, tracing, candidates and clusters,
// representatives with Lloyd refinement, cluster control, evaluation. It
// returns everything the outputs (probes.json, report.html, baked EXRs) need.
#pragma once
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "cluster/clusters.hpp"
#include "core/image.hpp"
#include "evaluate/evaluate.hpp"
#include "evaluate/refine.hpp"
#include "features/features.hpp"
#include "grid/grid.hpp"
#include "match/distances.hpp"
#include "place/edits.hpp"
#include "scene/scene.hpp"
#include "trace/advect.hpp"

namespace pp {

enum class Representative { Medoid, Mean };

struct PlaceOptions {
    std::string device;           ///< selector; "" = PROBEPLACE_DEVICE or the default
    std::optional<float> spacing; ///< overrides the scene's grid spacing
    float densityScale = 1.0f;
    std::optional<glm::ivec2> resolution;
    std::optional<int> spp, bounces;
    std::optional<uint64_t> seed;
    std::optional<float> aggressiveness;
    std::optional<int> maxProbes;
    Representative representative = Representative::Medoid;
    bool lloyd = true;
    int lloydRounds = 10;
    bool refine = true; ///< add probes where the error stays high (issue 6)
    RefineSettings refineSettings;
    FeatureSettings features;
    MatchSettings match;
    AdvectSettings advect;
    ClusterSettings cluster;
    size_t batchProbes = 0; ///< probes rendered at once (bounds the pixel memory); 0: 64 MiB, at most 1,024
    size_t maxMemory = 0;   ///< bytes a run may hold (place/resources.hpp); 0: what the machine has
    bool progress = false;
    glm::ivec2 bakeResolution{512, 256}; ///< final probes for the engine; {0,0}: no bake
    std::optional<Edits> edits;          ///< an artist's edits (docs/edits.md)
    std::string probesDir; ///< probes rendered by an engine (place/engine_probes.hpp); "" = render
    std::string cacheDir;  ///< feature cache folder; "" = none (host/features/feature_cache.hpp)
    std::string sceneKey;  ///< hash of what in the scene affects rendering (the CLI's textHash)
    bool shuffle = false;  ///< test hook: feed candidates to clustering in a seeded random order
    uint64_t shuffleSeed = 0;
};

struct PlacedProbe {
    glm::vec3 position{0.0f};
    std::string source = "auto";           ///< auto | existing | refine
    std::string representative = "medoid"; ///< medoid | mean | lloyd | existing | refine
    int cluster = -1;                      ///< index into clusters, -1 for existing probes
    int32_t point = -1;                    ///< valid index when the probe sits on a grid point
    std::vector<uint32_t> members;         ///< grid indices of the cluster's candidates
    size_t basinSize = 0;                  ///< valid points the probe serves (after Lloyd)
    glm::vec3 influenceMin{0.0f}, influenceMax{0.0f};
};

struct StageTime {
    std::string stage;
    double seconds = 0;
};

struct Skipped {
    std::string what, why;
};

struct PlacementResult {
    std::string sceneName;
    Grid grid;
    std::vector<uint32_t> validGrid; ///< grid index of each valid point
    std::map<std::string, size_t> counts;
    std::vector<StageTime> times;
    std::vector<Skipped> skipped;
    std::string device;
    std::map<std::string, std::string> parameters; ///< as used, for probes.json
    std::vector<PlacedProbe> probes;
    Candidates candidates;
    std::vector<int> candidateCluster; ///< final cluster of each candidate (-1: dropped)
    std::vector<float> field;          ///< per valid point: unit g (3 floats), 0 where isotropic
    std::vector<float> flux;           ///< per valid point: Σ Y ΔΩ
    AdvectResult advect;
    Evaluation evaluation;         ///< of the final probes
    double errorBeforeLloyd = -1;  ///< mean error before Lloyd (-1 when it did not run)
    double errorBeforeRefine = -1; ///< mean error before refinement (-1 when it did not run)
    int lloydRounds = 0;
    int lumDistanceProbe = -1;      ///< the probe of the luminance-distance picture (largest basin)
    std::vector<float> lumDistance; ///< per valid point: d_L to that probe, stops
    /// A final probe baked at the bake resolution: rendered this run, or found in the feature
    /// cache's bake folder (a probe at the same position, scene and settings is the same file).
    struct Baked {
        PlanarImage image;  ///< rendered this run; empty when `cached` holds it
        std::string cached; ///< the cache's EXR for this probe ("" with no cache)
    };
    std::vector<Baked> baked; ///< per probe (empty: no bake)
    size_t peakRssBytes = 0, peakPixelBytes = 0;
    size_t estimatedMemoryBytes = 0; ///< the estimate checked before rendering (place/resources.hpp)
    bool fromCache = false;          ///< the probes' features and maps came from the feature cache
    std::string cacheFolder;
    double seconds(const std::string& stage) const;
};

/// Runs the method on a scene. Throws InputError/DeviceError as the CLI maps them.
PlacementResult place(const Scene& scene, const PlaceOptions& options);

} // namespace pp
