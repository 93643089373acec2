// What a placement produces, as types: the probes (where each came from and how it was
// chosen, as enums), the counts of every stage (one struct), the times, what was skipped,
// and the fields the report draws. Strings appear only where they are written out
// (output/probes_json.cpp), through the names below.
#pragma once
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "cluster/clusters.hpp"
#include "core/image.hpp"
#include "core/stage_timer.hpp"
#include "evaluate/evaluate.hpp"
#include "grid/grid.hpp"
#include "grid/rooms.hpp"
#include "trace/advect.hpp"

namespace pp {

/// Where a final probe came from.
enum class ProbeSource { Auto, Existing, Refine };
/// How a probe's position was chosen. Medoid and Mean are also the choices of
/// PlaceOptions::representative; the others are set by the later stages.
enum class Representative { Medoid, Mean, Lloyd, Existing, Refine, Artist, Room };

/// The probes.json names ("auto", "medoid", ...).
const char* toString(ProbeSource s);
const char* toString(Representative r);
/// The inverse of toString; nullopt for a name it does not know.
std::optional<ProbeSource> probeSourceFrom(std::string_view name);
std::optional<Representative> representativeFrom(std::string_view name);

/// The counts of every stage. fields() names each one as probes.json writes it, so the writer
/// and every reader (bench, tests) go through the same names; the optional ones appear only
/// when their stage ran.
struct StageCounts {
    size_t gridPoints = 0, valid = 0, rendered = 0;
    std::array<size_t, 4> particles{}; ///< per Termination
    size_t candidates = 0, initialClusters = 0, splitClusters = 0, mergedClusters = 0;
    size_t droppedForExisting = 0, mergedForBudget = 0, existingProbes = 0;
    size_t lloydRounds = 0, refineProbes = 0, finalProbes = 0;
    std::optional<size_t> decimated;                     ///< probes removed for the error (issue 10)
    std::optional<size_t> edits, editsIgnored;           ///< with an edits file
    std::optional<size_t> bakedFromCache, bakedRendered; ///< with a bake
    size_t probePoints =
        0; ///< valid points with a probe of their own (all of them without the adaptive grid)
    /// The adaptive grid (docs/adaptive.md): its coarse level, the valid points interpolated, the
    /// particle rounds, and the cells refined per reason.
    std::optional<size_t> adaptiveLevels, interpolated, adaptiveParticleRounds;
    std::optional<size_t> refinedParticle, refinedGeometry, refinedTurn, refinedMismatch;

    /// f(name, field) for every count, field a size_t& or std::optional<size_t>& (const with a
    /// const self).
    template <class Self, class F> static void fields(Self& s, F&& f) {
        f("grid_points", s.gridPoints);
        f("valid", s.valid);
        f("rendered", s.rendered);
        f("particles_stagnated", s.particles[size_t(Termination::Stagnated)]);
        f("particles_trapped", s.particles[size_t(Termination::Trapped)]);
        f("particles_blocked", s.particles[size_t(Termination::Blocked)]);
        f("particles_unterminated", s.particles[size_t(Termination::Unterminated)]);
        f("candidates", s.candidates);
        f("initial_clusters", s.initialClusters);
        f("split_clusters", s.splitClusters);
        f("merged_clusters", s.mergedClusters);
        f("dropped_for_existing", s.droppedForExisting);
        f("merged_for_budget", s.mergedForBudget);
        f("existing_probes", s.existingProbes);
        f("decimated", s.decimated);
        f("lloyd_rounds", s.lloydRounds);
        f("refine_probes", s.refineProbes);
        f("final_probes", s.finalProbes);
        f("edits", s.edits);
        f("edits_ignored", s.editsIgnored);
        f("baked_from_cache", s.bakedFromCache);
        f("baked_rendered", s.bakedRendered);
        f("probe_points", s.probePoints);
        f("adaptive_levels", s.adaptiveLevels);
        f("interpolated", s.interpolated);
        f("adaptive_particle_rounds", s.adaptiveParticleRounds);
        f("refined_particle", s.refinedParticle);
        f("refined_geometry", s.refinedGeometry);
        f("refined_turn", s.refinedTurn);
        f("refined_mismatch", s.refinedMismatch);
    }
};

/// probes.json's "counts": every count under its name, the optional ones only when set.
nlohmann::json toJson(const StageCounts& counts);
/// The inverse, for readers of probes.json (bench); a missing count reads as absent or 0, a
/// count that is not a non-negative integer throws InputError naming file and counts.NAME.
StageCounts stageCountsFrom(const nlohmann::json& counts, const std::string& file);

struct PlacedProbe {
    glm::vec3 position{0.0f};
    ProbeSource source = ProbeSource::Auto;
    Representative representative = Representative::Medoid;
    int cluster = -1;              ///< index into clusters, -1 for existing probes
    int32_t point = -1;            ///< valid index when the probe sits on a grid point
    std::vector<uint32_t> members; ///< grid indices of the cluster's candidates
    size_t basinSize = 0;          ///< valid points the probe serves (after Lloyd)
    glm::vec3 influenceMin{0.0f}, influenceMax{0.0f};
    ProjectionBox projection; ///< fitted to the walls around the points it serves (DESIGN.md §11)
    int32_t room = -1;        ///< the room it stands in (grid/rooms.hpp), -1 outside every room
    float clearance = 0;      ///< metres to the nearest surface (capped at 4 m)
};

struct Skipped {
    std::string what, why;
};

/// A final probe baked at the bake resolution: rendered this run, or found in the feature
/// cache's bake folder (a probe at the same position, scene and settings is the same file).
struct BakedProbe {
    PlanarImage image;  ///< rendered this run; empty when `cached` holds it
    std::string cached; ///< the cache's EXR for this probe ("" with no cache)
};

struct PlacementResult {
    std::string sceneName;
    Grid grid;
    std::vector<uint32_t> validGrid; ///< grid index of each valid point
    StageCounts counts;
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
    Rooms rooms;                   ///< the level's rooms on the grid (grid/rooms.hpp)
    RoomLattice roomLattice;       ///< the sites the rooms' selections try (place/room_probes.hpp)
    float probeClearance = 0;      ///< the clearance automatic probes kept (metres)
    double errorBeforeLloyd = -1;  ///< mean error before Lloyd (-1 when it did not run)
    double errorBeforeRefine = -1; ///< mean error before refinement (-1 when it did not run)
    int lloydRounds = 0;
    int lumDistanceProbe = -1;      ///< the probe of the luminance-distance picture (largest basin)
    std::vector<float> lumDistance; ///< per valid point: d_L to that probe, stops
    using Baked = BakedProbe;
    std::vector<BakedProbe> baked; ///< per probe (empty: no bake)
    size_t peakRssBytes = 0, peakPixelBytes = 0;
    /// The estimate checked before rendering (place/resources.hpp); under the adaptive grid the
    /// largest of those checked before each round of rendering.
    size_t estimatedMemoryBytes = 0;
    bool fromCache = false; ///< the probes' features and maps came from the feature cache
    std::string cacheFolder;
    double seconds(const std::string& stage) const;
};

} // namespace pp
