// The decoded texels of bc1 textures, kept from one execution to the next. A GL driver decodes
// (or transcodes) a compressed texture's blocks when they are uploaded and keeps the result with
// the texture object; a draw list is a plain value with no upload step, so the caller that owns
// its textures from frame to frame (`lfm bench raster --bc1`, render_frame's pass-by-pass
// frames, the kit's reference renderer) owns a DecodedTextures and passes it to execute() (ExecuteOptions::decoded).
// Each frame then finds its bc1 textures' decodes there instead of decoding every block again.
//
// An entry is found by the texture's content, never by its address: the decode rule, width,
// height, filter and every block byte must be equal (a 64-bit hash of them picks the candidates,
// a byte comparison confirms), so a list whose textures changed, or a new list at a reused
// address, can never see a stale decode. What a frame renders is therefore the same with or
// without a cache, whatever the cache holds (tests/raster_bc1_test.cpp).
//
// Thread safety: every member may be called from any number of threads at once (one mutex; the
// decoding itself runs outside it, on the frame's threads). An entry's texels are shared,
// immutable, with the frames that use them, so evicting it never invalidates a running frame.
// Memory: entries hold their decode and a copy of their blocks; beyond `capacity_bytes` the
// least recently used entries are dropped (not the ones just found or added).
//
// Implements: the cache and the lookup of a frame's textures through it (resolve_textures,
// frame.h). Does not implement: decoding (bc1.h).
#pragma once

#include "raster/bc1.h"
#include "raster/draw_list.h"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

namespace lfm::raster {

class DecodedTextures {
 public:
  // 1 GiB: the decodes of a few hundred 1024x1024 atlases, far more than a bundle renders.
  static constexpr std::size_t kDefaultCapacityBytes = std::size_t{1} << 30;
  explicit DecodedTextures(std::size_t capacity_bytes = kDefaultCapacityBytes) : capacity_(capacity_bytes) {}
  DecodedTextures(const DecodedTextures&) = delete;
  DecodedTextures& operator=(const DecodedTextures&) = delete;

  // The rgb8 texture of `bc1` decoded under `decode`, or null when none is held.
  std::shared_ptr<const Texture> find(const Texture& bc1, Bc1Decode decode);
  // Keeps `decoded` as the decode of `bc1` under `decode`; when an equal entry was added
  // meanwhile (another thread), returns that one, else `decoded`.
  std::shared_ptr<const Texture> add(const Texture& bc1, Bc1Decode decode, std::shared_ptr<const Texture> decoded);

  std::size_t entries() const;
  std::size_t bytes() const;  // texels and block copies held
  void clear();

 private:
  struct Entry {
    std::uint64_t hash;
    Bc1Decode decode;
    int width, height;
    Filter filter;
    std::vector<std::uint8_t> blocks;
    std::shared_ptr<const Texture> decoded;
    std::uint64_t last_use;
  };
  Entry* lookup(std::uint64_t hash, const Texture& bc1, Bc1Decode decode);
  void evict_beyond_capacity(const Entry* keep);

  mutable std::mutex mutex_;
  std::size_t capacity_;
  std::size_t bytes_ = 0;
  std::uint64_t clock_ = 0;
  std::vector<Entry> entries_;
};

}  // namespace lfm::raster
