// The batch loop shared by the pipeline and `evaluate`; see probe_batches.hpp.
#include "render/probe_batches.hpp"

#include <algorithm>
#include <span>

#include "core/page_aligned.hpp"

namespace pp {

size_t probesPerBatch(size_t requested, int width, int height) {
    const size_t bytes = size_t(3) * width * height * sizeof(float);
    return requested ? requested : std::clamp<size_t>((size_t(64) << 20) / bytes, 1, 1024);
}

size_t inBatches(size_t n, int width, int height, size_t batch, const BatchFill& fill, const BatchUse& use) {
    const size_t stride = size_t(3) * width * height;
    batch = probesPerBatch(batch, width, height);
    PixelBuffer pixels(std::min(batch, n) * stride); // read in place by a CPU device (page_aligned.hpp)
    for (size_t start = 0; start < n; start += batch) {
        const size_t m = std::min(batch, n - start);
        fill(start, m, pixels.data());
        use(start, m, pixels.data());
    }
    return pixels.size() * sizeof(float);
}

size_t renderInBatches(const ProbeRenderer& renderer, const RenderOptions& options,
                       const std::vector<glm::vec3>& positions, const std::vector<uint64_t>& ids,
                       size_t batch, const BatchUse& use) {
    return inBatches(
        positions.size(), options.width, options.height, batch,
        [&](size_t start, size_t m, float* out) {
            renderer.render(std::span(positions).subspan(start, m), std::span(ids).subspan(start, m), options,
                            out);
        },
        use);
}

} // namespace pp
