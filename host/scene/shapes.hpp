// Triangulated boxes and rectangles: the scene loader's room, box and quad
// shapes, and scenes built in code (the renderer's tests, the benchmark's
// procedural level).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "scene/scene.hpp"

namespace pp {

/// Appends the 12 triangles of an axis-aligned box: normals inward (a room, seen from inside) or
/// outward (a solid obstacle). Faces are wound counter-clockwise seen from the side their normal
/// points to, so (p1-p0)x(p2-p0) agrees with the vertex normals. Parts of the faces that lie
/// inside one of the openings (boxes that the face's plane passes strictly through) are left out.
void appendBox(TriangleMesh& mesh, const Box& box, bool inward, uint32_t material,
               const std::vector<Box>& openings = {});

/// Appends the rectangle corner + s u + t v (s,t in [0,1]) as two triangles, front side u x v.
void appendQuad(TriangleMesh& mesh, const glm::vec3& corner, const glm::vec3& u, const glm::vec3& v,
                uint32_t material);

namespace shapes {

/// Adds a material and returns its index.
uint32_t addMaterial(Scene& scene, const std::string& name, glm::vec3 albedo,
                     glm::vec3 emission = glm::vec3(0.0f));

/// Appends an axis-aligned box as one mesh of 12 triangles. inward = true makes it a room (front
/// faces and normals inside), false a solid obstacle (normals outside).
void addBox(Scene& scene, glm::vec3 min, glm::vec3 max, uint32_t material, bool inward);

/// Appends the rectangle corner + s u + t v (s,t in [0,1]) as two triangles, front side u x v.
void addRectangle(Scene& scene, glm::vec3 corner, glm::vec3 u, glm::vec3 v, uint32_t material);

/// A quad light emitting radiance towards u x v.
void addQuadLight(Scene& scene, glm::vec3 corner, glm::vec3 u, glm::vec3 v, glm::vec3 radiance);

/// A row of `rooms` rooms along +X (each size wide, walls of thickness wall between them, doors of
/// doorWidth x doorHeight in every inner wall), one point light under each ceiling and a quad light
/// in every other room; for benchmarks when no scene file is given.
Scene proceduralLevel(int rooms, glm::vec3 size = glm::vec3(8.0f, 3.0f, 6.0f), float wall = 0.2f,
                      float doorWidth = 1.2f, float doorHeight = 2.2f);

} // namespace shapes
} // namespace pp
