// Numerical report (issue 5, item 4): how far the float32 OpenCL kernels are
// from their float64 twins on real probe data, and whether that changes what
// the method decides. Prints markdown tables; never fails for a difference.
//
//   build/bench_numerics [--device SEL] [--probes N] [--only kernels|scenes] [--scenes a,b,...]
//
// Kernels, on probes of the station (N valid points in grid order by stride,
// rendered at 64x32 with the scene's spp; advection on every valid point's
// features at 32x16, 1 spp):
//   features   computeFeatures(device) against featuresTwin (float64);
//   distances  DistanceEngine::compute(device) against emdLinearTwin /
//              emdCircularTwin / fftDistanceTwin on the same float features,
//              every pair of the N probes;
//   advection  advect(device) against advect(reference) on the same light.
// Scenes: pp::place() with the device and with "reference" (bake off, each
// scene's settings, probes reduced to 32x16 at 1 spp where the scene asks for
// more than 32x16), compared on end cells and final probes.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numeric>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "device/device.hpp"
#include "features/features.hpp"
#include "grid/validity.hpp"
#include "match/distances.hpp"
#include "place/pipeline.hpp"
#include "render/embree_scene.hpp"
#include "render/path_tracer.hpp"
#include "scene/scene_loader.hpp"
#include "trace/advect.hpp"

using namespace pp;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

/// Max and mean of a stream of non-negative errors.
struct Acc {
    double max = 0, sum = 0;
    size_t n = 0;
    void add(double e) {
        if (!std::isfinite(e)) e = std::numeric_limits<double>::infinity();
        max = std::max(max, e);
        sum += e;
        ++n;
    }
    double mean() const { return n ? sum / n : 0.0; }
};

void row(const char* quantity, const char* definition, const Acc& a) {
    std::printf("| %s | %s | %zu | %.3g | %.3g |\n", quantity, definition, a.n, a.max, a.mean());
}

/// Linear EMD of float64 histograms (for the twin-vs-device histogram distance).
double emdLinear(const std::vector<double>& a, const float* b, double width) {
    double ca = 0, cb = 0, d = 0;
    for (size_t k = 0; k < a.size(); ++k) {
        ca += a[k], cb += b[k];
        d += std::abs(ca - cb);
    }
    return d * width;
}

double emdCircular(const std::vector<double>& a, const float* b, double width) {
    std::vector<double> D(a.size());
    double ca = 0, cb = 0;
    for (size_t k = 0; k < a.size(); ++k) {
        ca += a[k], cb += b[k];
        D[k] = ca - cb;
    }
    std::vector<double> s = D;
    std::nth_element(s.begin(), s.begin() + s.size() / 2, s.end());
    const double med = s[s.size() / 2];
    double d = 0;
    for (double v : D)
        d += std::abs(v - med);
    return d * width;
}

struct StationProbes {
    Scene scene;
    std::vector<float> pixels; ///< planar, probe k at k * 3 * W * H
    int W = 64, H = 32;
    size_t n = 0;
};

void kernels(const std::string& selector, size_t nProbes) {
    auto dev = Device::open(selector);
    auto ref = Device::open("reference");
    const auto t0 = Clock::now();
    Scene scene = loadEmbeddedScene("station");
    const EmbreeScene embree(scene);
    const Grid grid = buildGrid(scene, embree);
    std::vector<uint32_t> valid;
    for (size_t k = 0; k < grid.size(); ++k)
        if (grid.valid(k)) valid.push_back(uint32_t(k));
    const ProbeRenderer renderer(scene, embree);

    // N probes at 64x32, the station's spp, stride over the valid points in grid order.
    RenderOptions ro = renderOptionsFrom(scene.render);
    ro.width = 64, ro.height = 32;
    const int W = ro.width, H = ro.height;
    const size_t n = std::min(nProbes, valid.size());
    std::vector<glm::vec3> pos(n);
    std::vector<uint64_t> ids(n);
    for (size_t k = 0; k < n; ++k) {
        ids[k] = valid[k * valid.size() / n];
        pos[k] = grid.position(ids[k]);
    }
    std::vector<float> px(n * 3 * W * H);
    renderer.render(pos, ids, ro, px.data());
    const double renderS = since(t0);

    std::printf("## Kernels: float32 device against the float64 twins\n\n");
    std::printf(
        "device: %s; station, %zu of %zu valid points (stride in grid order), %dx%d, %d spp, %d bounce(s) "
        "(render %.1f s)\n\n",
        dev->description().c_str(), n, valid.size(), W, H, ro.spp, ro.bounces, renderS);

    // Features.
    FeatureSet fsd;
    fsd.resize(n);
    computeFeatures(*dev, px.data(), n, W, H, fsd);
    const FeatureSettings& s = fsd.settings;
    Acc fVec, flux, lumBin, hueBin, fftAbs, lumEmd, hueEmd, fftDist;
    const std::vector<float> w = fftWeights(s.fftOrder, MatchSettings{}.fftWeightBase);
    size_t lumMass = 0;
    for (size_t k = 0; k < n; ++k) {
        const FeatureTwin t = featuresTwin(px.data() + k * 3 * W * H, W, H, s);
        const float* L = &fsd.light[4 * k];
        const double phi = t.light[3];
        const double dv = std::sqrt(std::pow(L[0] - t.light[0], 2) + std::pow(L[1] - t.light[1], 2) +
                                    std::pow(L[2] - t.light[2], 2));
        fVec.add(phi > 0 ? dv / phi : dv);
        flux.add(phi > 0 ? std::abs(L[3] - phi) / phi : std::abs(L[3]));
        for (int b = 0; b < s.lumBins; ++b)
            lumBin.add(std::abs(fsd.lumOf(k)[b] - t.lum[b]));
        for (int b = 0; b < s.hueBins; ++b)
            hueBin.add(std::abs(fsd.hueOf(k)[b] - t.hue[b]));
        double fd = 0;
        for (int c = 0; c < s.fftCount(); ++c) {
            const double d = fsd.fftOf(k)[c] - t.fft[c];
            fftAbs.add(std::abs(d));
            fd += d * d * w[c];
        }
        fftDist.add(fd);
        lumEmd.add(emdLinear(t.lum, fsd.lumOf(k), s.lumBinWidth()));
        hueEmd.add(emdCircular(t.hue, fsd.hueOf(k), s.hueBinWidth()));
        lumMass += t.lum[0] > 0.5;
    }
    std::printf("### Features (computeFeatures on the device against featuresTwin)\n\n");
    std::printf("| quantity | error (definition) | values | max | mean |\n|---|---|---:|---:|---:|\n");
    row("light vector f", "abs(f - f64) / flux64 (vector norm)", fVec);
    row("flux sum Y dOmega", "abs(flux - flux64) / flux64", flux);
    row("luminance histogram bin", "absolute (unit mass)", lumBin);
    row("hue histogram bin", "absolute (unit mass)", hueBin);
    row("FFT magnitude", "absolute (DC = 1)", fftAbs);
    row("luminance histogram, EMD to twin", "stops", lumEmd);
    row("hue histogram, EMD to twin", "degrees", hueEmd);
    row("FFT magnitudes, d_F to twin", "sum (a - a64)^2 c^M", fftDist);
    std::printf("\n");

    // Distances: every pair, on the device's float features.
    std::vector<IndexPair> pairs;
    for (uint32_t a = 0; a < n; ++a)
        for (uint32_t b = a + 1; b < n; ++b)
            pairs.push_back({a, b});
    MatchSettings ms;
    DistanceEngine de(dev, fsd, ms);
    const PairDistances pd = de.compute(pairs, true);
    Acc lumRel, hueRel, fftRel, lumA, hueA, fftA;
    size_t flipL = 0, flipH = 0, flipF = 0, flipD = 0, matches = 0;
    double minTwin[3] = {1e300, 1e300, 1e300};
    for (size_t p = 0; p < pairs.size(); ++p) {
        const auto [a, b] = pairs[p];
        const double tl = emdLinearTwin(fsd.lumOf(a), fsd.lumOf(b), s.lumBins, s.lumBinWidth());
        const double th = emdCircularTwin(fsd.hueOf(a), fsd.hueOf(b), s.hueBins, s.hueBinWidth());
        const double tf = fftDistanceTwin(fsd.fftOf(a), fsd.fftOf(b), w);
        minTwin[0] = std::min(minTwin[0], tl), minTwin[1] = std::min(minTwin[1], th),
        minTwin[2] = std::min(minTwin[2], tf);
        lumRel.add(std::abs(pd.lum[p] - tl) / std::max(1e-6, std::abs(tl)));
        hueRel.add(std::abs(pd.hue[p] - th) / std::max(1e-6, std::abs(th)));
        fftRel.add(std::abs(pd.fft[p] - tf) / std::max(1e-6, std::abs(tf)));
        lumA.add(std::abs(pd.lum[p] - tl));
        hueA.add(std::abs(pd.hue[p] - th));
        fftA.add(std::abs(pd.fft[p] - tf));
        const bool ml = pd.lum[p] <= ms.tauLum, mh = pd.hue[p] <= ms.tauHue, mf = pd.fft[p] <= ms.tauFft;
        const bool tml = tl <= ms.tauLum, tmh = th <= ms.tauHue, tmf = tf <= ms.tauFft;
        flipL += ml != tml, flipH += mh != tmh, flipF += mf != tmf;
        flipD += (ml && mh && mf) != (tml && tmh && tmf);
        matches += tml && tmh && tmf;
    }
    std::printf(
        "### Distances (DistanceEngine on the device against the float64 twins, same float features)\n\n");
    std::printf(
        "%zu pairs (all pairs of the %zu probes); smallest twin distance: d_L %.3g stops, d_H %.3g deg, "
        "d_F %.3g; %zu pairs match at the default thresholds.\n\n",
        pairs.size(), n, minTwin[0], minTwin[1], minTwin[2], matches);
    std::printf(
        "| distance | relative error abs(d - d64) / max(1e-6, abs(d64)): max | mean | absolute error: max | "
        "mean | pairs whose decision d <= tau flips |\n|---|---:|---:|---:|---:|---:|\n");
    std::printf("| d_L luminance EMD (stops) | %.3g | %.3g | %.3g | %.3g | %zu |\n", lumRel.max,
                lumRel.mean(), lumA.max, lumA.mean(), flipL);
    std::printf("| d_H hue EMD (degrees) | %.3g | %.3g | %.3g | %.3g | %zu |\n", hueRel.max, hueRel.mean(),
                hueA.max, hueA.mean(), flipH);
    std::printf("| d_F FFT distance | %.3g | %.3g | %.3g | %.3g | %zu |\n", fftRel.max, fftRel.mean(),
                fftA.max, fftA.mean(), flipF);
    std::printf("| match (all three) | | | | | %zu |\n\n", flipD);

    // Advection: every valid point's features at 32x16, 1 spp, on the device; both runs get the same light.
    const auto ta = Clock::now();
    RenderOptions rs = renderOptionsFrom(scene.render);
    rs.width = 32, rs.height = 16, rs.spp = 1;
    FeatureSet all;
    all.resize(valid.size());
    const size_t batch = 1024;
    std::vector<float> bpx(batch * 3 * 32 * 16);
    for (size_t start = 0; start < valid.size(); start += batch) {
        const size_t m = std::min(batch, valid.size() - start);
        std::vector<glm::vec3> p(m);
        std::vector<uint64_t> id(m);
        for (size_t k = 0; k < m; ++k)
            id[k] = valid[start + k], p[k] = grid.position(id[k]);
        renderer.render(p, id, rs, bpx.data());
        computeFeatures(*dev, bpx.data(), m, 32, 16, all, start);
    }
    FieldGrid fg;
    fg.nx = grid.dims.x, fg.ny = grid.dims.y, fg.nz = grid.dims.z;
    fg.valid.assign(fg.size(), 0);
    std::vector<float> light(4 * fg.size(), 0.0f);
    for (size_t v = 0; v < valid.size(); ++v) {
        fg.valid[valid[v]] = 1;
        std::copy_n(&all.light[4 * v], 4, &light[4 * size_t(valid[v])]);
    }
    std::printf(
        "### Advection (advect on the device against the reference, the same light of %zu points, 32x16, "
        "1 spp; light from the device's features; render and features %.1f s)\n\n",
        valid.size(), since(ta));
    std::printf(
        "| h (cells) | particles with the same end cell | same termination | steps, abs difference: max "
        "/ mean | where end cells differ: distance in cells, max | distinct end cells dev / ref |\n"
        "|---:|---:|---:|---:|---:|---:|\n");
    for (float h : {0.25f, 0.5f, 1.0f}) {
        AdvectSettings as;
        as.step = h;
        const AdvectResult ad = advect(*dev, fg, light, valid, as);
        const AdvectResult ar = advect(*ref, fg, light, valid, as);
        size_t sameEnd = 0, sameReason = 0;
        Acc stepDiff, endDist;
        for (size_t v = 0; v < valid.size(); ++v) {
            sameEnd += ad.endCell[v] == ar.endCell[v];
            sameReason += ad.reason[v] == ar.reason[v];
            stepDiff.add(std::abs(double(ad.steps[v]) - double(ar.steps[v])));
            if (ad.endCell[v] != ar.endCell[v])
                endDist.add(glm::length(glm::vec3(grid.coords(ad.endCell[v]) - grid.coords(ar.endCell[v]))));
        }
        const std::set<uint32_t> endsD(ad.endCell.begin(), ad.endCell.end()),
            endsR(ar.endCell.begin(), ar.endCell.end());
        std::printf("| %.2g%s | %zu of %zu (%.3f %%) | %zu | %.0f / %.3g | %.3g | %zu / %zu |\n", h,
                    h == AdvectSettings{}.step ? " (default)" : "", sameEnd, valid.size(),
                    100.0 * sameEnd / valid.size(), sameReason, stepDiff.max, stepDiff.mean(), endDist.max,
                    endsD.size(), endsR.size());
    }
    std::printf("\n");
}

/// A scene whose mesh lives in ../shared/scenes (relative to the scene file).
bool needsShared(const fs::path& file) {
    std::ifstream f(file);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str().find("shared/scenes/") != std::string::npos;
}

void scenes(const std::string& selector, const std::vector<std::string>& only) {
    const fs::path dir = fs::path(PROBEPLACE_SOURCE_DIR) / "scenes";
    const bool shared = fs::is_directory(fs::path(PROBEPLACE_SOURCE_DIR) / ".." / "shared" / "scenes");
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().extension() == ".json") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    std::printf("## Scenes: place() on the device against the float64 reference\n\n");
    std::printf("Bake off, default thresholds; each scene's render settings, except that probes larger than "
                "32x16 are rendered at 32x16 with 1 spp (marked *). ../shared/scenes %s.\n\n",
                shared ? "present" : "absent: scenes that read meshes from it are skipped");
    std::printf(
        "| scene | rendered points | particles with the same end cell | candidates dev / ref | probes "
        "dev / ref | same probes "
        "| max probe offset (m) | mean error dev / ref | s dev / ref |\n"
        "|---|---:|---:|---:|---:|---|---:|---:|---:|\n");
    for (const auto& file : files) {
        const std::string name = file.stem().string();
        if (!only.empty() && std::find(only.begin(), only.end(), name) == only.end()) continue;
        if (!shared && needsShared(file)) {
            std::printf("| %s | skipped: ../shared/scenes absent | | | | | | | |\n", name.c_str());
            continue;
        }
        Scene scene = loadScene(file);
        PlaceOptions o;
        bool reduced = false;
        if (scene.render.width * scene.render.height > 32 * 16) {
            o.resolution = glm::ivec2(32, 16);
            o.spp = 1;
            reduced = true;
        }
        o.device = selector;
        auto t = Clock::now();
        const PlacementResult a = place(scene, o);
        const double sa = since(t);
        o.device = "reference";
        t = Clock::now();
        const PlacementResult b = place(scene, o);
        const double sb = since(t);
        size_t same = 0;
        // Particles start at every rendered point and, on the adaptive grid, again in its particle
        // rounds: compared one for one where both runs traced the same ones.
        const bool sameGrid =
            a.validGrid == b.validGrid && a.advect.endCell.size() == b.advect.endCell.size();
        if (sameGrid)
            for (size_t v = 0; v < a.advect.endCell.size(); ++v)
                same += a.advect.endCell[v] == b.advect.endCell[v];
        bool sameProbes = a.probes.size() == b.probes.size();
        double off = 0;
        for (size_t k = 0; sameProbes && k < a.probes.size(); ++k)
            off = std::max(off, double(glm::length(a.probes[k].position - b.probes[k].position)));
        sameProbes = sameProbes && off == 0.0;
        char sameStr[64];
        if (sameGrid)
            std::snprintf(sameStr, sizeof sameStr, "%zu of %zu (%.2f %%)", same, a.advect.endCell.size(),
                          100.0 * same / std::max<size_t>(1, a.advect.endCell.size()));
        else
            std::snprintf(sameStr, sizeof sameStr, "grids differ");
        char offStr[32];
        if (a.probes.size() == b.probes.size())
            std::snprintf(offStr, sizeof offStr, "%.3g", off);
        else
            std::snprintf(offStr, sizeof offStr, "n/a");
        std::printf("| %s%s | %zu | %s | %zu / %zu | %zu / %zu | %s | %s | %.4f / %.4f | %.1f / %.1f |\n",
                    name.c_str(), reduced ? " *" : "", a.validGrid.size(), sameStr, a.candidates.point.size(),
                    b.candidates.point.size(), a.probes.size(), b.probes.size(), sameProbes ? "yes" : "no",
                    offStr, a.evaluation.stats.mean, b.evaluation.stats.mean, sa, sb);
        std::fflush(stdout);
    }
    std::printf("\n");
}

} // namespace

int main(int argc, char** argv) {
    std::string selector = "cpu", only;
    size_t nProbes = 512;
    std::vector<std::string> sceneList;
    for (int a = 1; a + 1 < argc; a += 2) {
        if (!std::strcmp(argv[a], "--device"))
            selector = argv[a + 1];
        else if (!std::strcmp(argv[a], "--probes"))
            nProbes = std::max(2, std::atoi(argv[a + 1]));
        else if (!std::strcmp(argv[a], "--only"))
            only = argv[a + 1];
        else if (!std::strcmp(argv[a], "--scenes")) {
            std::stringstream ss(argv[a + 1]);
            for (std::string s; std::getline(ss, s, ',');)
                sceneList.push_back(s);
        }
    }
    std::printf("# probeplace numerical report (bench/bench_numerics.cpp)\n\n");
    if (only.empty() || only == "kernels") kernels(selector, nProbes);
    if (only.empty() || only == "scenes") scenes(selector, sceneList);
    return 0;
}
