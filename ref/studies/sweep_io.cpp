// sweep.csv / sweep.json (ref/studies/SWEEP.md), the Eckart-Young bound from svd factors and the
// Pareto front.
#include "ref/base/files.h"
#include "ref/base/escape.h"
#include "ref/studies/sweep.h"
#include "ref/resampling/view_resampling.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <sstream>
#include <stdexcept>

namespace lfm {

namespace {

// Significant digits of every real column: enough for any figure the sweep reports, and a
// value read back and written again gives the same text (a resumed sweep's file is the same).
constexpr int kCsvDigits = 9;

std::string real(double v) {
  if (!std::isfinite(v)) v = 0;  // never NaN or Inf in a file (no stage produces one)
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", kCsvDigits, v);
  return buf;
}

std::string join_sizes(const std::vector<int>& sizes) {
  std::string s;
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    if (i) s += '-';
    s += std::to_string(sizes[i]);
  }
  return s;
}

// One column: its name, how a row writes it, how a row reads it, and whether it is a number
// in JSON (int, real) or text.
enum class Type { text, integer, real, optional_real, optional_integer };
struct Column {
  const char* name;
  Type type;
  std::function<std::string(const SweepRow&)> get;
  std::function<void(SweepRow&, const std::string&)> set;
  bool time = false;
};

double parse_real(const std::string& s) {
  std::size_t n = 0;
  const double v = std::stod(s, &n);
  if (n != s.size() || !std::isfinite(v)) throw std::invalid_argument("not a finite number");
  return v;
}
long long parse_int(const std::string& s) {
  std::size_t n = 0;
  const long long v = std::stoll(s, &n);
  if (n != s.size()) throw std::invalid_argument("not an integer");
  return v;
}

#define LFM_TEXT(field) \
  [](const SweepRow& r) { return r.field; }, [](SweepRow& r, const std::string& v) { r.field = v; }
#define LFM_INT(field)                                          \
  [](const SweepRow& r) { return std::to_string(r.field); }, \
      [](SweepRow& r, const std::string& v) { r.field = static_cast<decltype(r.field)>(parse_int(v)); }
#define LFM_OPTIONAL_INT(field)                                                          \
  [](const SweepRow& r) { return r.field >= 0 ? std::to_string(r.field) : std::string(); }, \
      [](SweepRow& r, const std::string& v) { r.field = v.empty() ? -1 : parse_int(v); }
#define LFM_REAL(field) \
  [](const SweepRow& r) { return real(r.field); }, [](SweepRow& r, const std::string& v) { r.field = parse_real(v); }

const std::vector<Column>& columns() {
  static const std::vector<Column> cols = {
      {"method", Type::text, LFM_TEXT(setting.method)},
      {"target", Type::text, LFM_TEXT(setting.target)},
      {"target_value", Type::real, LFM_REAL(setting.target_value)},
      {"rank", Type::integer, LFM_INT(setting.rank)},
      {"view_res", Type::integer, LFM_INT(setting.view_resolution)},  // kViewResolutionAuto: -1
      {"view_interp", Type::text,
       [](const SweepRow& r) { return std::string(to_string(r.setting.view_interpolation)); },
       [](SweepRow& r, const std::string& v) { r.setting.view_interpolation = view_interpolation_from_string(v); }},
      {"sizes", Type::text, [](const SweepRow& r) { return join_sizes(r.setting.sizes); },
       [](SweepRow& r, const std::string& v) {
         r.setting.sizes.clear();
         std::stringstream ss(v);
         for (std::string part; std::getline(ss, part, '-');) r.setting.sizes.push_back(static_cast<int>(parse_int(part)));
         if (r.setting.sizes.empty()) throw std::invalid_argument("no size class");
       }},
      {"mean_rank", Type::real, LFM_REAL(mean_rank)},
      {"capture_s", Type::real, LFM_REAL(capture_s), true},
      {"visibility_s", Type::real, LFM_REAL(visibility_s), true},
      {"resample_s", Type::real, LFM_REAL(resample_s), true},
      {"factor_s", Type::real, LFM_REAL(factor_s), true},
      {"tile_s", Type::real, LFM_REAL(tile_s), true},
      {"write_s", Type::real, LFM_REAL(write_s), true},
      {"shared", Type::text, LFM_TEXT(shared)},
      {"factor_source", Type::text, LFM_TEXT(factor_source)},
      {"bundle_bytes", Type::integer, LFM_INT(bundle_bytes)},
      {"surface_bytes", Type::integer, LFM_INT(surface_bytes)},
      {"view_bytes", Type::integer, LFM_INT(view_bytes)},
      {"manifest_bytes", Type::integer, LFM_INT(manifest_bytes)},
      {"term_passes", Type::integer, LFM_INT(term_passes)},
      {"fragments_per_frame", Type::real, LFM_REAL(fragments_per_frame)},
      {"frame_ms", Type::real, LFM_REAL(frame_ms), true},
      {"psnr_all", Type::real, LFM_REAL(psnr_all)},
      {"psnr_interior", Type::real, LFM_REAL(psnr_interior)},
      {"psnr_band", Type::real, LFM_REAL(psnr_band)},
      {"psnr_highlights", Type::real, LFM_REAL(psnr_highlights)},
      {"psnr_captured", Type::real, LFM_REAL(psnr_captured)},
      {"rel_error", Type::real, LFM_REAL(rel_error)},
      {"ey_bound", Type::optional_real,
       [](const SweepRow& r) { return r.ey_bound >= 0 ? real(r.ey_bound) : std::string(); },
       [](SweepRow& r, const std::string& v) { r.ey_bound = v.empty() ? -1 : parse_real(v); }},
      {"bound_source", Type::text, LFM_TEXT(bound_source)},
      {"fallbacks", Type::integer, LFM_INT(fallbacks)},
      {"not_converged", Type::integer, LFM_INT(not_converged)},
      // The compression columns (ref/studies/SWEEP.md "Compression"): last, so that a sweep.csv
      // written before them is read as uncompressed rows (read_sweep_csv).
      {"compression", Type::text, LFM_TEXT(setting.compression)},
      {"gpu_bytes", Type::optional_integer, LFM_OPTIONAL_INT(gpu_bytes)},
      {"light_field_bytes", Type::optional_integer, LFM_OPTIONAL_INT(light_field_bytes)},
      {"photo_bytes", Type::optional_integer, LFM_OPTIONAL_INT(photo_bytes)},
      {"compress_s", Type::real, LFM_REAL(compress_s), true},
      // How manifest_bytes counts the manifest: "full" (manifest.json as JSON text),
      // "compact2" (manifest.json and manifest_arrays.bin, what a compressed bundle is written
      // with) or "compact" (the arrays file's first form); a sweep.csv without the column is
      // read as "full".
      {"manifest", Type::text, LFM_TEXT(manifest_form)},
  };
  return cols;
}

#undef LFM_TEXT
#undef LFM_INT
#undef LFM_REAL
#undef LFM_OPTIONAL_INT

// The first column of the compression columns: a header that ends before it is a sweep.csv
// written without them (its rows uncompressed, their bytes unknown).
constexpr const char* kFirstCompressionColumn = "compression";
// The last column: a header without it is a sweep.csv whose rows count the full manifest.
constexpr const char* kManifestFormColumn = "manifest";

}  // namespace

std::string SweepSetting::key() const {
  return factor_key() + (compression == "none" ? std::string() : "/" + compression);
}

std::string SweepSetting::factor_key() const {
  return method + "/" + target + "/" + real(target_value) + "/" + std::to_string(rank) + "/" +
         std::to_string(view_resolution) + "/" + std::string(to_string(view_interpolation)) + "/" +
         join_sizes(sizes);
}

std::string SweepSetting::label() const {
  // The size classes when they are not the pipeline's (rows of one N told apart).
  const std::string n = " N=" + view_resolution_name(view_resolution) +
                        (view_interpolation == ViewInterpolation::mls ? " mls" : "") +
                        (sizes.empty() || sizes == default_size_classes() ? "" : " S=" + join_sizes(sizes)) +
                        (compression == "none" ? "" : " " + compression);
  if (target == "rel_error") return method + " e<=" + real(target_value) + n;
  if (target == "psnr") return method + " >=" + real(target_value) + "dB" + n;
  return method + " K=" + std::to_string(rank) + n;
}

std::vector<std::string> sweep_columns() {
  std::vector<std::string> out;
  for (const Column& c : columns()) out.push_back(c.name);
  return out;
}

std::vector<std::string> sweep_time_columns() {
  std::vector<std::string> out;
  for (const Column& c : columns())
    if (c.time) out.push_back(c.name);
  return out;
}

std::string sweep_csv(const std::vector<SweepRow>& rows) {
  std::string s;
  const auto& cols = columns();
  for (std::size_t i = 0; i < cols.size(); ++i) {
    if (i) s += ',';
    s += cols[i].name;
  }
  s += "\n";
  for (const SweepRow& r : rows) {
    for (std::size_t i = 0; i < cols.size(); ++i) {
      // Text through the one CSV escaper (ref/base/escape.h); numbers as they are (a -1 stays -1).
      const std::string v = cols[i].get(r);
      if (i) s += ',';
      s += cols[i].type == Type::text ? csv_field(v) : v;
    }
    s += "\n";
  }
  return s;
}

std::vector<SweepRow> read_sweep_csv(const std::filesystem::path& csv) {
  std::istringstream in(read_file(csv));
  std::string line;
  // The header of this version; of the one before the compression columns (its rows are
  // uncompressed, their GPU and raw bytes unknown); or of the one before the view_interp
  // column too (its rows were made with the Delaunay blend, the only interpolation then).
  const auto& all = columns();
  std::vector<const Column*> cols, uncompressed, before, full;
  std::string header, header_uncompressed, header_before, header_full;
  bool compression_columns = false;
  for (const Column& c : all) {
    header += std::string(cols.empty() ? "" : ",") + c.name;
    cols.push_back(&c);
    if (std::string(c.name) != kManifestFormColumn) {
      header_full += std::string(full.empty() ? "" : ",") + c.name;
      full.push_back(&c);
    }
    compression_columns = compression_columns || std::string(c.name) == kFirstCompressionColumn;
    if (compression_columns) continue;
    header_uncompressed += std::string(uncompressed.empty() ? "" : ",") + c.name;
    uncompressed.push_back(&c);
    if (std::string(c.name) == "view_interp") continue;
    header_before += std::string(before.empty() ? "" : ",") + c.name;
    before.push_back(&c);
  }
  if (!std::getline(in, line)) line.clear();
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line == header_before) cols = before;
  else if (line == header_uncompressed) cols = uncompressed;
  else if (line == header_full) cols = full;
  else if (line != header)
    throw std::runtime_error(csv.string() + ": line 1: not a sweep.csv header of this version (expected '" +
                             header + "'); move the file away or choose another --out");
  std::vector<SweepRow> rows;
  for (int lineno = 2; std::getline(in, line); ++lineno) {
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> f = split_csv_fields(line);
    if (f.size() != cols.size())
      throw std::runtime_error(csv.string() + ": line " + std::to_string(lineno) + ": " + std::to_string(f.size()) +
                               " fields, expected " + std::to_string(cols.size()) +
                               " (a line cut short by an interrupt? delete it and rerun)");
    SweepRow r;
    for (std::size_t i = 0; i < cols.size(); ++i) {
      try {
        cols[i]->set(r, f[i]);
      } catch (const std::exception& e) {
        throw std::runtime_error(csv.string() + ": line " + std::to_string(lineno) + ": column " + cols[i]->name +
                                 ": cannot read '" + f[i] + "' (" + e.what() + ")");
      }
    }
    rows.push_back(std::move(r));
  }
  return rows;
}

nlohmann::json sweep_row_json(const SweepRow& row) {
  nlohmann::json j = nlohmann::json::object();
  for (const Column& c : columns()) {
    const std::string v = c.get(row);
    switch (c.type) {
      case Type::text: j[c.name] = v; break;
      case Type::integer: j[c.name] = parse_int(v); break;
      case Type::real: j[c.name] = parse_real(v); break;
      case Type::optional_real: j[c.name] = v.empty() ? nlohmann::json(nullptr) : nlohmann::json(parse_real(v)); break;
      case Type::optional_integer: j[c.name] = v.empty() ? nlohmann::json(nullptr) : nlohmann::json(parse_int(v)); break;
    }
  }
  j["key"] = row.setting.key();
  return j;
}

nlohmann::json sweep_json(const SweepResult& result) {
  nlohmann::json j;
  j["case"] = result.case_name;
  j["cameras"] = result.cameras;
  j["captured_cameras"] = result.captured_cameras;
  j["computed"] = result.computed;
  j["reused"] = result.reused;
  j["seconds"] = std::isfinite(result.seconds) ? result.seconds : 0.0;
  j["columns"] = sweep_columns();
  j["time_columns"] = sweep_time_columns();
  j["rows"] = nlohmann::json::array();
  for (const SweepRow& r : result.rows) j["rows"].push_back(sweep_row_json(r));
  nlohmann::json pareto;
  for (const auto& [name, cost] : {std::pair{"bytes", SweepCost::bytes}, std::pair{"frame_time", SweepCost::frame_time},
                                   std::pair{"gpu_bytes", SweepCost::gpu_bytes}}) {
    const ParetoFront f = pareto_front(result.rows, cost);
    nlohmann::json keys = nlohmann::json::array();
    for (const std::size_t i : f.rows) keys.push_back(result.rows[i].setting.key());
    pareto[name] = {{"front", keys},
                    {"knee", f.knee >= 0 ? nlohmann::json(result.rows[f.rows[f.knee]].setting.key())
                                         : nlohmann::json(nullptr)}};
  }
  j["pareto"] = pareto;
  j["knee_slope_fraction"] = kKneeSlopeFraction;
  return j;
}

double sweep_bound_from_svd(const LightFieldFactors& factors) {
  double tail = 0, energy = 0;
  for (const OwnerFactors& o : factors.owners)
    for (int c = 0; c < kLightFieldChannels; ++c) {
      const double norm2 = o.norm[c] * o.norm[c];
      double captured = 0;
      for (Eigen::Index k = 0; k < o.view[c].cols(); ++k) captured += o.view[c].col(k).cast<double>().squaredNorm();
      tail += std::max(0.0, norm2 - captured);
      energy += norm2;
    }
  return energy > 0 ? std::sqrt(tail / energy) : 0;
}

double sweep_cost(const SweepRow& row, SweepCost cost) {
  switch (cost) {
    case SweepCost::bytes: return static_cast<double>(row.bundle_bytes);
    case SweepCost::gpu_bytes: return static_cast<double>(row.gpu_bytes);
    case SweepCost::frame_time: break;
  }
  return row.frame_ms;
}

ParetoFront pareto_front(const std::vector<SweepRow>& rows, SweepCost cost) {
  std::vector<std::size_t> order(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) order[i] = i;
  // Cost ascending, then PSNR descending, then row order: a sweep keeps the first of the best.
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const double ca = sweep_cost(rows[a], cost), cb = sweep_cost(rows[b], cost);
    if (ca != cb) return ca < cb;
    return rows[a].psnr_interior > rows[b].psnr_interior;
  });
  ParetoFront f;
  double best = -1e300;
  for (const std::size_t i : order)
    if (rows[i].psnr_interior > best && (cost != SweepCost::gpu_bytes || rows[i].gpu_bytes >= 0)) {
      f.rows.push_back(i);
      best = rows[i].psnr_interior;
    }
  if (f.rows.empty()) return f;
  const auto& first = rows[f.rows.front()];
  const auto& last = rows[f.rows.back()];
  const double span = sweep_cost(last, cost) - sweep_cost(first, cost);
  const double mean_slope = span > 0 ? (last.psnr_interior - first.psnr_interior) / span : 0;
  f.knee = static_cast<long>(f.rows.size()) - 1;
  for (std::size_t k = 0; k + 1 < f.rows.size(); ++k) {
    const SweepRow& a = rows[f.rows[k]];
    const SweepRow& b = rows[f.rows[k + 1]];
    const double dc = sweep_cost(b, cost) - sweep_cost(a, cost);
    const double slope = dc > 0 ? (b.psnr_interior - a.psnr_interior) / dc : 0;
    if (slope < kKneeSlopeFraction * mean_slope) {
      f.knee = static_cast<long>(k);
      break;
    }
  }
  return f;
}

std::string pareto_text(const std::vector<SweepRow>& rows, SweepCost cost) {
  const ParetoFront f = pareto_front(rows, cost);
  const bool bytes = cost != SweepCost::frame_time;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "Pareto front, %s against interior PSNR (knee: the last point before a step that gains "
                "less than %.2f x the front's mean dB per %s):\n",
                cost == SweepCost::bytes ? "bundle bytes" : bytes ? "GPU texture bytes" : "frame time",
                kKneeSlopeFraction, bytes ? "byte" : "ms");
  std::string s = buf;
  for (std::size_t k = 0; k < f.rows.size(); ++k) {
    const SweepRow& r = rows[f.rows[k]];
    // Bytes as whole numbers (a %g of 1,292,553 would print 1.29255e+06).
    std::snprintf(buf, sizeof buf, bytes ? "  %-36s %12.0f %s %7.2f dB%s\n" : "  %-36s %12.6g %s %7.2f dB%s\n",
                  r.setting.label().c_str(), sweep_cost(r, cost), bytes ? "bytes" : "ms   ", r.psnr_interior,
                  static_cast<long>(k) == f.knee ? "  <- knee" : "");
    s += buf;
  }
  return s;
}

}  // namespace lfm
