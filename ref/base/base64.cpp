#include "ref/base/base64.h"

#include <algorithm>
#include <cstdint>
#include <stdexcept>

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

std::string base64_decode(std::string_view text) {
  std::string o;
  o.reserve(text.size() / 4 * 3);
  std::uint32_t acc = 0;
  int bits = 0, padding = 0;
  std::size_t symbols = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == ' ' || c == '\n' || c == '\r' || c == '\t') continue;
    int v = -1;
    if (c >= 'A' && c <= 'Z') v = c - 'A';
    else if (c >= 'a' && c <= 'z') v = c - 'a' + 26;
    else if (c >= '0' && c <= '9') v = c - '0' + 52;
    else if (c == '+') v = 62;
    else if (c == '/') v = 63;
    else if (c == '=' && padding < 2) {
      ++padding;
      ++symbols;
      continue;
    }
    if (v < 0 || padding > 0)
      throw std::invalid_argument("base64: character " + std::to_string(i) + " is not base64 text");
    ++symbols;
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      o += static_cast<char>((acc >> bits) & 255u);
    }
  }
  if (symbols % 4 == 1 || (padding > 0 && symbols % 4 != 0))
    throw std::invalid_argument("base64: " + std::to_string(symbols) + " symbols is not a length an encoder writes");
  return o;
}

std::string png_data_url(std::string_view png_bytes) {
  return "data:image/png;base64," + base64_encode(png_bytes);
}

}  // namespace lfm
