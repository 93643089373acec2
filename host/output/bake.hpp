// The bake: every final probe rendered at the engine's resolution. Its seed and its file in the
// feature cache's bake folder follow the position, not the probe's index, so a probe that stays
// where it was bakes to the same bits and, with the cache, is not rendered again.
//
// A cache file holds the probe's EXR bytes followed by the XXH3-64 of them, like every other
// cache file (features/feature_cache.hpp): a file that fails the check is a miss (the probe is
// baked again and the file rewritten) with a note under `skipped`, never a wrong output.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "place/result.hpp"
#include "render/path_tracer.hpp"

namespace pp {

/// The cache's file of a probe at position p of that scene, baked at width×height.
std::filesystem::path bakeCacheFile(const std::filesystem::path& cacheFolder, const std::string& sceneName,
                                    glm::vec3 p, int width, int height);

/// One BakedProbe per position: found in cacheFolder's bake folder (when cacheFolder is not
/// empty and holds it whole) or rendered with options. fromCache counts the first kind; a cache
/// file that fails its checksum is rendered again and noted in skipped.
std::vector<BakedProbe> bakeProbes(const ProbeRenderer& renderer, const RenderOptions& options,
                                   const std::vector<glm::vec3>& positions, const std::string& sceneName,
                                   const std::filesystem::path& cacheFolder, size_t& fromCache,
                                   std::vector<Skipped>& skipped);

/// Whether the cache file holds an EXR under a sound checksum; false with *why when it is
/// present but damaged ("" when it is absent).
bool bakeCacheSound(const std::filesystem::path& cached, std::string* why = nullptr);

/// Writes the EXR file exr into the cache as cached, with its checksum (atomically).
void storeBake(const std::filesystem::path& exr, const std::filesystem::path& cached);

/// Writes the EXR that the cache file holds to target (atomically); throws std::runtime_error
/// when its checksum fails, so that a file damaged after bakeProbes looked is never copied.
void restoreBake(const std::filesystem::path& cached, const std::filesystem::path& target);

} // namespace pp
