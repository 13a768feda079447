// Base64 (RFC 4648, standard alphabet, padded): how the pages the project writes (the viewer,
// the conformance report) embed PNG files as data: URLs, which a page opened from the file
// system may hand to WebGL without breaking the same-origin rule.
#pragma once

#include <string>
#include <string_view>

namespace lfm {

std::string base64_encode(std::string_view bytes);

// The bytes of base64 text (padded or not; ASCII whitespace is skipped, as in text a browser
// wrote into a page). Throws std::invalid_argument naming the offset of the first character
// outside the alphabet, or a length no encoder writes.
std::string base64_decode(std::string_view text);

// "data:image/png;base64,..." for the bytes of a PNG file.
std::string png_data_url(std::string_view png_bytes);

}  // namespace lfm
