// `probeplace export PROBES.json --format godot|unity|gltf|blender[,...] [-o PATH] [--scene SCENE.json]`:
// a placement into the engines (docs/export.md). The scene supplies the level's triangles (glTF)
// and the test for Godot's `interior`; without one the probes are exported alone.
#include <cstdio>
#include <fstream>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "core/embedded.hpp"
#include "output/export.hpp"
#include "scene/scene_loader.hpp"

namespace pp::cli {
namespace {

struct ExportCommand {
    std::string probes, formats, out, scene;
};

std::string fileText(const std::filesystem::path& p) {
    std::ifstream f(p, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

/// --scene, else probes.json's scene.file, else the embedded scene whose text has the file's hash.
/// A scene whose text no longer has the recorded hash is used with a warning: its geometry may
/// have moved since the placement.
std::optional<Scene> sceneFor(const ExportCommand& c, const ProbesFile& f) {
    std::filesystem::path file = c.scene;
    if (file.empty() && !f.sceneFile.empty()) {
        file = f.folder() / f.sceneFile;
        if (!std::filesystem::exists(file)) {
            std::fprintf(stderr,
                         "probeplace: warning: %s: scene.file %s not found; exporting the probes alone\n",
                         c.probes.c_str(), file.string().c_str());
            return std::nullopt;
        }
    }
    if (!file.empty()) {
        if (!f.sceneHash.empty() && textHash(fileText(file)) != f.sceneHash)
            std::fprintf(stderr,
                         "probeplace: warning: %s changed since %s was written (scene.hash differs)\n",
                         file.string().c_str(), c.probes.c_str());
        return loadScene(file);
    }
    const auto& embedded = embeddedScenes();
    auto it = embedded.find(f.sceneName + ".json");
    if (it != embedded.end() && textHash(it->second) == f.sceneHash) return loadEmbeddedScene(f.sceneName);
    std::fprintf(stderr, "probeplace: note: no scene for '%s' (give --scene); exporting the probes alone\n",
                 f.sceneName.c_str());
    return std::nullopt;
}

void run(const ExportCommand& c) {
    const std::vector<ExportFormat> formats = parseExportFormats(c.formats, "--format");
    const ProbesFile f = readProbesFile(c.probes);
    const std::optional<Scene> scene = sceneFor(c, f);
    for (ExportFormat format : formats) {
        // One format: -o is the file. Several: -o is a folder holding each under its usual name.
        std::filesystem::path out = c.out.empty() ? f.folder() / exportFileName(format)
                                    : formats.size() == 1
                                        ? std::filesystem::path(c.out)
                                        : std::filesystem::path(c.out) / exportFileName(format);
        for (const auto& written : exportProbes(format, f, scene ? &*scene : nullptr, out))
            std::printf("%s\n", written.string().c_str());
    }
}

} // namespace

void addExportCommand(CLI::App& app) {
    auto* cmd =
        app.add_subcommand("export", "Write probes.json for an engine: Godot, Unity, glTF or Blender");
    auto c = std::make_shared<ExportCommand>();
    cmd->add_option("PROBES", c->probes, "a probes.json written by probeplace place")->required();
    cmd->add_option("--format", c->formats, "godot, unity, gltf or blender; several separated by commas")
        ->required();
    cmd->add_option("-o,--output", c->out,
                    "output file (several formats: a folder); default beside probes.json: probes.tscn, "
                    "probes.prefab, level.gltf, probeplace_blender.py");
    cmd->add_option("--scene", c->scene, "the scene placed (default: scene.file of probes.json)");
    cmd->callback([c] { run(*c); });
}

} // namespace pp::cli
