// Progress on stderr; see progress.hpp.
#include "core/progress.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <unistd.h>

namespace pp {
namespace {

void toStderr(const std::string& text) {
    std::fputs(text.c_str(), stderr);
    std::fflush(stderr);
}

Progress::Style styleFor(bool enabled, size_t total) {
    if (!enabled || total == 0) return Progress::Style::Off;
    return ::isatty(2) == 1 ? Progress::Style::Bar : Progress::Style::Lines;
}

} // namespace

Progress::Progress(std::string label, size_t total, bool enabled)
    : Progress(std::move(label), total, styleFor(enabled, total), toStderr, Clock::now) {}

Progress::Progress(std::string label, size_t total, Style style,
                   std::function<void(const std::string&)> write, std::function<Clock::time_point()> now)
    : label_(std::move(label)), total_(total), style_(total > 0 ? style : Style::Off),
      write_(std::move(write)), now_(std::move(now)), start_(now_()), lastDraw_(start_) {
    if (style_ == Style::Bar) draw(0, false, start_);
}

Progress::~Progress() {
    finish();
}

std::string Progress::duration(double seconds) {
    const long s = std::lround(std::max(0.0, seconds));
    char buf[48];
    if (s < 60)
        std::snprintf(buf, sizeof buf, "%ld s", s);
    else if (s < 3600)
        std::snprintf(buf, sizeof buf, "%ld min %02ld s", s / 60, s % 60);
    else
        std::snprintf(buf, sizeof buf, "%ld h %02ld min", s / 3600, (s % 3600) / 60);
    return buf;
}

double Progress::eta(size_t done, size_t total, double elapsed) {
    if (done == 0 || total == 0) return -1.0;
    const double frac = double(std::min(done, total)) / double(total);
    return elapsed * (1.0 - frac) / frac;
}

void Progress::advance(size_t n) {
    const size_t done = done_.fetch_add(n, std::memory_order_relaxed) + n;
    if (style_ == Style::Off) return;
    std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock() || finished_) return;
    const auto now = now_();
    if (style_ == Style::Bar) {
        if (now - lastDraw_ < std::chrono::milliseconds(100) && done < total_) return;
    } else {
        const auto gap = std::chrono::duration<double>(kLineSeconds);
        if (now - start_ < gap || (printed_ && now - lastDraw_ < gap) || done >= total_) return;
    }
    lastDraw_ = now;
    draw(done, false, now);
}

void Progress::finish() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (finished_) return;
    finished_ = true;
    if (style_ == Style::Bar || (style_ == Style::Lines && printed_)) draw(done_.load(), true, now_());
}

void Progress::draw(size_t done, bool final, Clock::time_point now) {
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double left = eta(done, total_, elapsed);
    const double frac = double(std::min(done, total_)) / double(total_);
    std::string when;
    if (final)
        when = "done in " + duration(elapsed);
    else if (left >= 0.0)
        when = duration(elapsed) + ", ETA " + duration(left);
    else
        when = duration(elapsed);
    char text[256];
    if (style_ == Style::Bar) {
        constexpr int width = 30;
        const int filled = int(frac * width + 0.5);
        char bar[width + 1];
        for (int k = 0; k < width; ++k)
            bar[k] = k < filled ? '#' : '-';
        bar[width] = 0;
        std::snprintf(text, sizeof text, "\r%s [%s] %zu/%zu %s\x1b[K%s", label_.c_str(), bar, done, total_,
                      when.c_str(), final ? "\n" : "");
    } else {
        std::snprintf(text, sizeof text, "probeplace: %s %zu/%zu (%.1f %%), %s\n", label_.c_str(), done,
                      total_, 100.0 * frac, when.c_str());
        printed_ = true;
    }
    write_(text);
}

} // namespace pp
