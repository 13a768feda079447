#include "raster/profile.h"

#include <array>
#include <charconv>
#include <stdexcept>

namespace lfm::raster {

const Profile& profile_exact() {
  static const Profile p = [] {
    Profile q;
    q.name = "exact";
    q.description =
        "ideal model: 8 subpixel bits, top-left rule, pixel centres at .5, exact perspective "
        "interpolation in double, 8-bit bilinear weights with one rounding, products rounded "
        "to round(a*b/255), saturating 8-bit blending";
    return q;
  }();
  return p;
}

// Mesa 22.3 llvmpipe through OSMesa into an RGBA8 framebuffer object (raster/README.md "Profiles").
const Profile& profile_llvmpipe() {
  static const Profile p = [] {
    Profile q = profile_exact();
    q.name = "llvmpipe";
    q.description =
        "Mesa 22.3 llvmpipe (GALLIUM_DRIVER=llvmpipe), on a CPU with FMA: float clipping, "
        "8 subpixel bits, bottom-left rule, float plane interpolation with fused multiply-adds, "
        "8.8 fixed-point bilinear with 8-bit lerps, float products, 8-bit saturating blending";
    q.clip = ClipModel::mesa_float;
    q.viewport = ViewportArithmetic::fused_mul_add;
    q.vertex_order = VertexOrder::llvmpipe;
    q.fill_rule = FillRule::bottom_left;
    q.interpolation = Interpolation::plane_llvmpipe;
    q.addressing = TexelAddressing::fixed_point_float;
    q.bilinear = BilinearBlend::lerp_llvmpipe;
    q.product = ProductRounding::float32;
    q.bc1_decode = Bc1Decode::mesa_llvmpipe;
    return q;
  }();
  return p;
}

// Mesa 22.3 softpipe through OSMesa into an RGBA8 framebuffer object (raster/README.md "Profiles").
const Profile& profile_softpipe() {
  static const Profile p = [] {
    Profile q = profile_exact();
    q.name = "softpipe";
    q.description =
        "Mesa 22.3 softpipe (GALLIUM_DRIVER=softpipe): float clipping, float scanline "
        "coverage, float plane interpolation per 2x2 quad, float bilinear filtering, float "
        "products and a float colour buffer quantized when read back";
    q.clip = ClipModel::mesa_float;
    q.viewport = ViewportArithmetic::mul_add;
    q.coverage = Coverage::scanline_float;
    q.interpolation = Interpolation::plane_softpipe;
    q.addressing = TexelAddressing::float_weights;
    q.bilinear = BilinearBlend::lerp_float;
    q.product = ProductRounding::float32;
    q.blend = BlendArithmetic::float_buffer;
    q.bc1_decode = Bc1Decode::mesa_softpipe;
    return q;
  }();
  return p;
}

// The exact model into a half-float target (raster/README.md "Profiles"): what 8 bits per pass cost.
const Profile& profile_wide() {
  static const Profile p = [] {
    Profile q = profile_exact();
    q.name = "wide";
    q.description =
        "the exact model's coverage and interpolation with float bilinear filtering of the "
        "8-bit atlases (softpipe's footprint), float products and a half-float (RGBA16F) "
        "colour buffer, unclamped, quantized to 8 bits once when read back";
    q.addressing = TexelAddressing::float_weights;
    q.bilinear = BilinearBlend::lerp_float;
    q.product = ProductRounding::float32;
    q.blend = BlendArithmetic::half_float;
    return q;
  }();
  return p;
}

std::string check_profile(const Profile& p) {
  if (p.subpixel_bits < 0 || p.subpixel_bits > 12)
    return "subpixel_bits must be 0..12 (edge functions stay within 64 bits)";
  if (p.texcoord_frac_bits < 1 || p.texcoord_frac_bits > 16) return "texcoord_frac_bits must be 1..16";
  if (p.bilinear_weight_bits < 1 || p.bilinear_weight_bits > p.texcoord_frac_bits ||
      p.bilinear_weight_bits > 12)
    return "bilinear_weight_bits must be 1..min(12, texcoord_frac_bits)";
  if (p.addressing == TexelAddressing::fixed_point_float && p.bilinear_weight_bits != 8)
    return "fixed_point_float addressing has 8 weight bits";
  if (p.interpolation == Interpolation::exact_double && p.coverage != Coverage::edge_functions)
    return "exact_double interpolation needs edge_functions coverage (it uses the edge values)";
  if (p.interpolation == Interpolation::plane_softpipe && p.coverage != Coverage::scanline_float)
    return "plane_softpipe interpolation needs scanline_float coverage (its vertex order)";
  if (p.coverage == Coverage::scanline_float && p.interpolation != Interpolation::plane_softpipe)
    return "scanline_float coverage needs plane_softpipe interpolation";
  if ((p.addressing == TexelAddressing::float_weights) != (p.bilinear == BilinearBlend::lerp_float))
    return "float_weights addressing goes with lerp_float bilinear blending, and only it";
  if (p.addressing == TexelAddressing::float_weights && p.product != ProductRounding::float32)
    return "float_weights addressing needs float32 products";
  if (has_float_colour_buffer(p) && p.product != ProductRounding::float32)
    return "a float colour buffer needs float32 products";
  if (p.float_tile_size < 2 || p.float_tile_size % 2 || p.float_tile_slots < 1 ||
      p.float_tile_row_stride < 0)
    return "float_tile_size must be even and >= 2, float_tile_slots >= 1, row stride >= 0";
  if (p.clip == ClipModel::guard_band_double && !(p.guard_band >= 1.0f && p.guard_band <= 512.0f))
    return "guard_band must be in [1, 512]";
  return {};
}

const std::vector<const Profile*>& all_profiles() {
  static const std::vector<const Profile*> all = {&profile_exact(), &profile_llvmpipe(),
                                                  &profile_softpipe(), &profile_wide()};
  return all;
}

const Profile& profile_by_name(std::string_view name) {
  for (const Profile* p : all_profiles())
    if (p->name == name) return *p;
  std::string known;
  for (const Profile* p : all_profiles()) known += (known.empty() ? "" : ", ") + p->name;
  throw std::invalid_argument("unknown profile '" + std::string(name) + "' (known: " + known + ")");
}

}  // namespace lfm::raster

namespace lfm::raster {

namespace {

template <typename E, std::size_t N>
struct EnumNames {
  std::array<std::pair<E, const char*>, N> names;
  E parse(std::string_view field, std::string_view value) const {
    for (const auto& [e, n] : names)
      if (value == n) return e;
    std::string known;
    for (const auto& [e, n] : names) known += (known.empty() ? "" : ", ") + std::string(n);
    throw std::invalid_argument("profile field " + std::string(field) + ": unknown value '" +
                                std::string(value) + "' (known: " + known + ")");
  }
  const char* name(E e) const {
    for (const auto& [v, n] : names)
      if (v == e) return n;
    return "?";
  }
};

const EnumNames<ClipModel, 2> kClip{{{{ClipModel::guard_band_double, "guard_band_double"},
                                      {ClipModel::mesa_float, "mesa_float"}}}};
const EnumNames<ViewportArithmetic, 2> kViewport{{{{ViewportArithmetic::mul_add, "mul_add"},
                                                   {ViewportArithmetic::fused_mul_add, "fused_mul_add"}}}};
const EnumNames<VertexOrder, 2> kOrder{{{{VertexOrder::as_submitted, "as_submitted"},
                                         {VertexOrder::llvmpipe, "llvmpipe"}}}};
const EnumNames<Coverage, 2> kCoverage{{{{Coverage::edge_functions, "edge_functions"},
                                         {Coverage::scanline_float, "scanline_float"}}}};
const EnumNames<FillRule, 2> kFill{{{{FillRule::top_left, "top_left"}, {FillRule::bottom_left, "bottom_left"}}}};
const EnumNames<SnapRounding, 2> kSnap{{{{SnapRounding::nearest_even, "nearest_even"},
                                         {SnapRounding::nearest_away, "nearest_away"}}}};
const EnumNames<Interpolation, 3> kInterp{{{{Interpolation::exact_double, "exact_double"},
                                            {Interpolation::plane_llvmpipe, "plane_llvmpipe"},
                                            {Interpolation::plane_softpipe, "plane_softpipe"}}}};
const EnumNames<TexelAddressing, 3> kAddr{{{{TexelAddressing::fixed_point_double, "fixed_point_double"},
                                            {TexelAddressing::fixed_point_float, "fixed_point_float"},
                                            {TexelAddressing::float_weights, "float_weights"}}}};
const EnumNames<BilinearBlend, 3> kBilinear{{{{BilinearBlend::exact_sum, "exact_sum"},
                                              {BilinearBlend::lerp_llvmpipe, "lerp_llvmpipe"},
                                              {BilinearBlend::lerp_float, "lerp_float"}}}};
const EnumNames<ProductRounding, 2> kProduct{{{{ProductRounding::exact, "exact"},
                                               {ProductRounding::float32, "float32"}}}};
const EnumNames<FloatToUnorm8, 2> kToUnorm{{{{FloatToUnorm8::round_nearest, "round_nearest"},
                                             {FloatToUnorm8::truncate_half, "truncate_half"}}}};
const EnumNames<HalfRounding, 2> kToHalf{{{{HalfRounding::nearest_even, "nearest_even"},
                                            {HalfRounding::toward_zero, "toward_zero"}}}};
const EnumNames<BlendArithmetic, 4> kBlend{{{{BlendArithmetic::unorm8_saturate, "unorm8_saturate"},
                                             {BlendArithmetic::float_clamp, "float_clamp"},
                                             {BlendArithmetic::float_buffer, "float_buffer"},
                                             {BlendArithmetic::half_float, "half_float"}}}};

int parse_int(std::string_view field, std::string_view value) {
  int v = 0;
  const auto [ptr, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
  if (ec != std::errc() || ptr != value.data() + value.size())
    throw std::invalid_argument("profile field " + std::string(field) + ": '" + std::string(value) +
                                "' is not an integer");
  return v;
}

float parse_float(std::string_view field, std::string_view value) {
  try {
    std::size_t used = 0;
    const float v = std::stof(std::string(value), &used);
    if (used == value.size()) return v;
  } catch (const std::exception&) {
  }
  throw std::invalid_argument("profile field " + std::string(field) + ": '" + std::string(value) +
                              "' is not a number");
}

void set_field(Profile& p, std::string_view field, std::string_view value) {
  if (field == "clip") p.clip = kClip.parse(field, value);
  else if (field == "guard_band") p.guard_band = parse_float(field, value);
  else if (field == "viewport") p.viewport = kViewport.parse(field, value);
  else if (field == "vertex_order") p.vertex_order = kOrder.parse(field, value);
  else if (field == "coverage") p.coverage = kCoverage.parse(field, value);
  else if (field == "subpixel_bits") p.subpixel_bits = parse_int(field, value);
  else if (field == "snap") p.snap = kSnap.parse(field, value);
  else if (field == "fill_rule") p.fill_rule = kFill.parse(field, value);
  else if (field == "pixel_centre") p.pixel_centre = parse_float(field, value);
  else if (field == "interpolation") p.interpolation = kInterp.parse(field, value);
  else if (field == "addressing") p.addressing = kAddr.parse(field, value);
  else if (field == "texcoord_frac_bits") p.texcoord_frac_bits = parse_int(field, value);
  else if (field == "bilinear_weight_bits") p.bilinear_weight_bits = parse_int(field, value);
  else if (field == "bilinear") p.bilinear = kBilinear.parse(field, value);
  else if (field == "bc1_decode") p.bc1_decode = parse_bc1_decode(value);
  else if (field == "product") p.product = kProduct.parse(field, value);
  else if (field == "to_unorm8") p.to_unorm8 = kToUnorm.parse(field, value);
  else if (field == "blend") p.blend = kBlend.parse(field, value);
  else if (field == "to_half") p.to_half = kToHalf.parse(field, value);
  else if (field == "float_tile_size") p.float_tile_size = parse_int(field, value);
  else if (field == "float_tile_slots") p.float_tile_slots = parse_int(field, value);
  else if (field == "float_tile_row_stride") p.float_tile_row_stride = parse_int(field, value);
  else
    throw std::invalid_argument("unknown profile field '" + std::string(field) +
                                "' (see `lfm profiles` for the fields)");
}

}  // namespace

Profile parse_profile(std::string_view spec) {
  const std::size_t colon = spec.find(':');
  Profile p = profile_by_name(spec.substr(0, colon));
  if (colon == std::string_view::npos) return p;
  std::string_view rest = spec.substr(colon + 1);
  while (!rest.empty()) {
    const std::size_t comma = rest.find(',');
    const std::string_view item = rest.substr(0, comma);
    const std::size_t eq = item.find('=');
    if (eq == std::string_view::npos)
      throw std::invalid_argument("profile override '" + std::string(item) + "' is not field=value");
    set_field(p, item.substr(0, eq), item.substr(eq + 1));
    rest = comma == std::string_view::npos ? std::string_view{} : rest.substr(comma + 1);
  }
  p.name = std::string(spec);
  if (std::string e = check_profile(p); !e.empty())
    throw std::invalid_argument("profile " + p.name + ": " + e);
  return p;
}

const char* framebuffer_name(const Profile& p) {
  switch (p.blend) {
    case BlendArithmetic::float_buffer: return "float colour buffer, 8-bit when read back";
    case BlendArithmetic::half_float: return "half-float framebuffer";
    default: return "8-bit framebuffer";
  }
}

std::string describe_profile(const Profile& p) {
  std::string out;
  auto line = [&out](const char* field, const std::string& value) {
    out += std::string(field) + "=" + value + "\n";
  };
  line("clip", kClip.name(p.clip));
  line("guard_band", std::to_string(p.guard_band));
  line("viewport", kViewport.name(p.viewport));
  line("vertex_order", kOrder.name(p.vertex_order));
  line("coverage", kCoverage.name(p.coverage));
  line("subpixel_bits", std::to_string(p.subpixel_bits));
  line("snap", kSnap.name(p.snap));
  line("fill_rule", kFill.name(p.fill_rule));
  line("pixel_centre", std::to_string(p.pixel_centre));
  line("interpolation", kInterp.name(p.interpolation));
  line("addressing", kAddr.name(p.addressing));
  line("texcoord_frac_bits", std::to_string(p.texcoord_frac_bits));
  line("bilinear_weight_bits", std::to_string(p.bilinear_weight_bits));
  line("bilinear", kBilinear.name(p.bilinear));
  line("bc1_decode", bc1_decode_name(p.bc1_decode));
  line("product", kProduct.name(p.product));
  line("to_unorm8", kToUnorm.name(p.to_unorm8));
  line("blend", kBlend.name(p.blend));
  line("to_half", kToHalf.name(p.to_half));
  line("float_tile_size", std::to_string(p.float_tile_size));
  line("float_tile_slots", std::to_string(p.float_tile_slots));
  line("float_tile_row_stride", std::to_string(p.float_tile_row_stride));
  return out;
}

}  // namespace lfm::raster
