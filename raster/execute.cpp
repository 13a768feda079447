#include "raster/execute.h"

#include "raster/bands.h"
#include "raster/bc1.h"
#include "raster/blend.h"
#include "raster/frame.h"
#include "raster/fused_executor.h"
#include "raster/half_float.h"
#include "raster/interpolate.h"
#include "raster/parallel.h"
#include "raster/plain_executor.h"
#include "raster/setup.h"
#include "raster/softpipe_tile_cache.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <array>
#include <cstring>
#include <stdexcept>
#include <thread>
#include <vector>

namespace lfm::raster {

namespace {

// `n` pixels of the value `px` (4 channels), as Framebuffer's constructor fills them: the
// pattern, then copies of what is already there, doubling each time.
template <typename T>
void fill_pattern(std::vector<T>& v, std::size_t n, const T px[4]) {
  if (std::memcmp(px, std::array<T, 4>{}.data(), 4 * sizeof(T)) == 0) {
    v.assign(n * 4, T{});  // one fill (also over a reused buffer's old contents)
    return;
  }
  v.resize(n * 4);  // every element written below
  T* d = v.data();
  const std::size_t total = v.size();
  if (total > 0) std::memcpy(d, px, 4 * sizeof(T));
  for (std::size_t len = 4; len < total; len *= 2) std::memcpy(d + len, d, std::min(len, total - len) * sizeof(T));
}

// Rows [row0, row1] of the float colour buffer read back as glReadPixels(GL_UNSIGNED_BYTE)
// does: clamped, converted once (float_to_unorm8). For round_nearest, four channels at a time
// in SSE2: cvtps2dq rounds as lrint does (the current rounding mode), and the comparisons
// pick 0 for !(v > 0) (NaN included) and 255 for v >= 1, as float_to_unorm8 does.
void read_back_rows(const Profile& profile, const std::vector<float>& color_float, Framebuffer& fb, int row0,
                    int row1) {
  const std::size_t begin = static_cast<std::size_t>(row0) * fb.width * 4;
  const std::size_t end = static_cast<std::size_t>(row1 + 1) * fb.width * 4;
  std::size_t i = begin;
#if defined(__SSE2__)
  if (profile.to_unorm8 == FloatToUnorm8::round_nearest) {
    const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f), scale = _mm_set1_ps(255.0f);
    for (; i + 4 <= end; i += 4) {
      const __m128 v = _mm_loadu_ps(&color_float[i]);
      const __m128i r = _mm_and_si128(_mm_cvtps_epi32(_mm_mul_ps(v, scale)), _mm_castps_si128(_mm_cmpgt_ps(v, zero)));
      const __m128i ge1 = _mm_castps_si128(_mm_cmpge_ps(v, one));
      const __m128i q = _mm_or_si128(_mm_andnot_si128(ge1, r), _mm_and_si128(ge1, _mm_set1_epi32(255)));
      const __m128i b = _mm_packus_epi16(_mm_packs_epi32(q, q), _mm_setzero_si128());
      const std::int32_t px = _mm_cvtsi128_si32(b);
      std::memcpy(&fb.color[i], &px, 4);
    }
  }
#endif
  for (; i < end; ++i) fb.color[i] = float_to_unorm8(profile, color_float[i]);
}

// The frame of `list` under `profile`: the cleared framebuffer, the set-up primitives, and
// what the profile adds (softpipe's float colour buffer and its tile cache, the planes of
// plane interpolation).
Frame make_frame(const DrawList& list, const Profile& profile, int threads, DecodedTextures* cache,
                 Framebuffer&& storage) {
  // Clearing the framebuffer first touches ~10 MB of fresh memory at 1024x1024, a large share
  // of a frame's serial time: with a second thread, that one clears the colour buffer while
  // this one clears depth and write counts and sets the triangles up. `storage` is the
  // caller's framebuffer, whose memory is cleared and reused (nothing of it is read).
  Framebuffer fb = std::move(storage);
  SetupResult setup;
  if (threads > 1) {
    fb.width = list.width;
    fb.height = list.height;
    const std::size_t n = static_cast<std::size_t>(list.width) * static_cast<std::size_t>(list.height);
    std::thread colour([&] { fill_pattern(fb.color, n, list.clear_color.data()); });
    try {
      fb.depth.assign(n, depth_to_unorm(list.clear_depth));
      fb.writes.assign(n, 0);
      setup = setup_triangles(list, profile);
    } catch (...) {
      colour.join();
      throw;
    }
    colour.join();
  } else {
    fb.clear(list.width, list.height, list.clear_color.data(), depth_to_unorm(list.clear_depth));
    setup = setup_triangles(list, profile);
  }
  Frame frame{.list = list, .profile = profile, .setup = std::move(setup), .fb = std::move(fb)};
  if (has_float_colour_buffer(profile)) {
    // The clear colour as glClearColor(c / 255.0f) leaves it in softpipe's float tiles, or
    // rounded to half in an RGBA16F buffer: four values, rounded once, then copied.
    const bool half = profile.blend == BlendArithmetic::half_float;
    float clear[4];
    for (int c = 0; c < 4; ++c) {
      const float v = static_cast<float>(list.clear_color[c]) / 255.0f;
      clear[c] = half ? round_to_half(v, profile.to_half) : v;
    }
    frame.color_float = std::move(frame.fb.float_storage);  // the caller's, cleared here
    fill_pattern(frame.color_float, frame.fb.color.size() / 4, clear);
  }
  resolve_textures(list, profile, frame.decoded, frame.textures, threads, cache);
  if (profile.interpolation != Interpolation::exact_double) setup_texcoord_planes(frame);
  frame.tile_cache = make_softpipe_tile_cache(profile, list.width, list.height);
  return frame;
}

}  // namespace

void resolve_textures(const DrawList& list, const Profile& profile,
                      std::vector<std::shared_ptr<const Texture>>& decoded, std::vector<const Texture*>& textures,
                      int threads, DecodedTextures* cache) {
  std::vector<std::size_t> bc1;  // indices of the list's bc1 textures
  for (std::size_t t = 0; t < list.textures.size(); ++t)
    if (list.textures[t].format == TextureFormat::bc1) bc1.push_back(t);
  decoded.assign(bc1.size(), nullptr);
  std::vector<int> missing;  // indices into bc1 of those the cache does not hold
  for (std::size_t d = 0; d < bc1.size(); ++d) {
    if (cache != nullptr) decoded[d] = cache->find(list.textures[bc1[d]], profile.bc1_decode);
    if (decoded[d] == nullptr) missing.push_back(static_cast<int>(d));
  }
  // Each texture decodes into a slot of its own: the same texels for any thread count.
  parallel_for(static_cast<int>(missing.size()), threads, [&](int m) {
    const Texture& t = list.textures[bc1[missing[m]]];
    decoded[missing[m]] = std::make_shared<const Texture>(
        Texture{.width = t.width,
                .height = t.height,
                .format = TextureFormat::rgb8,
                .filter = t.filter,
                .texels = decode_bc1(t.texels.data(), t.width, t.height, profile.bc1_decode)});
  });
  if (cache != nullptr)
    for (int d : missing) decoded[d] = cache->add(list.textures[bc1[d]], profile.bc1_decode, decoded[d]);
  textures.clear();
  std::size_t next = 0;
  for (const Texture& t : list.textures)
    textures.push_back(t.format == TextureFormat::bc1 ? decoded[next++].get() : &t);
}

Framebuffer execute(const DrawList& list, const Profile& profile, const ExecuteOptions& options) {
  Framebuffer fb;
  execute(list, profile, fb, options);
  fb.float_storage = {};  // a framebuffer returned by value holds no working storage
  return fb;
}

void execute(const DrawList& list, const Profile& profile, Framebuffer& fb, const ExecuteOptions& options) {
  if (std::string error = validate(list); !error.empty()) throw std::invalid_argument(error);
  if (std::string error = check_profile(profile); !error.empty())
    throw std::invalid_argument("profile " + profile.name + ": " + error);
  int threads = options.threads > 0 ? options.threads
                                    : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  Frame frame = make_frame(list, profile, threads, options.decoded, std::move(fb));
  // With the tile cache emulated, the whole frame is one band: fragments in submission order.
  const int band_rows = frame.tile_cache.emulated ? list.height : kBandRows;
  const int bands = (list.height + band_rows - 1) / band_rows;
  threads = std::max(1, std::min(threads, bands));
  // The fused executor where asked for and exact (see fused_executor.h); softpipe's tile
  // cache sees tiles in the plain executor's order only.
  FusedPlan plan;
  const bool fused = options.executor == Executor::fused && !frame.tile_cache.emulated &&
                     plan_fused(list, profile, frame.textures, plan);
  for_each_band(bands, threads, [&](int band) {
    const int row0 = band * band_rows;
    const int row1 = std::min(list.height - 1, row0 + band_rows - 1);
    if (fused)
      run_fused_band(frame, plan, row0, row1);
    else
      run_plain_band(frame, row0, row1);
    // A float colour buffer is read back band by band, by the thread that owns the band.
    if (!frame.tile_cache.emulated && has_float_colour_buffer(profile))
      read_back_rows(profile, frame.color_float, frame.fb, row0, row1);
  });
  if (frame.tile_cache.emulated) flush_tile_cache(frame.tile_cache, profile, frame.color_float, frame.fb);
  frame.fb.float_storage = std::move(frame.color_float);  // for the caller's next frame
  fb = std::move(frame.fb);
}

}  // namespace lfm::raster
