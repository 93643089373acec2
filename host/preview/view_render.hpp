// One camera view of the preview: every surface the camera sees gets a GGX glossy coat over its
// own diffuse material, and the coat's reflection is computed three ways from the same lobe
// samples: path traced into the scene (the truth), and read from the probes under the engine's
// lookup with the lobe at the shading point (`box`) and prefiltered at the probe (`box-fixed`).
// The diffuse part is one path-traced image shared by all, so the views differ only in the
// reflection. docs/preview.md gives the model.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "preview/camera.hpp"
#include "preview/lookup.hpp"
#include "render/path_tracer.hpp"

namespace pp {

/// At most this many probe sets in one view.
inline constexpr size_t MaxSets = 4;

struct ViewSettings {
    int width = 480, height = 270;
    int spp = 4;          ///< camera samples per pixel; each takes one lobe sample per roughness
    float fovDeg = 75.0f; ///< horizontal field of view
    std::vector<float> roughness{0.2f, 0.5f}; ///< perceptual roughness of the coat (α = r²)
    RenderOptions trace;                      ///< bounces and seed of the paths (the scene's render settings)
    uint64_t seed = 1;                        ///< the view's random stream
    int threads = 0;                          ///< 0: all cores
};

/// Planar RGB images of one view (pixels[c * W * H + j * W + i], rows from the top).
struct ViewImages {
    int width = 0, height = 0;
    std::vector<float> diffuse;            ///< the path-traced camera image (diffuse and emitters)
    std::vector<std::vector<float>> truth; ///< per roughness: the coat's reflection, path traced
    /// Per roughness: the truth from the even-numbered camera samples alone and from the odd ones
    /// (empty with 1 spp): their difference measures the truth's own noise.
    std::vector<std::vector<float>> truthEven, truthOdd;
    /// Per probe set, per roughness, per LobeModel: the coat's reflection read from the probes.
    std::vector<std::vector<std::array<std::vector<float>, 2>>> probes;
    /// Per pixel: the share of its samples whose camera ray met a coated surface (0: sky only).
    std::vector<float> surface;
};

/// Renders the view; `sets` are the probe sets to read (each gets its own probe images).
/// Where a camera ray meets no surface (the sky, a quad light) the sample's radiance stands for
/// every image alike, so such pixels agree exactly.
ViewImages renderView(const ProbeRenderer& renderer, const EmbreeScene& embree, const Camera& camera,
                      const std::vector<const EngineLookup*>& sets, const ViewSettings& settings);

/// The image a player sees: (1 − coat) · diffuse + coat · reflection.
std::vector<float> composite(const std::vector<float>& diffuse, const std::vector<float>& reflection,
                             float coat);

} // namespace pp
