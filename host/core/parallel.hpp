// The one host-side thread helper: contiguous chunks of an index range on
// std::threads. Every host stage that fans out (evaluation maps, medoids,
// evaluation, EXR writing) uses it, so thread counts are decided in one place.
#pragma once
#include <cstddef>
#include <functional>

namespace pp {

/// Runs body(begin, end) over [0, n) on `threads` threads (0: all cores) in contiguous chunks.
/// The first exception a chunk throws is rethrown once all chunks have ended.
void parallelFor(size_t n, int threads, const std::function<void(size_t, size_t)>& body);

} // namespace pp
