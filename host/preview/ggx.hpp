// The GGX (Trowbridge-Reitz) lobe of the preview's glossy coat: sampling of the visible normals
// (Heitz 2018) and Smith's height-correlated masking. Directions are in a local frame with the
// shading normal as +z.
#pragma once
#include <glm/glm.hpp>

namespace pp {

/// An orthonormal frame around unit n (Duff et al. 2017).
struct Frame {
    glm::vec3 t, b, n;
    explicit Frame(const glm::vec3& n);
    glm::vec3 toLocal(const glm::vec3& w) const { return {glm::dot(w, t), glm::dot(w, b), glm::dot(w, n)}; }
    glm::vec3 toWorld(const glm::vec3& w) const { return w.x * t + w.y * b + w.z * n; }
};

/// Smith's Λ of GGX for local direction w.
float smithLambda(const glm::vec3& w, float alpha);

/// A microfacet normal drawn from the distribution of normals visible from local direction v
/// (v.z > 0), from two uniform numbers.
glm::vec3 sampleVisibleNormal(const glm::vec3& v, float alpha, float u1, float u2);

/// One sample of the coat's reflection: the reflected direction l (world) and the weight
/// f·cos/pdf = G2(v,l)/G1(v) of the sample (Fresnel = 1: the coat's weight is applied outside).
/// weight 0 when l falls below the surface.
struct CoatSample {
    glm::vec3 l{0.0f};
    float weight = 0.0f;
};
/// v: towards the viewer (world, unit), n: the shading normal facing v.
CoatSample sampleCoat(const glm::vec3& v, const glm::vec3& n, float alpha, float u1, float u2);

/// α of a perceptual roughness (Disney's, Unreal's and Godot's convention): roughness², at least
/// 1e-4 so that the mirror limit stays finite.
inline float alphaOf(float roughness) {
    return glm::max(roughness * roughness, 1e-4f);
}

} // namespace pp
