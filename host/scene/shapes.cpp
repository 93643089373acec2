// Boxes and rectangles as triangles; see shapes.hpp.
#include "scene/shapes.hpp"

#include <algorithm>

namespace pp {

void appendQuad(TriangleMesh& mesh, const glm::vec3& corner, const glm::vec3& u, const glm::vec3& v,
                uint32_t material) {
    glm::vec3 n = glm::normalize(glm::cross(u, v));
    uint32_t base = uint32_t(mesh.positions.size());
    for (const glm::vec3& p : {corner, corner + u, corner + u + v, corner + v}) {
        mesh.positions.push_back(p);
        mesh.normals.push_back(n);
    }
    mesh.triangles.push_back({base, base + 1, base + 2});
    mesh.triangles.push_back({base, base + 2, base + 3});
    mesh.materialIds.push_back(material);
    mesh.materialIds.push_back(material);
}

void appendBox(TriangleMesh& mesh, const Box& b, bool inward, uint32_t material,
               const std::vector<Box>& openings) {
    for (int a = 0; a < 3; ++a) {
        const int i = (a + 1) % 3, k = (a + 2) % 3; // e_i x e_k = e_a
        for (int side = 0; side < 2; ++side) {
            const float plane = side ? b.max[a] : b.min[a];
            const bool normalPlus = (side == 1) != inward; // outward normal of the max face is +e_a
            // Step 1: the openings that cut this face, as rectangles in (i, k).
            struct Rect {
                float i0, i1, k0, k1;
            };
            std::vector<Rect> holes;
            for (const Box& o : openings) {
                if (!(o.min[a] < plane && plane < o.max[a]))
                    continue; // it must pass through the face's plane
                Rect r{std::max(o.min[i], b.min[i]), std::min(o.max[i], b.max[i]),
                       std::max(o.min[k], b.min[k]), std::min(o.max[k], b.max[k])};
                if (r.i0 < r.i1 && r.k0 < r.k1) holes.push_back(r);
            }
            // Step 2: cut the face along the hole edges and keep the cells outside every hole.
            std::vector<float> is{b.min[i], b.max[i]}, ks{b.min[k], b.max[k]};
            for (const Rect& r : holes) {
                is.insert(is.end(), {r.i0, r.i1});
                ks.insert(ks.end(), {r.k0, r.k1});
            }
            std::sort(is.begin(), is.end());
            is.erase(std::unique(is.begin(), is.end()), is.end());
            std::sort(ks.begin(), ks.end());
            ks.erase(std::unique(ks.begin(), ks.end()), ks.end());
            for (size_t x = 0; x + 1 < is.size(); ++x) {
                for (size_t y = 0; y + 1 < ks.size(); ++y) {
                    float ci = 0.5f * (is[x] + is[x + 1]), ck = 0.5f * (ks[y] + ks[y + 1]);
                    bool open = false;
                    for (const Rect& r : holes)
                        open = open || (ci > r.i0 && ci < r.i1 && ck > r.k0 && ck < r.k1);
                    if (open) continue;
                    glm::vec3 corner(0.0f), du(0.0f), dv(0.0f);
                    corner[a] = plane;
                    corner[i] = is[x];
                    corner[k] = ks[y];
                    du[i] = is[x + 1] - is[x];
                    dv[k] = ks[y + 1] - ks[y];
                    // Step 3: wind it so that du x dv is the wanted normal.
                    if (normalPlus)
                        appendQuad(mesh, corner, du, dv, material);
                    else
                        appendQuad(mesh, corner, dv, du, material);
                }
            }
        }
    }
}

namespace shapes {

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

} // namespace shapes
} // namespace pp
