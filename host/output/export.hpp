// Exports of a placement into the engines (docs/export.md): a Godot 4 scene, a Unity prefab,
// glTF 2.0 and the Blender add-on. Every exporter reads the same ProbesFile (probes.json read
// back), so `probeplace export` and `place --export` write identical files.
#pragma once
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "output/probes_file.hpp"
#include "scene/scene.hpp"

namespace pp {

enum class ExportFormat { Godot, Unity, Gltf, Blender };

/// "godot,unity" to formats, in order, without repeats; InputError naming `option` otherwise.
std::vector<ExportFormat> parseExportFormats(const std::string& list, const std::string& option);

/// What `place --export` names each file in its output folder: probes.tscn, probes.prefab,
/// level.gltf, probeplace_blender.py.
std::string exportFileName(ExportFormat format);

/// The box an engine takes for a probe, with what each engine needs derived from it once.
struct EngineBox {
    glm::vec3 centre{0.0f}, size{0.0f}; ///< the projection box, each side at least kMinSide
    float blendDistance = 0;            ///< min(grid spacing, a quarter of the smallest side)
    float farDistance = 0;              ///< from the probe to the farthest box corner
    bool interior = false;              ///< geometry above the probe and the box's top corners
};
/// The shortest text that reads back as the same float ("1.5", "-0.25", "0"): exact round trips
/// without the noise of 9 digits everywhere.
inline std::string exportNumber(float v) {
    char b[32];
    for (int digits = 6; digits <= 9; ++digits) {
        std::snprintf(b, sizeof b, "%.*g", digits, double(v));
        if (std::strtof(b, nullptr) == v) break;
    }
    return std::string(b) == "-0" ? "0" : b;
}

inline constexpr float kMinSide = 0.01f; ///< metres: Godot's smallest probe size

/// The engine box of one probe; `scene` (may be null) answers `interior`.
EngineBox engineBox(const ProbeRecord& p, float spacing, const Scene* scene);

/// File texts; `out` is where the file goes (relative links are made from its folder).
std::string godotScene(const ProbesFile& f, const Scene* scene);
std::string unityPrefab(const ProbesFile& f, const Scene* scene);
/// The Unity .meta of a baked EXR: a texture importer for a lat-long cubemap with `guid`.
std::string unityTextureMeta(const std::string& guid);
/// 32 hex digits derived from the scene name and the EXR's name: the same on every export.
std::string unityGuid(const ProbesFile& f, const ProbeRecord& p);
/// glTF 2.0 as a .gltf (JSON, buffer inline as a data URI) or, with binary, GLB bytes.
std::string gltfFile(const ProbesFile& f, const Scene* scene, const std::filesystem::path& out, bool binary);

/// Writes one format to `out` atomically (Unity: also a .meta beside each baked EXR that exists).
/// Returns the files written.
std::vector<std::filesystem::path> exportProbes(ExportFormat format, const ProbesFile& f, const Scene* scene,
                                                const std::filesystem::path& out);

} // namespace pp
