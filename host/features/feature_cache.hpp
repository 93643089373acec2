// The feature cache (docs/design.md#data-flow): what rendering produced for every valid
// grid point — its features and its evaluation maps — kept on disk so that a
// re-run with other placement parameters or with artist edits renders
// nothing. Sharded: each shard holds a contiguous range of valid points and
// can be written on its own (by another machine: `probeplace render-cache`);
// loading merges the shards the folder holds into one cover of the points.
//
//   DIR/KEY/grid.bin         magic, key, grid layout, point states, valid-point order
//   DIR/KEY/shard-BBBBBBBB-EEEEEEEE.bin   magic, key, range [B, E), settings, arrays
//   DIR/KEY/plan.bin         magic, key, shard count N, valid points (render-cache only)
//
// Every file ends with the XXH3-64 of all its other bytes. A file that fails its checksum,
// its header or a range check is not used (a miss, noted); other names in the folder are
// ignored with a warning; temporaries of killed writers are removed once they are old.
#pragma once
#include <cstdint>
#include <filesystem>
#include <optional>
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

/// How the valid points are split among render-cache shards: shard I of N holds
/// [I*n/N, (I+1)*n/N).
struct ShardPlan {
    size_t shards = 1;
    size_t validPoints = 0;
    size_t begin(size_t i) const { return i * validPoints / shards; }
    size_t end(size_t i) const { return (i + 1) * validPoints / shards; }
};

/// What a load found besides the data: why files were passed over, and what is missing.
struct CacheScan {
    std::vector<std::string> notes;                 ///< "FILE: why it was not used"
    std::optional<ShardPlan> plan;                  ///< from plan.bin, when it is sound
    std::vector<std::pair<size_t, size_t>> missing; ///< valid-point ranges no sound shard covers
    bool gridSound = false;                         ///< grid.bin passed every check
};

class FeatureCache {
  public:
    /// key names what was rendered (scene geometry and lights, grid, render and feature settings).
    FeatureCache(std::filesystem::path dir, std::string key);

    const std::filesystem::path& folder() const { return folder_; }

    /// Loads the grid and a cover of [0, n) by sound shards; false when the folder is absent,
    /// grid.bin is unsound or the sound shards leave a gap (then nothing is used). scan, when
    /// given, says which files were passed over and why, and which ranges are missing.
    bool load(CachedProbes& out, const FeatureSettings& settings, CacheScan* scan = nullptr) const;
    /// The grid file alone; false when it is absent or unsound.
    bool loadGrid(Grid& grid, std::vector<uint32_t>& validGrid, std::string* why = nullptr) const;
    /// Whether sound shards cover valid points [begin, end).
    bool covers(size_t begin, size_t end, size_t validPoints, const FeatureSettings& settings) const;

    /// Writes the grid file (atomically).
    void writeGrid(const Grid& grid, const std::vector<uint32_t>& validGrid) const;
    /// Writes valid points [begin, end) of features and maps as one shard (atomically); entry 0 of
    /// features and maps is valid point `first`.
    void writeShard(size_t begin, size_t end, const FeatureSet& features, const EvalMaps& maps,
                    size_t first = 0) const;
    /// Writes the grid and every valid point in shards of 4,096, then removes the shard files it
    /// did not write (of another layout, or unsound): the folder then holds exactly one cover.
    void writeAll(const Grid& grid, const std::vector<uint32_t>& validGrid, const FeatureSet& features,
                  const EvalMaps& maps) const;

    std::optional<ShardPlan> loadPlan() const;
    void writePlan(const ShardPlan& plan) const;

    /// Removes temporaries (".NAME.tmpPID-K.bin") not modified for olderThanSeconds: a writer
    /// writes a whole file in seconds, so an old one belongs to a killed process. Returns how many.
    size_t cleanTemporaries(double olderThanSeconds = 600) const;

  private:
    std::filesystem::path folder_;
    std::string key_;
};

/// The message naming the render-cache shards a scan found missing; nullopt when the cache
/// was not made by render-cache (no plan.bin) or nothing is missing.
std::optional<std::string> missingShards(const CacheScan& scan, const std::filesystem::path& folder);

} // namespace pp
