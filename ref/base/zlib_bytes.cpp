#include "ref/base/zlib_bytes.h"

#include <zlib.h>

#include <stdexcept>

namespace lfm {

std::string deflate_bytes(std::string_view plain, int level, const std::string& what) {
  uLongf packed_size = compressBound(static_cast<uLong>(plain.size()));
  std::string packed(packed_size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(packed.data()), &packed_size, reinterpret_cast<const Bytef*>(plain.data()),
                static_cast<uLong>(plain.size()), level) != Z_OK)
    throw std::runtime_error(what + ": zlib could not compress the data (out of memory?)");
  packed.resize(packed_size);
  return packed;
}

bool inflate_exact(std::string_view packed, std::size_t plain_size, std::string& plain) {
  plain.assign(plain_size, '\0');
  uLongf got = static_cast<uLongf>(plain_size);
  const int z = uncompress(reinterpret_cast<Bytef*>(plain.data()), &got,
                           reinterpret_cast<const Bytef*>(packed.data()), static_cast<uLong>(packed.size()));
  return z == Z_OK && got == static_cast<uLongf>(plain_size);
}

}  // namespace lfm
