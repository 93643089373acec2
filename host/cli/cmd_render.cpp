// `probeplace render SCENE.json --at X,Y,Z`: one probe as an EXR, in the
// equirect mapping of docs/design.md — for looking at what the placement looks at.
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "core/bounds.hpp"
#include "core/errors.hpp"
#include "core/file_names.hpp"
#include "core/image.hpp"
#include "grid/validity.hpp"
#include "render/embree_scene.hpp"
#include "render/path_tracer.hpp"
#include "scene/scene_loader.hpp"

namespace pp::cli {

namespace {

struct RenderCommandOptions {
    std::string scene;
    std::string at;
    std::string output = "probe.exr";
    RenderGroup render;
    int threads = 0;
};

glm::vec3 parsePosition(const std::string& s) {
    glm::vec3 p;
    char tail = 0;
    if (std::sscanf(s.c_str(), "%f,%f,%f%c", &p.x, &p.y, &p.z, &tail) != 3 || !coordinateOk(p))
        throw InputError("--at '" + s + "': expected three comma-separated numbers X,Y,Z (metres), " +
                         coordinateExpectation());
    return p;
}

std::string formatVec(const glm::vec3& p) {
    std::string out;
    for (int a = 0; a < 3; ++a) {
        char buf[32];
        const auto r = std::to_chars(buf, buf + sizeof buf, p[a]);
        if (a) out += ",";
        out.append(buf, r.ptr);
    }
    return out;
}

// A position on the grid renders as that grid point's probe (same seed), so a probe of a
// placement run can be looked at again; anywhere else the id is a hash of the position.
uint64_t probeIdAt(const Scene& scene, const glm::vec3& p) {
    try {
        if (const auto k = gridLayout(scene).pointAt(p)) return *k;
    } catch (const InputError&) {
    }
    uint32_t bits[3];
    std::memcpy(bits, &p, sizeof bits);
    return (uint64_t(1) << 63) ^ (uint64_t(bits[0]) << 32) ^ (uint64_t(bits[1]) << 16) ^ bits[2];
}

void run(const RenderCommandOptions& opt) {
    const glm::vec3 at = parsePosition(opt.at);
    if (lowerExtension(opt.output) != ".exr")
        throw InputError("--output '" + opt.output +
                         "': expected a file name ending in .exr (an OpenEXR image)");
    opt.render.validate();
    checkOption("--threads", opt.threads, ranges::threads);
    const Scene scene = loadScene(opt.scene);
    if (opt.render.strictTextures) requireTextures(scene);
    RenderSettings rs = scene.render;
    opt.render.apply(rs);
    RenderOptions ro = renderOptionsFrom(rs);
    ro.threads = opt.threads;
    ro.progress = true;

    const EmbreeScene embree(scene);
    const PointState state = pointState(scene, embree, at);
    if (state != PointState::Valid)
        std::fprintf(stderr,
                     "probeplace: warning: --at %s is not a valid probe position (%s); rendering it anyway\n",
                     formatVec(at).c_str(), stateName(state));
    const ProbeRenderer renderer(scene, embree);
    const uint64_t id = probeIdAt(scene, at);
    RenderStats stats;
    const PlanarImage img = renderer.renderOne(at, id, ro, &stats);
    writeProbeExr(opt.output, img,
                  {{"scene", scene.name},
                   {"position", formatVec(at)},
                   {"resolution", std::to_string(ro.width) + "x" + std::to_string(ro.height)},
                   {"spp", std::to_string(ro.spp)},
                   {"bounces", std::to_string(ro.bounces)},
                   {"seed", std::to_string(ro.seed)},
                   {"probe_id", std::to_string(id)},
                   {"renderer", "path tracer, NEE + MIS, Lambert; see docs/renderer.md"}});
    std::printf(
        "wrote %s: %dx%d, %d spp, %d bounces, seed %llu, at (%s); %zu triangles, %.2f Mrays in %.2f s\n",
        opt.output.c_str(), ro.width, ro.height, ro.spp, ro.bounces, (unsigned long long)ro.seed,
        formatVec(at).c_str(), embree.triangleCount(), stats.rays * 1e-6, stats.seconds);
    if (stats.nonFiniteSamples)
        std::printf("dropped %llu NaN/Inf path samples\n", (unsigned long long)stats.nonFiniteSamples);
}

} // namespace

void addRenderCommand(CLI::App& app) {
    auto opt = std::make_shared<RenderCommandOptions>();
    auto* cmd = app.add_subcommand(
        "render", "Render one probe at a position to an EXR (the equirect mapping of docs/design.md)");
    cmd->add_option("scene", opt->scene, "scene file (JSON)")->required();
    cmd->add_option("--at", opt->at, "probe position X,Y,Z in metres")->required();
    cmd->add_option("-o,--output", opt->output, "output EXR")->capture_default_str();
    opt->render.add(*cmd, false);
    cmd->add_option("--threads", opt->threads, "worker threads, 0 = all cores")->capture_default_str();
    cmd->callback([opt] { run(*opt); });
}

} // namespace pp::cli
