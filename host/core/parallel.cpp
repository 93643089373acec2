// std::threads for parallelFor and parallelForDynamic; see parallel.hpp.
#include "core/parallel.hpp"

#include <algorithm>
#include <atomic>
#include <exception>
#include <system_error>
#include <thread>
#include <vector>

namespace pp {

namespace {

/// Runs worker(k) for k in [0, t) on t threads and rethrows the first exception a worker threw
/// after all have joined: on a std::thread it would otherwise end the program.
void runWorkers(size_t t, const std::function<void(size_t)>& worker) {
    if (t <= 1) {
        worker(0);
        return;
    }
    std::vector<std::exception_ptr> errors(t);
    auto guarded = [&](size_t k) {
        try {
            worker(k);
        } catch (...) {
            errors[k] = std::current_exception();
        }
    };
    std::vector<std::thread> pool;
    size_t k = 0;
    try {
        for (; k < t; ++k)
            pool.emplace_back(guarded, k);
    } catch (const std::system_error&) {
        for (; k < t; ++k)
            guarded(k); // no thread to be had: the rest on this one
    }
    for (auto& th : pool)
        th.join();
    for (const auto& e : errors)
        if (e) std::rethrow_exception(e);
}

} // namespace

int threadCount(int threads, size_t work) {
    const size_t t = threads > 0 ? size_t(threads) : std::max(1u, std::thread::hardware_concurrency());
    return int(std::max<size_t>(1, std::min(t, work)));
}

void parallelFor(size_t n, int threads, const std::function<void(size_t, size_t)>& body) {
    const size_t t = size_t(threadCount(threads, n));
    if (t <= 1) {
        body(0, n);
        return;
    }
    runWorkers(t, [&](size_t k) { body(n * k / t, n * (k + 1) / t); });
}

void parallelForDynamic(size_t n, size_t chunk, int threads,
                        const std::function<void(size_t, size_t)>& body) {
    chunk = std::max<size_t>(1, chunk);
    const size_t chunks = n / chunk + (n % chunk ? 1 : 0);
    const size_t t = size_t(threadCount(threads, chunks));
    std::atomic<size_t> next{0};
    std::atomic<bool> failed{false};
    runWorkers(t, [&](size_t) {
        try {
            for (size_t c; !failed.load(std::memory_order_relaxed) && (c = next.fetch_add(1)) < chunks;)
                body(c * chunk, std::min(n, (c + 1) * chunk));
        } catch (...) {
            failed = true; // the others stop at their next chunk
            throw;
        }
    });
}

} // namespace pp
