// Vector quantization (ref/bundle/vq.h): exact decoding, byte-identical codes for any thread
// count, k-means doing its job (exact on images with few distinct blocks, Lloyd lowering the
// error, known centroids), padding, the serialized form and its validation.
#include "ref/bundle/vq.h"

#include <doctest/doctest.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

// A smooth image with noise: like a light field map, it has structure k-means can find.
std::vector<std::uint8_t> test_image(int w, int h, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        const double v = 127.5 + 100 * std::sin(0.11 * x + 0.7 * c) * std::cos(0.07 * y - 0.3 * c) +
                         static_cast<double>(rng() % 9) - 4;
        rgb[(static_cast<std::size_t>(y) * w + x) * 3 + c] =
            static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 255.0)));
      }
  return rgb;
}

std::string error_of(const std::string& bytes) {
  try {
    lfm::vq_parse(bytes, "atlas.vq");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

void put_u32(std::string& s, std::size_t at, std::uint32_t v) {
  for (int b = 0; b < 4; ++b) s[at + b] = static_cast<char>((v >> (8 * b)) & 0xff);
}

std::string deflated(const std::string& plain) {
  uLongf n = compressBound(static_cast<uLong>(plain.size()));
  std::string out(n, '\0');
  REQUIRE(compress2(reinterpret_cast<Bytef*>(out.data()), &n, reinterpret_cast<const Bytef*>(plain.data()),
                    static_cast<uLong>(plain.size()), 9) == Z_OK);
  out.resize(n);
  return out;
}

// A file of the format written by hand: the header fields and a payload of `plain` deflated.
std::string vq_file(std::uint32_t w, std::uint32_t h, std::uint32_t block, std::uint32_t cw,
                    std::uint32_t index_bytes, const std::string& plain) {
  const std::string payload = deflated(plain);
  std::string s(lfm::kVqMagic, 8);
  s.resize(lfm::kVqHeaderBytes);
  const std::uint32_t fields[6] = {w, h, block, cw, index_bytes, static_cast<std::uint32_t>(payload.size())};
  for (int f = 0; f < 6; ++f) put_u32(s, 8 + 4 * f, fields[f]);
  return s + payload;
}

}  // namespace

TEST_CASE("vq: the code, its bytes and its decode do not depend on the thread count") {
  const int w = 203, h = 141;  // not multiples of the block: padded
  const auto img = test_image(w, h, 7);
  lfm::VqOptions o;
  o.codebook_size = 64;
  o.training_vectors = 1000;  // fewer than the 51 * 36 blocks: the sample is a subset
  const lfm::VqCode one = lfm::vq_encode(img.data(), w, h, o, 1);
  const std::string bytes = lfm::vq_serialize(one);
  for (int threads : {2, 3, 8}) {
    const lfm::VqCode many = lfm::vq_encode(img.data(), w, h, o, threads);
    CHECK(lfm::vq_serialize(many) == bytes);
  }
  CHECK(one.blocks_x() == 51);
  CHECK(one.blocks_y() == 36);
  CHECK(one.codewords() == 64);
  CHECK(bytes.size() > static_cast<std::size_t>(lfm::kVqHeaderBytes));
  // The same options and seed: the same code; another seed: another codebook.
  CHECK(lfm::vq_serialize(lfm::vq_encode(img.data(), w, h, o, 1)) == bytes);
  lfm::VqOptions other = o;
  other.seed = 12345;
  CHECK(lfm::vq_serialize(lfm::vq_encode(img.data(), w, h, other, 1)) != bytes);
}

TEST_CASE("vq: serialize and parse round-trip, and decode is the codeword table") {
  const int w = 37, h = 22;
  const auto img = test_image(w, h, 3);
  for (int block : {1, 2, 4, 8}) {
    for (int size : {5, 300}) {  // 300 codewords: two-byte indices (block 1 has enough distinct texels)
      lfm::VqOptions o;
      o.block = block;
      o.codebook_size = size;
      const lfm::VqCode c = lfm::vq_encode(img.data(), w, h, o, 2);
      const std::string bytes = lfm::vq_serialize(c);
      const lfm::VqCode back = lfm::vq_parse(bytes, "atlas.vq");
      CHECK(back.width == w);
      CHECK(back.height == h);
      CHECK(back.block == block);
      CHECK(back.codebook == c.codebook);
      CHECK(back.indices == c.indices);
      const auto dec = lfm::vq_decode(back);
      REQUIRE(dec.size() == img.size());
      // Every texel is its block's codeword texel.
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          const int word = c.indices[(y / block) * c.blocks_x() + x / block];
          for (int ch = 0; ch < 3; ++ch)
            REQUIRE(dec[(y * w + x) * 3 + ch] ==
                    c.codebook[(word * block * block + (y % block) * block + x % block) * 3 + ch]);
        }
      const int index_bytes = c.codewords() <= 256 ? 1 : 2;
      CHECK(static_cast<int>(static_cast<std::uint8_t>(bytes[24])) == index_bytes);
      if (block == 1 && size == 300) CHECK(index_bytes == 2);
    }
  }
}

TEST_CASE("vq: an image with fewer distinct blocks than codewords is coded exactly") {
  // 4 distinct 4x4 blocks in a 32x32 image (a checker of tiles), codebook 16: the codebook
  // stops at the 4 distinct vectors and the decode equals the image.
  const int w = 32, h = 32;
  std::vector<std::uint8_t> img(w * h * 3);
  const std::uint8_t colours[4][3] = {{0, 0, 0}, {255, 10, 20}, {30, 200, 40}, {7, 8, 250}};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int t = ((x / 4) + 2 * ((y / 4) % 2)) % 4;
      for (int c = 0; c < 3; ++c) img[(y * w + x) * 3 + c] = colours[t][c] + ((x % 4) == 1 ? 1 : 0);
    }
  lfm::VqOptions o;
  o.codebook_size = 16;
  const lfm::VqCode c = lfm::vq_encode(img.data(), w, h, o, 2);
  CHECK(c.codewords() == 4);
  CHECK(lfm::vq_decode(c) == img);
  CHECK(lfm::vq_psnr(img.data(), lfm::vq_decode(c).data(), img.size()) == lfm::kVqPsnrCap);
}

TEST_CASE("vq: k-means finds the cluster means, and Lloyd's iterations lower the error") {
  // Block 1 (a colour quantizer): two clusters of grey levels 10..14 and 200..204, codebook 2:
  // the codewords are the clusters' means, 12 and 202, rounded half up.
  std::vector<std::uint8_t> img;
  for (int i = 0; i < 50; ++i)
    for (int v : {10, 11, 12, 13, 14, 200, 201, 202, 203, 204}) img.insert(img.end(), 3, static_cast<std::uint8_t>(v));
  lfm::VqOptions o;
  o.block = 1;
  o.codebook_size = 2;
  const lfm::VqCode c = lfm::vq_encode(img.data(), 500, 1, o, 1);
  REQUIRE(c.codewords() == 2);
  const int lo = std::min(c.codebook[0], c.codebook[3]), hi = std::max(c.codebook[0], c.codebook[3]);
  CHECK(lo == 12);
  CHECK(hi == 202);

  const int w = 160, h = 120;
  const auto smooth = test_image(w, h, 11);
  lfm::VqOptions none;
  none.codebook_size = 32;
  none.iterations = 0;
  lfm::VqOptions some = none;
  some.iterations = 16;
  const auto d0 = lfm::vq_decode(lfm::vq_encode(smooth.data(), w, h, none, 2));
  const auto d16 = lfm::vq_decode(lfm::vq_encode(smooth.data(), w, h, some, 2));
  const auto e0 = lfm::vq_squared_error(smooth.data(), d0.data(), smooth.size());
  const auto e16 = lfm::vq_squared_error(smooth.data(), d16.data(), smooth.size());
  CHECK(e16 < e0);
  // A larger codebook codes better.
  lfm::VqOptions big = some;
  big.codebook_size = 256;
  const auto d256 = lfm::vq_decode(lfm::vq_encode(smooth.data(), w, h, big, 2));
  CHECK(lfm::vq_squared_error(smooth.data(), d256.data(), smooth.size()) < e16);
}

TEST_CASE("vq: options out of range are refused, naming the option") {
  const auto img = test_image(8, 8, 1);
  auto refused = [&](lfm::VqOptions o, const std::string& word) {
    try {
      lfm::vq_encode(img.data(), 8, 8, o, 1);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what()).find(word) != std::string::npos;
    }
    return false;
  };
  lfm::VqOptions o;
  o.block = 3;
  CHECK(refused(o, "block"));
  o = {};
  o.codebook_size = 0;
  CHECK(refused(o, "codebook"));
  o.codebook_size = 65537;
  CHECK(refused(o, "codebook"));
  o = {};
  o.iterations = -1;
  CHECK(refused(o, "iterations"));
  o = {};
  o.training_vectors = 0;
  CHECK(refused(o, "training"));
}

TEST_CASE("vq: a damaged file is refused naming the file and the field") {
  const auto img = test_image(20, 12, 5);
  lfm::VqOptions o;
  o.codebook_size = 8;
  const std::string good = lfm::vq_serialize(lfm::vq_encode(img.data(), 20, 12, o, 1));
  CHECK(error_of(good).empty());

  auto with = [&](std::size_t at, std::uint32_t v) {
    std::string s = good;
    put_u32(s, at, v);
    return error_of(s);
  };
  auto names = [](const std::string& err, const std::string& field) {
    return err.find("atlas.vq") != std::string::npos && err.find(field) != std::string::npos;
  };
  CHECK(names(error_of(good.substr(0, 10)), "header"));
  CHECK(names(error_of("LFMVQ2\r\n" + good.substr(8)), "magic"));
  CHECK(names(with(8, 0), "width"));
  CHECK(names(with(8, lfm::kVqMaxSide + 1), "width"));
  CHECK(names(with(12, 0xffffffffu), "height"));
  CHECK(names(with(16, 3), "block"));
  CHECK(names(with(16, 0x40000000u), "block"));
  CHECK(names(with(20, 0), "codewords"));
  CHECK(names(with(20, 70000), "codewords"));
  CHECK(names(with(24, 2), "index_bytes"));
  CHECK(names(with(28, 5), "payload_bytes"));  // the header and the file disagree
  CHECK(names(error_of(good + "x"), "payload_bytes"));
  CHECK(names(error_of(good.substr(0, good.size() - 1)), "payload_bytes"));
  CHECK(names(with(20, 9), "payload"));  // one codeword more than the stream holds
  // A stream cut short (the header's payload size fitted to it): not the header's bytes.
  {
    std::string cut = good.substr(0, good.size() - 3);
    put_u32(cut, 28, static_cast<std::uint32_t>(cut.size() - lfm::kVqHeaderBytes));
    CHECK(names(error_of(cut), "payload"));
  }
  // 20 x 12 texels, block 4: 5 x 3 blocks, 8 codewords of 48 bytes.
  const std::string codebook(8 * 48, '\x10');
  std::string indices(15, '\x03');
  CHECK(error_of(vq_file(20, 12, 4, 8, 1, codebook + indices)).empty());
  indices.back() = 8;  // an index beyond the codebook: the last block's
  CHECK(names(error_of(vq_file(20, 12, 4, 8, 1, codebook + indices)), "indices[14]"));
  // Two-byte indices, 300 codewords: block 7 has the last, 299 (0x012b, little-endian); 300 is
  // beyond the codebook.
  const std::string big_codebook(300 * 48, '\x20');
  auto wide = [](int last) {
    std::string w;
    for (int i = 0; i < 15; ++i)
      w += i == 7 ? std::string{static_cast<char>(last & 0xff), static_cast<char>(last >> 8)} : std::string{'\x01', '\0'};
    return w;
  };
  CHECK(lfm::vq_parse(vq_file(20, 12, 4, 300, 2, big_codebook + wide(299)), "atlas.vq").indices[7] == 299);
  CHECK(names(error_of(vq_file(20, 12, 4, 300, 2, big_codebook + wide(300))), "indices[7]"));
  // A width and height that would need gigabytes from a few bytes: refused before allocating.
  std::string huge = good;
  put_u32(huge, 8, lfm::kVqMaxSide);
  put_u32(huge, 12, lfm::kVqMaxSide);
  CHECK(names(error_of(huge), "payload_bytes"));

  // Random damage: an error or a valid code, never a crash.
  std::mt19937 rng(99);
  for (int trial = 0; trial < 2000; ++trial) {
    std::string s = good;
    const int flips = 1 + static_cast<int>(rng() % 4);
    for (int f = 0; f < flips; ++f) s[rng() % s.size()] = static_cast<char>(rng() & 0xff);
    if (rng() % 5 == 0) s.resize(rng() % s.size());
    try {
      const lfm::VqCode c = lfm::vq_parse(s, "atlas.vq");
      CHECK(lfm::vq_decode(c).size() == static_cast<std::size_t>(c.width) * c.height * 3);
    } catch (const std::runtime_error&) {
    }
  }
}
