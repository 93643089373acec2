// What every exporter shares: the format list, the engine box of a probe (one set of choices,
// written down in docs/export.md) and the atomic writing of the files.
#include "output/export.hpp"

#include <algorithm>
#include <cmath>

#include "core/atomic_file.hpp"
#include "core/embedded.hpp"
#include "core/errors.hpp"
#include "core/file_names.hpp"

namespace pp {
namespace {

/// Möller–Trumbore, upward ray from o: the distance to a hit of either side, or -1.
float hitUp(glm::vec3 o, glm::vec3 a, glm::vec3 b, glm::vec3 c) {
    const glm::vec3 d(0, 1, 0), e1 = b - a, e2 = c - a, p = glm::cross(d, e2);
    const float det = glm::dot(e1, p);
    if (std::abs(det) < 1e-12f) return -1;
    const glm::vec3 t = o - a;
    const float u = glm::dot(t, p) / det;
    if (u < 0 || u > 1) return -1;
    const glm::vec3 q = glm::cross(t, e1);
    const float v = glm::dot(d, q) / det;
    if (v < 0 || u + v > 1) return -1;
    const float s = glm::dot(e2, q) / det;
    return s > 1e-4f ? s : -1;
}

/// "Closed above": an upward ray from the probe and from each top corner of the box (pulled in by
/// a tenth, so that a wall at the box's side does not count) meets geometry; most of the five must.
/// A sky seen straight up or through a skylight over the box makes Godot's `interior` wrong.
bool closedAbove(const Scene& scene, glm::vec3 probe, const Box& box) {
    const glm::vec3 in = 0.1f * (box.max - box.min);
    const float top = std::max(probe.y, box.max.y - in.y);
    const glm::vec3 starts[5] = {probe,
                                 {box.min.x + in.x, top, box.min.z + in.z},
                                 {box.max.x - in.x, top, box.min.z + in.z},
                                 {box.min.x + in.x, top, box.max.z - in.z},
                                 {box.max.x - in.x, top, box.max.z - in.z}};
    int closed = 0;
    for (const glm::vec3& o : starts) {
        bool hit = false;
        for (const TriangleMesh& m : scene.meshes) {
            for (const glm::uvec3& t : m.triangles)
                if (hitUp(o, m.positions[t.x], m.positions[t.y], m.positions[t.z]) > 0) {
                    hit = true;
                    break;
                }
            if (hit) break;
        }
        closed += hit;
    }
    return closed >= 3;
}

} // namespace

std::vector<ExportFormat> parseExportFormats(const std::string& list, const std::string& option) {
    std::vector<ExportFormat> out;
    size_t start = 0;
    while (start <= list.size()) {
        const size_t end = std::min(list.find(',', start), list.size());
        const std::string name = list.substr(start, end - start);
        ExportFormat f;
        if (name == "godot")
            f = ExportFormat::Godot;
        else if (name == "unity")
            f = ExportFormat::Unity;
        else if (name == "gltf")
            f = ExportFormat::Gltf;
        else if (name == "blender")
            f = ExportFormat::Blender;
        else
            throw InputError(option + " '" + list + "': unknown format '" + name +
                             "'; expected godot, unity, gltf or blender, separated by commas");
        if (std::find(out.begin(), out.end(), f) == out.end()) out.push_back(f);
        start = end + 1;
    }
    return out;
}

std::string exportFileName(ExportFormat format) {
    switch (format) {
    case ExportFormat::Godot:
        return "probes.tscn";
    case ExportFormat::Unity:
        return "probes.prefab";
    case ExportFormat::Gltf:
        return "level.gltf";
    case ExportFormat::Blender:
        return "probeplace_blender.py";
    }
    return "";
}

EngineBox engineBox(const ProbeRecord& p, float spacing, const Scene* scene) {
    EngineBox e;
    e.centre = 0.5f * (p.projection.min + p.projection.max);
    e.size = glm::max(p.projection.max - p.projection.min, glm::vec3(kMinSide));
    // One grid cell of blending, but never more than a quarter of the box, so that a probe in a
    // small room does not bleed through its walls into the next one.
    e.blendDistance = std::max(0.0f, std::min(spacing, 0.25f * std::min({e.size.x, e.size.y, e.size.z})));
    const glm::vec3 lo = e.centre - 0.5f * e.size, hi = e.centre + 0.5f * e.size;
    const glm::vec3 far = glm::max(glm::abs(p.position - lo), glm::abs(hi - p.position));
    e.farDistance = glm::length(far);
    e.interior = scene && !scene->meshes.empty() && closedAbove(*scene, p.position, p.projection);
    return e;
}

std::vector<std::filesystem::path> exportProbes(ExportFormat format, const ProbesFile& f, const Scene* scene,
                                                const std::filesystem::path& out) {
    if (!out.parent_path().empty()) std::filesystem::create_directories(out.parent_path());
    std::vector<std::filesystem::path> written;
    switch (format) {
    case ExportFormat::Godot:
        writeFileAtomic(out, godotScene(f, scene));
        break;
    case ExportFormat::Unity:
        writeFileAtomic(out, unityPrefab(f, scene));
        for (const ProbeRecord& p : f.probes) {
            const std::filesystem::path exr = f.folder() / p.baked;
            if (p.baked.empty() || !std::filesystem::exists(exr)) continue;
            const std::filesystem::path meta = exr.string() + ".meta";
            writeFileAtomic(meta, unityTextureMeta(unityGuid(f, p)));
            written.push_back(meta);
        }
        break;
    case ExportFormat::Gltf: {
        const std::string ext = lowerExtension(out);
        if (ext != ".gltf" && ext != ".glb")
            throw InputError(out.string() + ": glTF output: expected a file name ending in .gltf or .glb");
        writeFileAtomic(out, gltfFile(f, scene, out, ext == ".glb"));
        break;
    }
    case ExportFormat::Blender:
        // The add-on reads probes.json itself (docs/blender.md); the export hands it over.
        writeFileAtomic(out, embeddedTools().at("probeplace_blender.py"));
        break;
    }
    written.insert(written.begin(), out);
    return written;
}

} // namespace pp
