// The bake: every final probe rendered at the engine's resolution. Its seed and its file in the
// feature cache's bake folder follow the position, not the probe's index, so a probe that stays
// where it was bakes to the same bits and, with the cache, is not rendered again.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "place/result.hpp"
#include "render/path_tracer.hpp"

namespace pp {

/// The cache's EXR of a probe at position p of that scene, baked at width×height.
std::filesystem::path bakeCacheFile(const std::filesystem::path& cacheFolder, const std::string& sceneName,
                                    glm::vec3 p, int width, int height);

/// One BakedProbe per position: found in cacheFolder's bake folder (when cacheFolder is not
/// empty and holds it) or rendered with options. fromCache counts the first kind.
std::vector<BakedProbe> bakeProbes(const ProbeRenderer& renderer, const RenderOptions& options,
                                   const std::vector<glm::vec3>& positions, const std::string& sceneName,
                                   const std::filesystem::path& cacheFolder, size_t& fromCache);

} // namespace pp
