// See cache_key.hpp. The strings hashed here are the cache's format: changing one moves every
// cached entry (which is harmless: a miss renders again).
#include "features/cache_key.hpp"

#include <fstream>
#include <iterator>

#include <nlohmann/json.hpp>

#include "core/hash.hpp"
#include "evaluate/error.hpp"
#include "grid/validity.hpp"
#include "render/path_tracer.hpp"

namespace pp {

std::string sceneRenderKey(const std::string& text, const std::filesystem::path& baseDir) {
    nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
    if (j.is_discarded() || !j.is_object()) return hex16(fnv1a(text));
    for (const char* k : {"name", "notes", "placement", "cluster_scale", "existing_probes"})
        j.erase(k);
    std::string all = j.dump();
    if (j.contains("shapes") && j["shapes"].is_array())
        for (const auto& s : j["shapes"])
            if (s.is_object() && s.value("type", "") == "mesh" && s.contains("file") &&
                s["file"].is_string()) {
                std::ifstream f(baseDir / s["file"].get<std::string>(), std::ios::binary);
                all.append(std::istreambuf_iterator<char>(f), {});
            }
    return hex16(fnv1a(all));
}

std::string sceneTexturesKey(const Scene& scene) {
    if (scene.textures.empty()) return "";
    std::string all;
    for (const Texture& t : scene.textures) {
        all += t.name + (t.srgb ? "|srgb|" : "|linear|");
        if (!t.bytes.empty()) {
            all.append(t.bytes.begin(), t.bytes.end());
        } else {
            std::ifstream f(t.name, std::ios::binary);
            all.append(std::istreambuf_iterator<char>(f), {});
        }
    }
    return "|textures " + hex16(fnv1a(all));
}

std::string featureCacheKey(const std::string& sceneKey, const RenderSettings& rs,
                            std::optional<float> spacing, float densityScale, const FeatureSettings& fs) {
    const std::string what =
        sceneKey + "|" + std::to_string(rs.width) + "x" + std::to_string(rs.height) + "|" +
        std::to_string(rs.spp) + "|" + std::to_string(rs.bounces) + "|" + std::to_string(rs.seed) + "|" +
        (spacing ? std::to_string(*spacing) : "scene") + "|" + std::to_string(densityScale) + "|" +
        std::to_string(fs.lumBins) + "," + std::to_string(fs.hueBins) + "," + std::to_string(fs.fftOrder) +
        "," + std::to_string(fs.lumMinLog2) + "," + std::to_string(fs.lumMaxLog2) + "|maps " +
        std::to_string(EvalMapsRevision) + "|renderer " + std::to_string(RendererRevision) + "|validity " +
        std::to_string(ValidityRevision) + "|" PROBEPLACE_VERSION;
    return hex16(fnv1a(what));
}

std::string featureCacheKey(const std::string& sceneKey, const Scene& scene, std::optional<float> spacing,
                            float densityScale, const FeatureSettings& features) {
    std::string key = sceneKey + sceneTexturesKey(scene);
    if (scene.grid.maxAboveFloor) key += "|floor " + std::to_string(*scene.grid.maxAboveFloor);
    return featureCacheKey(key, scene.render, spacing, densityScale, features);
}

} // namespace pp
