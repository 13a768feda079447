// LLVMFuzzerTestOneInput of one target (fuzz_targets.h), chosen at compile time by
// LFM_FUZZ_TARGET ("mesh_obj"). Linked with libFuzzer (-DLFM_FUZZ=ON, clang) it is the fuzzer
// lfm_fuzz_NAME; linked with replay_main.cpp (every other build) the same function replays the
// committed corpus in ctest. A finding aborts, so libFuzzer saves the input as a crash and the
// replay fails.
#include "ref/fuzz/fuzz_targets.h"

#include <cstdio>
#include <cstdlib>
#include <exception>

#ifndef LFM_FUZZ_TARGET
#error "LFM_FUZZ_TARGET names the target (ref/fuzz/CMakeLists.txt)"
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const lfm::fuzz::Target* const target = [] {
    const lfm::fuzz::Target* t = lfm::fuzz::find_target(LFM_FUZZ_TARGET);
    if (!t) {
      std::fprintf(stderr, "no fuzz target named %s\n", LFM_FUZZ_TARGET);
      std::abort();
    }
    return t;
  }();
  try {
    target->run(data, size);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lfm_fuzz_%s: finding: %s\n", LFM_FUZZ_TARGET, e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "lfm_fuzz_%s: finding: an exception that is no std::exception\n", LFM_FUZZ_TARGET);
    std::abort();
  }
  return 0;
}
