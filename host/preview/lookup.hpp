// The engine's reflection lookup at a shaded point, as the preview renders it: which probes
// serve x (their projection boxes hold it; the smallest box first; Godot's blend over
// blend_distance where boxes overlap), and how a probe is read there under the two lobe models
// of DESIGN.md §8 (`box`: the lobe integrated at x, each direction corrected through the box and
// read from the unfiltered map; `box-fixed`: the map prefiltered at the probe, read along the
// corrected mirror direction: Godot, Unity, EEVEE).
#pragma once
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "evaluate/lookup.hpp"
#include "preview/env_map.hpp"

namespace pp {

class EmbreeScene;

/// The preview's two ways of reading a probe on a glossy surface.
enum class LobeModel : uint8_t { Box, BoxFixed };
inline constexpr std::array<LobeModel, 2> AllLobeModels{LobeModel::Box, LobeModel::BoxFixed};
/// "box" or "box-fixed".
const char* lobeModelName(LobeModel m);

/// One probe as the engine holds it.
struct EngineProbe {
    glm::vec3 position{0.0f};
    ProjectionBox box;                 ///< projection box, which is also its influence (Godot's `size`)
    float blendDistance = 0;           ///< Godot's blend_distance (output/export.hpp's engineBox)
    EnvMap map;                        ///< the baked map, unfiltered
    std::vector<EnvLevel> prefiltered; ///< per roughness of the preview: the box-fixed maps
};

/// Where the ray x + tω (t ≥ 0) leaves the box, seen from the probe: normalize(h − probe); ω when
/// h is at the probe. x outside the box gives t = 0 (evaluate/lookup.hpp's conventions).
glm::vec3 boxCorrected(const glm::vec3& probe, const ProjectionBox& box, const glm::vec3& x,
                       const glm::vec3& w);

/// Points this close to a box (metres) count as inside it, clamped onto its face: a wall on the
/// face of a fitted box is inside it, whatever float rounding did to the face (a fitted floor
/// at y = 1.5e-8 must still hold the floor at y = 0).
inline constexpr float BoxSlack = 0.01f;

/// x moved into the box when it lies within BoxSlack of it; nullopt when it lies farther out.
std::optional<glm::vec3> intoBox(const ProjectionBox& box, const glm::vec3& x);

/// Godot 4's weight of a probe at x inside its box: 1 deeper than blendDistance from every face,
/// falling to 0 at the faces (the product over axes, squared).
float godotBlendWeight(const ProjectionBox& box, float blendDistance, const glm::vec3& x);

/// A probe serving x and its share of the reflection (the shares of one point sum to 1).
struct Serving {
    uint32_t probe = 0;
    float weight = 0;
    bool boxed = true; ///< false: no box holds x, the probe is read plainly (DESIGN.md §8)
};
inline constexpr int MaxServing = 4;

/// The engine's probe set and its lookup. Thread-safe after construction.
class EngineLookup {
  public:
    /// embree (may be null) answers line of sight for points in no box.
    EngineLookup(std::vector<EngineProbe> probes, const EmbreeScene* embree);
    const std::vector<EngineProbe>& probes() const { return probes_; }

    /// The probes that serve x, smallest box first, each taking Godot's blend weight of what the
    /// smaller ones left until the shares reach 1, then normalised. x in no box: the nearest
    /// probe in line of sight (else the nearest), read plainly. Returns the count (≥ 1).
    int serve(const glm::vec3& x, Serving out[MaxServing]) const;

    /// Probe p's unfiltered map towards direction ω leaving x, corrected through its box (boxed)
    /// or read along ω (not boxed).
    glm::vec3 readBox(const Serving& s, const glm::vec3& x, const glm::vec3& w) const;
    /// Probe p's box-fixed map of roughness index r along the corrected direction of r.
    glm::vec3 readFixed(const Serving& s, size_t roughness, const glm::vec3& x, const glm::vec3& r) const;

  private:
    std::vector<EngineProbe> probes_;
    std::vector<uint32_t> bySize_; ///< probe indices, smallest box first (ties: lowest index)
    const EmbreeScene* embree_;
};

} // namespace pp
