// Stage 10 of docs/design.md#data-flow: what a placement leaves behind (docs/report.md): probes.json,
// report.html and probes/NNN.exr, each written to a temporary name and renamed.
#pragma once
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "place/pipeline.hpp"

namespace pp {

/// probes.json as a JSON value: scene, grid, parameters, counts, seconds, skipped, device,
/// probes and candidates. Timings live under "seconds" so a re-run can be compared without them.
nlohmann::json probesJson(const PlacementResult& r, const std::string& sceneHash);

/// Writes probes.json, report.html (with report/NNN.png) and probes/NNN.exr into dir. With a scene
/// loaded from a file, probes.json records it as scene.file, relative to dir, for `probeplace export`;
/// the report draws its walls.
void writeOutputs(const std::filesystem::path& dir, const PlacementResult& r, const std::string& sceneHash,
                  const Scene* scene = nullptr);

} // namespace pp
