// bench_bake PROBES.json REFDIR [--spp 2,4,8,16,32] [--resolution 512x256] [--csv FILE]
//            [--suns-apart 1|0] [--stratify 1|0] [--emission-apart 1|0] [--quality high|balanced|fast]
//            [--stratify-paths 1|0] [--emission-spp N] [--refs2 DIR] [--dump DIR]:
// the bake of docs/benchmarks.md, "The bake". For every probe of a probes.json (a run of the
// scene it names; the embedded station when it names that) whose 1024-spp reference
// REFDIR/ref_<id>.exr exists, bakes the probe as `place` does (seed from the position, the
// scene's bake bounces) at each spp, with and without Open Image Denoise, and prints per spp and
// mode: the relative L2 to the reference, ΔΩ-weighted over RGB, of the raw map and after the
// evaluation's 32x16 reduction and cos^8 prefilter (mean and max over the probes), the largest
// deviation of a cube face's mean radiance from the undenoised bake's and from the reference's,
// and the seconds per probe, wall and CPU (CPU/2 is what 2 idle cores would take; the machine
// may be shared). The references are rendered apart (`probeplace render --spp 1024 --seed 7`,
// another seed than any bake's), see docs/benchmarks.md. --suns-apart, --stratify,
// --stratify-paths, --emission-spp, --emission-apart and --quality: the renderer's
// RenderOptions::sunsApart, ::stratifyPixels, ::stratifyPaths and ::emissionSpp, denoiseBake's
// emissionApart and OIDN's quality (the bake's by default). --refs2: a
// second reference per probe (DIR/ref_<id>.exr, another seed); where it exists the reference is
// the mean of both, and the two references' mutual relative L2 is printed per probe (their own
// noise: each carries about 1/√2 of it).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/denoiser.hpp"
#include "core/image.hpp"
#include "evaluate/error.hpp"
#include "output/bake.hpp"
#include "render/embree_scene.hpp"
#include "render/path_tracer.hpp"
#include "scene/scene_loader.hpp"

using namespace pp;
using Clock = std::chrono::steady_clock;

namespace {

double cpuSeconds() {
    timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

struct Timer {
    Clock::time_point wall0 = Clock::now();
    double cpu0 = cpuSeconds();
    double wall() const { return std::chrono::duration<double>(Clock::now() - wall0).count(); }
    double cpu() const { return cpuSeconds() - cpu0; }
};

std::vector<float> prefiltered(const PlanarImage& img) {
    std::vector<float> reduced(EvalFloats), out(EvalFloats);
    reduceProbe(img.pixels.data(), img.width, img.height, reduced.data());
    prefilterMap(reduced.data(), out.data());
    return out;
}

// The largest relative deviation of a face's mean (luminance) of a from b's.
double faceDeviation(const PlanarImage& a, const PlanarImage& b) {
    const auto fa = cubeFaceMeans(a), fb = cubeFaceMeans(b);
    double worst = 0;
    for (size_t f = 0; f < 6; ++f) {
        const double ya = 0.2126 * fa[f].x + 0.7152 * fa[f].y + 0.0722 * fa[f].z;
        const double yb = 0.2126 * fb[f].x + 0.7152 * fb[f].y + 0.0722 * fb[f].z;
        if (yb > 0) worst = std::max(worst, std::fabs(ya - yb) / yb);
    }
    return worst;
}

// raw; OIDN alone; OIDN with the low frequencies given back (what the bake writes)
constexpr size_t kModes = 3;
const char* kModeNames[kModes] = {"no", "OIDN only", "yes (bake)"};

struct Row {
    std::vector<double> raw, pre, faceVsUndenoised, faceVsReference, wall, cpu;
};

double mean(const std::vector<double>& v) {
    double s = 0;
    for (double x : v)
        s += x;
    return v.empty() ? 0 : s / double(v.size());
}
double maxOf(const std::vector<double>& v) {
    return v.empty() ? 0 : *std::max_element(v.begin(), v.end());
}

} // namespace

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr,
                     "usage: bench_bake PROBES.json REFDIR [--spp 2,4,8,16,32] [--resolution 512x256] "
                     "[--csv FILE]\n");
        return 2;
    }
    const std::filesystem::path probesFile = argv[1], refDir = argv[2];
    std::vector<int> spps{2, 4, 8, 16, 32};
    int W = 512, H = 256;
    std::string csv;
    std::filesystem::path refDir2, dump;
    // The bake's own options (bakeRenderOptions); the flags below change its sampling.
    RenderOptions sampling = bakeRenderOptions(BakeSettings{});
    bool emissionApart = kBakeEmissionApart;
    DenoiseQuality quality = kBakeDenoiseQuality;
    for (int a = 3; a + 1 < argc; a += 2) {
        const std::string k = argv[a], v = argv[a + 1];
        if (k == "--spp") {
            spps.clear();
            std::stringstream ss(v);
            for (std::string t; std::getline(ss, t, ',');)
                spps.push_back(std::stoi(t));
        } else if (k == "--resolution") {
            std::sscanf(v.c_str(), "%dx%d", &W, &H);
        } else if (k == "--csv") {
            csv = v;
        } else if (k == "--emission-apart") {
            emissionApart = v != "0";
        } else if (k == "--stratify") {
            sampling.stratifyPixels = v != "0";
        } else if (k == "--emission-spp") {
            sampling.emissionSpp = std::stoi(v);
        } else if (k == "--stratify-paths") {
            sampling.stratifyPaths = v != "0";
        } else if (k == "--suns-apart") {
            sampling.sunsApart = v != "0";
        } else if (k == "--quality") {
            quality = v == "fast"       ? DenoiseQuality::Fast
                      : v == "balanced" ? DenoiseQuality::Balanced
                                        : DenoiseQuality::High;
        } else if (k == "--dump") {
            dump = v;
        } else if (k == "--refs2") {
            refDir2 = v;
        }
    }
    const nlohmann::json j = nlohmann::json::parse(std::ifstream(probesFile));
    const std::string sceneName = j["scene"]["name"];
    const Scene scene = j["scene"].contains("file")
                            ? loadScene(probesFile.parent_path() / j["scene"]["file"].get<std::string>())
                            : loadEmbeddedScene(sceneName);
    const EmbreeScene embree(scene);
    const ProbeRenderer renderer(scene, embree);
    std::string why;
    const Denoiser* denoiser = Denoiser::get(&why);
    if (!denoiser) std::fprintf(stderr, "bench_bake: no denoiser (%s); only raw rows\n", why.c_str());

    const BakeSettings bake = bakeSettingsFrom(scene.render);
    sampling.width = W;
    sampling.height = H;
    sampling.bounces = bake.bounces;
    sampling.seed = bake.seed;
    std::vector<Row> rows(spps.size() * kModes); // [spp][mode]
    size_t probes = 0;
    for (const auto& p : j["probes"]) {
        const int id = p["id"];
        const std::filesystem::path refFile = refDir / ("ref_" + std::to_string(id) + ".exr");
        if (!std::filesystem::exists(refFile)) continue;
        PlanarImage ref = readImage(refFile);
        if (ref.width != W || ref.height != H) {
            std::fprintf(stderr, "bench_bake: %s is %dx%d, expected %dx%d\n", refFile.c_str(), ref.width,
                         ref.height, W, H);
            return 2;
        }
        const std::filesystem::path refFile2 = refDir2 / ("ref_" + std::to_string(id) + ".exr");
        if (!refDir2.empty() && std::filesystem::exists(refFile2)) {
            const PlanarImage ref2 = readImage(refFile2);
            if (ref2.width == W && ref2.height == H) {
                std::printf("bench_bake: probe %d: references' mutual rel. L2 %.4f; the mean of both is "
                            "the reference\n",
                            id, relativeL2(ref2.pixels.data(), ref.pixels.data(), W, H));
                for (size_t k = 0; k < ref.pixels.size(); ++k)
                    ref.pixels[k] = 0.5f * (ref.pixels[k] + ref2.pixels[k]);
            }
        }
        const std::vector<float> refPre = prefiltered(ref);
        const glm::vec3 pos(p["position"][0].get<float>(), p["position"][1].get<float>(),
                            p["position"][2].get<float>());
        ++probes;
        for (size_t s = 0; s < spps.size(); ++s) {
            RenderOptions o = sampling;
            o.spp = spps[s];
            // One render with the auxiliary images (the colour has renderOne's bits): the raw
            // row; then the filter alone, and the filter with the low frequencies given back (the
            // bake, bakeOne). Seconds: the render for the raw row, render + filter + fix else.
            const Timer render;
            ProbeRenderer::Aux aux;
            const uint64_t probeId = bakeProbeId(pos);
            const PlanarImage raw = renderer.renderWithAux(pos, probeId, o, aux);
            const double rawWall = render.wall(), rawCpu = render.cpu();
            auto record = [&](Row& r, const PlanarImage& img, double wall, double cpu) {
                r.raw.push_back(relativeL2(img.pixels.data(), ref.pixels.data(), W, H));
                const std::vector<float> pre = prefiltered(img);
                r.pre.push_back(relativeL2(pre.data(), refPre.data(), EvalWidth, EvalHeight));
                r.faceVsUndenoised.push_back(faceDeviation(img, raw));
                r.faceVsReference.push_back(faceDeviation(img, ref));
                r.wall.push_back(wall);
                r.cpu.push_back(cpu);
                size_t bad = 0;
                for (float v : img.pixels)
                    bad += !std::isfinite(v) || v < 0;
                if (bad)
                    std::fprintf(stderr, "bench_bake: probe %d at %d spp: %zu NaN or negative\n", id, o.spp,
                                 bad);
            };
            record(rows[kModes * s], raw, rawWall, rawCpu);
            if (!denoiser) continue;
            const Timer t;
            const PlanarImage filtered = denoiseBake(*denoiser, raw, aux, emissionApart, quality, false);
            record(rows[kModes * s + 1], filtered, rawWall + t.wall(), rawCpu + t.cpu());
            const Timer t2;
            const PlanarImage den = denoiseBake(*denoiser, raw, aux, emissionApart, quality);
            record(rows[kModes * s + 2], den, rawWall + t2.wall(), rawCpu + t2.cpu());
            if (!dump.empty()) { // planar float32 images, for a look at where the error lies
                auto write = [&](const char* what, const PlanarImage& img) {
                    std::ofstream f(
                        dump / (std::to_string(id) + "_" + std::to_string(o.spp) + "_" + what + ".f32"),
                        std::ios::binary);
                    f.write(reinterpret_cast<const char*>(img.pixels.data()),
                            std::streamsize(img.pixels.size() * sizeof(float)));
                };
                write("raw", raw);
                write("bake", den);
                write("ref", ref);
                write("albedo", aux.albedo);
            }
        }
        std::fprintf(stderr, "bench_bake: probe %d done\n", id);
    }
    std::printf("bench_bake: %s, %zu probes with a reference in %s, %dx%d, %d bounce(s), suns apart %d, "
                "stratified %d, "
                "paths stratified %d, emission spp %d, emission apart %d, denoiser %s, quality %d\n",
                sceneName.c_str(), probes, refDir.c_str(), W, H, bake.bounces, int(sampling.sunsApart),
                int(sampling.stratifyPixels), int(sampling.stratifyPaths), sampling.emissionSpp,
                int(emissionApart), denoiser ? denoiser->description().c_str() : "none", int(quality));
    std::printf(
        "| spp | denoised | rel. L2 raw: mean, max | rel. L2 cos^8: mean, max | face mean vs undenoised: "
        "max | face mean vs reference: max | s per probe: wall, CPU/2 |\n|---|---|---|---|---|---|---|\n");
    std::ofstream out;
    if (!csv.empty()) {
        out.open(csv);
        out << "spp,denoised,probe_index,rel_l2_raw,rel_l2_prefiltered,face_vs_undenoised,face_vs_reference,"
               "wall_s,"
               "cpu_s\n";
    }
    for (size_t s = 0; s < spps.size(); ++s)
        for (size_t d = 0; d < kModes; ++d) {
            const Row& r = rows[kModes * s + d];
            if (r.raw.empty()) continue;
            std::printf("| %d | %s | %.3f, %.3f | %.4f, %.4f | %.2f %% | %.2f %% | %.2f, %.2f |\n", spps[s],
                        kModeNames[d], mean(r.raw), maxOf(r.raw), mean(r.pre), maxOf(r.pre),
                        100 * maxOf(r.faceVsUndenoised), 100 * maxOf(r.faceVsReference), mean(r.wall),
                        mean(r.cpu) / 2);
            if (out)
                for (size_t k = 0; k < r.raw.size(); ++k)
                    out << spps[s] << "," << d << "," << k << "," << r.raw[k] << "," << r.pre[k] << ","
                        << r.faceVsUndenoised[k] << "," << r.faceVsReference[k] << "," << r.wall[k] << ","
                        << r.cpu[k] << "\n";
        }
    return 0;
}
