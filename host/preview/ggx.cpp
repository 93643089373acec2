// GGX visible-normal sampling and Smith masking; see ggx.hpp.
#include "preview/ggx.hpp"

#include <cmath>

namespace pp {

Frame::Frame(const glm::vec3& nIn) : n(nIn) {
    const float s = std::copysign(1.0f, n.z);
    const float a = -1.0f / (s + n.z), bb = n.x * n.y * a;
    t = {1.0f + s * n.x * n.x * a, s * bb, -s * n.x};
    b = {bb, s + n.y * n.y * a, -n.y};
}

float smithLambda(const glm::vec3& w, float alpha) {
    const float c2 = w.z * w.z;
    if (c2 <= 0.0f) return 1e30f;
    const float t2 = std::max(0.0f, 1.0f - c2) / c2;
    return 0.5f * (std::sqrt(1.0f + alpha * alpha * t2) - 1.0f);
}

glm::vec3 sampleVisibleNormal(const glm::vec3& v, float alpha, float u1, float u2) {
    // Heitz 2018, "Sampling the GGX Distribution of Visible Normals": stretch, sample the
    // projected hemisphere, unstretch.
    const glm::vec3 vh = glm::normalize(glm::vec3(alpha * v.x, alpha * v.y, v.z));
    const float len2 = vh.x * vh.x + vh.y * vh.y;
    const glm::vec3 t1 = len2 > 0.0f ? glm::vec3(-vh.y, vh.x, 0.0f) / std::sqrt(len2) : glm::vec3(1, 0, 0);
    const glm::vec3 t2 = glm::cross(vh, t1);
    const float r = std::sqrt(u1), phi = 2.0f * 3.14159265358979f * u2;
    const float p1 = r * std::cos(phi);
    float p2 = r * std::sin(phi);
    const float s = 0.5f * (1.0f + vh.z);
    p2 = (1.0f - s) * std::sqrt(std::max(0.0f, 1.0f - p1 * p1)) + s * p2;
    const glm::vec3 nh = p1 * t1 + p2 * t2 + std::sqrt(std::max(0.0f, 1.0f - p1 * p1 - p2 * p2)) * vh;
    return glm::normalize(glm::vec3(alpha * nh.x, alpha * nh.y, std::max(1e-6f, nh.z)));
}

CoatSample sampleCoat(const glm::vec3& v, const glm::vec3& n, float alpha, float u1, float u2) {
    const Frame f(n);
    const glm::vec3 vl = f.toLocal(v);
    CoatSample s;
    if (vl.z <= 0.0f) return s;
    const glm::vec3 m = sampleVisibleNormal(vl, alpha, u1, u2);
    const glm::vec3 ll = 2.0f * glm::dot(vl, m) * m - vl;
    if (ll.z <= 0.0f) return s;
    const float lv = smithLambda(vl, alpha), lo = smithLambda(ll, alpha);
    s.l = glm::normalize(f.toWorld(ll));
    s.weight = (1.0f + lv) / (1.0f + lv + lo);
    return s;
}

} // namespace pp
