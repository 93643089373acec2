// The preview's orchestrator; see preview.hpp.
#include "preview/preview.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/image.hpp"
#include "preview/image_diff.hpp"
#include "render/embree_scene.hpp"

namespace pp {

namespace {
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

std::string roughnessTag(float r) {
    char b[32];
    std::snprintf(b, sizeof b, "r%.2f", double(r));
    return b;
}
} // namespace

ImageError imageError(const ViewImages& v, size_t r, size_t set, LobeModel model, float coat, float heatScale,
                      int block, std::vector<unsigned char>* heatPng) {
    const std::vector<float>& S = v.probes[set][r][size_t(model)];
    ImageError e;
    e.reflectionL2 =
        relativeL2(blockMean(S, v.width, v.height, block), blockMean(v.truth[r], v.width, v.height, block));
    const std::vector<float> img = composite(v.diffuse, S, coat),
                             ref = composite(v.diffuse, v.truth[r], coat);
    std::vector<unsigned char> heat = heatMap(img, ref, v.width, v.height, block, heatScale, &e.heatMean);
    if (heatPng) *heatPng = std::move(heat);
    return e;
}

double truthNoise(const ViewImages& v, size_t r, int block, int spp) {
    if (v.truthEven.empty() || spp < 2) return 0.0;
    const std::vector<float> e = blockMean(v.truthEven[r], v.width, v.height, block),
                             o = blockMean(v.truthOdd[r], v.width, v.height, block),
                             t = blockMean(v.truth[r], v.width, v.height, block);
    // Var(even − odd) = σ²(1/nEven + 1/nOdd) and Var(truth) = σ²/spp.
    const double nEven = double((spp + 1) / 2), nOdd = double(spp / 2);
    const double factor = std::sqrt((1.0 / spp) / (1.0 / nEven + 1.0 / nOdd));
    double d2 = 0, t2 = 0;
    for (size_t k = 0; k < t.size(); ++k) {
        d2 += double(e[k] - o[k]) * double(e[k] - o[k]);
        t2 += double(t[k]) * double(t[k]);
    }
    return t2 > 0 ? factor * std::sqrt(d2 / t2) : 0.0;
}

PreviewReport runPreview(const Scene& scene, const EmbreeScene& embree, const ProbeRenderer& renderer,
                         const std::vector<ProbeSetSpec>& sets, const std::vector<Camera>& cameras,
                         const PreviewSettings& s, const std::filesystem::path& out) {
    PreviewReport rep;
    rep.sceneName = scene.name;
    rep.view = s.view;
    rep.coat = s.coat;
    // Step 1: every set's maps and their box-fixed prefilters.
    auto t = Clock::now();
    std::vector<EngineLookup> lookups;
    for (const ProbeSetSpec& set : sets) {
        size_t rendered = 0;
        MapSettings ms = s.maps;
        ms.roughness = s.view.roughness;
        lookups.push_back(buildLookup(set, renderer, embree, ms, &rendered));
        rep.renderedMaps += rendered;
        rep.sets.push_back(set.name);
        rep.setSizes.push_back(set.positions.size());
    }
    std::vector<const EngineLookup*> ptrs;
    for (const auto& l : lookups)
        ptrs.push_back(&l);
    rep.mapSeconds = since(t);

    // Step 2: each view, its PNGs and its errors.
    t = Clock::now();
    const std::filesystem::path dir = out / "preview";
    std::filesystem::create_directories(dir);
    for (size_t v = 0; v < cameras.size(); ++v) {
        const auto tv = Clock::now();
        ViewSettings vs = s.view;
        vs.seed = s.view.seed ^ (0x9e37ull * (v + 1));
        const ViewImages img = renderView(renderer, embree, cameras[v], ptrs, vs);
        PreviewView pv;
        pv.camera = cameras[v];
        for (float f : img.surface)
            pv.surfaceShare += f;
        pv.surfaceShare /= double(std::max<size_t>(1, img.surface.size()));
        const std::string stem = "v" + std::to_string(v) + "_";
        for (size_t r = 0; r < vs.roughness.size(); ++r) {
            PreviewImages pi;
            pi.roughness = vs.roughness[r];
            const std::string tag = stem + roughnessTag(pi.roughness);
            const std::vector<float> truth = composite(img.diffuse, img.truth[r], s.coat);
            const float exposure = viewExposure(truth, img.width, img.height);
            pi.truth = "preview/" + tag + "_truth.png";
            pi.noiseFloor = truthNoise(img, r, s.block, vs.spp);
            writeRgb8(out / pi.truth, img.width, img.height, toneMap(truth, img.width, img.height, exposure));
            for (size_t k = 0; k < sets.size(); ++k) {
                std::array<std::string, 2> probe, heat;
                std::array<ImageError, 2> err;
                for (LobeModel m : AllLobeModels) {
                    const size_t mi = size_t(m);
                    const std::string name = tag + "_" + sets[k].name + "_" + lobeModelName(m);
                    probe[mi] = "preview/" + name + ".png";
                    heat[mi] = "preview/" + name + "_heat.png";
                    std::vector<unsigned char> heatPng;
                    err[mi] = imageError(img, r, k, m, s.coat, s.heatScale, s.block, &heatPng);
                    writeRgb8(out / probe[mi], img.width, img.height,
                              toneMap(composite(img.diffuse, img.probes[k][r][mi], s.coat), img.width,
                                      img.height, exposure));
                    writeRgb8(out / heat[mi], img.width, img.height, heatPng);
                }
                pi.probes.push_back(probe);
                pi.heat.push_back(heat);
                pi.error.push_back(err);
            }
            pv.images.push_back(std::move(pi));
        }
        pv.seconds = since(tv);
        rep.views.push_back(std::move(pv));
    }
    rep.viewSeconds = since(t);
    return rep;
}

} // namespace pp
