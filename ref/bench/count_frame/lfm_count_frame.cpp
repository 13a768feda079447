// lfm_count_frame: executes one draw list FRAMES times on one thread and prints a hash of the
// framebuffer, for instruction counts under valgrind's callgrind (raster/README.md "A frame's
// limit"). It links lfm::raster and the synthetic frame only: `lfm` itself cannot run under
// valgrind 3.19 (a library OpenImageIO loads executes an instruction valgrind does not
// decode), and the count must be of the rasterizer, not of a program around it.
//
//   lfm_count_frame bench|FILE.drawlist PROFILE FRAMES [fused|plain]
//   lfm_count_frame lines bench|FILE.drawlist PROFILE [--json]
//   lfm_count_frame memcpy
//
// `lines` counts the bytes the frame must touch (texel_lines.h): the distinct 64-byte lines of
// the texels that the exact kernel's lookups filter, the lines its loads touch where the
// textures lie, and the framebuffer's bytes, and how the AVX2 kernel addresses the passes
// (own, shared or reused lookups); exit 1 when its pass did not visit exactly the fragments
// execute() shades.
//
// `memcpy` measures the machine's side of a frame's limit (raster/README.md): 256 MiB copied
// 10 times with memcpy, the best and the median rate in GB/s of bytes read plus bytes written.
//
// `bench` is `lfm bench raster`'s default frame (lfm_like_frame(1024, 3674, 9)); a .drawlist
// comes from `lfm export-draws`. Exit 0 done, 2 usage error, 3 unreadable input.
#include "raster/draw_list_io.h"
#include "raster/exact_kernel.h"
#include "raster/execute.h"
#include "raster/fused_executor.h"
#include "raster/profile.h"
#include "ref/base/json_text.h"
#include "ref/bench/count_frame/texel_lines.h"
#include "ref/bench/raster_frames.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

namespace {

constexpr int kFailedCheck = 1, kUsage = 2, kBadInput = 3;
constexpr int kBenchSize = 1024, kBenchTriangles = 3674, kBenchPasses = 9;  // bench raster's defaults
constexpr int kMaxFrames = 1000;

int usage(const char* why) {
  std::fprintf(stderr,
               "lfm_count_frame: %s\nusage: lfm_count_frame bench|FILE.drawlist PROFILE FRAMES [fused|plain]\n"
               "       lfm_count_frame lines bench|FILE.drawlist PROFILE [--json]\n"
               "       lfm_count_frame memcpy\n",
               why);
  return kUsage;
}

// FNV-1a over the colour and write-count planes: equal hashes mean equal framebuffers.
std::uint64_t hash_of(const lfm::raster::Framebuffer& fb) {
  std::uint64_t h = 1469598103934665603ull;
  for (const auto c : fb.color) h = (h ^ c) * 1099511628211ull;
  for (const auto c : fb.writes) h = (h ^ c) * 1099511628211ull;
  return h;
}

constexpr std::size_t kCopyBytes = std::size_t{256} << 20;  // far beyond any cache
constexpr int kCopies = 10;

int memcpy_rate() {
  std::vector<char> a(kCopyBytes, 1), b(kCopyBytes, 2);  // written once: no page faults timed
  std::vector<double> seconds;
  for (int i = 0; i < kCopies; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    std::memcpy(i % 2 ? a.data() : b.data(), i % 2 ? b.data() : a.data(), kCopyBytes);
    seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(seconds.begin(), seconds.end());
  const double bytes = 2.0 * static_cast<double>(kCopyBytes);  // read and written
  std::printf("memcpy %zu MiB x %d: best %.1f GB/s, median %.1f GB/s (bytes read + written)\n", kCopyBytes >> 20,
              kCopies, bytes / seconds.front() / 1e9, bytes / seconds[kCopies / 2] / 1e9);
  return 0;
}

// The frame `source` names: bench raster's default, or a .drawlist file.
lfm::raster::DrawList frame_of(const std::string& source) {
  return source == "bench" ? lfm::bench::lfm_like_frame(kBenchSize, kBenchTriangles, kBenchPasses)
                           : lfm::raster::read_draw_list(source);
}

// How the exact kernel's AVX2 two-pixel path addresses the list's passes (exact_kernel.h):
// bilinear MODULATE pairs that make their own lookups, pairs that share some lookups'
// addresses (link_shared_addresses), passes that reuse both lookups (link_reused_lookups), and
// the rest.
struct Addressing {
  std::size_t own = 0, shared = 0, reused = 0, other = 0, lookups_shared = 0;
};

Addressing addressing_of(const lfm::raster::DrawList& list) {
  Addressing a;
  std::vector<std::vector<std::int32_t>> entry_of;
  if (!lfm::raster::fused_applies(list, entry_of)) {
    a.other = list.passes.size();
    return a;
  }
  std::vector<const lfm::raster::Texture*> textures;
  for (const lfm::raster::Texture& t : list.textures) textures.push_back(&t);
  std::vector<lfm::raster::ExactPass> passes = lfm::raster::exact_passes(list, textures);
  lfm::raster::link_reused_lookups(list, entry_of, passes);
  lfm::raster::link_shared_addresses(list, entry_of, passes);
  for (const lfm::raster::ExactPass& ep : passes) {
    switch (ep.addressing) {
      case lfm::raster::PassAddressing::pair: ++a.own; break;
      case lfm::raster::PassAddressing::shared:
        ++a.shared;
        a.lookups_shared += (ep.share[0] >= 0) + (ep.share[1] >= 0);
        break;
      case lfm::raster::PassAddressing::reused: ++a.reused; break;
      default: ++a.other;
    }
  }
  return a;
}

int texel_lines(const std::string& source, const std::string& profile_spec, bool json) {
  lfm::raster::Profile profile;
  try {
    profile = lfm::raster::parse_profile(profile_spec);
  } catch (const std::exception& e) {
    return usage(e.what());
  }
  if (!lfm::raster::exact_kernel_applies(profile))
    return usage("lines counts the exact kernel's lookups: name a profile it runs (exact, or a variant that keeps "
                 "its arithmetic)");
  lfm::raster::DrawList list;
  try {
    list = frame_of(source);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lfm_count_frame: %s\n", e.what());
    return kBadInput;
  }
  lfm::bench::TexelLines n;
  try {
    n = lfm::bench::count_texel_lines(list, profile);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "lfm_count_frame: %s: %s\n", source.c_str(), e.what());
    return kBadInput;
  }
  const std::size_t line_bytes = n.lines * lfm::bench::kCacheLineBytes;
  const Addressing a = addressing_of(list);
  if (json) {
    const nlohmann::json j = {{"source", source},
                              {"profile", profile.name},
                              {"covered_pixels", n.covered_pixels},
                              {"pixel_passes", n.pixel_passes},
                              {"lookups", n.lookups},
                              {"texels_filtered", n.texels},
                              {"texel_lines", n.lines},
                              {"line_bytes", lfm::bench::kCacheLineBytes},
                              {"texel_line_bytes", line_bytes},
                              {"load_lines", n.load_lines},
                              {"textures_read", n.textures_read},
                              {"textures", list.textures.size()},
                              {"texture_bytes", n.texture_bytes},
                              {"framebuffer_bytes", n.framebuffer_bytes},
                              {"bytes", line_bytes + n.framebuffer_bytes},
                              {"tied_bands", n.tied_bands},
                              {"write_mismatches", n.write_mismatches},
                              {"passes_addressed", {{"own", a.own}, {"shared", a.shared}, {"reused", a.reused},
                                                    {"other", a.other}, {"lookups_shared", a.lookups_shared}}}};
    std::printf("%s\n", lfm::json_text(j).c_str());
  } else {
    std::printf("%zu covered pixels, %zu pixel-passes, %zu lookups, %zu texels filtered\n", n.covered_pixels,
                n.pixel_passes, n.lookups, n.texels);
    std::printf("texel lines %zu of %zu bytes: %zu bytes (%.1f MB) of %zu in %zu of %zu textures\n", n.lines,
                lfm::bench::kCacheLineBytes, line_bytes, line_bytes / 1e6, n.texture_bytes, n.textures_read,
                list.textures.size());
    std::printf("lines the x86-64 kernels' loads touch, at these textures' addresses: %zu (%.1f MB)\n", n.load_lines,
                n.load_lines * lfm::bench::kCacheLineBytes / 1e6);
    std::printf("framebuffer %zu bytes (%.1f MB); both %.1f MB\n", n.framebuffer_bytes, n.framebuffer_bytes / 1e6,
                (line_bytes + n.framebuffer_bytes) / 1e6);
    std::printf("bands run pass by pass (depth ties) %zu; pixels whose fragment count differs from execute's %zu\n",
                n.tied_bands, n.write_mismatches);
    std::printf("passes as the AVX2 kernel addresses them: %zu own, %zu shared (%zu lookups at earlier lookups' "
                "addresses), %zu reused, %zu other\n",
                a.own, a.shared, a.lookups_shared, a.reused, a.other);
  }
  if (n.write_mismatches != 0) {
    std::fprintf(stderr, "lfm_count_frame: the count visited other fragments than execute() shades at %zu pixels\n",
                 n.write_mismatches);
    return kFailedCheck;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && std::string(argv[1]) == "memcpy") return memcpy_rate();
  if (argc >= 2 && std::string(argv[1]) == "lines") {
    const bool json = argc == 5 && std::string(argv[4]) == "--json";
    if (argc != 4 && !json) return usage("lines takes bench|FILE.drawlist, PROFILE and optionally --json");
    return texel_lines(argv[2], argv[3], json);
  }
  if (argc < 4 || argc > 5) return usage("expected 3 or 4 arguments");
  const std::string source = argv[1], executor = argc > 4 ? argv[4] : "fused";
  if (executor != "fused" && executor != "plain") return usage("the executor is fused or plain");
  int frames = 0;
  try {
    std::size_t used = 0;
    frames = std::stoi(argv[3], &used);
    if (used != std::string(argv[3]).size() || frames < 1 || frames > kMaxFrames) throw std::exception();
  } catch (const std::exception&) {
    return usage("FRAMES is an integer from 1 to 1000");
  }
  lfm::raster::Profile profile;
  lfm::raster::DrawList list;
  try {
    profile = lfm::raster::parse_profile(argv[2]);
  } catch (const std::exception& e) {
    return usage(e.what());
  }
  try {
    list = frame_of(source);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lfm_count_frame: %s\n", e.what());
    return kBadInput;
  }
  const lfm::raster::ExecuteOptions options{
      executor == "plain" ? lfm::raster::Executor::plain : lfm::raster::Executor::fused, 1};
  lfm::raster::Framebuffer fb;
  for (int f = 0; f < frames; ++f) lfm::raster::execute(list, profile, fb, options);  // one framebuffer
  std::printf("hash %016llx\n", static_cast<unsigned long long>(hash_of(fb)));
  return 0;
}
