// Progress bar on stderr; see progress.hpp.
#include "core/progress.hpp"

#include <algorithm>
#include <cstdio>

#include <unistd.h>

namespace pp {

Progress::Progress(std::string label, size_t total, bool enabled)
    : label_(std::move(label)), total_(total), active_(enabled && isatty(2) == 1 && total > 0),
      start_(std::chrono::steady_clock::now()), lastDraw_(start_) {
    if (active_) draw(0, false);
}

Progress::~Progress() {
    finish();
}

void Progress::advance(size_t n) {
    const size_t done = done_.fetch_add(n, std::memory_order_relaxed) + n;
    if (!active_) return;
    const auto now = std::chrono::steady_clock::now();
    std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock() || finished_) return;
    if (now - lastDraw_ < std::chrono::milliseconds(100) && done < total_) return;
    lastDraw_ = now;
    draw(done, false);
}

void Progress::finish() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (finished_) return;
    finished_ = true;
    if (active_) draw(done_.load(), true);
}

void Progress::draw(size_t done, bool final) {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double frac = total_ ? double(std::min(done, total_)) / double(total_) : 1.0;
    constexpr int width = 30;
    const int filled = int(frac * width + 0.5);
    char bar[width + 1];
    for (int k = 0; k < width; ++k)
        bar[k] = k < filled ? '#' : '-';
    bar[width] = 0;
    char eta[32] = "";
    if (final)
        std::snprintf(eta, sizeof eta, "%.1fs", elapsed);
    else if (frac > 0.0)
        std::snprintf(eta, sizeof eta, "ETA %.0fs", elapsed * (1.0 - frac) / frac);
    std::fprintf(stderr, "\r%s [%s] %zu/%zu %s\x1b[K%s", label_.c_str(), bar, done, total_, eta,
                 final ? "\n" : "");
    std::fflush(stderr);
}

} // namespace pp
