// Seeded station-like levels for scaling studies (`probeplace generate`): rooms
// on a 2-D layout joined by corridors through door openings, warm ceiling
// lights, coloured accent lamps with visible emissive geometry. The output is
// scene JSON that loadScene reads; the same options give the same bytes on
// every platform (own integer-to-number mappings, no std distributions).
#pragma once
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace pp {

struct GeneratorOptions {
    int rooms = 12; ///< number of rooms, >= 1
    uint64_t seed = 1;
    float spacing = 0.5f; ///< grid spacing written into the level, metres
};

struct GeneratedLevel {
    std::string json; ///< the scene file's text
    int rooms = 0, corridors = 0, doors = 0, lights = 0;
    double interiorVolume = 0.0; ///< m^3 of walkable space (rooms, corridors, doorways, minus obstacles)
    double estimatedValidPoints = 0.0; ///< interiorVolume / spacing^3
    /// The rooms and corridors, for the textured overlay: x0, x1, z0, z1, height (floor at y = 0),
    /// and the doors of each as (wall 0:z0 1:z1 2:x0 3:x1, from, to) along the wall.
    struct SpaceBox {
        double x0, x1, z0, z1, h;
        bool corridor;
        std::vector<std::array<double, 3>> doors;
    };
    std::vector<SpaceBox> spaces;
};

/// Builds a level. Throws InputError when rooms < 1 or spacing <= 0.
GeneratedLevel generateLevel(const GeneratorOptions& options);

/// `generate --textured`: the level of generateLevel plus a glTF overlay with procedural
/// textures, written beside `file`: <stem>.gltf (checkered and noise floors in the rooms,
/// striped corridor floors, coloured emissive wall panels) and its PNGs in <stem>_textures/.
/// Returns the level, whose json names the overlay as a mesh shape; the caller writes it to file.
GeneratedLevel generateTexturedLevel(const GeneratorOptions& options, const std::filesystem::path& file);

/// Pretty-prints JSON text with short objects and arrays kept on one line (the layout of the
/// shipped scenes). Deterministic.
std::string formatSceneJson(const std::string& json);

} // namespace pp
