// Sharded rendering into the feature cache (`probeplace render-cache`): shard I
// of N renders valid points [I*n/N, (I+1)*n/N) of the grid into a shared cache
// folder and exits, so that a farm's scheduler (Slurm job arrays, Kubernetes
// Indexed Jobs, Open MPI's mpirun) can render a level that one machine cannot,
// and `probeplace place --cache DIR` then renders nothing. A shard writes its
// range as a few files, each atomically: a killed shard leaves whole files and
// temporaries, and its re-run renders only what is missing.
#pragma once
#include <cstddef>
#include <functional>
#include <optional>
#include <string>

#include "features/features.hpp"
#include "grid/validity.hpp"
#include "scene/scene.hpp"

namespace pp {

/// Which shard this process renders, and where that was read.
struct ShardSpec {
    size_t index = 0, count = 1;
    std::string
        source; ///< "--shard", "SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX" or "OMPI_COMM_WORLD_RANK"
};

/// From --shard I/N when given, else from the scheduler's environment: SLURM_ARRAY_TASK_ID
/// (less SLURM_ARRAY_TASK_MIN) of SLURM_ARRAY_TASK_COUNT, JOB_COMPLETION_INDEX of shardCount
/// (Kubernetes Indexed Jobs), OMPI_COMM_WORLD_RANK of OMPI_COMM_WORLD_SIZE. Throws InputError
/// naming the option or variable and what was expected.
ShardSpec shardFromEnvironment(const std::string& shardOption, std::optional<size_t> shardCount);

/// What the shard renders: the scene with the render overrides applied, and the grid, feature
/// and cache settings that make the cache key (the same as place's for the same options).
struct ShardJob {
    std::string device;             ///< selector, as --device
    std::optional<float> spacing;   ///< --spacing
    float densityScale = 1.0f;      ///< --density-scale
    FeatureSettings features;       ///< --fft-order and the fixed histogram settings
    size_t batch = 0;               ///< probes at once; 0 as place's --batch 0
    std::string cacheDir, sceneKey; ///< the shared folder and sceneRenderKey() of the scene file
    bool progress = false;
    /// Called before the shard builds the grid (not when grid.bin is there), before its validity
    /// rays run: the CLI's check of the lattice (place/resources.hpp, checkGridBox). May throw.
    std::function<void(const EmbreeScene&, const GridOptions&)> beforeGrid;
};

struct ShardResult {
    std::string folder;        ///< DIR/KEY
    size_t validPoints = 0;    ///< of the whole grid
    size_t begin = 0, end = 0; ///< this shard's valid points
    size_t rendered = 0;       ///< points rendered by this run (0: the shard was complete)
    size_t files = 0;          ///< shard files written by this run
    size_t temporariesRemoved = 0;
    bool gridFromCache = false; ///< grid.bin was there (no validity pass)
    double seconds = 0;
};

/// Renders one shard into the cache. Idempotent: the parts of the range that sound files already
/// cover are not rendered again. Throws InputError when the folder was started with another
/// shard count (plan.bin), DeviceError for the device.
ShardResult renderCacheShard(const Scene& scene, const ShardJob& job, const ShardSpec& shard);

} // namespace pp
