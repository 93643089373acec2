// Files compiled into the binary by cmake/EmbedKernels.cmake.
#pragma once
#include <map>
#include <string>

namespace pp {
/// kernels/*.cl by file name ("features.cl"), shared headers already inlined.
const std::map<std::string, std::string>& embeddedKernels();
/// scenes/*.json by file name ("station.json").
const std::map<std::string, std::string>& embeddedScenes();
/// tools/blender/*.py by file name ("probeplace_blender.py"): what `export --format blender` writes.
const std::map<std::string, std::string>& embeddedTools();
} // namespace pp
