// The "What a player sees" section of report.html (docs/preview.md): per camera view, the
// path-traced truth beside the probes' reflection under the exported engine's lookup
// (box-fixed: Godot, Unity, EEVEE) and its heat map, for the placement and for each baseline
// the preview rendered. The PNGs lie beside the report and load lazily.
#pragma once
#include <filesystem>
#include <string>

#include "preview/preview.hpp"

namespace pp {

/// The section as an HTML fragment (a <section id="player-views">), links relative to the folder
/// of the report.
std::string previewSection(const PreviewReport& r);

/// A page of its own holding the section (preview.html).
std::string previewPage(const PreviewReport& r);

/// Puts the section into an existing report.html, in place of an earlier one or before
/// </body>; false (and nothing written) when the file does not exist.
bool addPreviewToReport(const std::filesystem::path& report, const PreviewReport& r);

} // namespace pp
