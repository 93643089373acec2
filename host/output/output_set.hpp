// The output folder of a placement as one consistent set (DESIGN.md §11): probes.json,
// report.html and probes/NNN.exr are written into a temporary sibling folder and renamed into
// place at the end, so a killed run leaves the old set or the new one, never a mixture, and a
// re-run with fewer probes leaves no stale probe images behind. docs/decisions.md says why.
#pragma once
#include <filesystem>
#include <string>

namespace pp {

/// A scene's `name` as one safe folder name: letters, digits, '-', '_' and '.', no leading
/// dot (so never "." or ".."), at most 100 characters; "scene" when nothing is left. The
/// default output folder out/<name>/ then always lies inside out/.
std::string safeFolderName(const std::string& name);

class OutputSet {
  public:
    /// Checks the target before any work and throws InputError naming it when it cannot be an
    /// output folder: a file that is not a folder, a dangling link, a folder that holds files
    /// but no probes.json (not an output of ours: it would be replaced whole), or a parent where
    /// no folder can be made (/proc, read-only). Creates the staging folder beside the target,
    /// and removes the staging folders of earlier runs that were killed (their process is gone).
    explicit OutputSet(std::filesystem::path target);
    ~OutputSet(); ///< without commit(), removes the staging folder
    OutputSet(const OutputSet&) = delete;
    OutputSet& operator=(const OutputSet&) = delete;

    /// Where the writers put the set.
    const std::filesystem::path& staging() const { return staging_; }
    /// Where the set appears on commit().
    const std::filesystem::path& target() const { return target_; }
    /// Swaps the staging folder into place (one rename(2), RENAME_EXCHANGE over an old set) and
    /// removes the old set.
    void commit();

  private:
    std::filesystem::path target_, staging_;
    bool committed_ = false;
};

} // namespace pp
