// Godot 4 text scene (.tscn, format=3): a Node3D "ReflectionProbes" with one ReflectionProbe per
// probe. Godot centres a probe's box on the node and captures at node + origin_offset, so the node
// sits at the box centre and origin_offset leads to the probe (docs/export.md). Properties at
// Godot's defaults are left out, as Godot's own saver does.
#include "output/export.hpp"

namespace pp {
namespace {

std::string v3(glm::vec3 v) {
    return "Vector3(" + exportNumber(v.x) + ", " + exportNumber(v.y) + ", " + exportNumber(v.z) + ")";
}

// Godot 4's defaults, so that only what differs is written.
constexpr float kGodotBlend = 1.0f, kGodotMaxDistance = 0.0f;
const glm::vec3 kGodotSize(20.0f, 20.0f, 20.0f);

} // namespace

std::string godotScene(const ProbesFile& f, const Scene* scene) {
    std::string o = "[gd_scene format=3]\n\n[node name=\"ReflectionProbes\" type=\"Node3D\"]\n";
    for (const ProbeRecord& p : f.probes) {
        const EngineBox e = engineBox(p, f.spacing, scene);
        // Godot clamps origin_offset into the box; clamping here keeps the file as Godot reads it.
        const glm::vec3 offset = glm::clamp(p.position - e.centre, -0.5f * e.size, 0.5f * e.size);
        char name[32];
        std::snprintf(name, sizeof name, "Probe_%03d", p.id);
        o += "\n[node name=\"" + std::string(name) + "\" type=\"ReflectionProbe\" parent=\".\"]\n";
        o += "transform = Transform3D(1, 0, 0, 0, 1, 0, 0, 0, 1, " + exportNumber(e.centre.x) + ", " +
             exportNumber(e.centre.y) + ", " + exportNumber(e.centre.z) + ")\n";
        if (e.farDistance != kGodotMaxDistance) o += "max_distance = " + exportNumber(e.farDistance) + "\n";
        if (e.size != kGodotSize) o += "size = " + v3(e.size) + "\n";
        if (offset != glm::vec3(0.0f)) o += "origin_offset = " + v3(offset) + "\n";
        o += "box_projection = true\n";
        if (e.interior) o += "interior = true\n";
        if (e.blendDistance != kGodotBlend) o += "blend_distance = " + exportNumber(e.blendDistance) + "\n";
    }
    return o;
}

} // namespace pp
