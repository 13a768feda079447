// lfm verify: compare a render against a golden image (ref/compare/verify.h has the rules).
// Exit statuses: ref/compare/verify.h kVerifyExit* (0 pass, 1 warn, 2 fail, 3 size mismatch, 4 file
// error, 5 usage error). So that every usage error of this command exits 5, not CLI11's codes
// (which main.cpp would return), the registered subcommand takes its arguments unparsed
// (prefix_command) and this file parses them with its own CLI::App.
#include "ref/base/image_io.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"
#include "ref/compare/plan_tolerance.h"
#include "ref/compare/verify.h"

#include <nlohmann/json.hpp>

#include <charconv>
#include <cstdio>
#include <string>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

namespace {

struct VerifyArgs {
  std::string expected, actual, bundle, camera, tolerance, background, diff, size;
  bool exact = false, json = false;
  int position_deviation = 0;
  bool position_deviation_given = false;
  int subpixel_bits = 0;  // 0: not given (8)
};

constexpr const char* kName = "lfm verify";

void add_options(CLI::App& app, VerifyArgs& a) {
  app.add_option("EXPECTED", a.expected, "golden image (ours)")->required();
  app.add_option("ACTUAL", a.actual, "image to check (yours); any format OpenImageIO reads")
      ->required();
  app.add_option("--bundle", a.bundle, "bundle the images were rendered from (needs --camera): "
                                       "coverage, pass counts and ambiguous edge pixels");
  app.add_option("--camera", a.camera, "camera of the bundle the images show");
  app.add_option("--size", a.size, "WxH: the images were rendered with the camera resized to this "
                                   "size (lfm render --size); without it the images must be the "
                                   "camera's size (else exit 3)");
  app.add_flag("--exact", a.exact, "pass only when every counted pixel is identical (the default "
                                   "without --bundle)");
  app.add_option("--tolerance", a.tolerance,
                 "auto (needs --bundle: base + per-pass LSB; the default with --bundle) or N, a "
                 "fixed per-channel threshold 0..255");
  app.add_option("--position-deviation", a.position_deviation,
                 "P: a pixel over threshold passes if a matching pixel lies within P pixels in "
                 "both images (at ambiguous pixels only with --bundle; default 1 with "
                 "--tolerance auto, else 0)");
  app.add_option("--background", a.background,
                 "R,G,B background colour, 0..255 each (default: the bundle's, else 0,0,0): "
                 "pixels of it in both images are not counted, or with --bundle are strays "
                 "when they differ from it outside the coverage");
  app.add_option("--subpixel-bits", a.subpixel_bits,
                 "the implementation's declared subpixel precision (its GL_SUBPIXEL_BITS), 4..8 "
                 "(default 8; needs --bundle, whose atlases render the frame at that precision)");
  app.add_option("--diff", a.diff, "write a colour-coded difference image (key: README)");
  app.add_flag("--json", a.json, "print one JSON object on stdout");
}

bool parse_int(const std::string& s, int lo, int hi, int& out) {
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, out);
  return ec == std::errc() && p == end && out >= lo && out <= hi;
}

std::array<std::uint8_t, 3> parse_background(const std::string& s) {
  std::array<std::uint8_t, 3> rgb{};
  std::stringstream ss(s);
  std::string part;
  int k = 0;
  while (std::getline(ss, part, ',')) {
    int v = 0;
    if (k >= 3 || !parse_int(part, 0, 255, v))
      throw lfm::VerifyUsageError("--background must be R,G,B with each 0..255, got '" + s + "'");
    rgb[k++] = static_cast<std::uint8_t>(v);
  }
  if (k != 3)
    throw lfm::VerifyUsageError("--background must be R,G,B with each 0..255, got '" + s + "'");
  return rgb;
}

// --size WxH (cli_util.h's rule), or nullopt.
std::optional<std::pair<int, int>> parse_size(const std::string& s) {
  try {
    return lfm::cli::parse_size(s);
  } catch (const lfm::cli::UsageError&) {
    return std::nullopt;
  }
}

lfm::VerifyOptions make_options(const VerifyArgs& a) {
  if (a.bundle.empty() != a.camera.empty())
    throw lfm::VerifyUsageError("--bundle and --camera go together (the map is the bundle seen "
                                "from that camera)");
  if (!a.size.empty() && a.bundle.empty())
    throw lfm::VerifyUsageError("--size goes with --bundle and --camera (it resizes the camera)");
  if (!a.size.empty() && !parse_size(a.size))
    throw lfm::VerifyUsageError("--size '" + a.size + "': expected WxH, each in 1.." +
                                std::to_string(lfm::raster::kMaxFramebufferSize));
  if (a.exact && !a.tolerance.empty())
    throw lfm::VerifyUsageError("--exact and --tolerance exclude each other");
  if (a.subpixel_bits != 0 && a.bundle.empty())
    throw lfm::VerifyUsageError("--subpixel-bits goes with --bundle and --camera (it changes the map)");
  if (a.subpixel_bits != 0 && a.subpixel_bits < lfm::kMinSubpixelBits)
    throw lfm::VerifyUsageError("--subpixel-bits must be at least " + std::to_string(lfm::kMinSubpixelBits) +
                                " (OpenGL ES 3.0 and Vulkan require SUBPIXEL_BITS >= 4), got " +
                                std::to_string(a.subpixel_bits));
  lfm::VerifyOptions o;
  if (!a.background.empty()) o.background = parse_background(a.background);
  if (a.tolerance == "auto") {
    o.auto_tolerance = true;
  } else if (!a.tolerance.empty()) {
    if (!parse_int(a.tolerance, 0, 255, o.threshold))
      throw lfm::VerifyUsageError("--tolerance must be auto or an integer 0..255, got '" +
                                  a.tolerance + "'");
  } else if (a.exact || a.bundle.empty()) {
    o.exact = true;
  } else {
    o.auto_tolerance = true;
  }
  if (a.position_deviation_given)
    o.position_deviation = a.position_deviation;
  else if (o.auto_tolerance)
    o.position_deviation = lfm::kDefaultAmbiguousDeviation;
  lfm::validate_verify_options(o, !a.bundle.empty());
  return o;
}

// Exit 4: say which file and why on stderr, and in the JSON object when asked.
int file_error(const VerifyArgs& a, const char* status, const std::string& file,
               const std::string& why) {
  std::fprintf(stderr, "%s: %s\n", kName, why.c_str());
  if (a.json)
    std::cout << nlohmann::json{{"status", status},
                                {"exit_code", lfm::kVerifyExitFileError},
                                {"file", file},
                                {"error", why}}
                     .dump()
              << "\n";
  return lfm::kVerifyExitFileError;
}

// Exit 3: the images are not the size of the frame the bundle's camera (or --size) gives.
int camera_size_mismatch(const VerifyArgs& a, const lfm::ImageU8& expected, const std::string& why,
                         int camera_width = 0, int camera_height = 0) {
  if (a.json) {
    nlohmann::json j{{"status", "size_mismatch"},
                     {"exit_code", lfm::kVerifyExitSizeMismatch},
                     {"width", expected.width},
                     {"height", expected.height},
                     {"camera", a.camera},
                     {"error", why}};
    if (camera_width > 0) {
      j["camera_width"] = camera_width;
      j["camera_height"] = camera_height;
    }
    std::cout << j.dump() << "\n";
  } else {
    std::cout << kName << " SIZE_MISMATCH: " << why << "\n";
  }
  return lfm::kVerifyExitSizeMismatch;
}

int run_verify(const VerifyArgs& a, const lfm::VerifyOptions& options) {
  lfm::ImageU8 expected, actual;
  try {
    expected = lfm::load_image8(a.expected);
  } catch (const lfm::UnreadableImageError& e) {
    return file_error(a, "unreadable", a.expected, std::string("EXPECTED ") + e.what());
  }
  try {
    actual = lfm::load_image8(a.actual);
  } catch (const lfm::UnreadableImageError& e) {
    return file_error(a, "unreadable", a.actual, std::string("ACTUAL ") + e.what());
  }
  std::optional<lfm::ToleranceMap> map;
  const bool same_size = expected.width == actual.width && expected.height == actual.height;
  if (!a.bundle.empty() && same_size) {  // images of different sizes: verify_images says so
    const std::string images = std::to_string(expected.width) + "x" + std::to_string(expected.height);
    if (!a.size.empty() && *parse_size(a.size) != std::make_pair(expected.width, expected.height))
      return camera_size_mismatch(a, expected, "the images are " + images + " but --size says " + a.size);
    try {
      map = lfm::bundle_tolerance_map(a.bundle, a.camera, expected.width, expected.height,
                                      !a.size.empty(), a.subpixel_bits ? a.subpixel_bits : lfm::kDefaultSubpixelBits);
    } catch (const lfm::CameraSizeMismatch& e) {
      return camera_size_mismatch(a, expected, e.what(), e.camera_width, e.camera_height);
    } catch (const std::exception& e) {
      return file_error(a, "unreadable", a.bundle,
                        "cannot build the tolerance map from bundle " + a.bundle + ", camera " +
                            a.camera + ": " + e.what());
    }
  }
  lfm::VerifyOptions opt = options;
  if (map && map->background && a.background.empty()) opt.background = *map->background;
  lfm::ImageU8 diff;
  lfm::VerifyResult r;
  try {
    r = lfm::verify_images(expected, actual, opt, map ? &*map : nullptr,
                           a.diff.empty() ? nullptr : &diff);
  } catch (const std::invalid_argument& e) {  // a malformed map: the bundle's fault
    return file_error(a, "unreadable", a.bundle, a.bundle + ": " + e.what());
  }
  if (!a.diff.empty()) {
    if (r.status == lfm::VerifyStatus::size_mismatch) {
      std::fprintf(stderr, "%s: sizes differ, no diff image written to %s\n", kName,
                   a.diff.c_str());
    } else {
      try {
        lfm::write_image(a.diff, diff);
      } catch (const std::exception& e) {
        return file_error(a, "write_error", a.diff, std::string("--diff: ") + e.what());
      }
    }
  }
  if (a.json)
    std::cout << lfm::verify_result_json(r).dump() << "\n";
  else
    std::cout << kName << " " << lfm::verify_summary(r);
  return lfm::verify_exit_code(r.status);
}

const lfm::cli::Command verify_cmd{
    "", "verify",
    "compare a render against a golden image: pass/warn/fail (exit 0/1/2), see lfm verify --help",
    [](CLI::App& sub) -> lfm::cli::Command::Action {
      // Arguments stay unparsed here and go to the App below, whose errors exit 5.
      sub.prefix_command();
      sub.set_help_flag();
      return [&sub] {
        VerifyArgs a;
        CLI::App app{"Compare ACTUAL against EXPECTED over the object's pixels. Exit status: "
                     "0 pass, 1 warn, 2 fail, 3 size mismatch, 4 file error, 5 usage error.",
                     kName};
        add_options(app, a);
        std::vector<std::string> args = sub.remaining_for_passthrough();
        try {
          app.parse(args);
        } catch (const CLI::CallForHelp& e) {
          app.exit(e);
          return lfm::kVerifyExitPass;
        } catch (const CLI::ParseError& e) {
          app.exit(e);
          return lfm::kVerifyExitUsage;
        }
        a.position_deviation_given = app.count("--position-deviation") > 0;
        lfm::VerifyOptions options;
        try {
          options = make_options(a);
        } catch (const lfm::VerifyUsageError& e) {
          std::fprintf(stderr, "%s: usage error: %s\nRun with --help for more information.\n",
                       kName, e.what());
          return lfm::kVerifyExitUsage;
        }
        try {
          return run_verify(a, options);
        } catch (const std::exception& e) {  // anything unforeseen is not a verdict
          return file_error(a, "error", a.actual, e.what());
        }
      };
    }};

}  // namespace
