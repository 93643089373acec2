// Bounded resources (issue 11): before anything is rendered, the memory a placement will hold
// and the disk its feature cache will take are estimated from the grid and the settings, and a
// run that would not fit is refused with the estimate (exit 2) instead of being killed by the
// OOM killer after minutes. docs/decisions.md gives the per-point figures and how they were
// measured.
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

#include "features/features.hpp"
#include "grid/validity.hpp"

namespace pp {

struct ResourceEstimate {
    size_t memoryBytes = 0; ///< peak resident memory, estimated
    size_t cacheBytes = 0;  ///< the feature cache's files (0 with no cache)
    std::string breakdown;  ///< what the memory figure is made of, for the message
};

/// The sizes that drive the estimate.
struct ResourceInputs {
    size_t gridPoints = 0, validPoints = 0, triangles = 0;
    /// Points with a probe of their own (features and evaluation maps): at most validPoints, all
    /// of them when not given. The adaptive grid renders a share it learns only as it refines, so
    /// it is checked with 0 up front and then with each round's total before that round renders
    /// (pipeline.cpp).
    size_t renderedPoints = SIZE_MAX;
    int width = 128, height = 64; ///< probe resolution
    size_t batch = 0;             ///< probes rendered at once (0: the pipeline's 64 MiB default)
    FeatureSettings features;
    bool cache = false;
};

ResourceEstimate estimateResources(const ResourceInputs& in);

/// The inputs a scene and the settings give: its triangles, probe size, batch and features (the
/// point counts are the caller's).
ResourceInputs sceneResources(const Scene& scene, const EmbreeScene& embree, size_t batch,
                              const FeatureSettings& features);

/// What this machine can give: MemAvailable of /proc/meminfo, else the physical memory.
size_t machineMemoryBytes();

/// "8G", "512M", "1.5GiB", "300000000": bytes. Throws InputError naming option.
size_t parseMemorySize(const std::string& text, const std::string& option);

/// "1.23 GiB".
std::string formatBytes(size_t bytes);

/// Throws InputError with the estimate when it exceeds maxMemory (0: machineMemoryBytes()).
/// where names the grid for the message.
void checkMemory(const ResourceEstimate& e, size_t maxMemory, const std::string& where);

/// The limit checkMemory holds an estimate to: maxMemory, else machineMemoryBytes() (0: unknown).
size_t memoryLimit(size_t maxMemory);

/// The check before the validity rays, on the lattice alone (in.gridPoints its points;
/// in.validPoints is not used). Every lattice point counted valid and rendered bounds the run:
/// when that fits, nothing more is done. Else `sample` (the per-point rules at 4,096 lattice points) decides,
/// each share taken at the lower end of its Wilson interval (z = 4): a lattice mostly outside
/// the level (at least half its points see no geometry: a grid box 100 km tall) is refused as
/// such, and otherwise the run is refused only when its valid share would not fit, so that a
/// large lattice that is mostly solid goes on to the exact check after validity. Without
/// `sample` (reachability from player starts, which no sample sees, may leave far fewer points)
/// only the lattice's own bytes are checked. in.renderedPoints applies to the valid share (the
/// adaptive grid: 0, its rounds are checked as they come).
void checkLattice(ResourceInputs in, size_t maxMemory, const std::string& where,
                  const std::function<ValiditySample(size_t)>& sample);

/// checkLattice on the grid that `options` lays out in scene, before buildGrid's validity rays
/// run: place, evaluate and render-cache call it, so that none of them spends minutes on a grid
/// box 100 km tall. `in` gives all but the lattice's size (set here); the message names
/// "<scene>: grid". The validity sample is left out for a scene with player starts (above).
void checkGridBox(const Scene& scene, const EmbreeScene& embree, const GridOptions& options,
                  ResourceInputs in, size_t maxMemory);

/// Whether the cache's estimated files fit the free space of cacheDir (or of its nearest
/// existing ancestor); when not, *why says so. The cache is a convenience: a cache that does
/// not fit is not written, and the run goes on.
bool cacheFits(const ResourceEstimate& e, const std::string& cacheDir, std::string* why);

} // namespace pp
