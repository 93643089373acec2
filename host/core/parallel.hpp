// The one host-side thread helper: chunks of an index range on std::threads.
// Every host stage that fans out (the path tracer, grid validity, evaluation
// maps, medoids, evaluation, EXR writing) uses it, so thread counts are decided
// in one place and a worker's exception always reaches the caller.
#pragma once
#include <cstddef>
#include <functional>

namespace pp {

/// Runs body(begin, end) over [0, n) on `threads` threads (0: all cores) in contiguous chunks.
/// The first exception a chunk throws is rethrown once all chunks have ended.
void parallelFor(size_t n, int threads, const std::function<void(size_t, size_t)>& body);

/// The number of threads parallelFor uses for `threads` (0: all cores), at most `work`, at least 1.
int threadCount(int threads, size_t work);

/// Dynamic chunks, for work whose cost varies over the range (rows that see the sky or a lamp,
/// grid points in walls or in rooms): body(begin, end) runs over chunks of `chunk` indices that
/// the threads take from a shared counter, so no thread idles while another holds a slow chunk.
/// Which thread runs a chunk is not fixed; results must not depend on it. After an exception
/// no further chunk starts; the first one is rethrown once every thread has ended.
void parallelForDynamic(size_t n, size_t chunk, int threads, const std::function<void(size_t, size_t)>& body);

} // namespace pp
