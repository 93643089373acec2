// The lookup models of DESIGN.md §8: how an engine reads a probe's map at a
// shaded point x. `plain` reads the map as rendered at the probe. The two box
// models intersect the reflection ray x + tω with the probe's projection box
// and read the map towards that hit point (parallax correction): `box` reads
// the probe's unfiltered map and prefilters the result at x (the glossy lobe
// sized at the shading point, what the placement optimises); `box-fixed` reads
// the map prefiltered at the probe (Godot box_projection, Unity Box
// Projection, EEVEE's parallax on rough surfaces).
#pragma once
#include <optional>
#include <string>

#include <glm/glm.hpp>

#include "evaluate/error.hpp"

namespace pp {

enum class LookupModel { Box, BoxFixed, Plain };

/// "box", "box-fixed" or "plain".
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

/// The float64 twin of the `box` order read from a probe's map at its rendered resolution (planar
/// RGB, width×height): for each of the width×height directions ω at x, the map read bilinearly
/// at ω' (as boxLookupReference does on 32×16), then reduced to 32×16 (ΔΩ-weighted box filter)
/// and, when prefilter is set, prefiltered with the cos^8 lobe; written plainly for the tests.
void boxExactReference(const float* probeMap, int width, int height, const glm::dvec3& probe,
                       const glm::dvec3& boxMin, const glm::dvec3& boxMax, const glm::dvec3& x,
                       bool prefilter, double* out);

} // namespace pp
