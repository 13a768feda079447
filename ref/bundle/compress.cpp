#include "ref/bundle/compress.h"

#include "raster/bc1.h"
#include "raster/parallel.h"

#include "ref/base/byte_order.h"
#include "ref/base/files.h"
#include "ref/base/image_io.h"
#include "ref/bundle/atlas_files.h"
#include "ref/bundle/manifest_arrays.h"

#include <nlohmann/json.hpp>
#include <squish.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace lfm {

namespace {

// libsquish's settings: DXT1 (BC1), the iterative cluster fit (its best quality: the cluster
// fit repeated over the orderings its own result suggests), the uniform metric (compress.h).
constexpr int kSquishFlags = squish::kDxt1 | squish::kColourIterativeClusterFit;
// The packaged version (Debian 12 libsquish-dev; squish.h has no version macro, so the
// build's pkg-config version is checked against this in ref/CMakeLists.txt).
constexpr const char* kSquishVersion = "1.15";

// KTX 1 constants (Khronos KTX File Format Specification 1.1; OpenGL enums).
constexpr std::array<std::uint8_t, 12> kKtxIdentifier = {0xAB, 0x4B, 0x54, 0x58, 0x20, 0x31,
                                                         0x31, 0xBB, 0x0D, 0x0A, 0x1A, 0x0A};
constexpr std::uint32_t kKtxEndianness = 0x04030201;
constexpr std::uint32_t kGlCompressedRgbS3tcDxt1 = 0x83F0;  // GL_COMPRESSED_RGB_S3TC_DXT1_EXT
constexpr std::uint32_t kGlRgb = 0x1907;                    // GL_RGB
constexpr std::size_t kKtxHeaderBytes = 64;
constexpr const char* kKtxOrientationKey = "KTXorientation";
constexpr const char* kKtxOrientation = "S=r,T=d";  // row 0 is the image's top row (bundle.h)
// Key/value data a reader accepts before the image (ours is 28 bytes; other writers add a
// few more pairs): a limit checked before anything is allocated.
constexpr std::uint32_t kKtxMaxKeyValueBytes = 1 << 16;


// A copy of `rgb` (w x h) padded to (pw x ph) by repeating its last column and row.
template <class T>
std::vector<T> padded(const std::vector<T>& v, int w, int h, int pw, int ph) {
  if (v.empty()) return v;
  std::vector<T> out(static_cast<std::size_t>(pw) * ph * 3);
  for (int y = 0; y < ph; ++y)
    for (int x = 0; x < pw; ++x) {
      const std::size_t src = (static_cast<std::size_t>(std::min(y, h - 1)) * w + std::min(x, w - 1)) * 3;
      const std::size_t dst = (static_cast<std::size_t>(y) * pw + x) * 3;
      for (int c = 0; c < 3; ++c) out[dst + c] = v[src + c];
    }
  return out;
}

}  // namespace

std::string with_extension(const std::string& file, const char* ext) {
  const std::size_t dot = file.rfind('.');
  return (dot == std::string::npos ? file : file.substr(0, dot)) + ext;
}

int quant_step(const std::vector<int>& steps, int k) {
  if (steps.empty()) return 1;
  return steps[static_cast<std::size_t>(std::min<int>(k, static_cast<int>(steps.size()) - 1))];
}

std::uint8_t quant_byte(std::uint8_t v, int step) {
  if (step <= 1) return v;
  int q = v / step;
  const int r = v % step;
  if (2 * r > step || (2 * r == step && q % 2 == 1)) ++q;
  return static_cast<std::uint8_t>(std::min(q, 255 / step) * step);
}

std::string quant_steps_text(const std::vector<int>& steps, char sep) {
  std::string t;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    if (i) t.push_back(sep);
    t.append(std::to_string(steps[i]));
  }
  return t;
}

const std::vector<int>& quant_steps_of(const CompressOptions& o) {
  return o.quant_steps.empty() ? kQuantDefaultSteps : o.quant_steps;
}

const char* atlas_extension(const std::string& mode) {
  if (mode.empty() || mode == kCompressQuant) return ".png";
  if (mode == kCompressPack) return ".lfmp";
  return mode == kCompressBc1 ? ".ktx" : mode == kCompressVq ? ".vq" : ".vqbc1";
}

AtlasFormat atlas_format(const std::string& mode) {
  if (mode.empty() || mode == kCompressQuant) return AtlasFormat::png;
  if (mode == kCompressPack) return AtlasFormat::pack;
  return mode == kCompressBc1 ? AtlasFormat::bc1 : mode == kCompressVq ? AtlasFormat::vq : AtlasFormat::vq_bc1;
}

void check_compress_mode(const std::string& mode) {
  if (mode.empty() || mode == kCompressBc1 || mode == kCompressVq || mode == kCompressVqBc1 || quant_texels(mode))
    return;
  throw std::invalid_argument("'" + mode + "' is not a compression (expected " + kCompressModes + ")");
}

void check_compress_options(const CompressOptions& o) {
  check_compress_mode(o.mode);
  if (!o.quant_steps.empty() && !quant_texels(o.mode))
    throw std::invalid_argument("quantization steps belong to --compress quant and pack, not to '" + o.mode + "'");
  for (int step : o.quant_steps)
    if (step < 1 || step > kQuantMaxStep)
      throw std::invalid_argument("quantization step " + std::to_string(step) + " outside 1.." +
                                  std::to_string(kQuantMaxStep) + " (8-bit levels; 1 keeps a term's texels)");
  if (o.mode != kCompressVq && o.mode != kCompressVqBc1) return;
  validate_vq_options(o.vq);
  if (o.mode == kCompressVqBc1 && o.vq.block != kBc1BlockSide)
    throw std::invalid_argument("vq+bc1 needs VQ blocks of 4 (one codeword per BC1 block), not " +
                                std::to_string(o.vq.block));
}

BundleCompression bc1_compression() {
  BundleCompression c;
  c.mode = kCompressBc1;
  c.encoder = "libsquish";
  c.encoder_version = kSquishVersion;
  c.encoder_flags = {"kDxt1", "kColourIterativeClusterFit"};
  c.metric = {1, 1, 1};
  return c;
}

std::vector<std::uint8_t> encode_bc1(const std::uint8_t* rgb, int width, int height, int valid_width,
                                     int valid_height, int threads) {
  if (width % kBc1BlockSide != 0 || height % kBc1BlockSide != 0)
    throw std::invalid_argument("encode_bc1: sizes must be multiples of 4");
  const int bw = width / kBc1BlockSide, bh = height / kBc1BlockSide;
  std::vector<std::uint8_t> blocks(static_cast<std::size_t>(bw) * bh * kBc1BlockBytes);
  float metric[3] = {1.0f, 1.0f, 1.0f};
  parallel_for(bw * bh, std::max(1, threads), [&](int i) {
    const int bx = i % bw, by = i / bw;
    std::uint8_t rgba[16 * 4];
    int mask = 0;
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) {
        const int x = bx * 4 + k, y = by * 4 + j, t = 4 * j + k;
        const std::uint8_t* p = rgb + (static_cast<std::size_t>(y) * width + x) * 3;
        rgba[4 * t] = p[0];
        rgba[4 * t + 1] = p[1];
        rgba[4 * t + 2] = p[2];
        rgba[4 * t + 3] = 255;  // opaque: squish then never uses the transparent index
        if (x < valid_width && y < valid_height) mask |= 1 << t;
      }
    std::uint8_t* out = blocks.data() + static_cast<std::size_t>(i) * kBc1BlockBytes;
    if (mask == 0) std::memset(out, 0, kBc1BlockBytes);  // all padding: any block will do
    else squish::CompressMasked(rgba, mask, out, kSquishFlags, metric);
  });
  return blocks;
}

namespace {

// The bundle's and the terms' atlas sizes padded to multiples of 4 (the BC1 modes).
void pad_bundle_sizes(Bundle& b) {
  b.surface_atlas_width = bc1_padded(b.surface_atlas_width);
  b.surface_atlas_height = bc1_padded(b.surface_atlas_height);
  b.view_atlas_width = bc1_padded(b.view_atlas_width);
  b.view_atlas_height = bc1_padded(b.view_atlas_height);
  for (BundleTerm& t : b.terms)
    for (auto* size : {&t.surface_size, &t.view_size}) *size = {bc1_padded((*size)[0]), bc1_padded((*size)[1])};
}

// The manifest's record of the compression (`compression` object).
BundleCompression compression_record(const CompressOptions& options) {
  const std::string& mode = options.mode;
  BundleCompression c = mode == kCompressVq || quant_texels(mode) ? BundleCompression{} : bc1_compression();
  c.mode = mode;
  if (quant_texels(mode)) c.quant_steps = quant_steps_of(options);
  if (mode == kCompressVq || mode == kCompressVqBc1) {
    c.vq_block = options.vq.block;
    c.vq_codebook_size = options.vq.codebook_size;
    c.vq_iterations = options.vq.iterations;
    c.vq_training_vectors = options.vq.training_vectors;
    c.vq_seed = options.vq.seed;
  }
  return c;
}

// quant: the texels rounded (quant_byte) and the PNG file.
void quant_atlas(Atlas& a, int step) {
  for (std::uint8_t& v : a.rgb) v = quant_byte(v, step);
  a.stored = png_bytes(a.width, a.height, 3, a.rgb.data(), kQuantPngLevel);
}

// bc1 and vq+bc1: every atlas padded to multiples of 4, then BC1 blocks (vq+bc1: through VQ).
void compress_bc1_atlases(Bundle& b, const CompressOptions& options, int threads) {
  pad_bundle_sizes(b);
  for (BundleTerm& t : b.terms) {
    for (int s = 0; s < 2; ++s)
      for (Atlas* a : {&t.surface[s], &t.view[s]}) {
        if (!a->present()) continue;
        const int w = a->width, h = a->height, pw = bc1_padded(w), ph = bc1_padded(h);
        const std::vector<std::uint8_t> rgb = padded(a->rgb, w, h, pw, ph);
        a->values = padded(a->values, w, h, pw, ph);
        a->width = pw;
        a->height = ph;
        if (options.mode == kCompressVqBc1) {
          a->rgb = rgb;  // VQ codes the padding texels too (they repeat the edge)
          vq_atlas(*a, options.vq, true, threads);
          continue;
        }
        a->bc1 = encode_bc1(rgb.data(), pw, ph, w, h, threads);
        a->rgb = raster::decode_bc1(a->bc1.data(), pw, ph, raster::Bc1Decode::ext_spec);
        a->format = AtlasFormat::bc1;
        a->file = with_extension(a->file, ".ktx");
      }
  }
}

}  // namespace

void compress_bundle(Bundle& b, const CompressOptions& options, int threads) {
  check_compress_options(options);
  const std::string& mode = options.mode;
  if (mode.empty()) return;
  if (b.compression.active()) throw std::logic_error("compress_bundle: the bundle is already compressed");
  if (quant_texels(mode)) {  // sizes unchanged: the texels rounded, PNG or .lfmp bytes
    const std::vector<int>& steps = quant_steps_of(options);
    std::vector<std::pair<Atlas*, int>> work;  // each atlas and its term's step
    for (std::size_t k = 0; k < b.terms.size(); ++k)
      for (int s = 0; s < 2; ++s)
        for (Atlas* a : {&b.terms[k].surface[s], &b.terms[k].view[s]})
          if (a->present()) work.push_back({a, quant_step(steps, static_cast<int>(k))});
    // One atlas a thread (its deflate is the cost); each atlas's bytes are its own.
    parallel_for(static_cast<int>(work.size()), std::max(1, threads), [&](int i) {
      Atlas& a = *work[i].first;
      if (mode == kCompressQuant) return quant_atlas(a, work[i].second);
      for (std::uint8_t& v : a.rgb) v = quant_byte(v, work[i].second);  // pack codes them next
    });
    if (mode == kCompressPack) pack_bundle_atlases(b, steps, threads);
  } else if (mode == kCompressVq) {  // the atlas keeps its sizes: VQ pads internally (vq.h)
    for (BundleTerm& t : b.terms)
      for (int s = 0; s < 2; ++s)
        for (Atlas* a : {&t.surface[s], &t.view[s]})
          if (a->present()) vq_atlas(*a, options.vq, false, threads);
  } else {
    compress_bc1_atlases(b, options, threads);
  }
  b.compression = compression_record(options);
}

Bundle compressed_layout(const Bundle& b, const CompressOptions& options) {
  check_compress_options(options);
  if (b.compression.active()) throw std::logic_error("compressed_layout: the bundle is already compressed");
  Bundle out = b;
  const std::string& mode = options.mode;
  if (mode.empty()) return out;
  const bool blocks = mode != kCompressVq && !quant_texels(mode);  // the BC1 modes
  if (blocks) pad_bundle_sizes(out);
  const char* ext = atlas_extension(mode);
  for (BundleTerm& t : out.terms)
    for (int s = 0; s < 2; ++s)
      for (Atlas* a : {&t.surface[s], &t.view[s]}) {
        if (!a->present()) continue;
        if (blocks) {
          a->width = bc1_padded(a->width);
          a->height = bc1_padded(a->height);
        }
        a->rgb.clear();
        a->values.clear();
        a->file = with_extension(a->file, ext);
      }
  out.compression = compression_record(options);
  return out;
}

void write_processed_bundle(const Bundle& b, const std::filesystem::path& dir, bool float_atlases,
                            int threads, bool full_manifest) {
  if (b.compression.active() && !full_manifest) write_bundle_compact_manifest(b, dir, threads, float_atlases);
  else write_bundle(b, dir, float_atlases, threads);
}

std::string ktx_bc1_bytes(int width, int height, const std::vector<std::uint8_t>& blocks) {
  std::string s(kKtxIdentifier.begin(), kKtxIdentifier.end());
  std::string kv = std::string(kKtxOrientationKey) + '\0' + kKtxOrientation + '\0';
  const std::uint32_t kv_size = static_cast<std::uint32_t>(kv.size());
  while (kv.size() % 4) kv.push_back('\0');  // valuePadding
  for (std::uint32_t v : {kKtxEndianness, 0u /* glType */, 1u /* glTypeSize */, 0u /* glFormat */,
                          kGlCompressedRgbS3tcDxt1, kGlRgb, static_cast<std::uint32_t>(width),
                          static_cast<std::uint32_t>(height), 0u /* depth */, 0u /* array elements */,
                          1u /* faces */, 1u /* mipmap levels */,
                          static_cast<std::uint32_t>(4 + kv.size()) /* bytesOfKeyValueData */})
    put_le32(s, v);
  put_le32(s, kv_size);
  s += kv;
  put_le32(s, static_cast<std::uint32_t>(blocks.size()));  // imageSize
  s.append(reinterpret_cast<const char*>(blocks.data()), blocks.size());
  return s;  // 8-byte blocks: the image is a multiple of 4 bytes, no mipPadding
}

std::vector<std::uint8_t> read_ktx_bc1(const std::string& s, const std::string& file, int width,
                                       int height) {
  auto fail = [&](const std::string& field, const std::string& what) {
    throw std::runtime_error(file + ": " + field + ": " + what);
  };
  if (width <= 0 || height <= 0 || width % kBc1BlockSide != 0 || height % kBc1BlockSide != 0)
    fail("pixelWidth", "the manifest's atlas is " + std::to_string(width) + "x" + std::to_string(height) +
                           ": a BC1 atlas has sizes that are multiples of 4 (the padding rule)");
  if (s.size() < kKtxHeaderBytes) fail("header", "the file has " + std::to_string(s.size()) + " bytes, less than KTX 1's 64-byte header");
  if (std::memcmp(s.data(), kKtxIdentifier.data(), kKtxIdentifier.size()) != 0)
    fail("identifier", "not a KTX 1 file");
  if (get_le32(s, 12) != kKtxEndianness) fail("endianness", "expected 0x04030201 (a little-endian KTX file)");
  struct Field {
    const char* name;
    std::size_t at;
    std::uint32_t expected;
    const char* meaning;
  };
  const Field fields[] = {
      {"glType", 16, 0, "0 (compressed)"},
      {"glTypeSize", 20, 1, "1"},
      {"glFormat", 24, 0, "0 (compressed)"},
      {"glInternalFormat", 28, kGlCompressedRgbS3tcDxt1, "0x83F0 (GL_COMPRESSED_RGB_S3TC_DXT1_EXT)"},
      {"glBaseInternalFormat", 32, kGlRgb, "0x1907 (GL_RGB)"},
      {"pixelWidth", 36, static_cast<std::uint32_t>(width), "the manifest's atlas width"},
      {"pixelHeight", 40, static_cast<std::uint32_t>(height), "the manifest's atlas height"},
      {"pixelDepth", 44, 0, "0 (a 2D texture)"},
      {"numberOfArrayElements", 48, 0, "0 (not an array)"},
      {"numberOfFaces", 52, 1, "1 (not a cube map)"},
      {"numberOfMipmapLevels", 56, 1, "1 (atlases have no mipmaps)"},
  };
  for (const Field& f : fields)
    if (get_le32(s, f.at) != f.expected)
      fail(f.name, std::to_string(get_le32(s, f.at)) + ", expected " + std::to_string(f.expected) + ": " + f.meaning);
  const std::uint32_t kv = get_le32(s, 60);
  if (kv > kKtxMaxKeyValueBytes || kv % 4 != 0)
    fail("bytesOfKeyValueData", std::to_string(kv) + " is not a multiple of 4 up to " +
                                    std::to_string(kKtxMaxKeyValueBytes));
  const std::size_t image_at = kKtxHeaderBytes + kv;
  // Each pair: its size, then key and value; the pairs fill bytesOfKeyValueData exactly.
  for (std::size_t at = kKtxHeaderBytes; at < image_at;) {
    if (at + 4 > image_at || at + 4 > s.size()) fail("keyAndValueByteSize", "runs past bytesOfKeyValueData");
    const std::uint32_t n = get_le32(s, at);
    const std::size_t next = at + 4 + (static_cast<std::size_t>(n) + 3) / 4 * 4;
    if (n == 0 || next > image_at) fail("keyAndValueByteSize", "runs past bytesOfKeyValueData");
    at = next;
  }
  const std::size_t blocks = static_cast<std::size_t>(width / kBc1BlockSide) * (height / kBc1BlockSide);
  const std::size_t bytes = blocks * kBc1BlockBytes;
  if (s.size() < image_at + 4) fail("imageSize", "missing: the file ends inside its header");
  if (get_le32(s, image_at) != bytes)
    fail("imageSize", std::to_string(get_le32(s, image_at)) + ", expected " + std::to_string(bytes) +
                          " (8 bytes per 4x4 block of " + std::to_string(width) + "x" + std::to_string(height) + ")");
  if (s.size() != image_at + 4 + bytes)
    fail("size", "the file has " + std::to_string(s.size()) + " bytes, expected " +
                     std::to_string(image_at + 4 + bytes) + " (one image, no other mipmap levels)");
  const auto* p = reinterpret_cast<const std::uint8_t*>(s.data()) + image_at + 4;
  return std::vector<std::uint8_t>(p, p + bytes);
}

namespace {
bool bc1_mode(const std::string& mode) { return mode == kCompressBc1 || mode == kCompressVqBc1; }
bool vq_mode(const std::string& mode) { return mode == kCompressVq || mode == kCompressVqBc1; }
const char* file_format(const std::string& mode) {
  return mode == kCompressBc1    ? "KTX 1"
         : mode == kCompressVq   ? "LFMVQ1"
         : mode == kCompressQuant ? "PNG"
         : mode == kCompressPack ? "LFMPAK1"
                                 : "LFMVQB1";
}
}  // namespace

nlohmann::json compression_json(const BundleCompression& c) {
  const bool bc1 = bc1_mode(c.mode), vq = vq_mode(c.mode);
  nlohmann::json j = {{"mode", c.mode},
                      {"texture_format", bc1 ? "GL_COMPRESSED_RGB_S3TC_DXT1_EXT" : "GL_RGB8"},
                      {"file_format", file_format(c.mode)}};
  if (quant_texels(c.mode)) j["quant_steps"] = c.quant_steps;
  if (bc1) {
    j["padding"] = "atlas sizes rounded up to multiples of 4 (right and bottom)";
    j["encoder"] = c.encoder;
    j["encoder_version"] = c.encoder_version;
    j["encoder_flags"] = c.encoder_flags;
    j["metric"] = c.metric;
  }
  if (vq)
    j["vq"] = {{"block", c.vq_block}, {"codebook_size", c.vq_codebook_size}, {"iterations", c.vq_iterations},
               {"training_vectors", c.vq_training_vectors}, {"seed", c.vq_seed}};
  return j;
}

BundleCompression read_compression_json(const nlohmann::json& j, const std::string& file) {
  auto fail = [&](const std::string& field, const std::string& what) {
    throw std::runtime_error(file + ": compression" + (field.empty() ? "" : "." + field) + ": " + what);
  };
  if (!j.is_object()) fail("", "expected an object");
  auto text = [&](const nlohmann::json& o, const char* key, const std::string& where) {
    if (!o.contains(key) || !o.at(key).is_string()) fail(where + key, "expected a string");
    return o.at(key).get<std::string>();
  };
  BundleCompression c;
  c.mode = text(j, "mode", "");
  if (c.mode != kCompressBc1 && c.mode != kCompressVq && c.mode != kCompressVqBc1 && !quant_texels(c.mode))
    fail("mode", "'" + c.mode + "': this lfm reads " + kCompressModes + " (a newer lfm wrote this bundle?)");
  const bool bc1 = bc1_mode(c.mode), vq = vq_mode(c.mode);
  const char* texture = bc1 ? "GL_COMPRESSED_RGB_S3TC_DXT1_EXT" : "GL_RGB8";
  const char* format = file_format(c.mode);
  if (text(j, "texture_format", "") != texture) fail("texture_format", std::string("expected ") + texture);
  if (text(j, "file_format", "") != format) fail("file_format", std::string("expected ") + format);
  if (quant_texels(c.mode)) {
    const char* key = "quant_steps";
    if (!j.contains(key) || !j.at(key).is_array() || j.at(key).empty()) fail(key, "expected an array of steps");
    for (const auto& v : j.at(key)) {
      if (!v.is_number_integer() || v.get<long long>() < 1 || v.get<long long>() > kQuantMaxStep)
        fail(key, "expected integers in 1.." + std::to_string(kQuantMaxStep));
      c.quant_steps.push_back(v.get<int>());
    }
  }
  if (bc1) {
    c.encoder = text(j, "encoder", "");
    c.encoder_version = text(j, "encoder_version", "");
    if (!j.contains("encoder_flags") || !j.at("encoder_flags").is_array()) fail("encoder_flags", "expected an array of strings");
    for (const auto& f : j.at("encoder_flags")) {
      if (!f.is_string()) fail("encoder_flags", "expected an array of strings");
      c.encoder_flags.push_back(f.get<std::string>());
    }
    if (!j.contains("metric") || !j.at("metric").is_array() || j.at("metric").size() != 3) fail("metric", "expected 3 numbers");
    for (int i = 0; i < 3; ++i) {
      const auto& v = j.at("metric")[i];
      if (!v.is_number() || !std::isfinite(v.get<double>())) fail("metric", "expected 3 finite numbers");
      c.metric[i] = v.get<double>();
    }
  }
  if (vq) {
    if (!j.contains("vq") || !j.at("vq").is_object()) fail("vq", "expected an object");
    const nlohmann::json& v = j.at("vq");
    auto integer = [&](const char* key, long long lo, long long hi) {
      if (!v.contains(key) || !v.at(key).is_number_integer()) fail(std::string("vq.") + key, "expected an integer");
      const long long x = v.at(key).get<long long>();
      if (x < lo || x > hi)
        fail(std::string("vq.") + key, std::to_string(x) + " outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
      return x;
    };
    c.vq_block = static_cast<int>(integer("block", 1, kVqMaxBlock));
    c.vq_codebook_size = static_cast<int>(integer("codebook_size", 1, kVqMaxCodebookSize));
    c.vq_iterations = static_cast<int>(integer("iterations", 0, 1 << 20));
    c.vq_training_vectors = static_cast<int>(integer("training_vectors", 1, 1 << 30));
    if (!v.contains("seed") || !v.at("seed").is_number_unsigned()) fail("vq.seed", "expected an unsigned integer");
    c.vq_seed = v.at("seed").get<std::uint64_t>();
  }
  return c;
}

void read_bc1_atlas(Atlas& a, const std::filesystem::path& path, const std::string& what) {
  const std::string name = what + " (" + a.file + ")";
  if (a.width % kBc1BlockSide != 0 || a.height % kBc1BlockSide != 0)
    throw std::runtime_error(name + ": the atlas is " + std::to_string(a.width) + "x" + std::to_string(a.height) +
                             ": a BC1 atlas has sizes that are multiples of 4 (the padding rule)");
  // Limits before allocation: the file can be at most a header, the key/value limit, and
  // the blocks the manifest's size implies.
  const std::uintmax_t most = kKtxHeaderBytes + kKtxMaxKeyValueBytes + 4 +
                              static_cast<std::uintmax_t>(a.width / 4) * (a.height / 4) * kBc1BlockBytes;
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw std::runtime_error(name + ": cannot read its size: " + ec.message());
  if (size > most)
    throw std::runtime_error(name + ": " + std::to_string(size) + " bytes, more than a " + std::to_string(a.width) +
                             "x" + std::to_string(a.height) + " BC1 KTX file can hold (" + std::to_string(most) + ")");
  a.bc1 = read_ktx_bc1(read_file(path), name, a.width, a.height);
  a.rgb = raster::decode_bc1(a.bc1.data(), a.width, a.height, raster::Bc1Decode::ext_spec);
  a.format = AtlasFormat::bc1;
}

}  // namespace lfm
