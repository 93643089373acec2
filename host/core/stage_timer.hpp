// Seconds per named stage: the orchestrator of a pipeline calls lap(stage) as each stage
// ends, and a stage met again (rendering, batch after batch) adds to its earlier time.
#pragma once
#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

namespace pp {

struct StageTime {
    std::string stage;
    double seconds = 0;
};

class StageTimer {
  public:
    explicit StageTimer(std::vector<StageTime>& times) : times_(times) {}
    /// Charges the time since the last lap (or since construction) to stage.
    void lap(const std::string& stage) {
        const auto t1 = Clock::now();
        const double s = std::chrono::duration<double>(t1 - t0_).count();
        auto it =
            std::find_if(times_.begin(), times_.end(), [&](const StageTime& t) { return t.stage == stage; });
        if (it == times_.end())
            times_.push_back({stage, s});
        else
            it->seconds += s;
        t0_ = t1;
    }

  private:
    using Clock = std::chrono::steady_clock;
    std::vector<StageTime>& times_;
    Clock::time_point t0_ = Clock::now();
};

} // namespace pp
