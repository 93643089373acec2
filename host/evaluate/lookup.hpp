// The lookup models of DESIGN.md §8: how an engine reads a probe's map at a
// shaded point x. `plain` reads the map as rendered at the probe; `box`
// (parallax correction: Godot box_projection, Unity Box Projection, Unreal box
// captures, EEVEE's custom parallax) intersects the reflection ray x + tω with
// the probe's projection box and reads the map towards that hit point.
#pragma once
#include <optional>
#include <string>

#include <glm/glm.hpp>

#include "evaluate/error.hpp"

namespace pp {

enum class LookupModel { Box, Plain };

/// "box" or "plain".
const char* lookupName(LookupModel m);
/// The model named s; nullopt for another name.
std::optional<LookupModel> parseLookup(const std::string& s);

/// An axis-aligned box in the scene's frame (a probe's projection box).
struct ProjectionBox {
    glm::vec3 min{0.0f}, max{0.0f};
    float volume() const;
    /// Closed: a point on a face is inside.
    bool contains(const glm::vec3& p) const;
    bool operator==(const ProjectionBox&) const = default;
};

/// Ĩ_P(ω) for every direction ω of the 32×16 map (DESIGN.md §2 mapping): h is where x + tω
/// (t ≥ 0) leaves the box, ω' = normalize(h − P), and the value is `probeMap` (planar RGB, 32×16,
/// already prefiltered or raw) read bilinearly at ω', wrapping in azimuth and clamped at the
/// poles. Degenerate input stays finite: a zero-extent box, P outside its box or on h (then
/// ω' = ω), x on a face or outside the box (t = 0), ω parallel to a face (that slab is skipped).
void boxLookup(const float* probeMap, const glm::vec3& probe, const ProjectionBox& box, const glm::vec3& x,
               float* out);

/// The float64 twin of boxLookup, written plainly (std::atan2, std::acos), for the tests.
void boxLookupReference(const float* probeMap, const glm::dvec3& probe, const glm::dvec3& boxMin,
                        const glm::dvec3& boxMax, const glm::dvec3& x, double* out);

} // namespace pp
