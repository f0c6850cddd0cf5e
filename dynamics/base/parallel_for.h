// The one parallel loop of ecotraj: dataset generation, ensemble training and active learning
// run their independent jobs through it.
#pragma once

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace ecotraj {

/// Runs f(i) for every i in [0, count) on up to `threads` threads (the calling thread is one of
/// them), handing out indices in increasing order as threads become free, so jobs of uneven
/// length balance. After an exception no further index starts (those running finish); the
/// first exception thrown is rethrown once all threads have joined. threads < 1 counts as 1.
template <typename F>
void ParallelFor(int count, int threads, F&& f) {
  if (count <= 0) return;
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    for (int i = next++; i < count; i = next++) {
      try {
        f(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = count;
      }
    }
  };
  std::vector<std::thread> pool;
  const int extra = std::min(std::max(threads, 1), count) - 1;
  pool.reserve(extra);
  for (int t = 0; t < extra; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

/// The machine's hardware threads, at least 1.
inline int HardwareThreads() {
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

}  // namespace ecotraj
