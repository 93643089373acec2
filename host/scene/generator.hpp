// Seeded station-like levels for scaling studies (`probeplace generate`): rooms
// on a 2-D layout joined by corridors through door openings, warm ceiling
// lights, coloured accent lamps with visible emissive geometry. The output is
// scene JSON that loadScene reads; the same options give the same bytes on
// every platform (own integer-to-number mappings, no std distributions).
#pragma once
#include <cstdint>
#include <string>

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
};

/// Builds a level. Throws InputError when rooms < 1 or spacing <= 0.
GeneratedLevel generateLevel(const GeneratorOptions& options);

/// Pretty-prints JSON text with short objects and arrays kept on one line (the layout of the
/// shipped scenes). Deterministic.
std::string formatSceneJson(const std::string& json);

} // namespace pp
