#include "ref/gl/gl_wire.h"

#include <sys/socket.h>
#include <sys/types.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace lfm::gl::wire {

namespace {

// A draw list of the largest supported framebuffer with a few textures is a few GiB at most;
// anything beyond this is a corrupted header, not a message.
constexpr std::uint64_t kMaxMessageBytes = std::uint64_t{16} << 30;

struct Header {
  std::uint32_t magic;
  std::uint32_t type;
  std::uint64_t size;
};

bool send_all(int fd, const void* data, std::size_t n) {
  const auto* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t k = ::send(fd, p, n, MSG_NOSIGNAL);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) return false;
    p += k;
    n -= static_cast<std::size_t>(k);
  }
  return true;
}

// Returns the number of bytes read before end of stream (n when complete).
std::size_t receive_all(int fd, void* data, std::size_t n) {
  auto* p = static_cast<char*>(data);
  std::size_t got = 0;
  while (got < n) {
    const ssize_t k = ::recv(fd, p + got, n - got, 0);
    if (k < 0 && errno == EINTR) continue;
    if (k < 0) throw std::runtime_error(std::string("GL worker socket: ") + std::strerror(errno));
    if (k == 0) break;
    got += static_cast<std::size_t>(k);
  }
  return got;
}

}  // namespace

void Writer::append(const void* data, std::size_t n) {
  if (n == 0) return;
  const std::size_t at = bytes_.size();
  bytes_.resize(at + n);
  std::memcpy(bytes_.data() + at, data, n);
}

void Reader::take(void* dst, std::size_t n) {
  if (n > bytes_.size() - pos_) fail();
  if (n > 0) std::memcpy(dst, bytes_.data() + pos_, n);
  pos_ += n;
}

void Reader::fail() { throw std::runtime_error("GL worker message is truncated or corrupt"); }

void put_draw_list(Writer& w, const raster::DrawList& list) {
  w.put<std::int32_t>(list.width);
  w.put<std::int32_t>(list.height);
  w.put(list.viewport);
  w.put(list.clear_color);
  w.put(list.clear_depth);
  w.put_vector(list.positions);
  w.put_vector(list.triangles);
  w.put<std::uint64_t>(list.textures.size());
  for (const raster::Texture& t : list.textures) {
    w.put<std::int32_t>(t.width);
    w.put<std::int32_t>(t.height);
    w.put(t.format);
    w.put(t.filter);
    w.put_vector(t.texels);
  }
  w.put<std::uint64_t>(list.passes.size());
  for (const raster::Pass& p : list.passes) {
    w.put_vector(p.triangles);
    w.put<std::int32_t>(p.texture0);
    w.put<std::int32_t>(p.texture1);
    w.put_vector(p.texcoord0);
    w.put_vector(p.texcoord1);
    w.put(p.combine);
    w.put<std::int32_t>(p.rgb_scale);
    w.put(p.blend);
    w.put(p.depth);
  }
}

raster::DrawList get_draw_list(Reader& r) {
  raster::DrawList list;
  list.width = r.get<std::int32_t>();
  list.height = r.get<std::int32_t>();
  list.viewport = r.get<raster::Viewport>();
  list.clear_color = r.get<std::array<std::uint8_t, 4>>();
  list.clear_depth = r.get<float>();
  list.positions = r.get_vector<raster::ClipPosition>();
  list.triangles = r.get_vector<std::array<std::uint32_t, 3>>();
  const auto textures = r.get<std::uint64_t>();
  for (std::uint64_t i = 0; i < textures; ++i) {
    raster::Texture t;
    t.width = r.get<std::int32_t>();
    t.height = r.get<std::int32_t>();
    t.format = r.get<raster::TextureFormat>();
    t.filter = r.get<raster::Filter>();
    t.texels = r.get_vector<std::uint8_t>();
    list.textures.push_back(std::move(t));
  }
  const auto passes = r.get<std::uint64_t>();
  for (std::uint64_t i = 0; i < passes; ++i) {
    raster::Pass p;
    p.triangles = r.get_vector<std::uint32_t>();
    p.texture0 = r.get<std::int32_t>();
    p.texture1 = r.get<std::int32_t>();
    p.texcoord0 = r.get_vector<raster::TexCoord>();
    p.texcoord1 = r.get_vector<raster::TexCoord>();
    p.combine = r.get<raster::Combine>();
    p.rgb_scale = r.get<std::int32_t>();
    p.blend = r.get<raster::Blend>();
    p.depth = r.get<raster::DepthMode>();
    list.passes.push_back(std::move(p));
  }
  return list;
}

bool send_message(int fd, MessageType type, const std::vector<std::uint8_t>& payload) {
  const Header h{kMagic, static_cast<std::uint32_t>(type), payload.size()};
  return send_all(fd, &h, sizeof h) && send_all(fd, payload.data(), payload.size());
}

bool receive_message(int fd, MessageType& type, std::vector<std::uint8_t>& payload) {
  Header h{};
  const std::size_t got = receive_all(fd, &h, sizeof h);
  if (got == 0) return false;
  if (got != sizeof h || h.magic != kMagic || h.size > kMaxMessageBytes)
    throw std::runtime_error("GL worker sent a broken message header");
  type = static_cast<MessageType>(h.type);
  payload.resize(h.size);
  if (receive_all(fd, payload.data(), payload.size()) != payload.size())
    throw std::runtime_error("GL worker connection closed in the middle of a message");
  return true;
}

}  // namespace lfm::gl::wire
