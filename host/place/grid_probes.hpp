// Stages 2–3: which valid points get a probe of their own (the adaptive grid, grid/adaptive.hpp,
// or every valid point), their probes from the engine's folder, the feature cache or the renderer,
// and each probe's features and evaluation maps (place/probe_data.hpp).
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

#include "core/stage_timer.hpp"
#include "device/device.hpp"
#include "grid/adaptive.hpp"
#include "place/pipeline.hpp"
#include "place/probe_data.hpp"
#include "render/path_tracer.hpp"

namespace pp {

class EmbreeScene;

/// Probe j of src into slot k of dst (the cache and the shuffle hook reorder probes).
void copyProbe(ProbeData& dst, size_t k, const ProbeData& src, size_t j);

/// The test hook's seeded reordering of the points with a probe (and of their probes).
void shuffleProbes(std::vector<uint32_t>& grid, ProbeData& data, uint64_t seed);

/// The engine's probes (--probes-dir: every valid point), else the renderer's and the feature
/// cache's (r.fromCache: data holds the cache's probes on entry). Leaves r.validGrid the points
/// with a probe, data their probes, and counts and skipped what was done; checkMemoryFor is called
/// with each round's probe count before it is rendered. Returns the adaptive grid.
AdaptiveGrid gridProbes(const PlaceOptions& o, const DevicePtr& device, const ProbeRenderer& renderer,
                        const RenderOptions& ro, bool useHue, const EmbreeScene& embree, PlacementResult& r,
                        ProbeData& data, StageTimer& timer, size_t& pixelBytes,
                        const std::function<void(size_t probes)>& checkMemoryFor);

} // namespace pp
