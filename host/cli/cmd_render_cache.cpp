// `probeplace render-cache SCENE.json --shard I/N --cache DIR`: one shard of the rendering into a
// shared feature cache (docs/scale-out.md). Parse, call renderCacheShard(), print.
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>

#include <unistd.h>

#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "core/data_dir.hpp"
#include "core/embedded.hpp"
#include "features/cache_key.hpp"
#include "features/render_cache.hpp"
#include "place/resources.hpp"
#include "scene/scene_loader.hpp"

namespace pp::cli {
namespace {

struct RenderCacheCommand {
    std::string scene, shard;
    std::optional<size_t> shardCount;
    DeviceGroup device;
    RenderGroup render;
    GridGroup grid;
    MatchGroup match; ///< for the feature settings, which are part of what is cached
    CacheGroup cache;
};

void run(const RenderCacheCommand& c) {
    c.render.validate();
    c.grid.validate();
    c.match.validate();
    if (c.cache.folder().empty())
        throw InputError("render-cache --no-cache: expected a cache folder to fill");
    const ShardSpec spec = shardFromEnvironment(c.shard, c.shardCount);
    Scene scene;
    std::string text, label;
    if (c.scene.empty()) {
        label = "station.json (embedded)";
        text = embeddedScenes().at("station.json");
        scene = loadEmbeddedScene("station");
    } else {
        scene = loadScene(c.scene);
        std::ifstream f(c.scene, std::ios::binary);
        std::stringstream ss;
        ss << f.rdbuf();
        text = ss.str();
        label = c.scene;
    }
    c.render.apply(scene.render);
    const GridOptions go = c.grid.options(false);
    ShardJob job{c.device.selector(),
                 go.spacing,
                 go.densityScale,
                 c.match.features,
                 c.render.batchProbes(),
                 c.cache.folder(),
                 sceneRenderKey(text, c.scene.empty() ? shippedScenesDir()
                                                      : std::filesystem::path(c.scene).parent_path()),
                 true, // progress: a bar on a terminal, else a line every 10 s (core/progress.hpp)
                 {}};  // beforeGrid: below
    // A shard holds one file's points at a time, so the check counts the grid and the valid
    // points' overhead, not every point's features (renderedPoints 0): what it refuses is a grid
    // box mostly outside the level, or a lattice too large to hold at all.
    job.beforeGrid = [&](const EmbreeScene& embree, const GridOptions& options) {
        ResourceInputs in = sceneResources(scene, embree, job.batch, job.features);
        in.renderedPoints = 0;
        checkGridBox(scene, embree, options, in, 0);
    };
    const ShardResult r = renderCacheShard(scene, job, spec);
    std::printf(
        "probeplace render-cache %s: shard %zu/%zu (from %s): valid points %zu..%zu of %zu, %zu rendered "
        "in %zu file(s)%s, %.2f s\n  cache: %s\n",
        label.c_str(), spec.index, spec.count, spec.source.c_str(), r.begin, r.end, r.validPoints, r.rendered,
        r.files, r.rendered ? "" : " (already complete)", r.seconds, r.folder.c_str());
}

} // namespace

void addRenderCacheCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "render-cache",
        "Render one shard of a scene's grid points into a shared feature cache (docs/scale-out.md)");
    auto c = std::make_shared<RenderCacheCommand>();
    cmd->add_option("SCENE", c->scene, "scene file; default the embedded scenes/station.json");
    cmd->add_option("--shard", c->shard,
                    "I/N: render shard I of N (else from SLURM_ARRAY_TASK_ID, JOB_COMPLETION_INDEX or "
                    "OMPI_COMM_WORLD_RANK)");
    cmd->add_option("--shard-count", c->shardCount, "N, with Kubernetes' JOB_COMPLETION_INDEX");
    c->device.add(*cmd);
    c->render.add(*cmd);
    c->grid.add(*cmd);
    c->match.add(*cmd);
    c->cache.add(*cmd);
    cmd->callback([c] { run(*c); });
}

} // namespace pp::cli
