#include "raster/decoded_textures.h"

#include <algorithm>
#include <cstring>
#include <utility>

namespace lfm::raster {

namespace {

// FNV-1a over the blocks, 8 bytes at a time, and the fields that make two decodes differ. It
// only picks candidates: equality is decided by comparing the bytes.
std::uint64_t content_hash(const Texture& t, Bc1Decode decode) {
  constexpr std::uint64_t kPrime = 0x100000001b3ull;
  std::uint64_t h = 0xcbf29ce484222325ull;
  auto mix = [&](std::uint64_t v) { h = (h ^ v) * kPrime; };
  mix(static_cast<std::uint64_t>(decode));
  mix(static_cast<std::uint64_t>(static_cast<std::uint32_t>(t.width)) << 32 | static_cast<std::uint32_t>(t.height));
  mix(static_cast<std::uint64_t>(t.filter));
  const std::uint8_t* p = t.texels.data();
  const std::size_t n = t.texels.size();
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    std::uint64_t v;
    std::memcpy(&v, p + i, 8);
    mix(v);
  }
  for (; i < n; ++i) mix(p[i]);
  return h;
}

std::size_t entry_bytes(const std::vector<std::uint8_t>& blocks, const Texture& decoded) {
  return blocks.size() + decoded.texels.size();
}

}  // namespace

DecodedTextures::Entry* DecodedTextures::lookup(std::uint64_t hash, const Texture& t, Bc1Decode decode) {
  for (Entry& e : entries_)
    if (e.hash == hash && e.decode == decode && e.width == t.width && e.height == t.height && e.filter == t.filter &&
        e.blocks == t.texels)
      return &e;
  return nullptr;
}

std::shared_ptr<const Texture> DecodedTextures::find(const Texture& bc1, Bc1Decode decode) {
  const std::uint64_t hash = content_hash(bc1, decode);
  std::lock_guard<std::mutex> lock(mutex_);
  Entry* e = lookup(hash, bc1, decode);
  if (e == nullptr) return nullptr;
  e->last_use = ++clock_;
  return e->decoded;
}

std::shared_ptr<const Texture> DecodedTextures::add(const Texture& bc1, Bc1Decode decode,
                                                    std::shared_ptr<const Texture> decoded) {
  const std::uint64_t hash = content_hash(bc1, decode);
  std::lock_guard<std::mutex> lock(mutex_);
  if (Entry* e = lookup(hash, bc1, decode)) {
    e->last_use = ++clock_;
    return e->decoded;
  }
  entries_.push_back(Entry{.hash = hash,
                           .decode = decode,
                           .width = bc1.width,
                           .height = bc1.height,
                           .filter = bc1.filter,
                           .blocks = bc1.texels,
                           .decoded = decoded,
                           .last_use = ++clock_});
  bytes_ += entry_bytes(entries_.back().blocks, *decoded);
  evict_beyond_capacity(&entries_.back());
  return decoded;
}

// Drops the least recently used entries until the rest fit, never `keep` (so one texture
// larger than the capacity is still held for the frames that use it).
void DecodedTextures::evict_beyond_capacity(const Entry* keep) {
  const std::uint64_t keep_use = keep->last_use;
  while (bytes_ > capacity_ && entries_.size() > 1) {
    auto oldest = entries_.end();
    for (auto it = entries_.begin(); it != entries_.end(); ++it)
      if (it->last_use != keep_use && (oldest == entries_.end() || it->last_use < oldest->last_use)) oldest = it;
    if (oldest == entries_.end()) return;
    bytes_ -= entry_bytes(oldest->blocks, *oldest->decoded);
    entries_.erase(oldest);
  }
}

std::size_t DecodedTextures::entries() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return entries_.size();
}

std::size_t DecodedTextures::bytes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return bytes_;
}

void DecodedTextures::clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  entries_.clear();
  bytes_ = 0;
}

}  // namespace lfm::raster
