// `probeplace preview`: camera views of the level with the probes' reflections beside the
// path-traced truth (docs/preview.md). This orchestrator only orders the stages: the probe sets'
// maps (probe_sets), each view (view_render), the comparison (image_diff) and the files.
#pragma once
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "preview/camera.hpp"
#include "preview/probe_sets.hpp"
#include "preview/view_render.hpp"

namespace pp {

struct PreviewSettings {
    ViewSettings view;
    float coat = 0.5f;      ///< weight of the glossy coat over the diffuse material
    float heatScale = 1.0f; ///< the heat map's white: |ΔY| equal to the truth's mean Y
    int block = 6;          ///< errors compare means of block×block pixels (image_diff.hpp)
    MapSettings maps;
};

/// How far one probe image is from the truth.
struct ImageError {
    double reflectionL2 = 0; ///< relative L2 of the coat's reflection: ‖S − S_truth‖ / ‖S_truth‖
    double heatMean = 0;     ///< mean of the heat map: |ΔY| of the images / the truth's mean Y
};

/// One view at one roughness: the PNGs (relative to the output folder) and the errors.
struct PreviewImages {
    float roughness = 0;
    std::string truth;
    std::vector<std::array<std::string, 2>> probes, heat; ///< per set, per LobeModel
    std::vector<std::array<ImageError, 2>> error;         ///< per set, per LobeModel
    /// The truth's own noise on the same scale as reflectionL2: ‖T − T*‖ / ‖T‖ estimated from the
    /// halves of its samples (0 with 1 spp). Differences below it are noise.
    double noiseFloor = 0;
};

struct PreviewView {
    Camera camera;
    std::vector<PreviewImages> images; ///< per roughness
    double surfaceShare = 0;           ///< of the pixels, the share that shows a coated surface
    double seconds = 0;
};

struct PreviewReport {
    std::string sceneName;
    std::vector<std::string> sets; ///< "auto", "uniform"
    std::vector<size_t> setSizes;
    std::vector<PreviewView> views;
    ViewSettings view;
    float coat = 0.5f;
    size_t renderedMaps = 0; ///< probes that had no baked EXR and were rendered
    double mapSeconds = 0, viewSeconds = 0;
};

/// Builds each set's lookup, renders every view and writes its PNGs under out/preview/.
PreviewReport runPreview(const Scene& scene, const EmbreeScene& embree, const ProbeRenderer& renderer,
                         const std::vector<ProbeSetSpec>& sets, const std::vector<Camera>& cameras,
                         const PreviewSettings& settings, const std::filesystem::path& out);

/// The errors of one probe image against the truth at one roughness.
ImageError imageError(const ViewImages& v, size_t roughness, size_t set, LobeModel model, float coat,
                      float heatScale, int block, std::vector<unsigned char>* heatPng = nullptr);

/// The truth's noise floor at one roughness (PreviewImages::noiseFloor).
double truthNoise(const ViewImages& v, size_t roughness, int block, int spp);

} // namespace pp
