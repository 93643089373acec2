// See bake.hpp.
#include "output/bake.hpp"

#include <string_view>
#include <system_error>

#include "core/hash.hpp"

namespace pp {
namespace {

uint64_t positionHash(glm::vec3 p) {
    return fnv1a(std::string_view(reinterpret_cast<const char*>(&p), sizeof p));
}

} // namespace

std::filesystem::path bakeCacheFile(const std::filesystem::path& cacheFolder, const std::string& sceneName,
                                    glm::vec3 p, int width, int height) {
    const uint64_t named =
        fnv1a(sceneName + "|renderer " + std::to_string(RendererRevision) + "|" PROBEPLACE_VERSION,
              positionHash(p));
    return cacheFolder / "bake" /
           (std::to_string(width) + "x" + std::to_string(height) + "-" + hex16(named) + ".exr");
}

std::vector<BakedProbe> bakeProbes(const ProbeRenderer& renderer, const RenderOptions& options,
                                   const std::vector<glm::vec3>& positions, const std::string& sceneName,
                                   const std::filesystem::path& cacheFolder, size_t& fromCache) {
    std::vector<BakedProbe> baked;
    fromCache = 0;
    for (const glm::vec3 p : positions) {
        BakedProbe b;
        if (!cacheFolder.empty()) {
            b.cached = bakeCacheFile(cacheFolder, sceneName, p, options.width, options.height).string();
            // A hit is a whole file (written atomically; an empty one is left by a crash at worst).
            std::error_code ec;
            if (std::filesystem::is_regular_file(b.cached, ec) &&
                std::filesystem::file_size(b.cached, ec) > 0 && !ec) {
                ++fromCache;
                baked.push_back(std::move(b));
                continue;
            }
        }
        const uint64_t h = positionHash(p);
        b.image = renderer.renderOne(p, uint64_t(1) << 40 | (h & ((uint64_t(1) << 40) - 1)), options);
        baked.push_back(std::move(b));
    }
    return baked;
}

} // namespace pp
