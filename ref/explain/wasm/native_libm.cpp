// The module's log and cos (WebAssembly build only): the native libm's values at the arguments
// the factorization's random starts give them (the table libm_table.cpp prints), so the page's
// numbers equal `lfm factor --json`'s bit for bit. These definitions take the place of musl's
// in the link. An argument outside the table (a grid beyond the page's limits) falls back to
// the browser's Math.log / Math.cos and is counted: lfm_libm_misses() > 0 tells the page that
// its numbers may differ from the native ones in the last bits.
#include <emscripten/emscripten.h>

#include <cstdint>
#include <cstring>

extern const std::uint64_t kNativeLog[][2];
extern const int kNativeLogSize;
extern const std::uint64_t kNativeCos[][2];
extern const int kNativeCosSize;

namespace {

int misses = 0;

EM_JS(double, browser_log, (double x), { return Math.log(x); });
EM_JS(double, browser_cos, (double x), { return Math.cos(x); });

// Binary search on the argument's bits (the tables hold positive arguments, sorted: their bit
// patterns sort as the values do).
bool lookup(const std::uint64_t (*table)[2], int size, double x, double* y) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  int lo = 0, hi = size;
  while (lo < hi) {
    const int mid = lo + (hi - lo) / 2;
    if (table[mid][0] < b) lo = mid + 1;
    else hi = mid;
  }
  if (lo == size || table[lo][0] != b) return false;
  std::memcpy(y, &table[lo][1], sizeof *y);
  return true;
}

}  // namespace

extern "C" {

double log(double x) {
  double y;
  if (lookup(kNativeLog, kNativeLogSize, x, &y)) return y;
  ++misses;
  return browser_log(x);
}

double cos(double x) {
  double y;
  if (lookup(kNativeCos, kNativeCosSize, x, &y)) return y;
  ++misses;
  return browser_cos(x);
}

EMSCRIPTEN_KEEPALIVE int lfm_libm_misses() { return misses; }

}  // extern "C"
