// A minimal fork-join parallel loop over std::thread: dynamic chunks from an atomic counter.
#pragma once
#include <cstddef>
#include <functional>

namespace octrace {

/// Number of worker threads for `requested` (0 = every core).
unsigned thread_count(unsigned requested = 0);

/// Calls body(begin, end) on disjoint chunks of [0, n) of at most `grain` items, from up to
/// `threads` threads; returns when all are done. An exception from a chunk is rethrown here.
void parallel_for(size_t n, size_t grain, const std::function<void(size_t, size_t)>& body, unsigned threads = 0);

/// The threads parallel_for(n, grain, ..., threads) runs on.
unsigned worker_count(size_t n, size_t grain, unsigned threads = 0);
/// parallel_for whose body is also told which of the worker_count() threads runs the chunk:
/// for scratch kept per thread rather than made again for each chunk.
void parallel_for_workers(size_t n, size_t grain, const std::function<void(size_t, size_t, unsigned)>& body, unsigned threads = 0);

}  // namespace octrace
