// See probe_data.hpp.
#include "place/probe_data.hpp"

#include <algorithm>

#include "core/parallel.hpp"

namespace pp {

BatchUse featuresAndMaps(Device& device, int width, int height, ProbeData& data, StageTimer& timer,
                         const std::string& fillStage, Progress* progress) {
    return [&device, width, height, &data, &timer, fillStage, progress](size_t start, size_t m,
                                                                        const float* pixels) {
        const size_t stride = size_t(3) * width * height;
        timer.lap(fillStage);
        computeFeatures(device, pixels, m, width, height, data.features, start);
        timer.lap("features");
        parallelFor(m, 0, [&](size_t b, size_t e) {
            data.maps.add(pixels + b * stride, e - b, width, height, start + b);
        });
        timer.lap("evaluation maps");
        if (progress) progress->advance(m);
    };
}

void renderMaps(const ProbeRenderer& renderer, const RenderOptions& ro,
                const std::vector<glm::vec3>& positions, const std::vector<uint64_t>& ids, size_t batch,
                EvalMaps& maps, Progress* progress) {
    maps.resize(positions.size());
    renderInBatches(renderer, ro, positions, ids, batch, [&](size_t start, size_t m, const float* pixels) {
        const size_t stride = size_t(3) * ro.width * ro.height;
        parallelFor(m, 0, [&](size_t b, size_t e) {
            maps.add(pixels + b * stride, e - b, ro.width, ro.height, start + b);
        });
        if (progress) progress->advance(m);
    });
}

FeatureSet concatenated(const FeatureSet& a, const FeatureSet& b) {
    const FeatureSettings& s = a.settings;
    const size_t n = a.count;
    FeatureSet all = a;
    all.resize(n + b.count);
    std::copy(b.light.begin(), b.light.end(), all.light.begin() + 4 * n);
    std::copy(b.lum.begin(), b.lum.end(), all.lum.begin() + n * s.lumBins);
    std::copy(b.hue.begin(), b.hue.end(), all.hue.begin() + n * s.hueBins);
    std::copy(b.fft.begin(), b.fft.end(), all.fft.begin() + n * s.fftCount());
    return all;
}

void writeCacheInBackground(BackgroundTask& writer, const FeatureCache& cache, const Grid& grid,
                            const std::vector<uint32_t>& validGrid, const ProbeData& data) {
    // The kernel's page cache takes 126 MB of the station in 0.5 s and 885 MB at 72,000 points in
    // 3.7 s, which the later stages need not wait for. A cache that cannot be written only warns.
    writer.start([&cache, &grid, &validGrid, &data, &error = writer.error] {
        try {
            cache.writeAll(grid, validGrid, data.features, data.maps);
        } catch (const std::exception& e) {
            error = e.what();
        }
    });
}

} // namespace pp
