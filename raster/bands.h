// Bands: how both executors share a frame among threads without the result depending on the
// thread count. The framebuffer is split into bands of kBandRows rows; one thread owns a band
// at a time (for_each_band hands bands out in any order), and within a band fragments are
// processed in submission order. Bands share no pixels, so no two threads ever write the same
// pixel and every band's result is the single-threaded one.
//
// Implements: the band size, the band loop on the worker pool, and per-thread scratch memory
// that no two threads share a cache line of. Does not implement: which rows a band holds
// (execute.cpp: kBandRows rows, or the whole frame when softpipe's tile cache is emulated,
// see softpipe_tile_cache.h) nor what is done to a band (plain_executor.h, fused_executor.h).
#pragma once

#include "raster/parallel.h"

#include <cstddef>
#include <new>
#include <vector>

namespace lfm::raster {

// Rows per band: one thread owns a band at a time, and within a band fragments are processed
// in submission order, so the result never depends on threads.
constexpr int kBandRows = 16;

// Runs `work(band)` for every band on `threads` threads (the one worker pool, parallel.h);
// bands are independent.
template <typename Work>
void for_each_band(int bands, int threads, Work&& work) {
  parallel_for(bands, threads, [&](int b) { work(b); });
}

// Per-thread scratch lives in whole cache lines of its own: two threads' small buffers that
// shared a line would make every write of one evict the other's copy (false sharing). With
// glibc's allocator where the buffers landed depended on unrelated earlier allocations, so
// the 2-thread fused frame took 30% longer or not depending on the command line's length.
constexpr std::size_t kCacheLine = 64;

template <typename T>
struct CacheLineAllocator {
  using value_type = T;
  CacheLineAllocator() = default;
  template <typename U>
  CacheLineAllocator(const CacheLineAllocator<U>&) {}
  static std::size_t bytes(std::size_t n) { return (n * sizeof(T) + kCacheLine - 1) / kCacheLine * kCacheLine; }
  T* allocate(std::size_t n) {
    return static_cast<T*>(::operator new(bytes(n), std::align_val_t{kCacheLine}));
  }
  void deallocate(T* p, std::size_t) { ::operator delete(p, std::align_val_t{kCacheLine}); }
  template <typename U>
  bool operator==(const CacheLineAllocator<U>&) const { return true; }
};
template <typename T>
using ScratchVector = std::vector<T, CacheLineAllocator<T>>;

}  // namespace lfm::raster
