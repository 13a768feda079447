// Deflate and inflate of whole buffers through zlib: the one place the binary files lfm
// writes (the VQ files, the compact manifest's arrays; ref/bundle/README.md) call zlib.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace lfm {

// `plain` as one zlib stream at deflate `level` (compress2). The bytes depend only on `plain`
// and `level`. Throws std::runtime_error "<what>: zlib could not compress ..." on failure.
std::string deflate_bytes(std::string_view plain, int level, const std::string& what);

// Whether `packed` is one zlib stream of exactly `plain_size` bytes; if so they are in `plain`.
// The caller checks plain_size against its limits first: this allocates plain_size bytes.
bool inflate_exact(std::string_view packed, std::size_t plain_size, std::string& plain);

}  // namespace lfm
