// Write-to-temporary-then-rename, so that a failed run never leaves a
// half-written output (docs/design.md#command-line-and-exit-codes).
#pragma once
#include <filesystem>
#include <string>

namespace pp {

/// Hands out a temporary path beside the target; commit() renames it into place. Destroyed
/// without commit(), it removes the temporary.
class AtomicFile {
  public:
    explicit AtomicFile(std::filesystem::path target);
    ~AtomicFile();
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    const std::filesystem::path& temporary() const { return temp_; }
    void commit();

  private:
    std::filesystem::path target_, temp_;
    bool committed_ = false;
};

/// Writes text to a file atomically.
void writeFileAtomic(const std::filesystem::path& file, const std::string& text);

/// Copies a file atomically (the target appears whole or not at all).
void copyFileAtomic(const std::filesystem::path& from, const std::filesystem::path& to);

} // namespace pp
