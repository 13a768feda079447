// Little-endian 32-bit fields of the binary files lfm writes (the VQ files, the KTX 1 BC1
// atlases, the .vqbc1 files: ref/bundle/README.md): one definition, so every writer and
// reader agrees on the byte order whatever the machine's.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace lfm {

inline void put_le32(std::string& out, std::uint32_t v) {
  for (int b = 0; b < 4; ++b) out.push_back(static_cast<char>((v >> (8 * b)) & 0xFF));
}

// The field at byte `at` (the caller has checked that at + 4 <= bytes.size()).
inline std::uint32_t get_le32(const std::string& bytes, std::size_t at) {
  std::uint32_t v = 0;
  for (int b = 3; b >= 0; --b) v = (v << 8) | static_cast<std::uint8_t>(bytes[at + b]);
  return v;
}

}  // namespace lfm
