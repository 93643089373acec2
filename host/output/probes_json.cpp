// probes.json and the writing of every output file.
#include <cstdio>

#include "core/atomic_file.hpp"
#include "core/image.hpp"
#include "core/parallel.hpp"
#include "output/bake.hpp"
#include "output/outputs.hpp"
#include "output/report.hpp"

namespace pp {
namespace {

nlohmann::json vec(glm::vec3 v) {
    return {v.x, v.y, v.z};
}

} // namespace

nlohmann::json probesJson(const PlacementResult& r, const std::string& sceneHash) {
    using nlohmann::json;
    json j;
    j["scene"] = {{"name", r.sceneName}, {"hash", sceneHash}};
    j["grid"] = {{"min", vec(r.grid.min)},
                 {"spacing", r.grid.spacing},
                 {"dims", {r.grid.dims.x, r.grid.dims.y, r.grid.dims.z}}};
    j["parameters"] = r.parameters;
    j["counts"] = toJson(r.counts);
    json secs = json::object();
    double total = 0;
    for (const auto& t : r.times)
        secs[t.stage] = t.seconds, total += t.seconds;
    secs["total"] = total;
    secs["tracing_and_clustering"] = r.seconds("tracing") + r.seconds("clustering");
    j["seconds"] = secs;
    j["memory"] = {{"peak_rss_bytes", r.peakRssBytes}, {"peak_probe_pixel_bytes", r.peakPixelBytes}};
    json skipped = json::array();
    for (const auto& s : r.skipped)
        skipped.push_back({{"what", s.what}, {"why", s.why}});
    j["skipped"] = skipped;
    j["device"] = r.device;
    j["error"] = {{"mean", r.evaluation.stats.mean},
                  {"p95", r.evaluation.stats.p95},
                  {"max", r.evaluation.stats.max},
                  {"raw",
                   {{"mean", r.evaluation.statsRaw.mean},
                    {"p95", r.evaluation.statsRaw.p95},
                    {"max", r.evaluation.statsRaw.max}}},
                  {"lookup", lookupName(r.evaluation.lookup)},
                  {"uncovered_fraction", r.evaluation.uncoveredFraction},
                  {"mean_before_lloyd", r.errorBeforeLloyd},
                  {"mean_before_refine", r.errorBeforeRefine}};
    json probes = json::array();
    for (size_t k = 0; k < r.probes.size(); ++k) {
        const PlacedProbe& p = r.probes[k];
        probes.push_back({{"id", k},
                          {"position", vec(p.position)},
                          {"source", toString(p.source)},
                          {"representative", toString(p.representative)},
                          {"cluster", p.cluster},
                          {"grid_index", p.point >= 0 ? json(r.validGrid[p.point]) : json(nullptr)},
                          {"members", p.members},
                          {"basin_size", p.basinSize},
                          {"influence", {{"min", vec(p.influenceMin)}, {"max", vec(p.influenceMax)}}},
                          {"projection", {{"min", vec(p.projection.min)}, {"max", vec(p.projection.max)}}},
                          {"room", p.room >= 0 ? json(p.room) : json(nullptr)},
                          {"clearance", p.clearance},
                          {"baked", r.baked.empty() ? json(nullptr) : json(report::bakedName(k))}});
    }
    j["probes"] = probes;
    json rooms = json::array();
    for (size_t id = 0; id < r.rooms.rooms.size(); ++id) {
        const Room& room = r.rooms.rooms[id];
        size_t count = 0;
        for (const PlacedProbe& p : r.probes)
            count += p.room == int32_t(id);
        rooms.push_back({{"id", id},
                         {"min", vec(room.min)},
                         {"max", vec(room.max)},
                         {"centre", vec(room.centre)},
                         {"points", room.points},
                         {"probes", count}});
    }
    j["rooms"] = rooms;
    json cands = json::array();
    for (size_t c = 0; c < r.candidates.point.size(); ++c) {
        const uint32_t g = r.validGrid[r.candidates.point[c]];
        cands.push_back({{"grid_index", g},
                         {"position", vec(r.grid.position(g))},
                         {"particles", r.candidates.particles[c]},
                         {"cluster", r.candidateCluster[c]}});
    }
    j["candidates"] = cands;
    return j;
}

void writeOutputs(const std::filesystem::path& dir, const PlacementResult& r, const std::string& sceneHash,
                  const Scene* scene) {
    std::filesystem::create_directories(dir);
    // A probe the cache holds is copied; a rendered one is written and then kept in the cache.
    // Its file names the scene and the position, not the index, so the cached copy fits any run.
    // Zip-compressing a 512×256 float EXR takes ~35 ms, so the files are written on all cores.
    parallelFor(r.baked.size(), 0, [&](size_t begin, size_t end) {
        for (size_t k = begin; k < end; ++k) {
            const PlacementResult::Baked& b = r.baked[k];
            const std::filesystem::path target = dir / report::bakedName(k);
            if (b.image.width == 0) {
                restoreBake(b.cached, target); // checked again: the cache may change under us
                continue;
            }
            const glm::vec3 p = r.probes[k].position;
            writeProbeExr(
                target, b.image,
                {{"scene", r.sceneName},
                 {"position", std::to_string(p.x) + "," + std::to_string(p.y) + "," + std::to_string(p.z)}});
            if (b.cached.empty()) continue;
            try {
                storeBake(target, b.cached); // the cache is a convenience: a failure only warns
            } catch (const std::exception& e) {
                std::fprintf(stderr, "probeplace: warning: bake cache: %s\n", e.what());
            }
        }
    });
    report::write(dir, r, scene);
    nlohmann::json j = probesJson(r, sceneHash);
    if (scene && !scene->file.empty())
        j["scene"]["file"] = std::filesystem::absolute(scene->file)
                                 .lexically_relative(std::filesystem::absolute(dir))
                                 .generic_string();
    writeFileAtomic(dir / "probes.json", j.dump(2) + "\n");
}

} // namespace pp
