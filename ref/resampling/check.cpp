#include "ref/resampling/check.h"

#include "raster/parallel.h"
#include "ref/base/files.h"
#include "ref/resampling/decomposition.h"
#include "ref/resampling/resample_io.h"
#include "ref/resampling/unseen_surface.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <map>
#include <mutex>
#include <sstream>

namespace lfm {

namespace fs = std::filesystem;

namespace {

// Failures of one unit of work (a triangle, an owner), merged in index order afterwards so the
// report does not depend on the thread count.
struct Findings {
  std::vector<std::string> failures;
  std::size_t count = 0;
  double max_part = 0, max_matrix = 0;
  std::size_t samples = 0, entries = 0, files = 0;
  void fail(std::string s) {
    ++count;
    if (failures.size() < kMaxReportedFailures) failures.push_back(std::move(s));
  }
};

void merge(CheckReport& r, const Findings& f) {
  r.failure_count += f.count;
  for (const auto& s : f.failures)
    if (r.failures.size() < kMaxReportedFailures) r.failures.push_back(s);
  r.max_part_sum_error = std::max(r.max_part_sum_error, f.max_part);
  r.max_matrix_error = std::max(r.max_matrix_error, f.max_matrix);
  r.samples_checked += f.samples;
  r.matrix_entries_checked += f.entries;
}

std::vector<int> expected_map_views(const ResampledLightField& lf, int owner) {
  if (lf.partition == Partition::triangle_centred) return lf.textures[owner].views;
  // The views common to the ring's seen triangles (an unseen one is left out), stated again
  // here: the check re-derives each rule rather than calling the code it checks
  // (resampling.h vertex_map_views).
  std::vector<int> views;
  bool first = true;
  for (int t : lf.rings[owner]) {
    const auto& other = lf.textures[t].views;
    if (other.empty()) continue;
    std::vector<int> both;
    if (first) both = other;
    else std::set_intersection(views.begin(), views.end(), other.begin(), other.end(),
                               std::back_inserter(both));
    first = false;
    views.swap(both);
  }
  return views;
}

void check_texture(const ResampledLightField& lf, int t, Findings& f) {
  const TriangleTexture& tex = lf.textures[t];
  const std::string name = "triangle " + std::to_string(t);
  if (!std::binary_search(lf.sizes.begin(), lf.sizes.end(), tex.size)) {
    f.fail(name + ": size " + std::to_string(tex.size) + " is not a size class");
    return;
  }
  const int expected = tex.views.empty() ? lf.sizes.front() : size_class_for(tex.longest_edge_px, lf.sizes);
  if (tex.size != expected)
    f.fail(name + ": size " + std::to_string(tex.size) + " but the size class rule gives " +
           std::to_string(expected) + " for a " + std::to_string(tex.longest_edge_px) + " px edge");
  const std::size_t n = tex.views.size() * static_cast<std::size_t>(tex.texels()) * kLightFieldChannels;
  if (tex.samples.size() != n) {
    f.fail(name + ": " + std::to_string(tex.samples.size()) + " samples, expected " + std::to_string(n));
    return;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const float x = tex.samples[i];
    if (!std::isfinite(x) || x < lf.value_min || x > lf.value_max) {
      f.fail(name + ": sample " + std::to_string(i) + " = " + std::to_string(x) +
             " is not finite or outside the value range");
      break;
    }
  }
  f.samples += n;
  // Check 3: the three weighted parts sum back to the texture.
  const int nk = tex.texels();
  for (std::size_t s = 0; s < tex.views.size(); ++s) {
    const std::vector<float> p0 = weighted_texture(tex, static_cast<int>(s), 0);
    const std::vector<float> p1 = weighted_texture(tex, static_cast<int>(s), 1);
    const std::vector<float> p2 = weighted_texture(tex, static_cast<int>(s), 2);
    const float* src = tex.texture(static_cast<int>(s));
    for (int i = 0; i < nk * kLightFieldChannels; ++i) {
      const double sum = static_cast<double>(p0[i]) + p1[i] + p2[i];
      const double err = std::abs(sum - src[i]) / std::max<double>(std::abs(src[i]), FLT_MIN);
      f.max_part = std::max(f.max_part, err);
      if (err > kPartSumTolerance) {
        f.fail(name + ", view " + std::to_string(tex.views[s]) + ", texel " +
               std::to_string(i / kLightFieldChannels) + ": weighted parts sum to " +
               std::to_string(sum) + ", texture holds " + std::to_string(src[i]));
        return;
      }
    }
  }
}

void check_view_map(const ResampledLightField& lf, int o, Findings& f) {
  const ViewMap& m = lf.view_maps[o];
  const std::string name = (lf.partition == Partition::vertex_centred ? "vertex " : "triangle ") +
                           std::to_string(o) + " view map";
  if (m.views != expected_map_views(lf, o))
    f.fail(name + ": its views are not the views that see all of its triangles");
  if (m.points.size() != m.views.size()) {
    f.fail(name + ": point count differs from view count");
    return;
  }
  for (const auto& p : m.points)
    if (!p.allFinite() || p.norm() > 1 + kDiskTolerance) {
      f.fail(name + ": a view point lies outside the unit disk");
      break;
    }
  std::vector<std::pair<double, double>> pts;
  for (const auto& p : m.points) pts.push_back({p.x(), p.y()});
  std::sort(pts.begin(), pts.end());
  const int distinct = static_cast<int>(std::unique(pts.begin(), pts.end()) - pts.begin());
  if (static_cast<int>(m.views.size()) - distinct != m.duplicate_views)
    f.fail(name + ": duplicate_views is " + std::to_string(m.duplicate_views) + ", points say " +
           std::to_string(m.views.size() - distinct));
  const ViewMapFallback want = distinct == 0   ? ViewMapFallback::no_views
                               : distinct == 1 ? ViewMapFallback::single_view
                               : distinct == 2 ? ViewMapFallback::two_views
                                               : m.fallback;
  if (m.fallback != want ||
      (distinct >= 3 && m.fallback != ViewMapFallback::delaunay &&
       m.fallback != ViewMapFallback::collinear))
    f.fail(name + ": fallback " + std::string(to_string(m.fallback)) + " does not fit " +
           std::to_string(distinct) + " distinct view points");
  const int want_n = lf.view_resolution == kViewResolutionAuto ? choose_view_resolution(m.points)
                                                                : lf.view_resolution;
  if (m.resolution != want_n)
    f.fail(name + ": resolution " + std::to_string(m.resolution) + ", the rule gives " +
           std::to_string(want_n) + " (view_resampling.h)");
  const std::vector<int> cells = m.views.empty() ? std::vector<int>{} : used_view_cells(m.resolution);
  if (m.cells != cells) f.fail(name + ": used cells are not the disk cells of the grid");
  if (m.blends.size() != m.cells.size()) {
    f.fail(name + ": blend count differs from cell count");
    return;
  }
  if (m.cells_inside_hull + m.cells_outside_hull != static_cast<int>(m.cells.size()))
    f.fail(name + ": inside + outside hull cells differ from the used cells");
  if (m.cells_mls > m.cells_inside_hull ||
      (m.cells_mls > 0 && lf.view_interpolation != ViewInterpolation::mls))
    f.fail(name + ": " + std::to_string(m.cells_mls) + " MLS cells, but the interpolation is " +
           std::string(to_string(lf.view_interpolation)) + " and " +
           std::to_string(m.cells_inside_hull) + " cells are inside the hull");
  int mls_cells = 0;
  for (std::size_t c = 0; c < m.blends.size(); ++c) {
    const CellBlend& b = m.blends[c];
    // Three slots with weights >= 0 (the Delaunay, outside-hull and segment rules), or an MLS
    // fit: kMlsNeighbours distinct slots (all inside the support), weights of either sign.
    const bool mls = b.size() == kMlsNeighbours;
    mls_cells += mls;
    double sum = 0;
    bool bad = b.slot.size() != b.weight.size() || (b.size() != 3 && !mls);
    for (int k = 0; !bad && k < b.size(); ++k) {
      bad |= b.slot[k] < 0 || b.slot[k] >= static_cast<int>(m.views.size()) ||
             !std::isfinite(b.weight[k]) || (!mls && !(b.weight[k] >= 0));
      for (int q = 0; mls && q < k; ++q) bad |= b.slot[q] == b.slot[k];
      sum += b.weight[k];
    }
    if (bad || std::abs(sum - 1) > kBlendSumTolerance) {
      f.fail(name + ": cell " + std::to_string(m.cells[c]) + " has a bad blend");
      return;
    }
  }
  if (mls_cells != m.cells_mls)
    f.fail(name + ": " + std::to_string(mls_cells) + " cells have MLS blends, the map records " +
           std::to_string(m.cells_mls));
}

// Check 5 on one matrix (`m` assembled or read from a file).
void check_matrix(const ResampledLightField& lf, const LightFieldMatrix& m, Findings& f) {
  const int o = m.owner;
  const std::string name = (lf.partition == Partition::vertex_centred ? "F_v of vertex " : "matrix of triangle ") +
                           std::to_string(o);
  const ViewMap& map = lf.view_maps[o];
  const std::vector<MatrixRow> rows = matrix_rows(lf, o);
  bool rows_ok = m.rows.size() == rows.size();
  for (std::size_t r = 0; rows_ok && r < rows.size(); ++r)
    rows_ok = rows[r].triangle == m.rows[r].triangle && rows[r].texel == m.rows[r].texel &&
              rows[r].hat == m.rows[r].hat;
  if (!rows_ok) {
    f.fail(name + ": the row map is not the ring's texels in order");
    return;
  }
  if (m.columns != map.cells) {
    f.fail(name + ": the column map is not the used view-map cells");
    return;
  }
  for (const auto& ch : m.channel)
    if (ch.rows() != m.row_count() || ch.cols() != m.column_count()) {
      f.fail(name + ": a channel is " + std::to_string(ch.rows()) + " x " + std::to_string(ch.cols()) +
             ", expected " + std::to_string(m.row_count()) + " x " + std::to_string(m.column_count()));
      return;
    }
  const double lo = std::min(0.0, static_cast<double>(lf.value_min));
  const double hi = std::max(0.0, static_cast<double>(lf.value_max));
  // Row blocks of one triangle each (the row map was just verified to be ring order).
  for (Eigen::Index r0 = 0; r0 < m.row_count();) {
    const int t = rows[r0].triangle;
    Eigen::Index r1 = r0;
    while (r1 < m.row_count() && rows[r1].triangle == t) ++r1;
    const TriangleTexture& tex = lf.textures[t];
    const auto& tri = lf.mesh.triangles[t];
    const int corner = lf.partition == Partition::triangle_centred ? -1
                       : tri[0] == o ? 0 : tri[1] == o ? 1 : 2;
    // An unseen triangle's rows read unseen_texture's fill, in the map's slot order.
    const std::vector<float> fill = tex.views.empty() && !map.views.empty() ? unseen_texture(lf, o, t) : std::vector<float>{};
    auto texture = [&](int s) { return fill.empty() ? tex.texture(s) : fill.data() + s * kLightFieldChannels * tex.texels(); };
    std::vector<int> slot(map.views.size());
    for (std::size_t s = 0; s < map.views.size(); ++s) {
      slot[s] = tex.views.empty() ? static_cast<int>(s) : tex.slot_of(map.views[s]);
      if (slot[s] < 0) {
        f.fail(name + ": view " + std::to_string(map.views[s]) + " of its map does not see triangle " +
               std::to_string(t));
        return;
      }
    }
    for (Eigen::Index c = 0; c < m.column_count(); ++c) {
      const CellBlend& b = map.blends[c];
      // A blend with negative weights (an MLS cell) reaches past the samples' range: weights
      // summing to 1 with negative part n give values within n (hi - lo) of [lo, hi].
      double neg = 0;
      for (double w : b.weight) neg += std::max(0.0, -w);
      const double lo_c = lo - neg * (hi - lo), hi_c = hi + neg * (hi - lo);
      for (Eigen::Index r = r0; r < r1; ++r) {
        const int k = rows[r].texel;
        const auto ij = texel_coords(k, tex.size);
        const double hat = corner < 0 ? 1.0 : texel_hat_weights(ij[0], ij[1], tex.size)[corner];
        for (int ch = 0; ch < kLightFieldChannels; ++ch) {
          double blend = 0;
          for (int q = 0; q < b.size(); ++q)
            blend += b.weight[q] * texture(slot[b.slot[q]])[k * kLightFieldChannels + ch];
          const double want = hat * blend;
          const double got = m.channel[ch](r, c);
          const double err = std::abs(got - want) / std::max(std::abs(want), static_cast<double>(FLT_MIN));
          f.max_matrix = std::max(f.max_matrix, err);
          if (!std::isfinite(got) || got < lo_c - kMatrixTolerance * std::abs(lo_c) ||
              got > hi_c + kMatrixTolerance * std::abs(hi_c) || err > kMatrixTolerance) {
            f.fail(name + ": entry (" + std::to_string(r) + ", " + std::to_string(c) + ") channel " +
                   std::to_string(ch) + " is " + std::to_string(got) + ", expected " + std::to_string(want));
            return;
          }
        }
      }
    }
    r0 = r1;
  }
  f.entries += static_cast<std::size_t>(m.row_count()) * m.column_count() * kLightFieldChannels;
}

bool same_matrix(const LightFieldMatrix& a, const LightFieldMatrix& b) {
  if (a.owner != b.owner || a.columns != b.columns || a.rows.size() != b.rows.size()) return false;
  for (std::size_t r = 0; r < a.rows.size(); ++r)
    if (a.rows[r].triangle != b.rows[r].triangle || a.rows[r].texel != b.rows[r].texel ||
        std::memcmp(&a.rows[r].hat, &b.rows[r].hat, sizeof(float)) != 0)
      return false;
  for (int ch = 0; ch < kLightFieldChannels; ++ch) {
    if (a.channel[ch].rows() != b.channel[ch].rows() || a.channel[ch].cols() != b.channel[ch].cols())
      return false;
    if (std::memcmp(a.channel[ch].data(), b.channel[ch].data(), sizeof(float) * a.channel[ch].size()) != 0)
      return false;
  }
  return true;
}

CheckReport run_checks(const ResampledLightField& lf, const CheckOptions& options,
                       const fs::path* files_dir) {
  CheckReport r;
  r.owners = matrix_count(lf);
  // Check 2.
  {
    Findings f;
    for (int s : lf.sizes)
      for (int j = 0; j < s; ++j)
        for (int i = 0; i + j <= s - 1; ++i) {
          const auto w = texel_hat_weights(i, j, s);
          if (std::abs(w[0] + w[1] + w[2] - 1) > kHatSumTolerance || *std::min_element(w.begin(), w.end()) < 0 ||
              *std::max_element(w.begin(), w.end()) > 1)
            f.fail("size " + std::to_string(s) + " texel (" + std::to_string(i) + ", " +
                   std::to_string(j) + "): hat weights do not form a partition of unity");
        }
    merge(r, f);
  }
  const int nt = static_cast<int>(lf.textures.size());
  std::vector<Findings> tf(nt);
  parallel_for(nt, options.threads, [&](int t) {
    check_texture(lf, t, tf[t]);
    if (files_dir) {
      const fs::path p = *files_dir / texture_file_name(t);
      try {
        if (!same_matrix(read_light_field_matrix(p), texture_matrix(lf, t)))
          tf[t].fail(p.string() + ": differs from the textures in " + kResampledFile);
        ++tf[t].files;
      } catch (const std::exception& e) {
        tf[t].fail(e.what());
      }
    }
  });
  for (const Findings& f : tf) {
    merge(r, f);
    r.texture_files_checked += f.files;
  }
  r.textures_checked = nt;
  std::vector<Findings> of(r.owners);
  parallel_for(r.owners, options.threads, [&](int o) {
    check_view_map(lf, o, of[o]);
    if (of[o].count) return;
    try {
      LightFieldMatrix m = light_field_matrix(lf, o);
      if (files_dir) {
        const fs::path p = *files_dir / matrix_file_name(lf.partition, o);
        LightFieldMatrix onfile = read_light_field_matrix(p);
        ++of[o].files;
        if (!same_matrix(onfile, m)) of[o].fail(p.string() + ": differs from the matrix assembled from " + kResampledFile);
        m = std::move(onfile);
      }
      check_matrix(lf, m, of[o]);
    } catch (const std::exception& e) {
      of[o].fail("owner " + std::to_string(o) + ": " + e.what());
    }
  });
  for (int o = 0; o < r.owners; ++o) {
    merge(r, of[o]);
    r.matrix_files_checked += of[o].files;
    const ViewMap& m = lf.view_maps[o];
    ++r.fallback_counts[static_cast<int>(m.fallback)];
    if (m.fallback == ViewMapFallback::delaunay) ++r.owners_delaunay;
    else if (m.fallback == ViewMapFallback::no_views) ++r.owners_without_views;
    else ++r.owners_fallback;
  }
  r.matrices_checked = r.owners;
  r.ok = r.failure_count == 0;
  return r;
}

}  // namespace

std::string CheckReport::summary() const {
  std::ostringstream s;
  s << (ok ? "ok" : "FAILED") << ": " << owners << " owners (" << owners_delaunay << " delaunay, "
    << owners_fallback << " fallback [" << fallbacks(ViewMapFallback::single_view) << " single_view, "
    << fallbacks(ViewMapFallback::two_views) << " two_views, " << fallbacks(ViewMapFallback::collinear)
    << " collinear], " << owners_without_views
    << " without views), " << matrices_checked << " matrices / " << matrix_entries_checked
    << " entries, " << textures_checked << " textures / " << samples_checked << " samples";
  if (matrix_files_checked + texture_files_checked)
    s << ", " << matrix_files_checked << " matrix files, " << texture_files_checked << " texture files";
  s << "; max part-sum error " << max_part_sum_error << ", max matrix error " << max_matrix_error;
  if (!ok) s << "; " << failure_count << " failure(s), first: " << (failures.empty() ? "?" : failures.front());
  return s.str();
}

CheckReport check_light_field(const ResampledLightField& lf, const CheckOptions& options) {
  return run_checks(lf, options, nullptr);
}

CheckReport CheckResampling(const fs::path& dir, const CheckOptions& options) {
  CheckReport fail_report;
  fail_report.dir = dir.string();
  auto failed = [&](const std::string& what) {
    fail_report.failure_count = 1;
    fail_report.failures = {what};
    return fail_report;
  };
  nlohmann::json diag;
  try {
    diag = nlohmann::json::parse(read_file(dir / kDiagnosticsFile));
  } catch (const std::exception& e) {
    return failed((dir / kDiagnosticsFile).string() + ": " + e.what() +
                  " (a folder without diagnostics.json is incomplete: rerun lfm resample)");
  }
  ResampledLightField lf;
  try {
    lf = read_resampled(dir / kResampledFile);
  } catch (const std::exception& e) {
    return failed(e.what());
  }
  bool intermediate = false;
  try {
    intermediate = diag.at("intermediate").get<bool>();
  } catch (const std::exception& e) {
    return failed((dir / kDiagnosticsFile).string() + ": 'intermediate' missing or not a boolean");
  }
  CheckReport r = run_checks(lf, options, intermediate ? &dir : nullptr);
  r.dir = dir.string();
  // Check 6: the fallback list.
  Findings f;
  std::map<int, std::pair<std::string, std::size_t>> listed;
  try {
    for (const auto& e : diag.at("fallback_owners"))
      listed[e.at("owner").get<int>()] = {e.at("fallback").get<std::string>(), e.at("views").get<std::size_t>()};
  } catch (const std::exception& e) {
    f.fail((dir / kDiagnosticsFile).string() + ": fallback_owners is malformed (" + e.what() + ")");
  }
  for (int o = 0; o < r.owners; ++o) {
    const ViewMap& m = lf.view_maps[o];
    const auto it = listed.find(o);
    if (m.fallback == ViewMapFallback::delaunay) {
      if (it != listed.end()) f.fail("owner " + std::to_string(o) + " is listed as a fallback but has a Delaunay view map");
    } else if (it == listed.end() || it->second.first != to_string(m.fallback) ||
               it->second.second != m.views.size()) {
      f.fail("owner " + std::to_string(o) + " (" + std::string(to_string(m.fallback)) + ", " +
             std::to_string(m.views.size()) + " views) is not listed with its fallback in diagnostics.json");
    }
  }
  for (const auto& [o, v] : listed)
    if (o < 0 || o >= r.owners) f.fail("diagnostics.json lists owner " + std::to_string(o) + ", which does not exist");
  merge(r, f);
  r.ok = r.failure_count == 0;
  return r;
}

nlohmann::json check_report_json(const std::string& dir, const CheckReport& r) {
  return {{"dir", dir},
          {"ok", r.ok},
          {"owners", r.owners},
          {"owners_delaunay", r.owners_delaunay},
          {"owners_fallback", r.owners_fallback},
          {"owners_without_views", r.owners_without_views},
          {"fallbacks",
           {{"single_view", r.fallbacks(ViewMapFallback::single_view)},
            {"two_views", r.fallbacks(ViewMapFallback::two_views)},
            {"collinear", r.fallbacks(ViewMapFallback::collinear)},
            {"no_views", r.fallbacks(ViewMapFallback::no_views)}}},
          {"textures_checked", r.textures_checked},
          {"samples_checked", r.samples_checked},
          {"matrices_checked", r.matrices_checked},
          {"matrix_entries_checked", r.matrix_entries_checked},
          {"matrix_files_checked", r.matrix_files_checked},
          {"texture_files_checked", r.texture_files_checked},
          {"max_part_sum_error", r.max_part_sum_error},
          {"max_matrix_error", r.max_matrix_error},
          {"failure_count", r.failure_count},
          {"failures", r.failures},
          {"summary", r.summary()}};
}

}  // namespace lfm
