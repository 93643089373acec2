// Progress with an ETA on stderr (docs/decisions.md, "Progress"), for any stage that loops over
// many items on several threads. On a terminal, a bar redrawn in place at most ten times a
// second. Off a terminal (a log, a batch job, a test capturing output), one line at most every
// kLineSeconds and none before: a stage that ends within that time prints nothing, so short
// runs and the summaries tests read stay as they are; a stage that printed a line ends with one.
#pragma once
#include <atomic>
#include <chrono>
#include <cstddef>
#include <functional>
#include <mutex>
#include <string>

namespace pp {

/// Thread-safe. finish() (or the destructor) ends the bar or writes the last line.
class Progress {
  public:
    using Clock = std::chrono::steady_clock;
    enum class Style { Off, Bar, Lines };
    /// Seconds between two lines off a terminal, and before the first.
    static constexpr double kLineSeconds = 10.0;

    /// enabled = false silences it; else a bar when stderr is a terminal, lines when it is not.
    Progress(std::string label, size_t total, bool enabled = true);
    /// The style, where the text goes and the clock, given (for tests).
    Progress(std::string label, size_t total, Style style, std::function<void(const std::string&)> write,
             std::function<Clock::time_point()> now);
    ~Progress();
    Progress(const Progress&) = delete;
    Progress& operator=(const Progress&) = delete;

    void advance(size_t n = 1);
    void finish();
    bool active() const { return style_ != Style::Off; }

    /// "45 s", "4 min 05 s", "2 h 03 min": a duration for people.
    static std::string duration(double seconds);
    /// The estimate of the time left after `done` of total items took `elapsed` seconds, from the
    /// mean rate so far; negative when nothing is done yet.
    static double eta(size_t done, size_t total, double elapsed);

  private:
    void draw(size_t done, bool final, Clock::time_point now);

    std::string label_;
    size_t total_;
    Style style_;
    std::function<void(const std::string&)> write_;
    std::function<Clock::time_point()> now_;
    bool finished_ = false;
    bool printed_ = false; ///< a line was written (Lines)
    std::atomic<size_t> done_{0};
    Clock::time_point start_, lastDraw_;
    std::mutex mutex_;
};

} // namespace pp
