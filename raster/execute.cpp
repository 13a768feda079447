#include "raster/execute.h"

#include "raster/bands.h"
#include "raster/bc1.h"
#include "raster/blend.h"
#include "raster/frame.h"
#include "raster/fused_executor.h"
#include "raster/half_float.h"
#include "raster/interpolate.h"
#include "raster/plain_executor.h"
#include "raster/setup.h"
#include "raster/softpipe_tile_cache.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <thread>
#include <vector>

namespace lfm::raster {

namespace {

// `n` pixels of colour `rgba`, as Framebuffer's constructor fills them: the 4-byte pattern,
// then copies of what is already there, doubling each time.
void clear_color(std::vector<std::uint8_t>& color, std::size_t n, const std::uint8_t rgba[4]) {
  color.resize(n * 4);
  if (rgba[0] == 0 && rgba[1] == 0 && rgba[2] == 0 && rgba[3] == 0) return;  // resize zeroed it
  std::uint8_t* d = color.data();
  const std::size_t total = color.size();
  if (total > 0) std::memcpy(d, rgba, 4);
  for (std::size_t len = 4; len < total; len *= 2) std::memcpy(d + len, d, std::min(len, total - len));
}

// The frame of `list` under `profile`: the cleared framebuffer, the set-up primitives, and
// what the profile adds (softpipe's float colour buffer and its tile cache, the planes of
// plane interpolation).
Frame make_frame(const DrawList& list, const Profile& profile, int threads) {
  // Clearing the framebuffer first touches ~10 MB of fresh memory at 1024x1024, a large share
  // of a frame's serial time: with a second thread, that one clears the colour buffer while
  // this one clears depth and write counts and sets the triangles up.
  Framebuffer fb;
  SetupResult setup;
  if (threads > 1) {
    fb.width = list.width;
    fb.height = list.height;
    const std::size_t n = static_cast<std::size_t>(list.width) * static_cast<std::size_t>(list.height);
    std::thread colour([&] { clear_color(fb.color, n, list.clear_color.data()); });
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
    fb = Framebuffer(list.width, list.height, list.clear_color.data(), depth_to_unorm(list.clear_depth));
    setup = setup_triangles(list, profile);
  }
  Frame frame{.list = list, .profile = profile, .setup = std::move(setup), .fb = std::move(fb)};
  if (has_float_colour_buffer(profile)) {
    // The clear colour as glClearColor(c / 255.0f) leaves it in softpipe's float tiles, or
    // rounded to half in an RGBA16F buffer.
    const bool half = profile.blend == BlendArithmetic::half_float;
    frame.color_float.resize(frame.fb.color.size());
    for (std::size_t i = 0; i < frame.color_float.size(); ++i) {
      const float c = static_cast<float>(list.clear_color[i % 4]) / 255.0f;
      frame.color_float[i] = half ? round_to_half(c, profile.to_half) : c;
    }
  }
  resolve_textures(list, profile, frame.decoded, frame.textures);
  if (profile.interpolation != Interpolation::exact_double) setup_texcoord_planes(frame);
  frame.tile_cache = make_softpipe_tile_cache(profile, list.width, list.height);
  return frame;
}

}  // namespace

void resolve_textures(const DrawList& list, const Profile& profile, std::vector<Texture>& decoded,
                      std::vector<const Texture*>& textures) {
  decoded.clear();
  for (const Texture& t : list.textures)
    if (t.format == TextureFormat::bc1)
      decoded.push_back(Texture{.width = t.width,
                                .height = t.height,
                                .format = TextureFormat::rgb8,
                                .filter = t.filter,
                                .texels = decode_bc1(t.texels.data(), t.width, t.height, profile.bc1_decode)});
  textures.clear();
  std::size_t next = 0;  // `decoded` is complete: pointers into it stay valid
  for (const Texture& t : list.textures) textures.push_back(t.format == TextureFormat::bc1 ? &decoded[next++] : &t);
}

Framebuffer execute(const DrawList& list, const Profile& profile, const ExecuteOptions& options) {
  if (std::string error = validate(list); !error.empty()) throw std::invalid_argument(error);
  if (std::string error = check_profile(profile); !error.empty())
    throw std::invalid_argument("profile " + profile.name + ": " + error);
  int threads = options.threads > 0 ? options.threads
                                    : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  Frame frame = make_frame(list, profile, threads);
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
  });
  if (frame.tile_cache.emulated) {
    flush_tile_cache(frame.tile_cache, profile, frame.color_float, frame.fb);
  } else if (has_float_colour_buffer(profile)) {
    // Read back as glReadPixels(GL_UNSIGNED_BYTE) does: clamped, converted once.
    for (std::size_t i = 0; i < frame.color_float.size(); ++i)
      frame.fb.color[i] = float_to_unorm8(profile, frame.color_float[i]);
  }
  return std::move(frame.fb);
}

}  // namespace lfm::raster
