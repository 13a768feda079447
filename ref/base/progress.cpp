#include "ref/base/progress.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>

namespace lfm {

namespace {
// Redraw at most this often: a terminal line rewritten per item slows small stages down.
constexpr double kRedrawSeconds = 0.1;
}  // namespace

bool stderr_is_terminal() { return ::isatty(2) == 1; }

Progress::Progress(std::string stage, long total, std::string unit, bool enabled)
    : stage_(std::move(stage)), unit_(std::move(unit)), total_(total),
      enabled_(enabled && stderr_is_terminal() && total > 0),
      start_(std::chrono::steady_clock::now()), last_draw_(start_) {}

Progress::~Progress() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (printed_) std::fputc('\n', stderr);
}

void Progress::update(long done) {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (done <= done_) return;
  done_ = done;
  redraw_if_due();
}

void Progress::add(long n) {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  done_ += n;
  redraw_if_due();
}

void Progress::redraw_if_due() {
  const auto now = std::chrono::steady_clock::now();
  const bool final = done_ >= total_;
  if (!final && std::chrono::duration<double>(now - last_draw_).count() < kRedrawSeconds) return;
  last_draw_ = now;
  draw(done_, final);
}

void Progress::draw(long done, bool final) {
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = elapsed > 0 ? done / elapsed : 0;
  char left[32] = "";
  if (!final && rate > 0) {
    const long s = std::lround((total_ - done) / rate);
    std::snprintf(left, sizeof left, "  %ld:%02ld left", s / 60, s % 60);
  } else if (final) {
    const long s = std::lround(elapsed);
    std::snprintf(left, sizeof left, "  %ld:%02ld", s / 60, s % 60);
  }
  // \r returns to the line's start, \x1b[K clears what a longer earlier line left behind.
  std::fprintf(stderr, "\r%s: %ld / %ld %s  %.1f/s%s\x1b[K", stage_.c_str(), done, total_,
               unit_.c_str(), rate, left);
  std::fflush(stderr);
  printed_ = true;
}

}  // namespace lfm
