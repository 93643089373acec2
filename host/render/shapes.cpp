// Boxes and rectangles as triangles; see shapes.hpp.
#include "render/shapes.hpp"

#include "scene/scene_loader.hpp"

namespace pp::shapes {

uint32_t addMaterial(Scene& scene, const std::string& name, glm::vec3 albedo, glm::vec3 emission) {
    scene.materials.push_back(Material{name, albedo, emission});
    return uint32_t(scene.materials.size() - 1);
}

void addBox(Scene& scene, glm::vec3 lo, glm::vec3 hi, uint32_t material, bool inward) {
    TriangleMesh m;
    m.source = std::string(inward ? "room" : "box") + " " + std::to_string(scene.meshes.size());
    appendBox(m, Box{lo, hi}, inward, material);
    scene.meshes.push_back(std::move(m));
}

void addRectangle(Scene& scene, glm::vec3 corner, glm::vec3 u, glm::vec3 v, uint32_t material) {
    TriangleMesh m;
    m.source = "rectangle " + std::to_string(scene.meshes.size());
    appendQuad(m, corner, u, v, material);
    scene.meshes.push_back(std::move(m));
}

void addQuadLight(Scene& scene, glm::vec3 corner, glm::vec3 u, glm::vec3 v, glm::vec3 radiance) {
    Light l;
    l.type = LightType::Quad;
    l.corner = corner;
    l.u = u;
    l.v = v;
    l.radiance = radiance;
    scene.lights.push_back(l);
}

Scene proceduralLevel(int rooms, glm::vec3 size, float wall, float doorWidth, float doorHeight) {
    Scene s;
    s.name = "procedural_" + std::to_string(rooms) + "_rooms";
    const uint32_t grey = addMaterial(s, "wall", glm::vec3(0.6f));
    const uint32_t red = addMaterial(s, "red", glm::vec3(0.7f, 0.15f, 0.1f));
    const float L = rooms * size.x;
    addBox(s, glm::vec3(0.0f), glm::vec3(L, size.y, size.z), grey, true);
    for (int r = 1; r < rooms; ++r) {
        // An inner wall with a door in its middle: three boxes (two sides and a lintel).
        const float x = r * size.x;
        const float z0 = 0.5f * (size.z - doorWidth), z1 = 0.5f * (size.z + doorWidth);
        addBox(s, {x - 0.5f * wall, 0, 0}, {x + 0.5f * wall, size.y, z0}, grey, false);
        addBox(s, {x - 0.5f * wall, 0, z1}, {x + 0.5f * wall, size.y, size.z}, grey, false);
        addBox(s, {x - 0.5f * wall, doorHeight, z0}, {x + 0.5f * wall, size.y, z1}, grey, false);
    }
    for (int r = 0; r < rooms; ++r) {
        const float cx = (r + 0.5f) * size.x;
        // A table-like block in each room, red in every third.
        addBox(s, {cx - 1.0f, 0, 1.0f}, {cx + 0.2f, 0.8f, 2.0f}, r % 3 == 0 ? red : grey, false);
        Light p;
        p.type = LightType::Point;
        p.position = {cx + 1.5f, size.y - 0.4f, 0.5f * size.z};
        p.intensity = glm::vec3(30.0f, 27.0f, 22.0f);
        s.lights.push_back(p);
        if (r % 2 == 1)
            addQuadLight(s, {cx - 0.5f, size.y - 0.01f, 0.5f * size.z - 0.5f}, {1.0f, 0, 0}, {0, 0, 1.0f},
                         glm::vec3(8.0f));
    }
    s.sky = glm::vec3(0.0f);
    s.grid.min = glm::vec3(0.25f);
    s.grid.max = glm::vec3(L - 0.25f, size.y - 0.25f, size.z - 0.25f);
    s.grid.spacing = 0.5f;
    return s;
}

} // namespace pp::shapes
