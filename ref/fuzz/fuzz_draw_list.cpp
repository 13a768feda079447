#include "ref/fuzz/fuzz_draw_list.h"

#include "raster/draw_list_io.h"
#include "raster/execute.h"
#include "ref/gl/gl_wire.h"

#include <exception>
#include <stdexcept>

namespace lfm::fuzz {

std::vector<std::uint8_t> draw_list_bytes(const raster::DrawList& list) {
  gl::wire::Writer w;
  gl::wire::put_draw_list(w, list);
  return w.bytes();
}

namespace {

// Validates, applies the work caps, and executes under every profile with both executors.
FuzzOutcome execute_checked(const raster::DrawList& list) {
  if (!raster::validate(list).empty()) return FuzzOutcome::invalid;
  long texels = 0;
  for (const raster::Texture& t : list.textures) texels += static_cast<long>(t.width) * t.height;
  if (static_cast<long>(list.width) * list.height > kFuzzMaxPixels ||
      list.triangles.size() > kFuzzMaxTriangles || list.passes.size() > kFuzzMaxPasses ||
      texels > kFuzzMaxTexels)
    return FuzzOutcome::too_large;
  for (const raster::Profile* profile : raster::all_profiles()) {
    const raster::Framebuffer plain = raster::execute(list, *profile, {raster::Executor::plain, 1});
    const raster::Framebuffer fused = raster::execute(list, *profile, {raster::Executor::fused, 2});
    if (plain.color != fused.color || plain.depth != fused.depth || plain.writes != fused.writes)
      throw std::logic_error("plain and fused executors disagree under profile " + profile->name);
  }
  return FuzzOutcome::executed;
}

}  // namespace

FuzzOutcome fuzz_draw_list_bytes(const std::uint8_t* data, std::size_t size) {
  raster::DrawList list;
  try {
    const std::vector<std::uint8_t> bytes(data, data + size);
    gl::wire::Reader r(bytes);
    list = gl::wire::get_draw_list(r);
  } catch (const std::exception&) {
    return FuzzOutcome::unreadable;
  }
  return execute_checked(list);
}

FuzzOutcome fuzz_draw_list_file_bytes(const std::uint8_t* data, std::size_t size) {
  raster::DrawList list;
  try {
    list = raster::decode_draw_list(data, size, "fuzz.drawlist");
  } catch (const std::runtime_error&) {  // the documented refusal; anything else is a bug
    return FuzzOutcome::unreadable;
  }
  return execute_checked(list);
}

}  // namespace lfm::fuzz
