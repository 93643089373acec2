// Cameras and default views of the preview; see camera.hpp.
#include "preview/camera.hpp"

#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/errors.hpp"
#include "core/json_file.hpp"
#include "grid/validity.hpp"
#include "render/embree_scene.hpp"

namespace pp {

namespace {
constexpr float EyeHeight = 1.6f;

bool finite(const glm::vec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

std::string text(const glm::vec3& v) {
    std::ostringstream s;
    s << v.x << "," << v.y << "," << v.z;
    return s.str();
}

// The floor under p: where a ray down from p hits a surface (p.y − 1.6 when none does).
float floorUnder(const EmbreeScene& embree, const glm::vec3& p) {
    const Hit h = embree.intersect(p, glm::vec3(0, -1, 0), 0.0f, 1e30f, MaskSurfaces);
    return h.valid() ? p.y - h.t : p.y - EyeHeight;
}
} // namespace

Pinhole::Pinhole(const Camera& c, int width, int height, float fovDeg) : origin(c.position) {
    forward_ = glm::normalize(c.target - c.position);
    glm::vec3 up(0, 1, 0);
    if (std::fabs(glm::dot(up, forward_)) > 0.999f) up = glm::vec3(0, 0, 1);
    right_ = glm::normalize(glm::cross(forward_, up));
    up_ = glm::cross(right_, forward_);
    width_ = float(width);
    height_ = float(height);
    halfW_ = std::tan(0.5f * glm::radians(fovDeg));
    halfH_ = halfW_ * height_ / width_;
    pixelAngle = 2.0f * halfW_ / width_;
}

glm::vec3 Pinhole::ray(float px, float py) const {
    const float sx = (2.0f * px / width_ - 1.0f) * halfW_, sy = (1.0f - 2.0f * py / height_) * halfH_;
    return glm::normalize(forward_ + sx * right_ + sy * up_);
}

Camera parseCamera(const std::string& t, const std::string& label) {
    const std::string expected =
        "--camera '" + t + "': expected X,Y,Z:TX,TY,TZ (camera position and the point it looks at, metres)";
    const size_t colon = t.find(':');
    if (colon == std::string::npos) throw InputError(expected);
    auto vec = [&](const std::string& s) {
        glm::vec3 v;
        std::istringstream in(s);
        // std::stof accepts "nan" and "inf", so that they reach checkCamera's message.
        std::vector<std::string> parts;
        std::string part;
        while (std::getline(in, part, ','))
            parts.push_back(part);
        if (parts.size() != 3) throw InputError(expected);
        for (int a = 0; a < 3; ++a) {
            size_t used = 0;
            try {
                v[a] = std::stof(parts[a], &used);
            } catch (const std::exception&) {
                throw InputError(expected);
            }
            if (used != parts[a].size()) throw InputError(expected);
        }
        return v;
    };
    Camera c;
    c.position = vec(t.substr(0, colon));
    c.target = vec(t.substr(colon + 1));
    c.label = label;
    return c;
}

void checkCamera(const Camera& c, const Scene& scene, const EmbreeScene& embree) {
    const std::string what = c.label + " (" + text(c.position) + " looking at " + text(c.target) + ")";
    if (!finite(c.position) || !finite(c.target)) throw InputError(what + ": expected finite coordinates");
    if (!(glm::length(c.target - c.position) > 1e-4f))
        throw InputError(what + ": the target is the camera's position; expected a point to look at");
    if (pointState(scene, embree, c.position) == PointState::InsideGeometry)
        throw InputError(
            what + ": the camera stands inside geometry; expected a position in the level's open space");
}

std::vector<Box> sceneRooms(const Scene& scene, float minSide) {
    std::vector<Box> rooms;
    if (scene.file.empty() || !std::filesystem::exists(scene.file)) return rooms;
    const nlohmann::json j = readJsonFile(scene.file.string(), "a scene file");
    const float scale = j.contains("scale") && j["scale"].is_number() ? j["scale"].get<float>() : 1.0f;
    if (!j.contains("shapes") || !j["shapes"].is_array()) return rooms;
    for (const auto& s : j["shapes"]) {
        if (!s.is_object() || s.value("type", "") != "room") continue;
        Box b;
        for (int a = 0; a < 3; ++a) {
            b.min[a] = scale * s["min"][a].get<float>();
            b.max[a] = scale * s["max"][a].get<float>();
        }
        if (b.max.x - b.min.x >= minSide && b.max.z - b.min.z >= minSide) rooms.push_back(b);
    }
    return rooms;
}

std::vector<Box> roomsFromBoxes(const std::vector<Box>& boxes, float minSide) {
    std::vector<Box> rooms;
    for (const Box& b : boxes) {
        if (b.max.x - b.min.x < minSide || b.max.z - b.min.z < minSide) continue;
        bool seen = false;
        for (const Box& r : rooms)
            seen = seen || (r.min == b.min && r.max == b.max);
        if (!seen) rooms.push_back(b);
    }
    return rooms;
}

std::vector<Camera> defaultViews(const std::vector<Box>& rooms, const Scene& scene, const EmbreeScene& embree,
                                 size_t maxViews) {
    std::vector<Camera> views;
    for (size_t r = 0; r < rooms.size() && (maxViews == 0 || views.size() < maxViews); ++r) {
        const Box& b = rooms[r];
        const glm::vec3 size = b.max - b.min;
        const float inset = std::min(0.6f, 0.15f * std::min(size.x, size.z));
        glm::vec2 from(b.min.x + inset, b.min.z + inset), to(b.max.x - inset, b.max.z - inset);
        for (const glm::vec3& s : scene.playerStarts)
            if (b.contains(s)) {
                // From the player start towards the room's farthest floor corner.
                from = {s.x, s.z};
                to = {s.x - b.min.x > b.max.x - s.x ? b.min.x + inset : b.max.x - inset,
                      s.z - b.min.z > b.max.z - s.z ? b.min.z + inset : b.max.z - inset};
                break;
            }
        const float top = b.max.y - 0.05f;
        Camera c;
        c.label = "room " + std::to_string(r);
        bool clear = false;
        for (int step = 0; step <= 8 && !clear; ++step) {
            const glm::vec2 xz = from + (to - from) * (0.05f * float(step));
            const float floor = floorUnder(embree, {xz.x, top, xz.y});
            c.position = {xz.x, std::min(floor + EyeHeight, top - 0.1f), xz.y};
            clear = pointState(scene, embree, c.position) == PointState::Valid &&
                    !embree.surfaceWithin(c.position, 0.2f);
        }
        if (!clear) continue;
        const float floor = c.position.y - EyeHeight;
        c.target = {to.x, floor + 0.8f, to.y};
        views.push_back(c);
    }
    return views;
}

} // namespace pp
