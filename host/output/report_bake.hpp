// The baked probes in report.html: each one as a small tone-mapped picture in its row of the
// probe table, beside its numbers, linking to its EXR (docs/report.md).
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "place/result.hpp"

namespace pp::report {

/// "report/probe-007.png": the picture of baked probe k, relative to the output folder.
std::string bakedPictureName(size_t k);

/// The probe table's cell of probe k: its picture (when it was baked) linking to its EXR, "–"
/// without a bake.
std::string bakedCell(const PlacementResult& r, size_t k);

/// Writes every baked probe's picture into dir/report/: the probe as r.baked holds it, or as the
/// EXR at dir/probes/NNN.exr when it came from the cache. One exposure for all probes of the run
/// (from the log-average luminance of all of them), so that a darker room looks darker; then
/// Reinhard's x/(1+x) on luminance and the sRGB curve.
void writeBakedPictures(const std::filesystem::path& dir, const PlacementResult& r);

/// The 8-bit sRGB picture of images (each planar RGB, width × height, reduced by box filtering to
/// at most pictureWidth columns) under one shared exposure; exposed for the tests.
std::vector<std::vector<unsigned char>> toneMapped(const std::vector<const PlanarImage*>& images,
                                                   int pictureWidth, int& width, int& height);

} // namespace pp::report
