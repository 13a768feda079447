// Only in the WebAssembly build (ref/explain/wasm/CMakeLists.txt puts this folder on its include
// path). Eigen 3.4 includes <mmintrin.h> before <emmintrin.h> when __SSE2__ is defined;
// emscripten 3.1.6 translates SSE2 (its compat <emmintrin.h>, -msse2 -msimd128) but has no MMX
// header, and Eigen's SSE2 code uses no MMX type, so an empty header is all it needs.
#pragma once
