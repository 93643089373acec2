// render-cache: one shard of the valid points into the shared feature cache.
#include "features/render_cache.hpp"

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <span>

#include "core/errors.hpp"
#include "core/page_aligned.hpp"
#include "core/parallel.hpp"
#include "core/progress.hpp"
#include "device/device.hpp"
#include "evaluate/error.hpp"
#include "features/cache_key.hpp"
#include "features/feature_cache.hpp"
#include "grid/validity.hpp"
#include "render/embree_scene.hpp"
#include "render/path_tracer.hpp"

namespace pp {
namespace {

// A whole non-negative decimal number, or nullopt.
std::optional<size_t> parseCount(const std::string& s) {
    if (s.empty() || s.size() > 9 || s.find_first_not_of("0123456789") != std::string::npos)
        return std::nullopt;
    return size_t(std::stoul(s));
}

std::optional<size_t> envCount(const char* name, bool& present) {
    const char* v = std::getenv(name);
    present = v != nullptr;
    return v ? parseCount(v) : std::nullopt;
}

ShardSpec checked(size_t index, size_t count, std::string source, const std::string& what) {
    if (count < 1 || index >= count)
        throw InputError(what + ": expected a shard index below the shard count (got " +
                         std::to_string(index) + " of " + std::to_string(count) + ")");
    return {index, count, std::move(source)};
}

// Each shard writes its range as a few files, so a killed shard loses at most one of them; at
// most 4,096 points a file, as place writes them.
size_t filePoints(size_t points) {
    return std::clamp<size_t>((points + 7) / 8, 1, 4096);
}

} // namespace

ShardSpec shardFromEnvironment(const std::string& option, std::optional<size_t> shardCount) {
    if (!option.empty()) {
        const size_t slash = option.find('/');
        const auto i = parseCount(option.substr(0, slash)),
                   n = slash == std::string::npos ? std::nullopt : parseCount(option.substr(slash + 1));
        if (!i || !n) throw InputError("--shard '" + option + "': expected I/N with 0 <= I < N, e.g. 0/4");
        if (shardCount && *shardCount != *n)
            throw InputError("--shard-count " + std::to_string(*shardCount) + ": expected the N of --shard " +
                             option);
        return checked(*i, *n, "--shard", "--shard '" + option + "'");
    }
    bool has = false, hasCount = false;
    // Slurm job arrays: the task id counts from the array's first index (--array=0-7 or 1-8).
    if (auto id = envCount("SLURM_ARRAY_TASK_ID", has); has) {
        bool hasMin = false;
        const auto count = envCount("SLURM_ARRAY_TASK_COUNT", hasCount);
        const auto min = envCount("SLURM_ARRAY_TASK_MIN", hasMin);
        if (!id || !count || (hasMin && (!min || *min > *id)))
            throw InputError("SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT: expected whole numbers from a job "
                             "array (sbatch --array=0-N)");
        return checked(*id - (hasMin ? *min : 0), *count, "SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_ID");
    }
    // Kubernetes Indexed Jobs give the index; the count is the Job's completions.
    if (auto id = envCount("JOB_COMPLETION_INDEX", has); has) {
        if (!id) throw InputError("JOB_COMPLETION_INDEX: expected a whole number");
        if (!shardCount)
            throw InputError("JOB_COMPLETION_INDEX is set: expected --shard-count N (the Job's completions)");
        return checked(*id, *shardCount, "JOB_COMPLETION_INDEX", "JOB_COMPLETION_INDEX");
    }
    if (auto rank = envCount("OMPI_COMM_WORLD_RANK", has); has) {
        const auto size = envCount("OMPI_COMM_WORLD_SIZE", hasCount);
        if (!rank || !size)
            throw InputError("OMPI_COMM_WORLD_RANK/OMPI_COMM_WORLD_SIZE: expected whole numbers from mpirun");
        return checked(*rank, *size, "OMPI_COMM_WORLD_RANK", "OMPI_COMM_WORLD_RANK");
    }
    throw InputError("render-cache: expected --shard I/N, or a scheduler's environment (SLURM_ARRAY_TASK_ID, "
                     "JOB_COMPLETION_INDEX with --shard-count, OMPI_COMM_WORLD_RANK)");
}

ShardResult renderCacheShard(const Scene& scene, const ShardJob& job, const ShardSpec& shard) {
    const auto started = std::chrono::steady_clock::now();
    ShardResult out;
    const FeatureCache cache(
        job.cacheDir, featureCacheKey(job.sceneKey, scene, job.spacing, job.densityScale, job.features));
    out.folder = cache.folder().string();
    out.temporariesRemoved = cache.cleanTemporaries();

    // The grid: from grid.bin when another shard wrote it (same key, same grid), else built.
    auto device = Device::open(job.device);
    EmbreeScene embree(scene);
    Grid grid;
    std::vector<uint32_t> validGrid;
    out.gridFromCache = cache.loadGrid(grid, validGrid);
    if (!out.gridFromCache) {
        GridOptions go;
        go.spacing = job.spacing;
        go.densityScale = job.densityScale;
        go.progress = job.progress;
        if (job.beforeGrid) job.beforeGrid(embree, go);
        grid = buildGrid(scene, embree, go);
        for (size_t k = 0; k < grid.size(); ++k)
            if (grid.valid(k)) validGrid.push_back(uint32_t(k));
        if (validGrid.empty())
            throw InputError(scene.name +
                             ": grid: no valid grid point; expected a grid box inside the level");
        cache.writeGrid(grid, validGrid);
    }
    const size_t n = validGrid.size();
    out.validPoints = n;

    // Every shard agrees on N: shards of two counts would cut the points in two ways.
    if (auto plan = cache.loadPlan()) {
        if (plan->shards != shard.count || plan->validPoints != n)
            throw InputError((cache.folder() / "plan.bin").string() + ": this cache is being rendered as " +
                             std::to_string(plan->shards) + " shards; expected --shard I/" +
                             std::to_string(plan->shards) + " (or another --cache folder)");
    } else {
        cache.writePlan({shard.count, n});
    }
    const ShardPlan plan{shard.count, n};
    out.begin = plan.begin(shard.index), out.end = plan.end(shard.index);

    // The shard's files, each rendered only when no sound file covers it yet.
    ProbeRenderer renderer(scene, embree);
    const RenderOptions ro = renderOptionsFrom(scene.render);
    const size_t stride = size_t(3) * ro.width * ro.height;
    const size_t batch =
        job.batch ? job.batch : std::clamp<size_t>((size_t(64) << 20) / (stride * sizeof(float)), 1, 1024);
    const size_t step = filePoints(out.end - out.begin);
    const char* killAfter = std::getenv("PROBEPLACE_TEST_KILL_AFTER_FILES"); // the kill-mid-shard test
    Progress progress("probes", out.end - out.begin, job.progress);
    for (size_t b = out.begin; b < out.end; b += step) {
        const size_t e = std::min(out.end, b + step), m = e - b;
        if (cache.covers(b, e, n, job.features)) {
            progress.advance(m);
            continue;
        }
        FeatureSet features;
        features.settings = job.features;
        features.resize(m);
        EvalMaps maps;
        maps.resize(m);
        std::vector<glm::vec3> positions(m);
        std::vector<uint64_t> ids(m);
        for (size_t v = 0; v < m; ++v) {
            positions[v] = grid.position(validGrid[b + v]);
            ids[v] = validGrid[b + v]; // the seed follows the grid point, as in place
        }
        PixelBuffer pixels(std::min(batch, m) * stride);
        for (size_t s = 0; s < m; s += batch) {
            const size_t k = std::min(batch, m - s);
            renderer.render(std::span(positions).subspan(s, k), std::span(ids).subspan(s, k), ro,
                            pixels.data());
            computeFeatures(*device, pixels.data(), k, ro.width, ro.height, features, s);
            parallelFor(k, 0, [&](size_t p, size_t q) {
                maps.add(pixels.data() + p * stride, q - p, ro.width, ro.height, s + p);
            });
            progress.advance(k);
        }
        cache.writeShard(b, e, features, maps, b);
        out.rendered += m;
        ++out.files;
        if (killAfter && std::to_string(out.files) == killAfter) std::raise(SIGKILL);
    }
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    return out;
}

} // namespace pp
