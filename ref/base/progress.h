// The one progress display of lfm: long stages (capture, visibility, resampling, factorization,
// golden, eval) report on stderr through it, one line that updates in place:
//   resample: 412 / 1839 view maps  57.3/s  0:25 left
// with the stage's name, the count, the rate and the time left. It prints only when enabled
// and stderr is a terminal, so logs and pipes stay clean; results never go to stderr.
// Thread-safe; counts only move forward (a stale lower count is ignored).
#pragma once

#include <chrono>
#include <mutex>
#include <string>

namespace lfm {

// True when stderr is a terminal (the CLI's default for every stage's `progress` option).
bool stderr_is_terminal();

class Progress {
 public:
  // `unit` names what is counted ("views", "view maps", "matrices").
  Progress(std::string stage, long total, std::string unit, bool enabled);
  ~Progress();  // ends the line if anything was printed
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  void update(long done);
  void add(long n = 1);  // done += n

 private:
  void redraw_if_due();  // under mutex_
  void draw(long done, bool final);
  std::string stage_, unit_;
  long total_ = 0, done_ = 0;
  bool enabled_ = false, printed_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
  std::mutex mutex_;
};

}  // namespace lfm
