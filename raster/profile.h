// Hardware profiles: every precision choice raster/ makes is a field of this plain struct
// (dEQP's rrRenderState style: precision knobs as data, no class hierarchy). The kernels in
// setup, rasterize, interpolate, texture_sample, combine and blend read these fields; the
// plain and fused executors share those kernels.
//
// Shipped profiles (raster/README.md "Profiles" documents each field and where its value comes from):
//   exact     the documented ideal model; golden images are made with it
//   llvmpipe  Mesa 22.3 llvmpipe's arithmetic for this fixed-function state
//   softpipe  Mesa 22.3 softpipe's arithmetic for this fixed-function state
//   wide      the exact model's geometry with float texel filtering and products into a
//             half-float (RGBA16F) colour buffer: the accuracy a wider target buys
#pragma once

#include "raster/bc1.h"
#include "raster/half_float.h"

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace lfm::raster {

// How triangles are clipped (GL spec 13.7: -w <= x, y, z <= w).
enum class ClipModel : std::uint8_t {
  // Near and far planes plus a guard band |x|, |y| <= guard_band * w, in double; the viewport
  // scissor then removes what lies between guard band and viewport. Clipped vertices carry
  // barycentric weights relative to the draw-list triangle (the exact profile).
  guard_band_double,
  // Mesa's draw module (draw_pipe_clip.c do_clip_tri): all six frustum planes in bit order
  // (x <= w, x >= -w, y <= w, y >= -w, z >= -w, z <= w), float plane distances, the new vertex
  // interpolated from the vertex nearer the plane, out + t * (in - out) in float, on the clip
  // position and on every attribute; the polygon fanned as (v[i-1], v[i], v[0]).
  mesa_float,
};

// How a vertex's window position is computed from its clip position (spec 13.8.1), float.
enum class ViewportArithmetic : std::uint8_t {
  // oow = 1 / w; window = (x * oow) * scale + translate, each operation rounded.
  mul_add,
  // The last multiply-add fused (llvm.fmuladd in llvmpipe's draw_llvm.c generate_viewport on a
  // CPU with FMA); vertices created by clipping use mul_add (draw_pipe_clip.c is plain C).
  fused_mul_add,
};

// The order in which a triangle's vertices reach coefficient setup (it changes the float
// rounding of plane equations, not coverage).
enum class VertexOrder : std::uint8_t {
  as_submitted,  // the draw-list (or clipper's fan) order
  // llvmpipe lp_setup_tri.c triangle_both: the first two vertices swapped when the triangle
  // is counter-clockwise in GL window space (clockwise in llvmpipe's y-down raster).
  llvmpipe,
};

// How a triangle's coverage is decided.
enum class Coverage : std::uint8_t {
  // Integer edge functions on vertices snapped to subpixel_bits, evaluated at the pixel's
  // sample point (D3D11, llvmpipe lp_setup_tri.c, dEQP rrRasterizer).
  edge_functions,
  // softpipe's float scanline setup (sp_setup.c setup_tri_edges / subtriangle): vertices
  // sorted by y, spans [(int)(xl + y dxdy), (int)(xr + y dxdy)) per row, no snapping.
  scanline_float,
};

// Which pixel centres lying exactly on an edge belong to the triangle, in GL window
// coordinates (y up), for edge_functions coverage. top_left: left edges and horizontal edges
// with the interior below them (D3D11's rule as the image is seen); bottom_left: left edges
// and horizontal edges with the interior above them (llvmpipe, lp_setup_tri.c with
// bottom_edge_rule as Mesa's state tracker sets it for GL).
enum class FillRule : std::uint8_t { top_left, bottom_left };

// How a float window coordinate becomes a subpixel integer.
enum class SnapRounding : std::uint8_t {
  nearest_even,  // lrint in the default rounding mode (cvtps2dq; llvmpipe calc_fixed_position)
  nearest_away,  // round half away from zero (C round())
};

// How fragment attributes (texture coordinates) and depth are interpolated.
enum class Interpolation : std::uint8_t {
  // Barycentrics from the exact integer edge functions at the sample point, perspective
  // correction in double: lambda_i = (b_i / w_i) / sum_j (b_j / w_j), attribute =
  // sum_i lambda_i a_i in double. Depth = sum_i b_i z_i (screen-linear) in double, rounded
  // to nearest on the depth grid.
  exact_double,
  // llvmpipe (lp_state_setup.c coefficients from the float window positions in setup order,
  // lp_bld_interp.c evaluation fma(dady, py, fma(dadx, px, a0)) at the integer pixel, the
  // 0.5 centre folded into a0): attribute = plane(a / w) * (1 / plane(1 / w)), then the
  // projective divide s * (1 / q); depth rint(clamp(z) * (2^24 - 1)) in float.
  plane_llvmpipe,
  // softpipe (sp_setup.c tri_persp_coeff from the y-sorted vertices, evaluated per 2x2 quad
  // from its even origin): attribute = plane(a / w) / plane(1 / w); depth truncated,
  // (unsigned)(z * (2^24 - 1)) (sp_quad_depth_test.c).
  plane_softpipe,
};

// How a texture coordinate becomes texel indices and bilinear weights.
enum class TexelAddressing : std::uint8_t {
  // In double: nearest i = floor(s * size); bilinear u = s * size - 1/2 rounded to nearest on
  // a grid of 2^texcoord_frac_bits, weights the top bilinear_weight_bits of its fraction.
  fixed_point_double,
  // llvmpipe's AoS path (lp_bld_sample_aos.c): nearest i = floor(s * (float)size); bilinear
  // U = rint(s * (float)(size * 2^8)) - 2^7 in float, i0 = U >> 8, weight U & 255.
  fixed_point_float,
  // softpipe (sp_tex_sample.c): u = clamp(s * size, 0, size) - 0.5 in float, i0 = floor(u),
  // weight u - floor(u) in float.
  float_weights,
};

// How the bilinear blend of four texels is computed and rounded.
enum class BilinearBlend : std::uint8_t {
  // One rounding of the exact weighted sum: (sum t_ij * w_ij + 2^(2n-1)) >> 2n, n weight bits.
  exact_sum,
  // Two 8-bit lerps along s, one along t, each a + ((w (b - a) + 2^(n-1)) >> n) with the
  // weight used as is (lp_bld_arit.c lp_build_lerp with prescaled weights).
  lerp_llvmpipe,
  // Float lerps v0 + w (v1 - v0) on texels converted to float (softpipe lerp_2d).
  lerp_float,
};

// How texture0 x texture1 (and RGB_SCALE) becomes the fragment colour.
enum class ProductRounding : std::uint8_t {
  exact,    // min(255, round(a * b * scale / 255)) in integers: round(a b / 255) is exact
  // (a * (1/255)) * (b * (1/255)) in float, times the scale and clamped only when the scale is
  // not 1 (ff_fragment_shader.cpp emits saturate only with a scale), then clamped as the
  // fragment colour (st/mesa clamp_color, softpipe clamp_fragment_color).
  float32,
};

// How the blend unit combines fragment colour and framebuffer.
enum class BlendArithmetic : std::uint8_t {
  // The fragment colour is quantized to 8 bits, then dst +/- src saturates in integers
  // (llvmpipe's unorm8 blend path, lp_bld_blend_aos.c; the exact model).
  unorm8_saturate,
  // dst converted to float, dst +/- src in float, clamped, quantized back every fragment.
  float_clamp,
  // The colour buffer stays float between fragments and passes, quantized to 8 bits only when
  // the frame is read back or its tile is evicted from softpipe's tile cache (sp_tile_cache.c,
  // simulated: see float_tile_* below).
  float_buffer,
  // An RGBA16F colour buffer (GL 3.0 / ARB_texture_float render target, WebGL2 with
  // EXT_color_buffer_float): fragment colour, blend and stored value unclamped (GL 4.6
  // compatibility spec 17.3.6: clamping applies to fixed-point buffers only; CLAMP_FRAGMENT_COLOR
  // FIXED_ONLY leaves a float buffer's fragments alone); dst +/- src in float, stored as
  // binary16 rounded to nearest even (raster/half_float.h) after every fragment, converted to
  // 8 bits (clamped, to_unorm8) once, when the frame is read back.
  half_float,
};

// How a float colour in [0, 1] becomes an 8-bit value.
enum class FloatToUnorm8 : std::uint8_t {
  round_nearest,  // rint(x * 255) half to even (llvmpipe cvtps2dq; softpipe float_to_ubyte agrees)
  truncate_half,  // (int)(x * 255 + 0.5)
};

struct Profile {
  std::string name;
  std::string description;

  // Vertex processing and setup.
  ClipModel clip = ClipModel::guard_band_double;
  float guard_band = 512.0f;  // 512 * 8192 px * 2^8 subpixels < 2^31
  ViewportArithmetic viewport = ViewportArithmetic::mul_add;
  VertexOrder vertex_order = VertexOrder::as_submitted;
  Coverage coverage = Coverage::edge_functions;
  int subpixel_bits = 8;  // D3D11 and llvmpipe FIXED_ORDER: 8
  SnapRounding snap = SnapRounding::nearest_even;
  FillRule fill_rule = FillRule::top_left;
  float pixel_centre = 0.5f;  // sample point offset within the pixel (GL: 0.5)

  // Interpolation.
  Interpolation interpolation = Interpolation::exact_double;

  // Texture sampling.
  TexelAddressing addressing = TexelAddressing::fixed_point_double;
  int texcoord_frac_bits = 8;     // subtexel precision (D3D11: 8)
  int bilinear_weight_bits = 8;   // llvmpipe's 8-bit AoS path: 8
  BilinearBlend bilinear = BilinearBlend::exact_sum;
  // How a bc1 texture's blocks become the texels that are then filtered (raster/bc1.h: each
  // value with its source).
  Bc1Decode bc1_decode = Bc1Decode::ext_spec;

  // Texture combine, fragment colour and blending.
  ProductRounding product = ProductRounding::exact;
  FloatToUnorm8 to_unorm8 = FloatToUnorm8::round_nearest;
  BlendArithmetic blend = BlendArithmetic::unorm8_saturate;
  // half_float's store of each blend result (and of the clear colour).
  HalfRounding to_half = HalfRounding::nearest_even;
  // float_buffer's tile cache (sp_tile_cache.h: TILE_SIZE 64, NUM_ENTRIES 50, slot
  // (tile_x + 5 tile_y) % 50): tiles that share a slot evict each other, and an evicted tile
  // is stored as 8 bits.
  int float_tile_size = 64;
  int float_tile_slots = 50;
  int float_tile_row_stride = 5;
};

// Checks that a profile's fields fit together (for example exact_double interpolation needs
// edge_functions coverage). Returns an empty string when they do, else what is wrong.
std::string check_profile(const Profile& profile);

// The shipped profiles, by name ("exact", "llvmpipe", "softpipe", "wide").
const Profile& profile_exact();
const Profile& profile_llvmpipe();
const Profile& profile_softpipe();
const Profile& profile_wide();
const std::vector<const Profile*>& all_profiles();
// Throws std::invalid_argument naming the known profiles if `name` is not one of them.
const Profile& profile_by_name(std::string_view name);

// A shipped profile with some fields changed, for accuracy studies: "NAME" or
// "NAME:field=value,field=value", e.g. "llvmpipe:bilinear=exact_sum,fill_rule=top_left".
// Fields and values are spelled as in this header (enum values without the type name).
// Throws std::invalid_argument naming the field or value that is not known.
Profile parse_profile(std::string_view spec);

// Whether the profile's colour buffer holds floats between fragments (float_buffer,
// half_float: the frame's color_float), converted to 8 bits when the frame is read back.
inline bool has_float_colour_buffer(const Profile& p) {
  return p.blend == BlendArithmetic::float_buffer || p.blend == BlendArithmetic::half_float;
}

// The colour buffer a profile renders into, in words: "8-bit framebuffer", "float colour
// buffer, 8-bit when read back" (float_buffer) or "half-float framebuffer" (half_float).
const char* framebuffer_name(const Profile& p);

// "field=value" for every field of `p`, one per line, in declaration order.
std::string describe_profile(const Profile& p);

}  // namespace lfm::raster
