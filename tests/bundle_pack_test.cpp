// Packed atlases (ref/bundle/pack.h, `--compress pack`): the range coder round trip and its
// cost against the entropy, the predictor against its definition, and packed bundles of every
// layout (vertex- and triangle-centred, adaptive rank, a view resolution per owner) decoding
// to quant's texels exactly, any thread count, with every damaged header field, payload byte
// and manifest record refused.
#include "ref/base/files.h"
#include "ref/bundle/bundle.h"
#include "ref/bundle/compress.h"
#include "ref/bundle/pack.h"
#include "ref/bundle/range_coder.h"
#include "ref/bundle/tiling.h"
#include "ref/factorization/factor_light_field.h"
#include "ref/scene/frames.h"
#include "ref/resampling/view_resampling.h"
#include "grid_bundle.h"
#include "temp_dir.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Every bundle layout the tiling makes: vertex-centred, triangle-centred, adaptive rank, and a
// view resolution per owner (8 and 16 alternating, one owner without views).
std::vector<std::pair<std::string, lfm::Bundle>> layouts() {
  std::vector<std::pair<std::string, lfm::Bundle>> out;
  out.push_back({"vertex-centred", lfm::test::grid_bundle(3)});
  {
    const lfm::ResampledLightField lf = lfm::test::grid_field(lfm::Partition::triangle_centred, 1.0, 7);
    out.push_back({"triangle-centred",
                   lfm::TileToImage(lf, lfm::GenVerInfo(lf.mesh), lfm::test::factor_field(lf, lfm::factor::Method::svd, 3))});
  }
  {
    const lfm::ResampledLightField lf = lfm::test::grid_field(lfm::Partition::vertex_centred, 1.0, 11, true);
    lfm::FactorLightFieldOptions fo;
    fo.factor.method = lfm::factor::Method::svd;
    fo.factor.rank = 4;
    fo.factor.compute_bound = false;
    fo.target = lfm::rank_target_error(0.35);
    lfm::Bundle b = lfm::TileToImage(lf, lfm::GenVerInfo(lf.mesh), lfm::FactorLightField(lf, fo));
    REQUIRE(b.adaptive());
    out.push_back({"adaptive rank", b});
  }
  {
    lfm::ResampledLightField lf = lfm::test::grid_field(lfm::Partition::vertex_centred, 0.9, 5, true);
    lf.view_resolution = lfm::kViewResolutionAuto;
    for (std::size_t o = 0; o < lf.view_maps.size(); ++o) {
      const lfm::ViewMap m = lf.view_maps[o];
      lf.view_maps[o] = lfm::build_view_map(m.views, m.points, o % 2 ? 16 : 8);
    }
    out.push_back({"view resolution per owner",
                   lfm::TileToImage(lf, lfm::GenVerInfo(lf.mesh), lfm::test::factor_field(lf, lfm::factor::Method::svd, 2))});
  }
  for (auto& [name, b] : out) {
    b.name = "grid";
    b.cameras = {{"front", lfm::look_at_camera({1.5, -3, 4}, {1.5, 1, 0}, {0, 0, 1}, 45, 40, 30)}};
  }
  return out;
}

std::vector<lfm::Atlas*> atlases(lfm::Bundle& b) {
  std::vector<lfm::Atlas*> out;
  for (lfm::BundleTerm& t : b.terms)
    for (int s = 0; s < 2; ++s)
      for (lfm::Atlas* a : {&t.surface[s], &t.view[s]})
        if (a->present()) out.push_back(a);
  return out;
}

}  // namespace

TEST_CASE("range coder: random bits under random and skewed probabilities decode exactly, near their entropy") {
  std::mt19937_64 g(20261225);
  for (const double p1 : {0.5, 0.1, 0.01, 0.0005}) {
    CAPTURE(p1);
    const int n = 200000;
    std::vector<int> bits(n), ctx(n);
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < n; ++i) {
      ctx[i] = static_cast<int>(g() % 4);
      // context c: a 1 with probability p1 * (c + 1) / 4 (different statistics per context)
      bits[i] = u(g) < p1 * (ctx[i] + 1) / 4 ? 1 : 0;
    }
    std::vector<lfm::RangeProb> pe(4), pd(4);
    lfm::RangeEncoder enc;
    double entropy = 0;
    for (int i = 0; i < n; ++i) {
      enc.bit(pe[ctx[i]], bits[i]);
      const double q = p1 * (ctx[i] + 1) / 4;
      entropy -= std::log2(bits[i] ? q : 1 - q);
    }
    const std::string out = enc.finish();
    lfm::RangeDecoder dec(reinterpret_cast<const std::uint8_t*>(out.data()), out.size());
    int wrong = 0;
    for (int i = 0; i < n; ++i) wrong += dec.bit(pd[ctx[i]]) != bits[i];
    CHECK(wrong == 0);
    CHECK_FALSE(dec.overrun());
    // The adaptive probabilities cost a few percent over the source's entropy, and the
    // 11-bit probabilities floor a bit's cost at about 0.02 bits.
    CHECK(out.size() * 8.0 <= entropy * 1.06 + 0.025 * n + 64);
    // A truncated stream is noticed.
    lfm::RangeDecoder cut(reinterpret_cast<const std::uint8_t*>(out.data()), out.size() / 2);
    std::vector<lfm::RangeProb> pc(4);
    for (int i = 0; i < n; ++i) cut.bit(pc[ctx[i]]);
    CHECK(cut.overrun());
  }
}

TEST_CASE("pack_predict: the median edge detector is the median of a, b and a + b - c, and the fallbacks") {
  for (int a = 0; a < 40; ++a)
    for (int b = 0; b < 40; ++b)
      for (int c = 0; c < 40; ++c) {
        int m[3] = {a, b, a + b - c};
        std::sort(m, m + 3);
        REQUIRE(lfm::pack_predict(a, b, c, true, true, true, 9) == m[1]);
      }
  CHECK(lfm::pack_predict(5, 8, 0, true, true, false, 9) == 6);
  CHECK(lfm::pack_predict(5, 0, 0, true, false, false, 9) == 5);
  CHECK(lfm::pack_predict(0, 7, 0, false, true, false, 9) == 7);
  CHECK(lfm::pack_predict(0, 0, 0, false, false, false, 9) == 9);
}

TEST_CASE("pack_layout: every texel of every block and tile is coded, extrapolated or copied from coded ones, once") {
  for (auto& [name, b] : layouts()) {
    CAPTURE(name);
    for (int k = 0; k < b.rank; ++k)
      for (bool surface : {true, false}) {
        const lfm::PackLayout L = lfm::pack_layout(b, k, surface);
        // 1 coded, 2 copied, 3 extrapolated
        std::vector<int> role(static_cast<std::size_t>(L.width) * L.height, 0);
        for (const lfm::PackSite& s : L.sites) {
          REQUIRE(role[s.at] == 0);
          for (std::int32_t n : {s.a, s.b, s.c})  // neighbours come before the site
            if (n >= 0) REQUIRE(role[n] == 1);
          role[s.at] = 1;
        }
        for (const lfm::PackExtrapolation& e : L.extrapolations) {
          REQUIRE(role[e.at] == 0);
          for (std::uint32_t n : {e.a, e.b, e.c}) REQUIRE(role[n] == 1);
          // the hypotenuse texel's sources are its left, upper and upper-left neighbours
          CHECK(e.a + 1 == e.at);
          CHECK(e.b + static_cast<std::uint32_t>(L.width) == e.at);
          CHECK(e.c + static_cast<std::uint32_t>(L.width) + 1 == e.at);
          role[e.at] = 3;
        }
        if (!surface) CHECK(L.extrapolations.empty());
        for (const auto& [dst, src] : L.copies) {
          REQUIRE(role[dst] == 0);
          REQUIRE(role[src] == 1);
          role[dst] = 2;
        }
        // Every texel a block or tile of the term holds is one or the other: a texel that is
        // non-zero in the term's atlas is covered.
        const lfm::Atlas& a = surface ? b.terms[k].surface[0] : b.terms[k].view[0];
        if (!a.present()) continue;
        for (std::size_t i = 0; i < role.size(); ++i)
          if (role[i] == 0) REQUIRE((a.rgb[i * 3] | a.rgb[i * 3 + 1] | a.rgb[i * 3 + 2]) == 0);
        CHECK(!L.sites.empty());
      }
  }
}

TEST_CASE("pack bundles: quant's texels but the hypotenuses' (the signed extrapolation), any thread count, read back, every layout") {
  TempDir t("compress_pack");
  for (auto& [name, plain] : layouts()) {
    CAPTURE(name);
    for (const std::vector<int>& steps : {std::vector<int>{1}, std::vector<int>{1, 4, 16}, std::vector<int>{3, 32}}) {
      CAPTURE(steps.size());
      lfm::CompressOptions q, p;
      q.mode = "quant";
      p.mode = "pack";
      q.quant_steps = p.quant_steps = steps;
      lfm::Bundle quant = plain, one = plain, three = plain;
      lfm::compress_bundle(quant, q, 1);
      lfm::compress_bundle(one, p, 1);
      lfm::compress_bundle(three, p, 3);
      CHECK(one.compression.mode == "pack");
      CHECK(one.compression.quant_steps == steps);
      const auto qa = atlases(quant), oa = atlases(one), ta = atlases(three);
      REQUIRE(qa.size() == oa.size());
      long long png = 0, packed = 0;
      for (std::size_t i = 0; i < qa.size(); ++i) {
        CAPTURE(oa[i]->file);
        CHECK(oa[i]->format == lfm::AtlasFormat::pack);
        CHECK(oa[i]->file == lfm::with_extension(qa[i]->file, ".lfmp"));
        // quant's texels, but at each hypotenuse texel the extrapolation of quant's signed
        // levels split into the two parts (and the copies of those): written out here.
        const bool surface = oa[i]->file.rfind("surface", 0) == 0;
        const int k = oa[i]->file[surface ? 8 : 5] - '0';
        const bool neg = oa[i]->file.find("_neg") != std::string::npos;
        const int step = lfm::quant_step(steps, k), top = 255 / step;
        const lfm::Atlas& qp = surface ? quant.terms[k].surface[0] : quant.terms[k].view[0];
        const lfm::Atlas& qn = surface ? quant.terms[k].surface[1] : quant.terms[k].view[1];
        const lfm::PackLayout L = lfm::pack_layout(plain, k, surface);
        std::vector<std::uint8_t> want = qa[i]->rgb;
        auto signed_level = [&](std::uint32_t t, int ch) {
          return (qp.present() ? qp.rgb[t * 3 + ch] / step : 0) - (qn.present() ? qn.rgb[t * 3 + ch] / step : 0);
        };
        for (const lfm::PackExtrapolation& e : L.extrapolations)
          for (int ch = 0; ch < 3; ++ch) {
            const int v = signed_level(e.a, ch) + signed_level(e.b, ch) - signed_level(e.c, ch);
            want[e.at * 3 + ch] = static_cast<std::uint8_t>(std::clamp(neg ? -v : v, 0, top) * step);
          }
        for (const auto& [dst, src] : L.copies)
          for (int ch = 0; ch < 3; ++ch) want[dst * 3 + ch] = want[src * 3 + ch];
        CHECK(oa[i]->rgb == want);
        std::size_t differ = 0;
        for (std::size_t x = 0; x < want.size(); ++x) differ += want[x] != qa[i]->rgb[x];
        CHECK(differ * 10 < want.size());  // only the hypotenuse texels and their copies
        CHECK(oa[i]->stored == ta[i]->stored);
        CHECK(oa[i]->stored.substr(0, 8) == lfm::kPackMagic);
        png += static_cast<long long>(qa[i]->stored.size());
        packed += static_cast<long long>(oa[i]->stored.size());
      }
      CHECK(packed < png);  // the layout's copies cost nothing
      // The header's flags (byte 28) are ones a reader knows.
      for (const lfm::Atlas* a : oa) CHECK(static_cast<std::uint8_t>(a->stored[28]) <= lfm::kPackFlags);
      const fs::path d = t.path / "p";
      lfm::write_bundle(one, d, false, 2);
      const lfm::Bundle r = lfm::read_bundle(d);
      CHECK(r.compression.mode == "pack");
      CHECK(r.compression.quant_steps == steps);
      lfm::Bundle rr = r;
      const auto ra = atlases(rr);
      REQUIRE(ra.size() == qa.size());
      for (std::size_t i = 0; i < qa.size(); ++i) {
        CHECK(ra[i]->rgb == oa[i]->rgb);
        CHECK(lfm::read_file(d / ra[i]->file) == oa[i]->stored);
      }
      const json m = json::parse(lfm::read_file(d / "manifest.json"));
      CHECK(m["version"] == 3);
      CHECK(m["compression"]["file_format"] == "LFMPAK1");
    }
  }
}

TEST_CASE("pack: damaged headers, payloads and records are refused naming the file, and an aligned layout is not packed") {
  TempDir t("compress_pack_damage");
  lfm::Bundle b = lfm::test::grid_bundle(2);
  lfm::CompressOptions p;
  p.mode = "pack";
  p.quant_steps = {1, 8};
  lfm::compress_bundle(b, p, 1);
  const fs::path d = t.path / "b";
  lfm::write_bundle(b, d, false, 1);
  const lfm::Atlas& a = b.terms[1].surface[0];
  const fs::path f = d / a.file;
  const std::string good = lfm::read_file(f);
  auto error_with = [&](const std::string& bytes) {
    lfm::write_file_atomic(f, bytes);
    const std::string e = lfm::test::bundle_read_error(d);
    lfm::write_file_atomic(f, good);
    return e;
  };
  CHECK(error_with(good).empty());
  auto put = [&](int field, std::uint32_t v) {
    std::string s = good;
    for (int i = 0; i < 4; ++i) s[8 + 4 * field + i] = static_cast<char>((v >> (8 * i)) & 0xFF);
    return s;
  };
  const char* fields[] = {"width", "height", "kind", "term", "step"};
  for (int fi = 0; fi < 5; ++fi) {
    CAPTURE(fields[fi]);
    const std::string e = error_with(put(fi, 999));
    CHECK(e.find(a.file) != std::string::npos);
    CHECK(e.find(std::string("header ") + fields[fi]) != std::string::npos);
  }
  CHECK(error_with(put(5, 4)).find("header flags 4") != std::string::npos);
  CHECK(error_with(put(6, 5)).find("payload") != std::string::npos);
  CHECK(error_with(good.substr(0, good.size() - 3)).find("truncated") != std::string::npos);
  CHECK(error_with(good.substr(0, 20)).find("no LFMPAK1 header") != std::string::npos);
  // Any payload byte changed: the CRC.
  for (std::size_t at : {static_cast<std::size_t>(lfm::kPackHeaderBytes), good.size() / 2, good.size() - 1}) {
    std::string s = good;
    s[at] = static_cast<char>(s[at] ^ 0x10);
    CHECK(error_with(s).find("CRC-32") != std::string::npos);
  }
  // The manifest's record.
  const std::string manifest = lfm::read_file(d / "manifest.json");
  json m = json::parse(manifest);
  m["compression"]["file_format"] = "PNG";
  lfm::write_file_atomic(d / "manifest.json", m.dump());
  CHECK(lfm::test::bundle_read_error(d).find("file_format") != std::string::npos);
  m = json::parse(manifest);
  m["compression"].erase("quant_steps");
  lfm::write_file_atomic(d / "manifest.json", m.dump());
  CHECK(lfm::test::bundle_read_error(d).find("quant_steps") != std::string::npos);
  lfm::write_file_atomic(d / "manifest.json", manifest);
  CHECK(lfm::test::bundle_read_error(d).empty());
  // Texels that are not quant's multiples, or a layout tiled with aligned blocks, do not
  // follow the coder's rule: the encoder's own checks refuse them.
  lfm::Bundle plain = lfm::test::grid_bundle(2);
  lfm::Atlas odd = plain.terms[1].surface[0];
  CHECK_THROWS_AS(lfm::pack_atlas_bytes(lfm::pack_layout(plain, 1, true), 1, true, odd, 8), std::logic_error);
  const lfm::ResampledLightField lf = lfm::test::grid_field(lfm::Partition::vertex_centred, 1.0, 31, true);
  lfm::TilingOptions to;
  to.align = 4;
  lfm::Bundle aligned = lfm::TileToImage(lf, lfm::GenVerInfo(lf.mesh), lfm::test::factor_field(lf, lfm::factor::Method::svd, 2), to);
  CHECK_THROWS_AS(lfm::compress_bundle(aligned, p, 1), std::logic_error);
}
