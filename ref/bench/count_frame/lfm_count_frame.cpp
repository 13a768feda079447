// lfm_count_frame: executes one draw list FRAMES times on one thread and prints a hash of the
// framebuffer, for instruction counts under valgrind's callgrind (raster/README.md "A frame's
// limit"). It links lfm::raster and the synthetic frame only: `lfm` itself cannot run under
// valgrind 3.19 (a library OpenImageIO loads executes an instruction valgrind does not
// decode), and the count must be of the rasterizer, not of a program around it.
//
//   lfm_count_frame bench|FILE.drawlist PROFILE FRAMES [fused|plain]
//   lfm_count_frame memcpy
//
// `memcpy` measures the machine's side of a frame's limit (raster/README.md): 256 MiB copied
// 10 times with memcpy, the best and the median rate in GB/s of bytes read plus bytes written.
//
// `bench` is `lfm bench raster`'s default frame (lfm_like_frame(1024, 3674, 9)); a .drawlist
// comes from `lfm export-draws`. Exit 0 done, 2 usage error, 3 unreadable input.
#include "raster/draw_list_io.h"
#include "raster/execute.h"
#include "raster/profile.h"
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

constexpr int kUsage = 2, kBadInput = 3;
constexpr int kBenchSize = 1024, kBenchTriangles = 3674, kBenchPasses = 9;  // bench raster's defaults
constexpr int kMaxFrames = 1000;

int usage(const char* why) {
  std::fprintf(stderr,
               "lfm_count_frame: %s\nusage: lfm_count_frame bench|FILE.drawlist PROFILE FRAMES [fused|plain]\n"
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

}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && std::string(argv[1]) == "memcpy") return memcpy_rate();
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
    list = source == "bench" ? lfm::bench::lfm_like_frame(kBenchSize, kBenchTriangles, kBenchPasses)
                             : lfm::raster::read_draw_list(source);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lfm_count_frame: %s\n", e.what());
    return kBadInput;
  }
  const lfm::raster::ExecuteOptions options{
      executor == "plain" ? lfm::raster::Executor::plain : lfm::raster::Executor::fused, 1};
  lfm::raster::Framebuffer fb;
  for (int f = 0; f < frames; ++f) fb = lfm::raster::execute(list, profile, options);
  std::printf("hash %016llx\n", static_cast<unsigned long long>(hash_of(fb)));
  return 0;
}
