// Stages 2–3: the features and evaluation maps of probes, batch by batch while their pixels are
// fresh, and the feature cache that keeps them for the grid points between runs.
#pragma once
#include <functional>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/progress.hpp"
#include "core/stage_timer.hpp"
#include "device/device.hpp"
#include "evaluate/error.hpp"
#include "features/feature_cache.hpp"
#include "features/features.hpp"
#include "render/path_tracer.hpp"
#include "render/probe_batches.hpp"

namespace pp {

/// Features and maps of n probes, probe k in slot k of both.
struct ProbeData {
    FeatureSet features;
    EvalMaps maps;
    ProbeData(const FeatureSettings& settings, size_t n = 0) {
        features.settings = settings;
        resize(n);
    }
    void resize(size_t n) {
        features.resize(n);
        maps.resize(n);
    }
};

/// A BatchUse that turns each batch of W×H probes into features and maps of data; the time up to
/// it goes to fillStage, then to "features" and "evaluation maps".
BatchUse featuresAndMaps(Device& device, int width, int height, ProbeData& data, StageTimer& timer,
                         const std::string& fillStage, Progress* progress);

/// Renders probes in batches and keeps only their evaluation maps (with maps.keepFine, their maps
/// at the rendered resolution too: set fineWidth and fineHeight to the render's size first).
void renderMaps(const ProbeRenderer& renderer, const RenderOptions& ro,
                const std::vector<glm::vec3>& positions, const std::vector<uint64_t>& ids, size_t batch,
                EvalMaps& maps, Progress* progress);

/// The feature set of a's probes followed by b's, for comparisons across the two.
FeatureSet concatenated(const FeatureSet& a, const FeatureSet& b);

/// One job on a thread of its own, joined by wait() or, if an exception leaves the caller first,
/// by the destructor (a joinable std::thread would end the program).
struct BackgroundTask {
    std::thread thread;
    std::string error;
    void start(std::function<void()> job) { thread = std::thread(std::move(job)); }
    /// Joins; false when nothing was running.
    bool wait() {
        if (!thread.joinable()) return false;
        thread.join();
        return true;
    }
    ~BackgroundTask() { wait(); }
};

/// Writes the grid and the valid points' features and maps to the cache on writer's thread, in
/// shards of 4,096 points (the unit a distributed render would hand out). The stages go on
/// meanwhile: they only read grid, validGrid and data. A failure is kept in writer.error.
void writeCacheInBackground(BackgroundTask& writer, const FeatureCache& cache, const Grid& grid,
                            const std::vector<uint32_t>& validGrid, const ProbeData& data);

} // namespace pp
