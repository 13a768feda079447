#include "raster/parallel.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace lfm {

void parallel_for(int count, int threads, const std::function<void(int)>& body,
                  const std::function<void(int)>& on_done) {
  if (count <= 0) return;
  std::atomic<int> next{0};
  std::mutex mutex;
  int done = 0;
  int error_index = count;
  std::exception_ptr error;
  auto worker = [&] {
    for (;;) {
      const int i = next.fetch_add(1);
      if (i >= count) return;
      try {
        body(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (i < error_index) {
          error_index = i;
          error = std::current_exception();
        }
        next.store(count);
        return;
      }
      if (on_done) {
        std::lock_guard<std::mutex> lock(mutex);
        on_done(++done);
      }
    }
  };
  const int n = std::max(1, std::min(threads, count));
  std::vector<std::thread> pool;
  pool.reserve(n - 1);
  for (int k = 1; k < n; ++k) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace lfm
