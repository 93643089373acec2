// Bounded resources (issue 11): before anything is rendered, the memory a placement will hold
// and the disk its feature cache will take are estimated from the grid and the settings, and a
// run that would not fit is refused with the estimate (exit 2) instead of being killed by the
// OOM killer after minutes. docs/decisions.md gives the per-point figures and how they were
// measured.
#pragma once
#include <cstddef>
#include <string>

#include "features/features.hpp"

namespace pp {

struct ResourceEstimate {
    size_t memoryBytes = 0; ///< peak resident memory, estimated
    size_t cacheBytes = 0;  ///< the feature cache's files (0 with no cache)
    std::string breakdown;  ///< what the memory figure is made of, for the message
};

/// The sizes that drive the estimate.
struct ResourceInputs {
    size_t gridPoints = 0, validPoints = 0, triangles = 0;
    int width = 128, height = 64; ///< probe resolution
    size_t batch = 0;             ///< probes rendered at once (0: the pipeline's 64 MiB default)
    FeatureSettings features;
    bool cache = false;
};

ResourceEstimate estimateResources(const ResourceInputs& in);

/// What this machine can give: MemAvailable of /proc/meminfo, else the physical memory.
size_t machineMemoryBytes();

/// "8G", "512M", "1.5GiB", "300000000": bytes. Throws InputError naming option.
size_t parseMemorySize(const std::string& text, const std::string& option);

/// "1.23 GiB".
std::string formatBytes(size_t bytes);

/// Throws InputError with the estimate when it exceeds maxMemory (0: machineMemoryBytes()).
/// where names the grid for the message.
void checkMemory(const ResourceEstimate& e, size_t maxMemory, const std::string& where);

/// Whether the cache's estimated files fit the free space of cacheDir (or of its nearest
/// existing ancestor); when not, *why says so. The cache is a convenience: a cache that does
/// not fit is not written, and the run goes on.
bool cacheFits(const ResourceEstimate& e, const std::string& cacheDir, std::string* why);

} // namespace pp
