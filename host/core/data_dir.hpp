// Where the shipped data (scenes/) lives at run time: found from the executable, never from the
// source tree, so an installed or moved binary finds its scenes.
#pragma once
#include <filesystem>

namespace pp {

/// PROBEPLACE_DATA_DIR when set; else <exe>/../share/probeplace (an install: bin/probeplace
/// beside share/probeplace/); else <exe>/share/probeplace (the build tree, which links it).
std::filesystem::path dataDir();

/// The shipped scenes: dataDir()/scenes.
std::filesystem::path shippedScenesDir();

/// The folder of the running executable ("." when /proc/self/exe cannot be read).
std::filesystem::path executableDir();

} // namespace pp
