// parallelFor: every index exactly once, in contiguous chunks, and a chunk's exception reaches
// the caller instead of ending the program.
#include <atomic>
#include <stdexcept>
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
