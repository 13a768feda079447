// Packed atlases: the layout's sites and copies, the predictor, the context model and the
// file (pack.h; the specification: ref/bundle/README.md "Packed atlases").
#include "ref/bundle/pack.h"

#include "ref/bundle/range_coder.h"
#include "ref/bundle/tiling.h"
#include "ref/resampling/resampling.h"
#include "ref/resampling/view_resampling.h"

#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <map>
#include <stdexcept>

namespace lfm {

namespace {

// (i, j) of every texel index of the normalized triangle of side S (resampling.h texel_index).
std::vector<std::array<int, 2>> triangle_coords(int S) {
  std::vector<std::array<int, 2>> ij(static_cast<std::size_t>(S) * (S + 1) / 2);
  for (int j = 0; j < S; ++j)
    for (int i = 0; i + j <= S - 1; ++i) ij[texel_index(i, j, S)] = {i, j};
  return ij;
}

void add_surface(PackLayout& L, const Bundle& b, int k) {
  std::map<int, std::vector<std::array<int, 2>>> coords;
  const auto w = static_cast<std::int64_t>(L.width);
  for (int t = 0; t < static_cast<int>(b.triangle_size.size()); ++t) {
    const int S = b.triangle_size[t];
    if (!coords.count(S)) coords[S] = triangle_coords(S);
    const auto& ij = coords[S];
    for (int s = 0; s < b.slots; ++s) {
      if (b.owner_rank(b.slot_owner(t, s)) <= k) continue;
      const auto [bx, by] = b.surface_blocks[t][s];
      if (bx - 1 < 0 || by - 1 < 0 || bx + S + 1 > L.width || by + S + 1 > L.height)
        throw std::runtime_error("triangle " + std::to_string(t) + " slot " + std::to_string(s) +
                                 ": its block lies outside term " + std::to_string(k) + "'s surface atlas");
      auto at = [&](int i, int j) { return static_cast<std::int32_t>((by + j) * w + bx + i); };
      for (int j = 0; j < S; ++j)
        for (int i = 0; i + j <= S - 1; ++i)
          L.sites.push_back({static_cast<std::uint32_t>(at(i, j)), i > 0 ? at(i - 1, j) : -1, j > 0 ? at(i, j - 1) : -1,
                             i > 0 && j > 0 ? at(i - 1, j - 1) : -1, i > 1 ? at(i - 2, j) : -1, j > 1 ? at(i, j - 2) : -1,
                             PackSiteKind::triangle});
      for (int i = 1; i <= S - 1; ++i) {
        const int j = S - i;
        L.extrapolations.push_back({static_cast<std::uint32_t>(at(i, j)), static_cast<std::uint32_t>(at(i - 1, j)),
                                    static_cast<std::uint32_t>(at(i, j - 1)), static_cast<std::uint32_t>(at(i - 1, j - 1))});
      }
      for (int j = -1; j <= S; ++j)
        for (int i = -1; i <= S; ++i) {
          const BlockTexelSource src = block_texel_source(i, j, S);
          if (src.count != 1 || (i >= 0 && j >= 0 && i + j <= S - 1)) continue;  // data texels
          const auto [si, sj] = ij[src.texel[0]];
          L.copies.push_back({static_cast<std::uint32_t>(at(i, j)), static_cast<std::uint32_t>(at(si, sj))});
        }
    }
  }
}

void add_view(PackLayout& L, const Bundle& b, int k) {
  struct Grid {
    std::vector<int> used, sources;
  };
  std::map<int, Grid> grids;
  const auto w = static_cast<std::int64_t>(L.width);
  const int owners = static_cast<int>(b.view_tiles.size());
  for (int o = 0; o < owners; ++o) {
    if (b.owner_rank(o) <= k) continue;
    const int N = b.owner_view_resolution(o), side = N + 2;
    if (!grids.count(N)) grids[N] = {used_view_cells(N), view_tile_sources(N)};
    const Grid& g = grids[N];
    const auto [tx, ty] = b.view_tiles[o];
    if (tx < 0 || ty < 0 || tx + side > L.width || ty + side > L.height)
      throw std::runtime_error("owner " + std::to_string(o) + ": its view tile lies outside term " +
                               std::to_string(k) + "'s view atlas");
    std::vector<char> used(static_cast<std::size_t>(N) * N, 0);
    for (int c : g.used) used[c] = 1;
    auto at = [&](int u, int v) { return static_cast<std::int32_t>((ty + v) * w + tx + u); };
    auto data = [&](int i, int j) { return i >= 0 && j >= 0 && i < N && j < N && used[j * N + i]; };
    for (int c : g.used) {
      const int i = c % N, j = c / N;
      L.sites.push_back({static_cast<std::uint32_t>(at(i + 1, j + 1)), data(i - 1, j) ? at(i, j + 1) : -1,
                         data(i, j - 1) ? at(i + 1, j) : -1, data(i - 1, j - 1) ? at(i, j) : -1,
                         data(i - 2, j) ? at(i - 1, j + 1) : -1, data(i, j - 2) ? at(i + 1, j - 1) : -1, PackSiteKind::view});
    }
    for (int v = 0; v < side; ++v)
      for (int u = 0; u < side; ++u) {
        if (data(u - 1, v - 1)) continue;
        const int c = g.used[g.sources[v * side + u]];
        L.copies.push_back({static_cast<std::uint32_t>(at(u, v)), static_cast<std::uint32_t>(at(c % N + 1, c / N + 1))});
      }
  }
}

// The context model (ref/bundle/README.md "Packed atlases", items 3 and 4): per site kind,
// channel, activity class and the previous channel's residual class, the probabilities of
// the zero flag, the sign (three, by the sign of a residual that correlates with this one:
// sign_context), the magnitude's bit length (unary) and its bits below the leading one.
inline constexpr int kActivityClasses = 13;
inline constexpr int kPrevClasses = 6;   // |previous channel's residual|: 0, 1, 2, 3, 4, 5+
inline constexpr int kMaxLength = 8;     // a magnitude below 256 has at most 8 bits
inline constexpr int kResidualCap = 127; // residuals kept for the contexts, clamped
struct Context {
  RangeProb zero;
  std::array<RangeProb, 3> sign;  // by sign_context + 1
  std::array<RangeProb, kMaxLength> length;
  std::array<std::array<RangeProb, kMaxLength>, kMaxLength> bits;
};
struct Models {
  std::vector<Context> ctx = std::vector<Context>(2 * 3 * kActivityClasses * kPrevClasses);
  Context& at(PackSiteKind kind, int channel, int activity, int prev) {
    return ctx[((static_cast<int>(kind) * 3 + channel) * kActivityClasses + activity) * kPrevClasses + prev];
  }
};

// The class of a non-negative size: 0, 1, 2, 3, 4, 5-6, 7-8, 9-12, 13-16, 17-24, 25-32, 33+
// as 0 .. 11.
int size_class(int x) {
  if (x <= 4) return x;
  return x <= 6 ? 5 : x <= 8 ? 6 : x <= 12 ? 7 : x <= 16 ? 8 : x <= 24 ? 9 : x <= 32 ? 10 : 11;
}
// Activity class of a site's neighbour levels: 0 when every present one is 0 (or none is),
// else 1 + size_class of their spread (largest minus smallest).
int activity_class(const int* lv, const bool* has) {
  int lo = 1 << 30, hi = -1;
  for (int q = 0; q < 3; ++q)
    if (has[q]) {
      lo = std::min(lo, lv[q]);
      hi = std::max(hi, lv[q]);
    }
  if (hi <= 0) return 0;
  return 1 + size_class(hi - lo);
}
int prev_class(int e) { return std::min(std::abs(e), kPrevClasses - 1); }
int sign_of(int x) { return (x > 0) - (x < 0); }

int bit_length(int m) {
  int n = 0;
  while (m > 0) {
    ++n;
    m >>= 1;
  }
  return n;
}

// One level: the difference from `p` coded (kEncode) or decoded into `v`. `v` lies in
// [0, max_level], so with p = 0 the sign is not coded, and the magnitude's length stops at
// the largest the sign allows.
template <bool kEncode, class Io>
int code_level(Io& io, Context& m, int p, int max_level, int v, int sign_context) {
  const int e = kEncode ? v - p : 0;
  if (io.bit(m.zero, e != 0) == 0) return p;
  int neg;
  if (p == 0) neg = 0;
  else if (p == max_level) neg = 1;
  else neg = io.bit(m.sign[sign_context + 1], e < 0);
  const int limit = neg ? p : max_level - p;  // the largest magnitude
  const int max_n = bit_length(limit);
  const int mag = kEncode ? std::abs(e) : 0;
  const int len = kEncode ? bit_length(mag) : 0;
  int n = 1;
  while (n < max_n && io.bit(m.length[n - 1], len > n) == 1) ++n;
  int r = 1;
  for (int q = n - 2; q >= 0; --q) r = (r << 1) | io.bit(m.bits[n - 1][q], (mag >> q) & 1);
  if (r > limit) return -1;  // only a damaged payload decodes past the range
  return neg ? p - r : p + r;
}

struct EncodeIo {
  RangeEncoder enc;
  int bit(RangeProb& p, int b) {
    enc.bit(p, b);
    return b;
  }
};
struct DecodeIo {
  RangeDecoder dec;
  int bit(RangeProb& p, int) { return dec.bit(p); }
};

// Codes (kEncode: reads rgb) or decodes (writes rgb) every site's levels under `flags`
// (pack.h). Returns false when a decoded level falls outside [0, max_level].
template <bool kEncode, class Io>
bool code_sites(Io& io, const PackLayout& L, int step, std::uint32_t flags, std::uint8_t* rgb) {
  Models models;
  const int max_level = 255 / step;
  const bool smooth = (flags & kPackSmoothPrediction) != 0;
  auto level = [&](std::int32_t t, int ch) { return rgb[static_cast<std::size_t>(t) * 3 + ch] / step; };
  std::array<int, 3> dc{0, 0, 0};
  // Per texel and channel: its coded residual, clamped to +-kResidualCap.
  std::vector<std::int8_t> res(static_cast<std::size_t>(L.width) * L.height * 3, 0);
  auto residual = [&](std::int32_t t, int ch) { return static_cast<int>(res[static_cast<std::size_t>(t) * 3 + ch]); };
  for (const PackSite& s : L.sites) {
    const std::int32_t nb[3] = {s.a, s.b, s.c};
    const bool has[3] = {s.a >= 0, s.b >= 0, s.c >= 0};
    int prev = 0;  // the previous channel's residual at this site
    for (int ch = 0; ch < 3; ++ch) {
      int lv[3] = {0, 0, 0};
      for (int q = 0; q < 3; ++q)
        if (has[q]) lv[q] = rgb[static_cast<std::size_t>(nb[q]) * 3 + ch] / step;
      int p = smooth ? pack_predict_smooth(lv[0], lv[1], lv[2], has[0], has[1], has[2],
                                           s.a2 >= 0 ? level(s.a2, ch) : -1, s.b2 >= 0 ? level(s.b2, ch) : -1, dc[ch], max_level)
                     : pack_predict(lv[0], lv[1], lv[2], has[0], has[1], has[2], dc[ch]);
      const int activity = activity_class(lv, has);
      // The sign's context: G and B by the previous channel's residual here, R by the sum of
      // the left and upper neighbours' R residuals.
      int sign_context = sign_of(prev);
      if (ch == 0) sign_context = sign_of((has[0] ? residual(s.a, 0) : 0) + (has[1] ? residual(s.b, 0) : 0));
      Context& m = models.at(s.kind, ch, activity, ch == 0 ? 0 : prev_class(prev));
      std::uint8_t& texel = rgb[static_cast<std::size_t>(s.at) * 3 + ch];
      const int v = code_level<kEncode>(io, m, p, max_level, kEncode ? texel / step : 0, sign_context);
      if (v < 0 || v > max_level) return false;
      if (!kEncode) texel = static_cast<std::uint8_t>(v * step);
      if (!has[0] && !has[1] && !has[2]) dc[ch] = v;
      res[static_cast<std::size_t>(s.at) * 3 + ch] = static_cast<std::int8_t>(std::clamp(v - p, -kResidualCap, kResidualCap));
      prev = v - p;
    }
  }
  return true;
}

std::uint32_t payload_crc(const char* data, std::size_t n) {
  return static_cast<std::uint32_t>(crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(data), static_cast<uInt>(n)));
}

void put32(std::string& s, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
std::uint32_t get32(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<std::uint8_t>(s[at + i]);
  return v;
}


}  // namespace

PackLayout pack_layout(const Bundle& b, int term, bool surface) {
  const auto size = surface ? b.surface_size(term) : b.view_size(term);
  PackLayout L;
  L.width = size[0];
  L.height = size[1];
  if (surface) add_surface(L, b, term);
  else add_view(L, b, term);
  return L;
}

int pack_predict_smooth(int a, int b, int c, bool has_a, bool has_b, bool has_c, int a2, int b2, int dc,
                        int max_level) {
  if (has_a && has_b && has_c) return std::clamp(a + b - c, 0, max_level);
  if (has_a && !has_b && a2 >= 0) return std::clamp(2 * a - a2, 0, max_level);
  if (has_b && !has_a && b2 >= 0) return std::clamp(2 * b - b2, 0, max_level);
  return pack_predict(a, b, c, has_a, has_b, has_c, dc);
}

int pack_predict(int a, int b, int c, bool has_a, bool has_b, bool has_c, int dc) {
  if (has_a && has_b && has_c) {
    if (c >= std::max(a, b)) return std::min(a, b);
    if (c <= std::min(a, b)) return std::max(a, b);
    return a + b - c;
  }
  if (has_a && has_b) return (a + b) / 2;
  if (has_a) return a;
  if (has_b) return b;
  return dc;
}

void pack_derive(const PackLayout& L, int step, std::uint8_t* pos, std::uint8_t* neg) {
  const int max_level = 255 / step;
  for (const PackExtrapolation& e : L.extrapolations)
    for (int ch = 0; ch < 3; ++ch) {
      // the signed level: the positive part's minus the negative part's
      auto level = [&](std::uint32_t t) {
        const std::size_t i = static_cast<std::size_t>(t) * 3 + ch;
        return (pos ? pos[i] / step : 0) - (neg ? neg[i] / step : 0);
      };
      const int v = level(e.a) + level(e.b) - level(e.c);
      const std::size_t i = static_cast<std::size_t>(e.at) * 3 + ch;
      if (pos) pos[i] = static_cast<std::uint8_t>(std::clamp(v, 0, max_level) * step);
      if (neg) neg[i] = static_cast<std::uint8_t>(std::clamp(-v, 0, max_level) * step);
    }
  for (std::uint8_t* rgb : {pos, neg})
    if (rgb)
      for (const auto& [dst, src] : L.copies)
        for (int ch = 0; ch < 3; ++ch)
          rgb[static_cast<std::size_t>(dst) * 3 + ch] = rgb[static_cast<std::size_t>(src) * 3 + ch];
}

std::string pack_atlas_bytes(const PackLayout& L, int term, bool surface, const Atlas& a, int step) {
  if (L.width != a.width || L.height != a.height)
    throw std::logic_error("pack: " + a.file + " is not the size of its layout");
  for (const PackSite& s : L.sites)
    for (int ch = 0; ch < 3; ++ch)
      if (a.rgb[static_cast<std::size_t>(s.at) * 3 + ch] % step != 0)
        throw std::logic_error("pack: " + a.file + ": a texel that is not a multiple of the step " + std::to_string(step));
  std::vector<std::uint8_t> rgb = a.rgb;
  // Every combination of the flags; the smallest payload (the lower flags on a tie).
  std::string payload;
  std::uint32_t flags = 0;
  for (std::uint32_t f = 0; f <= kPackFlags; ++f) {
    EncodeIo io;
    code_sites<true>(io, L, step, f, rgb.data());
    std::string p = io.enc.finish();
    if (f == 0 || p.size() < payload.size()) {
      payload = std::move(p);
      flags = f;
    }
  }
  std::string out(kPackMagic, 8);
  for (std::uint32_t v : {static_cast<std::uint32_t>(a.width), static_cast<std::uint32_t>(a.height),
                          static_cast<std::uint32_t>(surface ? 0 : 1), static_cast<std::uint32_t>(term),
                          static_cast<std::uint32_t>(step), flags, static_cast<std::uint32_t>(payload.size()),
                          payload_crc(payload.data(), payload.size())})
    put32(out, v);
  out += payload;
  return out;
}

std::vector<std::uint8_t> unpack_atlas(const PackLayout& L, int term, bool surface, int step, const std::string& bytes,
                                       const std::string& file) {
  const int w = L.width, h = L.height;
  auto fail = [&](const std::string& what) { throw std::runtime_error(file + ": " + what); };
  if (bytes.size() < static_cast<std::size_t>(kPackHeaderBytes) || std::memcmp(bytes.data(), kPackMagic, 8) != 0)
    fail("not a packed atlas (no LFMPAK1 header)");
  const std::uint32_t expect[5] = {static_cast<std::uint32_t>(w), static_cast<std::uint32_t>(h),
                                   static_cast<std::uint32_t>(surface ? 0 : 1), static_cast<std::uint32_t>(term),
                                   static_cast<std::uint32_t>(step)};
  const char* names[5] = {"width", "height", "kind", "term", "step"};
  for (int f = 0; f < 5; ++f) {
    const std::uint32_t v = get32(bytes, 8 + 4 * f);
    if (v != expect[f])
      fail(std::string("header ") + names[f] + " " + std::to_string(v) + ", the manifest says " +
           std::to_string(expect[f]));
  }
  const std::uint32_t flags = get32(bytes, 8 + 4 * 5);
  if (flags > kPackFlags) fail("header flags " + std::to_string(flags) + ": this lfm knows flags 0.." + std::to_string(kPackFlags));
  const std::uint32_t payload = get32(bytes, 8 + 4 * 6);
  if (payload != bytes.size() - kPackHeaderBytes)
    fail("payload of " + std::to_string(payload) + " bytes in a file that holds " +
         std::to_string(bytes.size() - kPackHeaderBytes) + " (truncated or damaged)");
  if (get32(bytes, 8 + 4 * 7) != payload_crc(bytes.data() + kPackHeaderBytes, payload))
    fail("the payload's CRC-32 does not match the header's (the file is damaged)");
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(w) * h * 3, 0);
  DecodeIo io{RangeDecoder(reinterpret_cast<const std::uint8_t*>(bytes.data()) + kPackHeaderBytes, payload)};
  if (!code_sites<false>(io, L, step, flags, rgb.data()) || io.dec.overrun())
    fail("the payload does not decode (damaged)");
  return rgb;
}

}  // namespace lfm
