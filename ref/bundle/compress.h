// Compressed atlases: a bundle whose atlases are stored as BC1 (S3TC DXT1) blocks, the texture
// format a real LFM viewer keeps its maps in on the GPU (the paper's S3TC). `lfm process
// --compress bc1` (ref/pipeline/pipeline.h ProcessOptions::compress) calls compress_bundle on
// the tiled bundle; write_bundle writes each atlas as a KTX 1 file and read_bundle reads it
// back (format: ref/bundle/README.md "Compressed atlases").
//
//  - Padding: a BC1 texture is made of 4x4 blocks, so every atlas (and, adaptive, every term's
//    cut height) is padded to a multiple of 4 on the right and at the bottom; the manifest's
//    atlas sizes are the padded ones (texture coordinates are normalized by them). No tile or
//    block reaches a padding texel, so the encoder gives them no weight (squish's mask) and
//    they hold whatever their block decodes to.
//  - Encoding: libsquish (Debian libsquish-dev), every 4x4 block on its own with
//    squish::CompressMasked at its best quality (kColourIterativeClusterFit), so the bytes do
//    not depend on the thread count. Colour metric uniform (1, 1, 1): an atlas is not viewed
//    as an image; each channel of a factor multiplies the same channel of the other factor,
//    and the PSNR we measure (lfm eval) weighs R, G and B alike.
//  - Decoding: Atlas::rgb holds the blocks decoded by the EXT spec's formula
//    (raster::Bc1Decode::ext_spec); render.h hands the blocks themselves to the draw list, so
//    each profile decodes them its own way.
#pragma once

#include "ref/bundle/bundle.h"
#include "ref/bundle/vq.h"

#include <nlohmann/json_fwd.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace lfm {

inline constexpr const char* kCompressNone = "";
inline constexpr const char* kCompressBc1 = "bc1";
inline constexpr const char* kCompressVq = "vq";
inline constexpr const char* kCompressVqBc1 = "vq+bc1";
inline constexpr const char* kCompressQuant = "quant";
// quant's texels (the hypotenuse texels extrapolated in integers), each atlas range-coded by
// the layout (ref/bundle/pack.h, .lfmp files).
inline constexpr const char* kCompressPack = "pack";
// The values of --compress and of a case's modelling.compress, for help texts.
inline constexpr const char* kCompressModes = "bc1, vq, vq+bc1, quant or pack";
// The modes whose texels are quant's rounded bytes (quant_steps apply): quant and pack.
inline bool quant_texels(const std::string& mode) { return mode == kCompressQuant || mode == kCompressPack; }

// Quant: each term's 8-bit texels rounded to multiples of the term's step, the atlases kept
// as PNG files (every reader of an uncompressed bundle reads them). Why: a term's texels cost
// the file the same bits whatever the term's weight in the image, but the terms after the
// first carry small corrections (their factors peak at a few tens of levels, tiling.h
// "Scales"), so a coarse step there costs the image little, while the first term's texels
// are the image itself. Measured on the bunny (ref/studies/SWEEP.md "Compression": K = 3,
// N = 16, sizes 4-8-16, the table there).
//  - Step of term k: quant_steps[k], the last entry repeating for later terms; 1 leaves a
//    term's texels as they are. Steps 1 .. kQuantMaxStep.
//  - Rounding (quant_byte): the nearest multiple of the step, a tie (an even step, a byte
//    halfway) to the even multiple so that ties do not all go one way (with every tie rounded
//    up, step 2 would raise every odd byte: a bias of half a level over the term); at most the
//    largest multiple not above 255. Zero stays zero, so the positive and negative parts stay
//    apart.
//  - Files: PNG at deflate level kQuantPngLevel (the uncompressed bundle's are written at
//    ref/base/image_io.cpp's faster level), the bytes held in Atlas::stored.
inline constexpr int kQuantMaxStep = 128;
inline constexpr int kQuantPngLevel = 9;
inline const std::vector<int> kQuantDefaultSteps = {1, 16};
// The step of term k (0-based) under `steps` (the last repeating; empty: 1).
int quant_step(const std::vector<int>& steps, int k);
// `v` rounded to a multiple of `step` (the rule above).
std::uint8_t quant_byte(std::uint8_t v, int step);
// "1,16,16" / "1-16-16" spellings: `steps` joined by `sep`.
std::string quant_steps_text(const std::vector<int>& steps, char sep);

// What compress_bundle does: the mode, and for the VQ modes the quantizer's options
// (ref/bundle/vq.h; vq+bc1 needs block 4, one codeword per BC1 block).
struct CompressOptions {
  std::string mode;
  VqOptions vq;
  // quant and pack: the steps of the terms (quant_step); empty takes kQuantDefaultSteps.
  std::vector<int> quant_steps;
  // How `lfm process` writes the compressed bundle (write_processed_bundle): the compact
  // manifest by default, the full JSON form when set (`--full-manifest`, as `lfm compress`).
  bool full_manifest = false;
};
// The steps compress_bundle applies: o.quant_steps, or kQuantDefaultSteps when empty.
const std::vector<int>& quant_steps_of(const CompressOptions& o);
// Throws std::invalid_argument listing the modes unless `mode` is "" or one of them.
void check_compress_mode(const std::string& mode);
// atlas_extension, atlas_format: ref/bundle/atlas_files.h.
// check_compress_mode, the VQ options (validate_vq_options; block 4 for vq+bc1) and the quant
// steps (each 1 .. kQuantMaxStep; steps only with quant and pack).
void check_compress_options(const CompressOptions& o);

inline constexpr int kBc1BlockSide = 4;   // texels per block side
inline constexpr int kBc1BlockBytes = 8;  // two RGB565 endpoints, 16 two-bit indices
inline int bc1_padded(int n) { return (n + kBc1BlockSide - 1) / kBc1BlockSide * kBc1BlockSide; }

// `file` with its extension replaced by `ext` (".ktx").
std::string with_extension(const std::string& file, const char* ext);

// The encoder and settings compress_bundle uses, as the manifest records them.
BundleCompression bc1_compression();

// BC1 blocks of an RGB8 image (width, height multiples of 4), blocks in row order; texels at
// x >= valid_width or y >= valid_height are padding the encoder ignores. Each block is
// encoded on its own, `threads` at a time; the bytes do not depend on it.
std::vector<std::uint8_t> encode_bc1(const std::uint8_t* rgb, int width, int height, int valid_width,
                                     int valid_height, int threads);

// Pads every atlas of `b` to multiples of 4 (bc1_padded) and stores it as `mode` ("bc1"):
// Atlas::bc1 the blocks, Atlas::rgb their decode (ext_spec), the file name *.ktx, the float
// values (when kept) padded by repeating the last column and row. Throws when the bundle is
// already compressed.
void compress_bundle(Bundle& b, const CompressOptions& options, int threads);
inline void compress_bundle(Bundle& b, const std::string& mode, int threads) {
  CompressOptions o;
  o.mode = mode;
  compress_bundle(b, o, threads);
}

// pack: every atlas of `b`, its texels already quant's under `steps`: each term's pairs
// derived (pack.h pack_derive: the hypotenuse texels from the signed levels, then the
// copies), each atlas coded as its .lfmp file (pack_atlas_bytes; Atlas::stored, the file
// name NAME.lfmp), a term's pair of atlases at a time on each of `threads`; the files then
// decoded and checked against the atlases (std::logic_error when a texel differs: a bundle
// tiled with aligned blocks).
void pack_bundle_atlases(Bundle& b, const std::vector<int>& steps, int threads);
// unpack_bundle_atlases (the reader's decode): atlas_files.h.

// The VQ modes (compress_vq.cpp). vq: the atlas (sizes unchanged) coded by vq_encode;
// Atlas::stored its vq_serialize bytes (NAME.vq), Atlas::rgb vq_decode's texels. vq+bc1: the
// atlas padded to multiples of 4, coded by vq_encode with block 4, each codeword BC1-encoded
// (encode_bc1), the atlas's blocks looked up from that BC1 codebook (Atlas::bc1), its texels
// their ext_spec decode, Atlas::stored the .vqbc1 file (vq_bc1_bytes).
void vq_atlas(Atlas& a, const VqOptions& options, bool bc1, int threads);
// The .vqbc1 file: magic "LFMVQB1\n" (8 bytes), uint32 width, height (multiples of 4),
// codewords (1 .. 65536), index_bytes (1 when codewords <= 256, else 2), little-endian; then
// the codebook (codewords x 8 bytes, BC1 blocks) and the indices ((width / 4) x (height / 4)
// x index_bytes, block rows from atlas row 0). read_vq_bc1 checks each field, the size and
// every index before allocating and returns the atlas's assembled blocks.
inline constexpr char kVqBc1Magic[9] = "LFMVQB1\n";
std::string vq_bc1_bytes(int width, int height, const std::vector<std::uint8_t>& codebook,
                         const std::vector<std::uint16_t>& indices);
std::vector<std::uint8_t> read_vq_bc1(const std::string& bytes, const std::string& file, int width, int height);
// Reads atlas `a` (file, width, height from the manifest) stored as .vq or .vqbc1 (format
// set by the caller): Atlas::stored, Atlas::rgb (and Atlas::bc1 for vq+bc1).
void read_vq_atlas(Atlas& a, const std::filesystem::path& path, const std::string& what);

// KTX 1 (Khronos KTX File Format 1.1) holding one BC1 texture: the header (64 bytes), one
// key/value pair (KTXorientation "S=r,T=d": texel row 0 is the top row of the atlas as an
// image), imageSize and the blocks. ktx_bc1_bytes writes it; read_ktx_bc1 validates every
// header field and the sizes against the manifest's (width x height) before reading the
// blocks, throwing std::runtime_error naming `file` and the field.
std::string ktx_bc1_bytes(int width, int height, const std::vector<std::uint8_t>& blocks);
std::vector<std::uint8_t> read_ktx_bc1(const std::string& bytes, const std::string& file, int width,
                                       int height);

// The manifest's "compression" object (ref/bundle/README.md) and its reading: every field
// checked, an unknown mode refused naming the manifest and the field.
nlohmann::json compression_json(const BundleCompression& c);
BundleCompression read_compression_json(const nlohmann::json& j, const std::string& file);

// Reads atlas `a` (file, width and height set from the manifest) from its KTX file `path`:
// Atlas::bc1 and, decoded (ext_spec), Atlas::rgb. The file's size is checked against the
// manifest's before it is read; errors name `what` (the manifest and field) and the file.
void read_bc1_atlas(Atlas& a, const std::filesystem::path& path, const std::string& what);

}  // namespace lfm
