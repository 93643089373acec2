// `probeplace generate --rooms N --seed S -o level.json [--spacing S] [--json]`:
// writes a seeded station-like level (host/scene/generator.hpp) atomically and
// prints its size and the estimated number of valid grid points.
#include <cstdio>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "core/atomic_file.hpp"
#include "core/errors.hpp"
#include "scene/generator.hpp"

namespace pp::cli {

namespace {
struct GenerateOptions {
    int rooms = 12;
    uint64_t seed = 1;
    float spacing = 0.5f;
    std::string output;
    bool json = false;
    bool textured = false;
};
} // namespace

void addGenerateCommand(CLI::App& app) {
    auto opt = std::make_shared<GenerateOptions>();
    CLI::App* cmd = app.add_subcommand("generate", "write a seeded station-like level for scaling studies");
    cmd->add_option("--rooms", opt->rooms,
                    "number of rooms (60 rooms at spacing 0.5 give about 100,000 valid points)")
        ->capture_default_str();
    cmd->add_option("--seed", opt->seed, "random seed; the same seed gives the same file")
        ->capture_default_str();
    cmd->add_option("--spacing", opt->spacing, "grid spacing written into the level, metres")
        ->capture_default_str();
    cmd->add_option("-o,--output", opt->output, "the scene file to write")->required();
    cmd->add_flag("--json", opt->json, "machine-readable summary on stdout");
    cmd->add_flag("--textured", opt->textured,
                  "also write a glTF overlay with procedural textures (checkers, stripes, noise, coloured "
                  "emissive panels) beside the level: <stem>.gltf and <stem>_textures/");
    cmd->callback([opt]() {
        GeneratorOptions g;
        g.rooms = opt->rooms;
        g.seed = opt->seed;
        g.spacing = opt->spacing;
        GeneratedLevel level = opt->textured ? generateTexturedLevel(g, opt->output) : generateLevel(g);
        try {
            writeFileAtomic(opt->output, level.json);
        } catch (const InputError&) {
            throw;
        } catch (const std::exception& e) {
            throw InputError(opt->output + ": cannot write the level: " + e.what());
        }
        if (opt->json) {
            nlohmann::ordered_json j{
                {"file", opt->output},
                {"rooms", level.rooms},
                {"corridors", level.corridors},
                {"doorways", level.doors},
                {"lights", level.lights},
                {"spacing", opt->spacing},
                {"interior_volume_m3", level.interiorVolume},
                {"estimated_valid_points", (long long)(level.estimatedValidPoints + 0.5)}};
            std::printf("%s\n", j.dump().c_str());
        } else {
            std::printf("%s: %d rooms, %d corridors, %d doorways, %d quad lights; interior %.0f m^3, "
                        "about %lld valid grid points at spacing %g m (interior volume / spacing^3)\n",
                        opt->output.c_str(), level.rooms, level.corridors, level.doors, level.lights,
                        level.interiorVolume, (long long)(level.estimatedValidPoints + 0.5),
                        double(opt->spacing));
        }
    });
}

} // namespace pp::cli
