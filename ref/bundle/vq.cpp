// Vector quantization of light field maps: k-means++ initialisation, Lloyd iterations on a
// training sample, a full nearest-codeword search for every block (vq.h says why each part is
// as it is).
#include "ref/bundle/vq.h"

#include "raster/parallel.h"

#include "ref/base/byte_order.h"
#include "ref/base/zlib_bytes.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

namespace lfm {
namespace {

// Blocks per parallel work item: fixed, so the split of the work does not depend on threads
// (results would not either: each item writes its own slots, and every sum is an integer).
constexpr int kVqChunk = 2048;

int dimension(int block) { return block * block * 3; }

bool valid_block(int b) { return b == 1 || b == 2 || b == 4 || b == 8; }

// Every block of the image as a vector (texel rows of the block, RGB), the image padded by
// repeating its last column and row (vq.h).
std::vector<std::uint8_t> gather_blocks(const std::uint8_t* rgb, int width, int height, int block) {
  const int bx_count = (width + block - 1) / block, by_count = (height + block - 1) / block;
  const int dim = dimension(block);
  std::vector<std::uint8_t> v(static_cast<std::size_t>(bx_count) * by_count * dim);
  std::size_t at = 0;
  for (int by = 0; by < by_count; ++by)
    for (int bx = 0; bx < bx_count; ++bx)
      for (int j = 0; j < block; ++j) {
        const int y = std::min(by * block + j, height - 1);
        for (int i = 0; i < block; ++i) {
          const int x = std::min(bx * block + i, width - 1);
          const std::uint8_t* p = rgb + (static_cast<std::size_t>(y) * width + x) * 3;
          v[at++] = p[0];
          v[at++] = p[1];
          v[at++] = p[2];
        }
      }
  return v;
}

// Sum of squared byte differences: at most 192 * 255^2 < 2^24 for block 8, exact in 32 bits.
std::uint32_t distance(const std::uint8_t* a, const std::uint8_t* b, int dim) {
  std::uint32_t s = 0;
  for (int d = 0; d < dim; ++d) {
    const int e = int(a[d]) - int(b[d]);
    s += static_cast<std::uint32_t>(e * e);
  }
  return s;
}

// Nearest codeword of every vector (the lowest index among equal distances), and its distance.
// Partial distance elimination: the sum stops, a texel row at a time, once it reaches the best
// so far (that codeword can no longer be strictly nearer), which changes no result.
void assign(const std::vector<std::uint8_t>& vectors, int dim,
            const std::vector<std::uint8_t>& codebook, int threads,
            std::vector<std::uint16_t>& label, std::vector<std::uint32_t>& dist) {
  const std::size_t count = vectors.size() / dim;
  const int codewords = static_cast<int>(codebook.size() / dim);
  int row = 3;  // the bytes of one texel row of a block: dim = 3 * block^2
  while (row * row < 3 * dim) row += 3;
  label.assign(count, 0);
  dist.assign(count, 0);
  const int chunks = static_cast<int>((count + kVqChunk - 1) / kVqChunk);
  parallel_for(chunks, threads, [&](int c) {
    const std::size_t end = std::min(count, static_cast<std::size_t>(c + 1) * kVqChunk);
    for (std::size_t i = static_cast<std::size_t>(c) * kVqChunk; i < end; ++i) {
      const std::uint8_t* v = vectors.data() + i * dim;
      std::uint32_t best = std::numeric_limits<std::uint32_t>::max();
      int best_c = 0;
      for (int k = 0; k < codewords; ++k) {
        const std::uint8_t* c = codebook.data() + static_cast<std::size_t>(k) * dim;
        std::uint32_t d = 0;
        for (int at = 0; at < dim && d < best; at += row) d += distance(v + at, c + at, row);
        if (d < best) {
          best = d;
          best_c = k;
        }
      }
      label[i] = static_cast<std::uint16_t>(best_c);
      dist[i] = best;
    }
  });
}

// k-means++ (Arthur and Vassilvitskii 2007): the first centre a uniformly drawn vector, each
// next one drawn with probability proportional to its squared distance to the nearest centre
// so far. Stops early when every vector coincides with a centre (fewer distinct vectors than
// codewords asked for). The draw maps the generator's 64 bits to [0, total) by a remainder:
// exact and the same everywhere (its bias, about total / 2^64, is negligible).
std::vector<std::uint8_t> kmeans_pp(const std::vector<std::uint8_t>& train, int dim,
                                    int codewords, std::uint64_t seed, int threads) {
  const std::size_t count = train.size() / dim;
  std::mt19937_64 rng(seed);
  std::vector<std::uint8_t> codebook;
  codebook.reserve(static_cast<std::size_t>(codewords) * dim);
  std::size_t first = static_cast<std::size_t>(rng() % count);
  codebook.insert(codebook.end(), train.begin() + first * dim, train.begin() + (first + 1) * dim);
  std::vector<std::uint32_t> nearest(count);
  const int chunks = static_cast<int>((count + kVqChunk - 1) / kVqChunk);
  auto update = [&](const std::uint8_t* centre, bool initial) {
    parallel_for(chunks, threads, [&](int c) {
      const std::size_t end = std::min(count, static_cast<std::size_t>(c + 1) * kVqChunk);
      for (std::size_t i = static_cast<std::size_t>(c) * kVqChunk; i < end; ++i) {
        const std::uint32_t d = distance(train.data() + i * dim, centre, dim);
        nearest[i] = initial ? d : std::min(nearest[i], d);
      }
    });
  };
  update(codebook.data(), true);
  for (int k = 1; k < codewords; ++k) {
    std::uint64_t total = 0;
    for (std::uint32_t d : nearest) total += d;
    if (total == 0) break;
    const std::uint64_t r = rng() % total;
    std::uint64_t cumulative = 0;
    std::size_t pick = 0;
    for (std::size_t i = 0; i < count; ++i) {
      cumulative += nearest[i];
      if (cumulative > r) {
        pick = i;
        break;
      }
    }
    codebook.insert(codebook.end(), train.begin() + pick * dim, train.begin() + (pick + 1) * dim);
    update(codebook.data() + static_cast<std::size_t>(k) * dim, false);
  }
  return codebook;
}

// Lloyd's algorithm on the training vectors: each codeword becomes the mean of its vectors,
// rounded half up (integer sums, so exact). A codeword left without vectors takes the
// training vector farthest from its own codeword (the lowest index on ties), which can only
// lower the distortion. Stops when an iteration changes no label.
void lloyd(const std::vector<std::uint8_t>& train, int dim, std::vector<std::uint8_t>& codebook,
           int iterations, int threads) {
  const std::size_t count = train.size() / dim;
  const int codewords = static_cast<int>(codebook.size() / dim);
  std::vector<std::uint16_t> label, previous;
  std::vector<std::uint32_t> dist;
  std::vector<std::uint64_t> sum(static_cast<std::size_t>(codewords) * dim);
  std::vector<std::uint64_t> members(codewords);
  for (int it = 0; it < iterations; ++it) {
    assign(train, dim, codebook, threads, label, dist);
    if (it > 0 && label == previous) return;
    std::fill(sum.begin(), sum.end(), 0);
    std::fill(members.begin(), members.end(), 0);
    for (std::size_t i = 0; i < count; ++i) {
      const std::uint8_t* v = train.data() + i * dim;
      std::uint64_t* s = sum.data() + static_cast<std::size_t>(label[i]) * dim;
      for (int d = 0; d < dim; ++d) s[d] += v[d];
      ++members[label[i]];
    }
    for (int k = 0; k < codewords; ++k) {
      std::uint8_t* c = codebook.data() + static_cast<std::size_t>(k) * dim;
      if (members[k] == 0) {
        std::size_t far = 0;
        for (std::size_t i = 1; i < count; ++i)
          if (dist[i] > dist[far]) far = i;
        std::memcpy(c, train.data() + far * dim, dim);
        dist[far] = 0;  // not taken twice in one iteration
        continue;
      }
      const std::uint64_t* s = sum.data() + static_cast<std::size_t>(k) * dim;
      for (int d = 0; d < dim; ++d)
        c[d] = static_cast<std::uint8_t>((s[d] + members[k] / 2) / members[k]);
    }
    previous.swap(label);
  }
}

[[noreturn]] void parse_error(const std::string& file, const std::string& field,
                              const std::string& what) {
  throw std::runtime_error(file + ": " + field + ": " + what +
                           " (a damaged or foreign file: rewrite the bundle with lfm process)");
}

// The checks vq_decode and vq_serialize share: the sizes agree and every index is in range.
void check_code(const VqCode& c) {
  if (c.width < 1 || c.width > kVqMaxSide || c.height < 1 || c.height > kVqMaxSide)
    throw std::invalid_argument("VqCode: width and height must be 1 to " + std::to_string(kVqMaxSide));
  if (!valid_block(c.block)) throw std::invalid_argument("VqCode: block must be 1, 2, 4 or 8");
  const std::size_t dim = dimension(c.block);
  if (c.codebook.empty() || c.codebook.size() % dim != 0 ||
      c.codebook.size() / dim > static_cast<std::size_t>(kVqMaxCodebookSize))
    throw std::invalid_argument("VqCode: codebook size must be 1 to 65536 codewords of block^2 * 3 bytes");
  if (c.indices.size() != static_cast<std::size_t>(c.blocks_x()) * c.blocks_y())
    throw std::invalid_argument("VqCode: indices must hold one index per block");
  const int cw = c.codewords();
  for (std::uint16_t i : c.indices)
    if (i >= cw) throw std::invalid_argument("VqCode: an index beyond the codebook");
}

}  // namespace

void validate_vq_options(const VqOptions& o) {
  if (!valid_block(o.block))
    throw std::invalid_argument("vq block must be 1, 2, 4 or 8 texels, not " + std::to_string(o.block));
  if (o.codebook_size < 1 || o.codebook_size > kVqMaxCodebookSize)
    throw std::invalid_argument("vq codebook size must be 1 to " + std::to_string(kVqMaxCodebookSize) +
                                ", not " + std::to_string(o.codebook_size));
  if (o.iterations < 0 || o.iterations > 10000)
    throw std::invalid_argument("vq iterations must be 0 to 10000, not " + std::to_string(o.iterations));
  if (o.training_vectors < 1)
    throw std::invalid_argument("vq training vectors must be at least 1, not " +
                                std::to_string(o.training_vectors));
}

VqCode vq_encode(const std::uint8_t* rgb, int width, int height, const VqOptions& options,
                 int threads) {
  validate_vq_options(options);
  if (width < 1 || height < 1 || width > kVqMaxSide || height > kVqMaxSide)
    throw std::invalid_argument("vq_encode: image sides must be 1 to " + std::to_string(kVqMaxSide));
  VqCode code;
  code.width = width;
  code.height = height;
  code.block = options.block;
  const int dim = dimension(options.block);
  const std::vector<std::uint8_t> vectors = gather_blocks(rgb, width, height, options.block);
  const std::size_t count = vectors.size() / dim;
  // The training sample: `training_vectors` blocks evenly spaced in block order.
  const std::size_t m = std::min(count, static_cast<std::size_t>(options.training_vectors));
  std::vector<std::uint8_t> train(m * dim);
  for (std::size_t i = 0; i < m; ++i) {
    const std::size_t src = static_cast<std::size_t>((static_cast<unsigned __int128>(i) * count) / m);
    std::memcpy(train.data() + i * dim, vectors.data() + src * dim, dim);
  }
  code.codebook = kmeans_pp(train, dim, options.codebook_size, options.seed, threads);
  lloyd(train, dim, code.codebook, options.iterations, threads);
  std::vector<std::uint32_t> dist;
  assign(vectors, dim, code.codebook, threads, code.indices, dist);
  return code;
}

std::vector<std::uint8_t> vq_decode(const VqCode& code) {
  check_code(code);
  const int b = code.block, bxs = code.blocks_x();
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(code.width) * code.height * 3);
  for (int y = 0; y < code.height; ++y)
    for (int x = 0; x < code.width; ++x) {
      const std::size_t word = code.indices[static_cast<std::size_t>(y / b) * bxs + x / b];
      const std::uint8_t* t =
          code.codebook.data() + (word * b * b + static_cast<std::size_t>(y % b) * b + x % b) * 3;
      std::uint8_t* p = rgb.data() + (static_cast<std::size_t>(y) * code.width + x) * 3;
      p[0] = t[0];
      p[1] = t[1];
      p[2] = t[2];
    }
  return rgb;
}

std::string vq_serialize(const VqCode& code) {
  check_code(code);
  const int cw = code.codewords();
  const int index_bytes = cw <= 256 ? 1 : 2;
  std::string plain(reinterpret_cast<const char*>(code.codebook.data()), code.codebook.size());
  plain.reserve(plain.size() + code.indices.size() * index_bytes);
  for (std::uint16_t i : code.indices) {
    plain.push_back(static_cast<char>(i & 0xff));
    if (index_bytes == 2) plain.push_back(static_cast<char>(i >> 8));
  }
  const std::string packed = deflate_bytes(plain, kVqDeflateLevel, "vq_serialize");
  std::string out(kVqMagic, 8);
  put_le32(out, static_cast<std::uint32_t>(code.width));
  put_le32(out, static_cast<std::uint32_t>(code.height));
  put_le32(out, static_cast<std::uint32_t>(code.block));
  put_le32(out, static_cast<std::uint32_t>(cw));
  put_le32(out, static_cast<std::uint32_t>(index_bytes));
  put_le32(out, static_cast<std::uint32_t>(packed.size()));
  out += packed;
  return out;
}

VqCode vq_parse(const std::string& bytes, const std::string& file) {
  if (bytes.size() < static_cast<std::size_t>(kVqHeaderBytes))
    parse_error(file, "header", "the file has " + std::to_string(bytes.size()) + " bytes, fewer than the " +
                                    std::to_string(kVqHeaderBytes) + "-byte header");
  if (bytes.compare(0, 8, kVqMagic, 8) != 0)
    parse_error(file, "magic", "not a vector-quantized atlas (expected \"LFMVQ1\")");
  const std::uint32_t width = get_le32(bytes, 8), height = get_le32(bytes, 12),
                      block = get_le32(bytes, 16), cw = get_le32(bytes, 20),
                      index_bytes = get_le32(bytes, 24), payload = get_le32(bytes, 28);
  auto range = [&](const char* field, std::uint32_t v, std::uint32_t lo, std::uint32_t hi) {
    if (v < lo || v > hi)
      parse_error(file, field, std::to_string(v) + " is outside " + std::to_string(lo) + " .. " +
                                   std::to_string(hi));
  };
  range("width", width, 1, kVqMaxSide);
  range("height", height, 1, kVqMaxSide);
  if (!valid_block(static_cast<int>(std::min<std::uint32_t>(block, 1000))))
    parse_error(file, "block", std::to_string(block) + " is not 1, 2, 4 or 8");
  range("codewords", cw, 1, kVqMaxCodebookSize);
  const std::uint32_t want_index_bytes = cw <= 256 ? 1 : 2;
  if (index_bytes != want_index_bytes)
    parse_error(file, "index_bytes", std::to_string(index_bytes) + " with " + std::to_string(cw) +
                                         " codewords (must be " + std::to_string(want_index_bytes) + ")");
  if (bytes.size() != kVqHeaderBytes + std::uint64_t(payload))
    parse_error(file, "payload_bytes", "the header says " + std::to_string(payload) + " bytes follow it, the file has " +
                                           std::to_string(bytes.size() - kVqHeaderBytes));
  const std::uint64_t dim = dimension(static_cast<int>(block));
  const std::uint64_t bx = (width + block - 1) / block, by = (height + block - 1) / block;
  const std::uint64_t codebook_bytes = std::uint64_t(cw) * dim;
  const std::uint64_t plain_size = codebook_bytes + bx * by * index_bytes;
  if (plain_size > kVqMaxInflateRatio * payload + 64)
    parse_error(file, "payload_bytes", std::to_string(payload) + " bytes cannot inflate to the " +
                                           std::to_string(plain_size) + " the header needs");
  std::string plain;
  if (!inflate_exact(std::string_view(bytes).substr(kVqHeaderBytes, payload), plain_size, plain))
    parse_error(file, "payload", "not a zlib stream of exactly the header's " + std::to_string(plain_size) +
                                     " bytes (codebook and indices)");
  VqCode code;
  code.width = static_cast<int>(width);
  code.height = static_cast<int>(height);
  code.block = static_cast<int>(block);
  code.codebook.assign(plain.begin(), plain.begin() + codebook_bytes);
  std::size_t at = codebook_bytes;
  code.indices.resize(bx * by);
  for (std::size_t i = 0; i < code.indices.size(); ++i) {
    std::uint16_t v = static_cast<std::uint8_t>(plain[at++]);
    if (index_bytes == 2) v = static_cast<std::uint16_t>(v | (static_cast<std::uint8_t>(plain[at++]) << 8));
    if (v >= cw)
      parse_error(file, "indices[" + std::to_string(i) + "]",
                  std::to_string(v) + " is beyond the " + std::to_string(cw) + " codewords");
    code.indices[i] = v;
  }
  return code;
}

std::uint64_t vq_squared_error(const std::uint8_t* a, const std::uint8_t* b, std::size_t bytes) {
  std::uint64_t s = 0;
  for (std::size_t i = 0; i < bytes; ++i) {
    const int e = int(a[i]) - int(b[i]);
    s += static_cast<std::uint64_t>(e * e);
  }
  return s;
}

double vq_psnr(const std::uint8_t* a, const std::uint8_t* b, std::size_t bytes) {
  const std::uint64_t se = vq_squared_error(a, b, bytes);
  if (se == 0 || bytes == 0) return kVqPsnrCap;
  const double mse = static_cast<double>(se) / static_cast<double>(bytes);
  return std::min(kVqPsnrCap, 10.0 * std::log10(255.0 * 255.0 / mse));
}

}  // namespace lfm
