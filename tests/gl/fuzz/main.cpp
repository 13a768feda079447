// libFuzzer entry (-DLFM_FUZZ=ON with clang): build/lfm_fuzz_draw_list CORPUS_DIR.
#include "tests/gl/fuzz_draw_list.h"

#include <cstdlib>
#include <exception>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    lfm::gl::fuzz_draw_list_bytes(data, size);
  } catch (const std::exception&) {
    std::abort();  // the executors disagreed: a bug, keep the input
  }
  return 0;
}
