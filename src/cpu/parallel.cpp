#include "parallel.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace octrace {

unsigned thread_count(unsigned requested) {
  if (requested) return requested;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw ? hw : 1;
}

unsigned worker_count(size_t n, size_t grain, unsigned threads) {
  const size_t chunks = (n + std::max<size_t>(grain, 1) - 1) / std::max<size_t>(grain, 1);
  return static_cast<unsigned>(std::max<size_t>(std::min<size_t>(thread_count(threads), chunks), 1));
}

void parallel_for(size_t n, size_t grain, const std::function<void(size_t, size_t)>& body, unsigned threads) {
  parallel_for_workers(n, grain, [&](size_t begin, size_t end, unsigned) { body(begin, end); }, threads);
}

void parallel_for_workers(size_t n, size_t grain, const std::function<void(size_t, size_t, unsigned)>& body, unsigned threads) {
  if (n == 0) return;
  if (grain == 0) grain = 1;
  const size_t chunks = (n + grain - 1) / grain;
  const unsigned workers = worker_count(n, grain, threads);
  if (workers <= 1) {
    body(0, n, 0);
    return;
  }
  std::atomic<size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&](unsigned worker) {
    for (;;) {
      const size_t c = next.fetch_add(1);
      if (c >= chunks) return;
      try {
        body(c * grain, std::min(n, (c + 1) * grain), worker);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = chunks;
      }
    }
  };
  std::vector<std::thread> pool;
  for (unsigned i = 1; i < workers; ++i) pool.emplace_back(work, i);
  work(0);
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace octrace
