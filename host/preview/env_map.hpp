// Equirect HDR maps as the preview reads them (DESIGN.md §2 mapping): interleaved RGB for
// bilinear reads in any direction, a mip chain for filtered reads, and the GGX prefilter that
// engines apply to a probe's map at the probe (the `box-fixed` model of host/preview/lookup.hpp).
#pragma once
#include <vector>

#include <glm/glm.hpp>

#include "core/image.hpp"

namespace pp {

/// One equirect level: rows from the top, RGB side by side.
struct EnvLevel {
    int width = 0, height = 0;
    std::vector<glm::vec3> texel;
    /// Bilinear at direction d (unit): wraps in azimuth, clamps at the poles.
    glm::vec3 sample(const glm::vec3& d) const;
};

/// A probe's map with its mip chain (each level a 2×2 box average of the one above, down to 1
/// row), for reads filtered over a solid angle.
class EnvMap {
  public:
    EnvMap() = default;
    explicit EnvMap(const PlanarImage& image);
    int width() const { return levels_.empty() ? 0 : levels_[0].width; }
    int height() const { return levels_.empty() ? 0 : levels_[0].height; }
    const EnvLevel& level(int k) const { return levels_[k]; }
    int levels() const { return int(levels_.size()); }
    /// The full-resolution map, bilinear.
    glm::vec3 sample(const glm::vec3& d) const { return levels_[0].sample(d); }
    /// Trilinear over the chain at a fractional level (0: full resolution).
    glm::vec3 sampleLevel(const glm::vec3& d, float lod) const;
    /// The level whose texel covers solid angle `omega` (steradians) at the equator.
    float lodFor(float omega) const;

  private:
    std::vector<EnvLevel> levels_;
};

/// The map prefiltered with the GGX lobe of roughness alpha (α = roughness²) around each texel's
/// direction r, with n = v = r (the split-sum approximation of Unreal, Godot and EEVEE), each
/// lobe sample weighted by n·l and read from the mip level its density calls for (filtered
/// importance sampling, Křivánek and Colbert 2008). `samples` Hammersley points per texel; the
/// result is width×height.
EnvLevel prefilterGgx(const EnvMap& map, float alpha, int width, int height, int samples, int threads = 0);

/// The resolution prefilterGgx is run at for roughness alpha: fine enough for its lobe, never
/// finer than the map.
glm::ivec2 prefilterResolution(float alpha, int mapWidth, int mapHeight);

} // namespace pp
