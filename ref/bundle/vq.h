// Vector quantization of light field maps (LFM paper, Chen et al. 2002, section "Compression
// of light field maps": the surface maps and view maps of each term coded as indices into a
// codebook). An RGB8 image is cut into block x block texel blocks; each block is a vector of
// block * block * 3 bytes; a codebook of at most codebook_size vectors is trained by k-means
// (Lloyd's algorithm) and every block is replaced by the index of its nearest codeword.
//
// Determinism: the codebook and the indices are a function of the image and the options only,
// byte for byte, for any thread count: distances and centroid sums are exact integers (sums of
// squared byte differences, sums of bytes), so no reduction depends on its order; ties go to
// the lowest codeword index; the seeded generator (std::mt19937_64, specified bit for bit by
// the C++ standard) is mapped to integers without std::uniform_*_distribution (whose results
// differ between standard libraries).
//
// Decoding is a table look-up: any implementation decodes the same bytes.
//
// This header sits below bundle.h and includes nothing of ref/bundle: a bundle stores VqCode
// (ref/bundle/README.md says how) and decodes it to an atlas before rendering.
//
// Does not implement: tree-structured search, a perceptual metric (the metric is the squared
// error of the stored bytes, which is what the bundle's PSNR counts), codebooks shared between
// images (one codebook per image: per term, sign part and kind when a bundle calls it per
// atlas), entropy coding of the indices.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace lfm {

// Defaults, each with its reason (their cost in PSNR on the bunny: ref/studies/SWEEP.md
// "Compression"):
// - block 4: a 4 x 4 block matches BC1's block, so a VQ-coded atlas that is then BC1-encoded
//   has one codeword per BC1 block; one index byte per 16 texels (48 bytes of RGB) is 48:1
//   before the codebook and deflate. Block 2 (12:1) costs 0.39-0.49 times block 4's dB.
// - codebook 256: one byte per index; a larger codebook needs two.
// - iterations 16: a cap that bounds the encoding time (each iteration is a full search of the
//   training sample); Lloyd's algorithm stops earlier when no training vector changes codeword.
// - training vectors 65536: the codebook is trained on at most that many blocks, evenly spaced
//   in the image (every block when there are fewer); every block is then coded by a full
//   search. 65536 samples are 256 per codeword; training on all of a 2452 x 2506 atlas's
//   384,000 blocks would cost six times as much per iteration.
inline constexpr int kVqDefaultBlock = 4;
inline constexpr int kVqDefaultCodebookSize = 256;
inline constexpr int kVqDefaultIterations = 16;
inline constexpr int kVqDefaultTrainingVectors = 65536;
inline constexpr std::uint64_t kVqDefaultSeed = 0x4c464d5651ull;  // "LFMVQ"

// Limits of the serialized form (vq_parse checks them before allocating anything).
inline constexpr int kVqMaxSide = 1 << 15;        // width, height: an atlas side in texels
inline constexpr int kVqMaxBlock = 8;             // block side: 1, 2, 4 or 8
inline constexpr int kVqMaxCodebookSize = 65536;  // uint16 indices

struct VqOptions {
  int block = kVqDefaultBlock;                  // block side in texels: 1, 2, 4 or 8
  int codebook_size = kVqDefaultCodebookSize;   // at most this many codewords, 1 .. 65536
  int iterations = kVqDefaultIterations;        // Lloyd iterations after k-means++ (0: none)
  int training_vectors = kVqDefaultTrainingVectors;  // blocks the codebook is trained on
  std::uint64_t seed = kVqDefaultSeed;          // k-means++ initialisation
};

// The coded image. blocks_x = ceil(width / block), blocks_y = ceil(height / block); an image
// whose sides are not multiples of block is padded on the right and bottom by repeating its
// last column and row (the padding texels are coded, and dropped when decoding).
struct VqCode {
  int width = 0, height = 0, block = kVqDefaultBlock;
  // codeword c, texel (i, j) of the block (i to the right, j down), channel ch:
  // codebook[(c * block * block + j * block + i) * 3 + ch]. Its size is a multiple of
  // block * block * 3: the number of codewords, at most codebook_size (fewer when the image has
  // fewer distinct blocks).
  std::vector<std::uint8_t> codebook;
  // Per block, rows of blocks from the image's row 0: the codeword of block (bx, by) is
  // indices[by * blocks_x + bx].
  std::vector<std::uint16_t> indices;
  int blocks_x() const { return block > 0 ? (width + block - 1) / block : 0; }
  int blocks_y() const { return block > 0 ? (height + block - 1) / block : 0; }
  int codewords() const { return block > 0 ? static_cast<int>(codebook.size()) / (block * block * 3) : 0; }
};

// Throws std::invalid_argument naming the option when it is out of range.
void validate_vq_options(const VqOptions& o);

// Codes an RGB8 image (width * height * 3 bytes, row 0 first). The result does not depend on
// threads (the search over blocks runs on that many threads, raster/parallel.h).
VqCode vq_encode(const std::uint8_t* rgb, int width, int height, const VqOptions& options,
                 int threads = 1);
// The decoded image: width * height * 3 bytes, row 0 first, each block its codeword.
// Throws std::invalid_argument when the code is inconsistent (vq_parse's checks).
std::vector<std::uint8_t> vq_decode(const VqCode& code);

// The stored bytes (little-endian; this is the format's definition):
//   magic "LFMVQ1\r\n" (8 bytes), then uint32 width, height, block, codewords, index_bytes
//   (1 when codewords <= 256, else 2) and payload_bytes, then payload_bytes bytes: a zlib
//   stream (RFC 1950, deflate) of the codebook (codewords * block^2 * 3 bytes) followed by the
//   indices (blocks_x * blocks_y * index_bytes bytes). Nothing follows. Deflate is lossless,
//   so the decode is still the same bytes everywhere; it pays because an atlas's index map
//   repeats (empty regions, the zero sign parts, tile borders), which a fixed-rate code cannot
//   use. The stream is written at kVqDeflateLevel with zlib (Debian zlib1g-dev, which libpng
//   and OpenImageIO already need); another zlib version may write other bytes for the same
//   code, all of them decoding to it.
inline constexpr char kVqMagic[9] = "LFMVQ1\r\n";
inline constexpr int kVqHeaderBytes = 8 + 6 * 4;
inline constexpr int kVqDeflateLevel = 9;  // the smallest stream (encoding time is k-means')
// Deflate cannot expand its input more than 1032 times (RFC 1951: a 258-byte match per
// ~2 bits): a header whose payload would have to inflate more is refused before allocating.
inline constexpr std::uint64_t kVqMaxInflateRatio = 1032;
std::string vq_serialize(const VqCode& code);
// Parses vq_serialize's bytes; `file` names them in errors. Checks the magic, each header
// field against its limit, the total size against the header and the inflated size against
// what the payload can hold, before allocating; then that the stream inflates to exactly the
// header's size, and every index against the codeword count; throws std::runtime_error
// "FILE: FIELD ...: what to do".
VqCode vq_parse(const std::string& bytes, const std::string& file);

// Squared error of a decoded image against the original, summed over every byte (the measure
// k-means minimizes), and the PSNR it gives (dB, 8-bit peak; capped at kVqPsnrCap when equal).
inline constexpr double kVqPsnrCap = 99.0;
std::uint64_t vq_squared_error(const std::uint8_t* a, const std::uint8_t* b, std::size_t bytes);
double vq_psnr(const std::uint8_t* a, const std::uint8_t* b, std::size_t bytes);

}  // namespace lfm
