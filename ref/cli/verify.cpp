// lfm verify: compare a render against a golden image (ref/compare/verify.h has the rules).
// Exit status, as every command's (ref/base/exit_status.h): 0 pass, or warn with the warning
// printed; 1 fail or a size mismatch; 2 usage error; 3 error (an image or the bundle
// unreadable, a camera not in the bundle, --diff not writable). With --bundle, the frame is
// chosen by lfm render's camera options, parsed and resolved by the same functions
// (cli_util.h add_camera_options, camera_of), so the options that rendered an image verify it.
#include "ref/base/image_io.h"
#include "ref/base/json_text.h"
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
  std::string expected, actual, bundle, tolerance, background, diff;
  lfm::cli::CameraArgs cam;  // lfm render's --camera | --look-at [--fov], --size
  bool exact = false, json = false;
  int position_deviation = 0;
  CLI::Option* position_deviation_option = nullptr;  // to tell a given value from the default
  int subpixel_bits = 0;  // 0: not given (8)
};

constexpr const char* kName = "lfm verify";

void add_options(CLI::App& app, VerifyArgs& a) {
  app.add_option("EXPECTED", a.expected, "golden image (ours)")->required();
  app.add_option("ACTUAL", a.actual, "image to check (yours); any format OpenImageIO reads")
      ->required();
  app.add_option("--bundle", a.bundle, "bundle the images were rendered from, with the camera "
                                       "options lfm render was given (--camera, or --look-at "
                                       "[--fov], and --size): coverage, pass counts and "
                                       "ambiguous edge pixels");
  // The images must be the size of that frame (else a size mismatch, exit 1): the camera's
  // own, 512x512 with --look-at, or --size's.
  lfm::cli::add_camera_options(app, a.cam);
  app.add_flag("--exact", a.exact, "pass only when every counted pixel is identical (the default "
                                   "without --bundle)");
  app.add_option("--tolerance", a.tolerance,
                 "auto (needs --bundle: base + per-pass LSB; the default with --bundle) or N, a "
                 "fixed per-channel threshold 0..255");
  a.position_deviation_option =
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
  app.add_option("--diff", a.diff, "write a colour-coded difference image (its key: ref/compare/README.md)");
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
      throw lfm::cli::UsageError("--background must be R,G,B with each 0..255, got '" + s + "'");
    rgb[k++] = static_cast<std::uint8_t>(v);
  }
  if (k != 3)
    throw lfm::cli::UsageError("--background must be R,G,B with each 0..255, got '" + s + "'");
  return rgb;
}

bool camera_option_given(const VerifyArgs& a) {
  return !a.cam.camera.empty() || !a.cam.look_at.empty() || !a.cam.size.empty() ||
         (a.cam.fov_option && a.cam.fov_option->count() > 0);
}

// Every option checked before an image is read: UsageError (exit 2) naming the option.
lfm::VerifyOptions make_options(const VerifyArgs& a) {
  using lfm::cli::UsageError;
  if (a.bundle.empty() && camera_option_given(a))
    throw UsageError("--camera, --look-at, --fov and --size go with --bundle (they choose the frame "
                     "of the bundle the images show)");
  if (!a.bundle.empty()) {
    if (a.cam.camera.empty() && a.cam.look_at.empty())
      throw UsageError("--bundle needs the camera the images were rendered from: --camera NAME or "
                       "--look-at ... (lfm render's options; the map is the bundle seen from it)");
    lfm::cli::check_camera_args(a.cam);  // lfm render's rule, --size included
  }
  if (a.exact && !a.tolerance.empty()) throw UsageError("--exact and --tolerance exclude each other");
  if (a.subpixel_bits != 0 && a.bundle.empty())
    throw UsageError("--subpixel-bits goes with --bundle (it changes the map)");
  if (a.subpixel_bits != 0 && a.subpixel_bits < lfm::kMinSubpixelBits)
    throw UsageError("--subpixel-bits must be at least " + std::to_string(lfm::kMinSubpixelBits) +
                     " (OpenGL ES 3.0 and Vulkan require SUBPIXEL_BITS >= 4), got " +
                     std::to_string(a.subpixel_bits));
  lfm::VerifyOptions o;
  if (!a.background.empty()) o.background = parse_background(a.background);
  if (a.tolerance == "auto") {
    o.auto_tolerance = true;
  } else if (!a.tolerance.empty()) {
    if (!parse_int(a.tolerance, 0, 255, o.threshold))
      throw UsageError("--tolerance must be auto or an integer 0..255, got '" + a.tolerance + "'");
  } else if (a.exact || a.bundle.empty()) {
    o.exact = true;
  } else {
    o.auto_tolerance = true;
  }
  if (a.position_deviation_option->count() > 0)
    o.position_deviation = a.position_deviation;
  else if (o.auto_tolerance)
    o.position_deviation = lfm::kDefaultAmbiguousDeviation;
  try {
    lfm::validate_verify_options(o, !a.bundle.empty());
  } catch (const lfm::VerifyUsageError& e) {
    throw UsageError(e.what());
  }
  return o;
}

// How the camera was given, for messages: "camera 'front'" or "--look-at 0,5,30,0,5,0".
std::string camera_text(const VerifyArgs& a) {
  if (!a.cam.camera.empty()) return "camera '" + a.cam.camera + "'";
  std::string s = "--look-at ";
  char buf[32];
  for (std::size_t i = 0; i < a.cam.look_at.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%s%g", i ? "," : "", a.cam.look_at[i]);
    s += buf;
  }
  return s;
}

// Exit 3: say which file and why on stderr, and in the JSON object when asked.
int file_error(const VerifyArgs& a, const char* status, const std::string& file,
               const std::string& why) {
  std::fprintf(stderr, "%s: error: %s\n", kName, why.c_str());
  if (a.json)
    std::cout << lfm::json_text(nlohmann::json{{"status", status},
                                               {"exit_code", lfm::cli::kExitError},
                                               {"file", file},
                                               {"error", why}})
              << "\n";
  return lfm::cli::kExitError;
}

// Exit 1: the images are not the size of the frame the camera options give (the camera's own,
// 512x512 with --look-at, or --size's).
int camera_size_mismatch(const VerifyArgs& a, const lfm::ImageU8& expected, const std::string& why,
                         int camera_width = 0, int camera_height = 0) {
  if (a.json) {
    nlohmann::json j{{"status", "size_mismatch"},
                     {"exit_code", lfm::verify_exit_code(lfm::VerifyStatus::size_mismatch)},
                     {"width", expected.width},
                     {"height", expected.height},
                     {"camera", a.cam.camera},
                     {"error", why}};
    if (!a.cam.look_at.empty()) j["look_at"] = a.cam.look_at;
    if (camera_width > 0) {
      j["camera_width"] = camera_width;
      j["camera_height"] = camera_height;
    }
    std::cout << lfm::json_text(j) << "\n";
  } else {
    std::cout << kName << " SIZE_MISMATCH: " << why << "\n";
  }
  return lfm::verify_exit_code(lfm::VerifyStatus::size_mismatch);
}

// Why the images do not fit the frame `cam` (what lfm render draws for these options).
std::string frame_size_problem(const VerifyArgs& a, const lfm::ImageU8& images, const lfm::CameraView& cam) {
  const std::string size = std::to_string(images.width) + "x" + std::to_string(images.height);
  const std::string frame = std::to_string(cam.width) + "x" + std::to_string(cam.height);
  if (!a.cam.size.empty()) return "the images are " + size + " but --size says " + a.cam.size;
  const std::string advice = " (render at that size, or give --size " + size +
                             " when the images were rendered with lfm render --size " + size + ")";
  if (!a.cam.camera.empty())
    return "the images are " + size + " but camera '" + a.cam.camera + "' of bundle " + a.bundle +
           " is " + frame + advice;
  return "the images are " + size + " but lfm render --look-at draws " + frame + advice;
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
    const int bits = a.subpixel_bits ? a.subpixel_bits : lfm::kDefaultSubpixelBits;
    const std::string what = "cannot build the tolerance map from bundle " + a.bundle + ", " + camera_text(a) + ": ";
    lfm::Bundle b;
    lfm::CameraView cam;
    try {
      // Geometry and plan only, unless the frame must be rendered at a coarser precision.
      b = lfm::read_bundle(a.bundle, false, /*load_texels=*/bits < lfm::kDefaultSubpixelBits);
      cam = lfm::cli::camera_of(b, a.cam);  // lfm render's frame for these options
    } catch (const std::exception& e) {  // unreadable, or no such camera (it names --look-at)
      return file_error(a, "unreadable", a.bundle, what + e.what());
    }
    if (cam.width != expected.width || cam.height != expected.height)
      return a.cam.size.empty() ? camera_size_mismatch(a, expected, frame_size_problem(a, expected, cam),
                                                       cam.width, cam.height)
                                : camera_size_mismatch(a, expected, frame_size_problem(a, expected, cam));
    try {
      map = lfm::plan_tolerance_map(b, cam, 0, bits);
    } catch (const std::exception& e) {
      return file_error(a, "unreadable", a.bundle, what + e.what());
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
    std::cout << lfm::json_text(lfm::verify_result_json(r)) << "\n";
  else
    std::cout << kName << " " << lfm::verify_summary(r);
  // A warning passes (exit 0) but is said where a script's log keeps it, whatever stdout holds.
  if (r.status == lfm::VerifyStatus::warn)
    std::fprintf(stderr, "%s: warning: %lld pixels over their threshold, each within %d times it "
                 "(at most %g of the counted pixels): a warning, not a failure (exit 0)\n",
                 kName, static_cast<long long>(r.over_threshold), lfm::kWarnThresholdFactor, lfm::kWarnFraction);
  return lfm::verify_exit_code(r.status);
}

const lfm::cli::Command verify_cmd{
    "", "verify",
    "compare a render against a golden image: pass or warn (exit 0), fail (exit 1)",
    [](CLI::App& sub) -> lfm::cli::Command::Action {
      auto a = std::make_shared<VerifyArgs>();
      add_options(sub, *a);
      sub.footer("Compares ACTUAL against EXPECTED over the object's pixels. With --bundle, give the "
                 "camera options lfm render drew the images with. Exit status: 0 pass, or warn (the "
                 "warning printed), 1 fail or size mismatch, 2 usage error, 3 error (an unreadable "
                 "image or bundle, a camera the bundle lacks, --diff not writable).");
      return [a] {
        const lfm::VerifyOptions options = make_options(*a);  // UsageError: exit 2, from main
        try {
          return run_verify(*a, options);
        } catch (const std::exception& e) {  // anything unforeseen is not a verdict
          return file_error(*a, "error", a->actual, e.what());
        }
      };
    }};

}  // namespace
