// The key of the feature cache, in one place: a hash of everything that changes what was
// rendered for the grid points (the scene's geometry, lights and mesh bytes, the grid, the
// render and feature settings, the revisions of the maps and the renderer), and of nothing
// that only changes the placement (aggressiveness, budget, edits), so those re-runs hit.
#pragma once
#include <filesystem>
#include <optional>
#include <string>

#include "features/features.hpp"
#include "scene/scene.hpp"

namespace pp {

/// Hash (16 hex digits) of what in a scene file changes its probes: the text without its name,
/// notes, placement settings, cluster scales and existing probes, plus the bytes of its mesh
/// files (relative to baseDir).
std::string sceneRenderKey(const std::string& sceneText, const std::filesystem::path& baseDir);

/// The cache folder's name for a scene of that render key rendered with these settings.
/// A hash of the scene's textures (names and contents: embedded bytes or the files), which the
/// scene text and mesh bytes of sceneRenderKey do not cover; empty for a scene without any.
std::string sceneTexturesKey(const Scene& scene);

std::string featureCacheKey(const std::string& sceneKey, const RenderSettings& render,
                            std::optional<float> spacing, float densityScale,
                            const FeatureSettings& features);

/// The folder's name for a loaded scene (its overrides applied): the key above with its
/// textures and grid.max_above_floor (which changes the grid's validity, so the cached grid).
/// Not which points the adaptive grid renders: the cache is a store of rendered points, and a
/// run renders only those it needs and does not find (so render-cache shards serve either mode).
std::string featureCacheKey(const std::string& sceneKey, const Scene& scene, std::optional<float> spacing,
                            float densityScale, const FeatureSettings& features);

} // namespace pp
