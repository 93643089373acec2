// The whole method, stage by stage: grid and validity, probes rendered in bounded
// batches, features, tracing, candidates and clusters, representatives, cluster
// control, Lloyd, refinement, the artist's edits and evaluation. It returns
// everything the outputs need (place/result.hpp); the bake of the final probes
// is an output stage that runs on the result (output/bake.hpp).
#pragma once
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "cluster/clusters.hpp"
#include "evaluate/decimate.hpp"
#include "evaluate/refine.hpp"
#include "features/features.hpp"
#include "grid/adaptive.hpp"
#include "match/distances.hpp"
#include "place/edits.hpp"
#include "place/result.hpp"
#include "place/room_probes.hpp"
#include "render/render_memo.hpp"
#include "scene/scene.hpp"
#include "trace/advect.hpp"

namespace pp {

struct PlaceOptions {
    std::string device;           ///< selector; "" = PROBEPLACE_DEVICE or the default
    std::optional<float> spacing; ///< overrides the scene's grid spacing
    float densityScale = 1.0f;
    std::optional<glm::ivec2> resolution;
    std::optional<int> spp, bounces;
    std::optional<uint64_t> seed;
    std::optional<float> aggressiveness;
    std::optional<int> maxProbes;
    std::optional<float> maxAboveFloor; ///< overrides the scene's grid.max_above_floor (metres)
    Representative representative = Representative::Medoid; ///< Medoid or Mean
    bool lloyd = true;
    int lloydRounds = 10;
    bool refine = true; ///< add probes where the error stays high (issue 6)
    /// Metres: automatic probes (representatives, Lloyd, refinement, an edit's region medoid) stand
    /// only where no surface is nearer, where their points have any such (DESIGN.md §6); 0: anywhere.
    float probeClearance = 0.5f;
    bool adaptive = true; ///< coarse to fine (grid/adaptive.hpp); false: every valid point rendered
    AdaptiveSettings adaptiveSettings;
    RefineSettings refineSettings;
    LookupModel lookup = LookupModel::Box; ///< the error's lookup model (DESIGN.md §8)
    bool decimate = true;                  ///< remove probes the error does not need (issue 10)
    DecimateSettings decimateSettings;
    RoomSettings roomSettings; ///< each room's probes (place/room_probes.hpp), --room-gain
    FeatureSettings features;
    MatchSettings match;
    AdvectSettings advect;
    ClusterSettings cluster;
    size_t batchProbes = 0; ///< probes rendered at once (bounds the pixel memory); 0: 64 MiB, at most 1,024
    size_t maxMemory = 0;   ///< bytes a run may hold (place/resources.hpp); 0: what the machine has
    bool progress = false;
    std::optional<Edits> edits; ///< an artist's edits (docs/edits.md)
    std::string probesDir;      ///< probes rendered by an engine (place/engine_probes.hpp); "" = render
    std::string cacheDir;       ///< feature cache folder; "" = none (host/features/feature_cache.hpp)
    std::string sceneKey;       ///< hash of what in the scene affects rendering (the CLI's textHash)
    bool shuffle = false;       ///< test hook: feed candidates to clustering in a seeded random order
    /// Test hook: probes rendered by earlier runs on this scene, used again (render/render_memo.hpp).
    std::shared_ptr<RenderMemo> renderMemo;
    uint64_t shuffleSeed = 0;
};

/// Runs the method on a scene. Throws InputError/DeviceError as the CLI maps them.
PlacementResult place(const Scene& scene, const PlaceOptions& options);

} // namespace pp
