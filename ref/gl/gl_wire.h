// The wire protocol between lfm_gl (the client, gl_render.cpp) and its GL worker process
// (worker/): length-prefixed binary messages over a Unix socket. Both ends are built from the
// same source tree for the same machine, so values travel in native byte order.
//
// Why a worker process at all: Gallium OSMesa creates its pipe screen once per process from
// GALLIUM_DRIVER (measured: after a first context, asking for softpipe still yields llvmpipe),
// so one process can talk to only one OSMesa driver. Each GlSession owns one worker.
#pragma once

#include "raster/draw_list.h"

#include <cstdint>
#include <string>
#include <vector>

namespace lfm::gl::wire {

inline constexpr std::uint32_t kMagic = 0x474d464cu;  // "LFMG"

enum class MessageType : std::uint32_t {
  render = 1,   // client -> worker: a draw list; answered by image or error
  time = 2,     // client -> worker: int32 frames, then a draw list; answered by times or error
  render_variant = 3,  // client -> worker: uint32 GlVariant flags, then a draw list; as render
  hello = 10,   // worker -> client once at start: renderer, version, platform strings
  image = 11,   // width, height, colour bytes, stencil (writes) bytes
  times = 12,   // per-frame seconds
  error = 13,   // a message; the worker stays usable after a render error
};

// Appends values to a byte buffer.
class Writer {
 public:
  template <class T>
  void put(const T& v) {
    append(&v, sizeof(T));
  }
  template <class T>
  void put_vector(const std::vector<T>& v) {
    put<std::uint64_t>(v.size());
    append(v.data(), v.size() * sizeof(T));
  }
  void put_string(const std::string& s) {
    put<std::uint64_t>(s.size());
    append(s.data(), s.size());
  }
  const std::vector<std::uint8_t>& bytes() const { return bytes_; }

 private:
  void append(const void* data, std::size_t n);
  std::vector<std::uint8_t> bytes_;
};

// Reads values back; throws std::runtime_error on a truncated or oversized message.
class Reader {
 public:
  explicit Reader(const std::vector<std::uint8_t>& bytes) : bytes_(bytes) {}
  template <class T>
  T get() {
    T v;
    take(&v, sizeof(T));
    return v;
  }
  template <class T>
  std::vector<T> get_vector() {
    const auto n = get<std::uint64_t>();
    if (n > (bytes_.size() - pos_) / sizeof(T)) fail();
    std::vector<T> v(n);
    take(v.data(), n * sizeof(T));
    return v;
  }
  std::string get_string() {
    const auto n = get<std::uint64_t>();
    if (n > bytes_.size() - pos_) fail();
    std::string s(reinterpret_cast<const char*>(bytes_.data() + pos_), n);
    pos_ += n;
    return s;
  }
  bool at_end() const { return pos_ == bytes_.size(); }

 private:
  void take(void* dst, std::size_t n);
  [[noreturn]] static void fail();
  const std::vector<std::uint8_t>& bytes_;
  std::size_t pos_ = 0;
};

void put_draw_list(Writer& w, const raster::DrawList& list);
raster::DrawList get_draw_list(Reader& r);

// Blocking send and receive of one whole message on a stream socket. send returns false if
// the peer is gone (no SIGPIPE: MSG_NOSIGNAL); receive returns false on a clean end of stream
// before a header and throws std::runtime_error on a broken message.
bool send_message(int fd, MessageType type, const std::vector<std::uint8_t>& payload);
bool receive_message(int fd, MessageType& type, std::vector<std::uint8_t>& payload);

}  // namespace lfm::gl::wire
