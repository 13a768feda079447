#include "raster/profile.h"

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

// Mesa 22.3 llvmpipe through OSMesa into an RGBA8 framebuffer object (README "Profiles").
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
    return q;
  }();
  return p;
}

// Mesa 22.3 softpipe through OSMesa into an RGBA8 framebuffer object (README "Profiles").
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
  if (p.blend == BlendArithmetic::float_buffer && p.product != ProductRounding::float32)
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
                                                  &profile_softpipe()};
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
