#include "core/parallel.hpp"

#include <algorithm>
#include <exception>
#include <system_error>
#include <thread>
#include <vector>

namespace pp {

void parallelFor(size_t n, int threads, const std::function<void(size_t, size_t)>& body) {
    size_t t = threads > 0 ? size_t(threads) : std::max(1u, std::thread::hardware_concurrency());
    t = std::min(t, std::max<size_t>(1, n));
    if (t <= 1) {
        body(0, n);
        return;
    }
    // An exception in a chunk is caught and the first one rethrown after every thread joined:
    // on a std::thread it would otherwise end the program.
    std::vector<std::exception_ptr> errors(t);
    auto chunk = [&](size_t k) {
        try {
            body(n * k / t, n * (k + 1) / t);
        } catch (...) {
            errors[k] = std::current_exception();
        }
    };
    std::vector<std::thread> pool;
    size_t k = 0;
    try {
        for (; k < t; ++k)
            pool.emplace_back(chunk, k);
    } catch (const std::system_error&) {
        for (; k < t; ++k)
            chunk(k); // no thread to be had: the rest on this one
    }
    for (auto& th : pool)
        th.join();
    for (const auto& e : errors)
        if (e) std::rethrow_exception(e);
}

} // namespace pp
