// Timing helpers of the benchmarks: the median of repeated runs (the figure every `lfm bench`
// reports), a timed loop with one untimed warm-up run, and the peak resident memory.
#pragma once

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <vector>

namespace lfm::bench {

// The upper median (v[n/2] of the sorted values); 0 for no values.
inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Runs `frame` once untimed, then `frames` times timed: the seconds of each timed run.
template <typename F>
std::vector<double> time_runs(int frames, F&& frame) {
  frame();
  std::vector<double> seconds;
  for (int i = 0; i < frames; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    frame();
    seconds.push_back(seconds_since(t0));
  }
  return seconds;
}

// Peak resident memory of this process in MB (Linux reports kilobytes).
inline double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

}  // namespace lfm::bench
