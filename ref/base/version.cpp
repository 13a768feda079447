#include "ref/base/version.h"

#ifndef LFM_VERSION
#error "LFM_VERSION is set by ref/CMakeLists.txt from the project's VERSION"
#endif

namespace lfm {
const char* const kLfmVersion = LFM_VERSION;
}  // namespace lfm
