// Bring your own probes (issue 6): a folder of probes rendered by a game
// engine replaces the renderer.
//   DIR/grid.json   {"min": [x,y,z], "spacing": s, "dims": [nx,ny,nz],
//                    "valid": [0|1 per grid point, x fastest] }   ("valid" may be omitted: all)
//   DIR/<grid index>.exr   one equirect probe (docs/design.md#conventions mapping) per valid point, all one size
#pragma once
#include <filesystem>
#include <vector>

#include "grid/grid.hpp"

namespace pp {

/// Reads DIR/grid.json; throws InputError naming the file and the field.
Grid loadProbeGrid(const std::filesystem::path& dir);

/// The size of the first valid point's probe, which every probe must have.
void probeSize(const std::filesystem::path& dir, uint32_t gridIndex, int& width, int& height);

/// Reads the probes of the given grid points into out (planar, probe k at out + k*3*W*H).
/// Throws InputError naming the file when one is missing, unreadable, of another size, or holds
/// NaN or Inf.
void readProbes(const std::filesystem::path& dir, const uint32_t* gridIndex, size_t n, int width, int height,
                float* out);

/// DIR/<grid index>.exr
std::filesystem::path probeFile(const std::filesystem::path& dir, uint32_t gridIndex);

} // namespace pp
