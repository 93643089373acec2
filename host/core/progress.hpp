// A progress bar with an ETA on stderr (docs/design.md#command-line-and-exit-codes), for any stage that loops
// over many items on several threads. Silent when stderr is not a terminal, so
// logs and tests stay clean.
#pragma once
#include <atomic>
#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

namespace pp {

/// Thread-safe; redraws at most ten times a second. finish() (or the destructor) ends the line.
class Progress {
  public:
    /// enabled = false silences it even on a terminal.
    Progress(std::string label, size_t total, bool enabled = true);
    ~Progress();
    Progress(const Progress&) = delete;
    Progress& operator=(const Progress&) = delete;

    void advance(size_t n = 1);
    void finish();
    bool active() const { return active_; }

  private:
    void draw(size_t done, bool final);

    std::string label_;
    size_t total_;
    bool active_;
    bool finished_ = false;
    std::atomic<size_t> done_{0};
    std::chrono::steady_clock::time_point start_, lastDraw_;
    std::mutex mutex_;
};

} // namespace pp
