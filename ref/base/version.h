#pragma once
// The lfm release: CMakeLists.txt's project VERSION, compiled into ref/base/version.cpp alone
// (LFM_VERSION), so the version exists once and a release bump recompiles one file. `lfm
// --version` prints it; every kit (`lfm_version`) and every run report records it.
namespace lfm {
extern const char* const kLfmVersion;
}  // namespace lfm
