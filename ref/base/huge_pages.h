// Large fresh buffers on transparent huge pages.
//
// On this project's virtual machines a page fault is dear (about 5 us a 4 KiB page,
// ref/pipeline/README.md "Memory"), and the stages that fill large fresh buffers (the
// tiling's atlases, the factorization's packed panels) spend a good part of their time
// faulting them in. Advised for huge pages before the first touch (madvise MADV_HUGEPAGE,
// honoured where the kernel's transparent_hugepage setting is "madvise" or "always"), a
// buffer takes 512 times fewer faults. Where the kernel refuses, the pages are ordinary ones;
// the contents are the same either way.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace lfm {

// x86-64's transparent huge page.
inline constexpr std::uintptr_t kHugePageBytes = std::uintptr_t{1} << 21;

// Advises the whole huge pages inside [p, p + bytes) (none when the range holds none). Call
// it before the buffer is first written: pages already touched stay as they are.
void advise_huge_pages(const void* p, std::size_t bytes);

// v = n zeros, its whole huge pages advised before the first touch (the zero-fill).
template <class T>
void assign_zeros_on_huge_pages(std::vector<T>& v, std::size_t n) {
  v.reserve(n);  // allocated, not yet touched
  advise_huge_pages(v.data(), n * sizeof(T));
  v.assign(n, T{});
}

// n uninitialized doubles, advised as above: for a buffer the caller fills whole.
inline std::unique_ptr<double[]> doubles_on_huge_pages(std::size_t n) {
  std::unique_ptr<double[]> p(new double[n]);
  advise_huge_pages(p.get(), n * sizeof(double));
  return p;
}

}  // namespace lfm
