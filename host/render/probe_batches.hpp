// Probes in bounded batches: the pixels of one batch are all that is ever held, and each
// batch is handed to a consumer (features and evaluation maps in the pipeline, maps alone in
// `evaluate`) while it is fresh. The pixels come from the renderer or from any fill function
// (an engine's folder of EXRs).
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include <glm/glm.hpp>

#include "render/path_tracer.hpp"

namespace pp {

/// fill(start, m, pixels): writes probes [start, start+m), planar W×H RGB each, probe k at
/// pixels + k*3*W*H.
using BatchFill = std::function<void(size_t start, size_t m, float* pixels)>;
/// use(start, m, pixels): consumes the batch that fill wrote.
using BatchUse = std::function<void(size_t start, size_t m, const float* pixels)>;

/// Probes at once for W×H probes: requested, or when it is 0 as many as 64 MiB of pixels hold,
/// at most 1,024 (every batch pays a features launch and its transfers, about 1 ms: 256 probes
/// of 32×16 a batch spent more on that than on the kernel).
size_t probesPerBatch(size_t requested, int width, int height);

/// Runs fill then use over [0, n) in batches of probesPerBatch(batch, W, H); returns the bytes of
/// the one pixel buffer.
size_t inBatches(size_t n, int width, int height, size_t batch, const BatchFill& fill, const BatchUse& use);

/// Renders a probe at each position (ids: their seeds' probe ids) in batches, each given to use.
size_t renderInBatches(const ProbeRenderer& renderer, const RenderOptions& options,
                       const std::vector<glm::vec3>& positions, const std::vector<uint64_t>& ids,
                       size_t batch, const BatchUse& use);

} // namespace pp
