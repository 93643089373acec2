// report.html (docs/report.md): one self-contained page that a browser opens
// from the folder with no server: the counts and timings in the style of the
// paper's Table 1, and SVG pictures of the field, the candidates and probes,
// the luminance distance around one probe (the paper's figure 11) and the
// error field (docs/design.md#error).
#pragma once
#include <string>

#include "place/pipeline.hpp"

namespace pp::report {

/// "probes/007.exr": where probe k is baked, relative to the output folder.
std::string bakedName(size_t k);

/// The whole page.
std::string html(const PlacementResult& r);

} // namespace pp::report
