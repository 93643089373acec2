// report.html (docs/report.md): one self-contained page that a browser opens
// from the folder with no server: the counts and timings in the style of the
// paper's Table 1, and SVG pictures of the field, the candidates and probes,
// the luminance distance around one probe (the paper's figure 11) and the
// error field (docs/design.md#error); the plan views lead (report_plan.hpp).
#pragma once
#include <filesystem>
#include <string>

#include "place/pipeline.hpp"
#include "scene/scene.hpp"

namespace pp::report {

/// "probes/007.exr": where probe k is baked, relative to the output folder.
std::string bakedName(size_t k);

/// The whole page; `scene` (may be null) gives the walls of the plan views and the volumes.
std::string html(const PlacementResult& r, const Scene* scene = nullptr);

/// "report/003.png": the picture of view k (0: all levels, then the slices in page order).
std::string pngName(size_t view);

/// Writes report.html and report/NNN.png, one per view, into dir.
void write(const std::filesystem::path& dir, const PlacementResult& r, const Scene* scene);

} // namespace pp::report
