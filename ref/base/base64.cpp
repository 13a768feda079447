#include "ref/base/base64.h"

#include <algorithm>
#include <cstdint>

namespace lfm {

std::string base64_encode(std::string_view bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string o;
  o.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
    std::uint32_t v = 0;
    for (std::size_t k = 0; k < 3; ++k)
      v = (v << 8) | (k < n ? static_cast<unsigned char>(bytes[i + k]) : 0u);
    for (std::size_t k = 0; k < 4; ++k) o += k <= n ? kAlphabet[(v >> (18 - 6 * k)) & 63] : '=';
  }
  return o;
}

std::string png_data_url(std::string_view png_bytes) {
  return "data:image/png;base64," + base64_encode(png_bytes);
}

}  // namespace lfm
