// libFuzzer entries (-DLFM_FUZZ=ON with clang): build/lfm_fuzz_draw_list CORPUS_DIR reads the
// wire format (gl_wire.h), build/lfm_fuzz_draw_list_file CORPUS_DIR the .drawlist file format
// (compiled with LFM_FUZZ_FILE_FORMAT).
#include "ref/gl/fuzz_draw_list.h"

#include <cstdlib>
#include <exception>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
#if defined(LFM_FUZZ_FILE_FORMAT)
    lfm::gl::fuzz_draw_list_file_bytes(data, size);
#else
    lfm::gl::fuzz_draw_list_bytes(data, size);
#endif
  } catch (const std::exception&) {
    std::abort();  // the executors disagreed, or a reader threw what it must not: keep the input
  }
  return 0;
}
