// The VQ modes of compressed bundles (compress.h): an atlas coded by ref/bundle/vq.h, alone
// (.vq) or with a codebook of BC1 blocks (.vqbc1), and read back to exact integers.
#include "ref/bundle/compress.h"

#include "raster/bc1.h"
#include "ref/base/byte_order.h"
#include "ref/base/files.h"

#include <cstring>
#include <stdexcept>

namespace lfm {

namespace {

constexpr std::size_t kVqBc1HeaderBytes = 8 + 4 * 4;


// The .vqbc1 file a w x h atlas can be at most: the header, a full codebook, 2-byte indices.
std::uintmax_t most_vq_bc1_bytes(int w, int h) {
  return kVqBc1HeaderBytes + static_cast<std::uintmax_t>(kVqMaxCodebookSize) * kBc1BlockBytes +
         static_cast<std::uintmax_t>(w / 4) * (h / 4) * 2;
}
// The .vq file likewise (vq.h's format).
std::uintmax_t most_vq_bytes(int w, int h) {
  const std::uintmax_t blocks = static_cast<std::uintmax_t>(w) * h;  // blocks of side 1 at most
  return kVqHeaderBytes + static_cast<std::uintmax_t>(kVqMaxCodebookSize) * kVqMaxBlock * kVqMaxBlock * 3 + blocks * 2;
}

}  // namespace

void vq_atlas(Atlas& a, const VqOptions& options, bool bc1, int threads) {
  const VqCode code = vq_encode(a.rgb.data(), a.width, a.height, options, threads);
  if (!bc1) {
    a.stored = vq_serialize(code);
    a.rgb = vq_decode(code);
    a.format = AtlasFormat::vq;
    a.file = with_extension(a.file, ".vq");
    return;
  }
  // One codeword per BC1 block (block 4, sizes multiples of 4): each codeword BC1-encoded once,
  // as a 4 x 4 image of its own, so that equal codewords give equal blocks.
  if (code.block != kBc1BlockSide || a.width % 4 != 0 || a.height % 4 != 0)
    throw std::invalid_argument("vq+bc1: needs block 4 and an atlas padded to multiples of 4");
  const int n = code.codewords();
  std::vector<std::uint8_t> codebook(static_cast<std::size_t>(n) * kBc1BlockBytes);
  for (int c = 0; c < n; ++c) {
    const std::vector<std::uint8_t> block = encode_bc1(code.codebook.data() + static_cast<std::size_t>(c) * 48, 4, 4, 4, 4, 1);
    std::memcpy(codebook.data() + static_cast<std::size_t>(c) * kBc1BlockBytes, block.data(), kBc1BlockBytes);
  }
  a.stored = vq_bc1_bytes(a.width, a.height, codebook, code.indices);
  a.bc1 = read_vq_bc1(a.stored, a.file, a.width, a.height);
  a.rgb = raster::decode_bc1(a.bc1.data(), a.width, a.height, raster::Bc1Decode::ext_spec);
  a.format = AtlasFormat::vq_bc1;
  a.file = with_extension(a.file, ".vqbc1");
}

std::string vq_bc1_bytes(int width, int height, const std::vector<std::uint8_t>& codebook,
                         const std::vector<std::uint16_t>& indices) {
  const std::uint32_t n = static_cast<std::uint32_t>(codebook.size() / kBc1BlockBytes);
  const int index_bytes = n <= 256 ? 1 : 2;
  std::string s(kVqBc1Magic, 8);
  for (std::uint32_t v : {static_cast<std::uint32_t>(width), static_cast<std::uint32_t>(height), n,
                          static_cast<std::uint32_t>(index_bytes)})
    put_le32(s, v);
  s.append(reinterpret_cast<const char*>(codebook.data()), codebook.size());
  for (std::uint16_t i : indices) {
    s.push_back(static_cast<char>(i & 0xFF));
    if (index_bytes == 2) s.push_back(static_cast<char>(i >> 8));
  }
  return s;
}

std::vector<std::uint8_t> read_vq_bc1(const std::string& s, const std::string& file, int width, int height) {
  auto fail = [&](const std::string& field, const std::string& what) {
    throw std::runtime_error(file + ": " + field + ": " + what);
  };
  if (s.size() < kVqBc1HeaderBytes) fail("header", "the file has " + std::to_string(s.size()) + " bytes, less than the 24-byte header");
  if (std::memcmp(s.data(), kVqBc1Magic, 8) != 0) fail("magic", "not a .vqbc1 file (expected \"LFMVQB1\\n\")");
  if (width % 4 != 0 || height % 4 != 0 || get_le32(s, 8) != static_cast<std::uint32_t>(width))
    fail("width", std::to_string(get_le32(s, 8)) + ", expected the manifest's " + std::to_string(width) + " (a multiple of 4)");
  if (get_le32(s, 12) != static_cast<std::uint32_t>(height))
    fail("height", std::to_string(get_le32(s, 12)) + ", expected the manifest's " + std::to_string(height));
  const std::uint32_t n = get_le32(s, 16), index_bytes = get_le32(s, 20);
  if (n < 1 || n > static_cast<std::uint32_t>(kVqMaxCodebookSize))
    fail("codewords", std::to_string(n) + " outside [1, " + std::to_string(kVqMaxCodebookSize) + "]");
  if (index_bytes != (n <= 256 ? 1u : 2u))
    fail("index_bytes", std::to_string(index_bytes) + ", expected " + (n <= 256 ? "1" : "2") + " for " + std::to_string(n) + " codewords");
  const std::size_t blocks = static_cast<std::size_t>(width / 4) * (height / 4);
  const std::size_t expected = kVqBc1HeaderBytes + static_cast<std::size_t>(n) * kBc1BlockBytes + blocks * index_bytes;
  if (s.size() != expected)
    fail("size", "the file has " + std::to_string(s.size()) + " bytes, expected " + std::to_string(expected) +
                     " (the header, 8 bytes per codeword, index_bytes per block)");
  const std::uint8_t* book = reinterpret_cast<const std::uint8_t*>(s.data()) + kVqBc1HeaderBytes;
  const std::uint8_t* idx = book + static_cast<std::size_t>(n) * kBc1BlockBytes;
  std::vector<std::uint8_t> out(blocks * kBc1BlockBytes);
  for (std::size_t b = 0; b < blocks; ++b) {
    const std::uint32_t i = index_bytes == 1 ? idx[b] : static_cast<std::uint32_t>(idx[2 * b] | idx[2 * b + 1] << 8);
    if (i >= n) fail("indices[" + std::to_string(b) + "]", std::to_string(i) + " is not below the " + std::to_string(n) + " codewords");
    std::memcpy(out.data() + b * kBc1BlockBytes, book + static_cast<std::size_t>(i) * kBc1BlockBytes, kBc1BlockBytes);
  }
  return out;
}

void read_vq_atlas(Atlas& a, const std::filesystem::path& path, const std::string& what) {
  const std::string name = what + " (" + a.file + ")";
  const bool bc1 = a.format == AtlasFormat::vq_bc1;
  // Limits before allocation: the most a file of the manifest's sizes can hold.
  const std::uintmax_t most = bc1 ? most_vq_bc1_bytes(a.width, a.height) : most_vq_bytes(a.width, a.height);
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw std::runtime_error(name + ": cannot read its size: " + ec.message());
  if (size > most)
    throw std::runtime_error(name + ": " + std::to_string(size) + " bytes, more than a " + std::to_string(a.width) + "x" +
                             std::to_string(a.height) + " atlas's file can hold (" + std::to_string(most) + ")");
  a.stored = read_file(path);
  if (bc1) {
    a.bc1 = read_vq_bc1(a.stored, name, a.width, a.height);
    a.rgb = raster::decode_bc1(a.bc1.data(), a.width, a.height, raster::Bc1Decode::ext_spec);
    return;
  }
  const VqCode code = vq_parse(a.stored, name);
  if (code.width != a.width || code.height != a.height)
    throw std::runtime_error(name + ": width: the code is " + std::to_string(code.width) + "x" + std::to_string(code.height) +
                             ", expected the manifest's " + std::to_string(a.width) + "x" + std::to_string(a.height));
  a.rgb = vq_decode(code);
}

}  // namespace lfm
