// The feature cache (docs/design.md#data-flow): what rendering produced for every valid
// grid point — its features and its evaluation maps — kept on disk so that a
// re-run with other placement parameters or with artist edits renders
// nothing. Sharded: each shard holds a contiguous range of valid points and
// can be written on its own (by another machine, say); loading merges every
// shard the folder holds and checks that they cover the grid exactly once.
//
//   DIR/KEY/grid.bin         magic, key, grid layout, point states, valid-point order
//   DIR/KEY/shard-BBBBBBBB-EEEEEEEE.bin   magic, key, range [B, E), settings, arrays
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "evaluate/error.hpp"
#include "features/features.hpp"
#include "grid/grid.hpp"

namespace pp {

struct CachedProbes {
    Grid grid;
    std::vector<uint32_t> validGrid; ///< grid index of each valid point, in cache order
    FeatureSet features;             ///< per valid point
    EvalMaps maps;                   ///< per valid point
};

class FeatureCache {
  public:
    /// key names what was rendered (scene geometry and lights, grid, render and feature settings).
    FeatureCache(std::filesystem::path dir, std::string key);

    const std::filesystem::path& folder() const { return folder_; }

    /// Loads the grid and every shard; false when the folder is absent, a shard is missing,
    /// overlapping, of other settings or of another key (then nothing is used).
    bool load(CachedProbes& out, const FeatureSettings& settings) const;

    /// Writes the grid file (atomically).
    void writeGrid(const Grid& grid, const std::vector<uint32_t>& validGrid) const;
    /// Writes valid points [begin, end) of features and maps as one shard (atomically).
    void writeShard(size_t begin, size_t end, const FeatureSet& features, const EvalMaps& maps) const;

  private:
    std::filesystem::path folder_;
    std::string key_;
};

} // namespace pp
