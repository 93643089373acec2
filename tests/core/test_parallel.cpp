// parallelFor: every index exactly once, in contiguous chunks, and a chunk's exception reaches
// the caller instead of ending the program.
#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "core/parallel.hpp"

using namespace pp;

TEST_CASE("parallelFor visits every index once and passes a chunk's exception on", "[core]") {
    for (size_t n : {0u, 1u, 7u, 1000u}) {
        std::vector<std::atomic<int>> seen(n);
        parallelFor(n, 3, [&](size_t b, size_t e) {
            for (size_t k = b; k < e; ++k)
                ++seen[k];
        });
        for (size_t k = 0; k < n; ++k)
            CHECK(seen[k] == 1);
    }
    std::atomic<int> finished{0};
    CHECK_THROWS_WITH(parallelFor(100, 4,
                                  [&](size_t b, size_t) {
                                      if (b >= 50) throw std::runtime_error("chunk at " + std::to_string(b));
                                      ++finished;
                                  }),
                      Catch::Contains("chunk at"));
    CHECK(finished == 2); // the other chunks still ran to their end
}

TEST_CASE("parallelForDynamic: every index once in chunks of the given size, the last one short", "[core]") {
    for (size_t n : {0u, 1u, 255u, 256u, 257u, 10000u}) {
        std::vector<std::atomic<int>> seen(n);
        std::atomic<int> shortChunks{0};
        parallelForDynamic(n, 256, 3, [&](size_t b, size_t e) {
            CHECK(b % 256 == 0);
            CHECK(e > b);
            if (e - b != 256) {
                ++shortChunks;
                CHECK(e == n); // only the last chunk may be short
            }
            for (size_t k = b; k < e; ++k)
                ++seen[k];
        });
        for (size_t k = 0; k < n; ++k)
            CHECK(seen[k] == 1);
        CHECK(shortChunks == (n % 256 ? 1 : 0));
    }
}

TEST_CASE("parallelForDynamic: a worker's exception reaches the caller and stops the handing out", "[core]") {
    std::atomic<int> started{0};
    CHECK_THROWS_WITH(parallelForDynamic(100000, 1, 4,
                                         [&](size_t b, size_t) {
                                             ++started;
                                             if (b == 10) throw std::runtime_error("chunk 10 failed");
                                             // Later chunks sleep, so the throwing thread gets a
                                             // core on a loaded machine (CI ran this at load 2 with
                                             // 4 threads on 2 cores, and 50,000 empty chunks ran
                                             // before it did).
                                             if (b > 10)
                                                 std::this_thread::sleep_for(std::chrono::microseconds(20));
                                         }),
                      Catch::Contains("chunk 10 failed"));
    // The other threads stop at their next chunk: far fewer than all 100,000 chunks ran.
    CHECK(started < 50000);
    // Thrown on a single thread too (no pool at all).
    CHECK_THROWS_AS(parallelForDynamic(10, 2, 1, [](size_t, size_t) { throw std::logic_error("x"); }),
                    std::logic_error);
}
