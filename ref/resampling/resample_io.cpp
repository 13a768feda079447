#include "ref/resampling/resample_io.h"

#include "raster/parallel.h"
#include "ref/base/files.h"
#include "ref/base/image_io.h"
#include "ref/base/json_text.h"
#include "ref/base/matrix_io.h"
#include "ref/resampling/visibility.h"
#include "ref/scene/calibration.h"
#include "ref/scene/frames.h"
#include "ref/scene/mesh.h"

#include <nlohmann/json.hpp>

#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace lfm {

namespace fs = std::filesystem;

static_assert(std::endian::native == std::endian::little,
              "the .lfr/.lfmat payloads are little-endian; add byte swapping for this host");

namespace {

const char* partition_name(Partition p) {
  return p == Partition::vertex_centred ? "vertex-centred" : "triangle-centred";
}

const char* kind_name(MatrixFileKind k) {
  switch (k) {
    case MatrixFileKind::vertex_centred: return "vertex-centred";
    case MatrixFileKind::triangle_centred: return "triangle-centred";
    case MatrixFileKind::texture: return "texture";
  }
  return "?";
}

// Binary output to a temporary file (files.h Temporary), renamed over the target by commit().
class BinaryWriter {
 public:
  explicit BinaryWriter(fs::path target) : tmp_(std::move(target)) {
    out_.open(tmp_.path(), std::ios::binary | std::ios::trunc);
    if (!out_)
      throw std::runtime_error("cannot write " + tmp_.target().string() + ": " + std::strerror(errno) +
                               " (does the directory exist and is it writable?)");
  }
  void text(const std::string& s) { out_.write(s.data(), static_cast<std::streamsize>(s.size())); }
  template <class T>
  void raw(const T* p, std::size_t n) {
    out_.write(reinterpret_cast<const char*>(p), static_cast<std::streamsize>(n * sizeof(T)));
  }
  void i32(std::int32_t v) { raw(&v, 1); }
  void f64(double v) { raw(&v, 1); }
  void commit() {
    out_.flush();
    if (!out_) throw std::runtime_error("cannot write " + tmp_.target().string() + ": write failed (disk full?)");
    out_.close();
    tmp_.commit();
  }

 private:
  Temporary tmp_;  // declared first: the stream closes before the temporary is removed
  std::ofstream out_;
};

// Binary input with bounds checks; errors name the file and what was being read.
class BinaryReader {
 public:
  explicit BinaryReader(const fs::path& path) : path_(path.string()) {
    in_.open(path, std::ios::binary);
    if (!in_) throw std::runtime_error("cannot read " + path_ + ": " + std::strerror(errno));
    in_.seekg(0, std::ios::end);
    size_ = static_cast<std::uint64_t>(in_.tellg());
    in_.seekg(0);
  }
  const std::string& path() const { return path_; }
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error(path_ + ": " + what +
                             " (the file is damaged or not written by this lfm; rerun lfm resample)");
  }
  std::string line(const std::string& what) {
    std::string s;
    if (!std::getline(in_, s)) fail("missing header line '" + what + "'");
    ++line_no_;
    return s;
  }
  // Reads header line "key values..." and returns the values.
  std::vector<std::string> header(const std::string& key) {
    std::istringstream ss(line(key));
    std::string k;
    ss >> k;
    if (k != key) fail("header line " + std::to_string(line_no_) + ": expected '" + key + "', found '" + k + "'");
    std::vector<std::string> v;
    for (std::string w; ss >> w;) v.push_back(w);
    return v;
  }
  long long header_int(const std::string& key, long long lo, long long hi) {
    const auto v = header(key);
    long long x = 0;
    if (v.size() != 1 || std::sscanf(v[0].c_str(), "%lld", &x) != 1 || x < lo || x > hi)
      fail("header line " + std::to_string(line_no_) + ": '" + key + "' needs one integer in [" +
           std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return x;
  }
  template <class T>
  void raw(T* p, std::size_t n, const std::string& what) {
    const std::uint64_t bytes = static_cast<std::uint64_t>(n) * sizeof(T);
    const std::uint64_t pos = static_cast<std::uint64_t>(in_.tellg());
    if (pos > size_ || bytes > size_ - pos) fail("truncated while reading " + what);
    in_.read(reinterpret_cast<char*>(p), static_cast<std::streamsize>(bytes));
    if (!in_) fail("read error in " + what);
  }
  std::int32_t i32(const std::string& what) {
    std::int32_t v;
    raw(&v, 1, what);
    return v;
  }
  std::int32_t count(const std::string& what, std::int64_t max) {
    const std::int32_t v = i32(what);
    if (v < 0 || v > max) fail(what + " = " + std::to_string(v) + " out of range [0, " + std::to_string(max) + "]");
    return v;
  }
  double f64(const std::string& what) {
    double v;
    raw(&v, 1, what);
    if (!std::isfinite(v)) fail(what + " is not finite");
    return v;
  }
  bool at_end() {
    return static_cast<std::uint64_t>(in_.tellg()) == size_;
  }
  std::uint64_t remaining() {
    const std::uint64_t pos = static_cast<std::uint64_t>(in_.tellg());
    return pos > size_ ? 0 : size_ - pos;
  }
  // Refuses `count` records of at least `bytes_each` bytes when the rest of the file cannot
  // hold them, so that no count read from the file sizes a buffer the file does not back.
  void need(std::uint64_t count, std::uint64_t bytes_each, const std::string& what) {
    const std::uint64_t left = remaining();
    if (bytes_each != 0 && count > left / bytes_each)
      fail(what + ": " + std::to_string(count) + " of " + std::to_string(bytes_each) +
           " bytes each do not fit in the " + std::to_string(left) + " bytes left in the file");
  }
  void need_bytes(std::uint64_t bytes, const std::string& what) {
    if (bytes > remaining())
      fail(what + " need at least " + std::to_string(bytes) + " bytes after the header, the file has " +
           std::to_string(remaining()));
  }
  // `v` resized to `n` elements read from the file, after need() vouched for them.
  template <class T>
  void array(std::vector<T>& v, std::uint64_t n, const std::string& what) {
    need(n, sizeof(T), what);
    v.resize(n);
    raw(v.data(), v.size(), what);
  }

 private:
  std::string path_;
  std::ifstream in_;
  std::uint64_t size_ = 0;
  int line_no_ = 0;
};

std::string padded(int n) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%05d", n);
  return buf;
}

std::string float_text(float x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(x));
  return buf;
}

}  // namespace

std::string matrix_file_name(Partition p, int owner) {
  return std::string("matrices/") + (p == Partition::vertex_centred ? "vertex_" : "triangle_") +
         padded(owner) + ".lfmat";
}
std::string texture_file_name(int triangle) { return "textures/tri_" + padded(triangle) + ".lfmat"; }

void write_resampled(const ResampledLightField& lf, const fs::path& path) {
  BinaryWriter w(path);
  std::ostringstream h;
  // Version 1 unless a map has MLS blends (then version 2: the interpolation's header line,
  // cells_mls, and a count per blend), so Delaunay files stay byte-identical to earlier ones.
  const bool v2 = lf.view_interpolation != ViewInterpolation::delaunay;
  h << "lfm-resampled " << (v2 ? 2 : 1) << "\npartition " << partition_name(lf.partition) << "\nviews " << lf.views
    << "\nview_resolution " << view_resolution_name(lf.view_resolution);
  if (v2) h << "\nview_interpolation " << to_string(lf.view_interpolation);
  h << "\nvertices " << lf.mesh.vertices.size()
    << "\ntriangles " << lf.mesh.triangles.size() << "\nsizes";
  for (int s : lf.sizes) h << " " << s;
  h << "\nchannels " << kLightFieldChannels << "\nvalue_range " << float_text(lf.value_min) << " "
    << float_text(lf.value_max) << "\nend\n";
  w.text(h.str());
  for (const auto& p : lf.mesh.vertices) w.raw(p.data(), 3);
  for (const auto& t : lf.mesh.triangles) w.raw(t.data(), 3);
  for (const TriangleTexture& tex : lf.textures) {
    w.i32(tex.size);
    w.i32(tex.largest_view);
    w.f64(tex.longest_edge_px);
    w.i32(static_cast<std::int32_t>(tex.views.size()));
    w.raw(tex.views.data(), tex.views.size());
    w.raw(tex.samples.data(), tex.samples.size());
  }
  for (const ViewMap& m : lf.view_maps) {
    w.i32(static_cast<int>(m.fallback));
    w.i32(m.resolution);
    w.i32(m.duplicate_views);
    w.i32(m.cells_inside_hull);
    w.i32(m.cells_outside_hull);
    if (v2) w.i32(m.cells_mls);
    w.i32(static_cast<std::int32_t>(m.views.size()));
    w.raw(m.views.data(), m.views.size());
    for (const auto& p : m.points) w.raw(p.data(), 2);
    w.i32(static_cast<std::int32_t>(m.cells.size()));
    w.raw(m.cells.data(), m.cells.size());
    for (const CellBlend& b : m.blends) {
      if (v2) w.i32(b.size());
      w.raw(b.slot.data(), b.slot.size());
      w.raw(b.weight.data(), b.weight.size());
    }
  }
  w.commit();
}

ResampledLightField read_resampled(const fs::path& path) {
  BinaryReader r(path);
  const std::string first = r.line("lfm-resampled 1");
  if (first != "lfm-resampled 1" && first != "lfm-resampled 2")
    r.fail("not a resampled light field (first line must be 'lfm-resampled 1' or 'lfm-resampled 2')");
  const bool v2 = first == "lfm-resampled 2";
  ResampledLightField lf;
  const auto part = r.header("partition");
  if (part.size() != 1 || (part[0] != "vertex-centred" && part[0] != "triangle-centred"))
    r.fail("partition must be vertex-centred or triangle-centred");
  lf.partition = part[0] == "vertex-centred" ? Partition::vertex_centred : Partition::triangle_centred;
  lf.views = static_cast<int>(r.header_int("views", 0, kMaxCameras));
  // A one-value header line parsed by `parse`, whose error names the value.
  auto one_value = [&](const std::string& key, const std::string& choices, auto parse) {
    const auto v = r.header(key);
    if (v.size() != 1) r.fail(key + " must be one value (" + choices + ")");
    try {
      return parse(v[0]);
    } catch (const std::exception& e) {
      r.fail(e.what());
    }
    return decltype(parse(v[0])){};
  };
  lf.view_resolution = one_value("view_resolution", "8, 16, 32 or auto",
                                 [](const std::string& v) { return view_resolution_from_string(v); });
  if (v2)
    lf.view_interpolation = one_value("view_interpolation", "delaunay or mls", [](const std::string& v) {
      return view_interpolation_from_string(v);
    });
  const int nv = static_cast<int>(r.header_int("vertices", 0, kMaxResampledElements));
  const int nt = static_cast<int>(r.header_int("triangles", 0, kMaxResampledElements));
  for (const auto& s : r.header("sizes")) {
    int x = 0;
    if (std::sscanf(s.c_str(), "%d", &x) != 1) r.fail("sizes: '" + s + "' is not an integer");
    lf.sizes.push_back(x);
  }
  try {
    check_size_classes(lf.sizes);
  } catch (const std::exception& e) {
    r.fail(std::string("sizes: ") + e.what());
  }
  if (r.header_int("channels", 1, 16) != kLightFieldChannels) r.fail("channels must be 3");
  const auto range = r.header("value_range");
  if (range.size() != 2 || std::sscanf(range[0].c_str(), "%f", &lf.value_min) != 1 ||
      std::sscanf(range[1].c_str(), "%f", &lf.value_max) != 1 || !std::isfinite(lf.value_min) ||
      !std::isfinite(lf.value_max) || lf.value_min > lf.value_max)
    r.fail("value_range needs two finite numbers MIN <= MAX");
  if (r.line("end") != "end") r.fail("header must end with the line 'end'");

  // The smallest payload these counts allow (format in resample_io.h: each texture record and
  // view map without views or cells), checked before the first buffer is sized.
  const int maps = lf.partition == Partition::vertex_centred ? nv : nt;
  constexpr std::uint64_t kTextureRecordBytes = 3 * sizeof(std::int32_t) + sizeof(double);
  const std::uint64_t map_bytes = (v2 ? 8 : 7) * sizeof(std::int32_t);
  const std::uint64_t least = std::uint64_t(nv) * 3 * sizeof(double) +
                              std::uint64_t(nt) * (3 * sizeof(std::int32_t) + kTextureRecordBytes) +
                              std::uint64_t(maps) * map_bytes;
  r.need_bytes(least, "header: vertices " + std::to_string(nv) + " and triangles " + std::to_string(nt) +
                         " (with their textures and view maps)");

  lf.mesh.vertices.resize(nv);
  for (int v = 0; v < nv; ++v) {
    r.raw(lf.mesh.vertices[v].data(), 3, "vertex " + std::to_string(v));
    if (!lf.mesh.vertices[v].allFinite()) r.fail("vertex " + std::to_string(v) + " is not finite");
  }
  lf.mesh.triangles.resize(nt);
  for (int t = 0; t < nt; ++t) {
    r.raw(lf.mesh.triangles[t].data(), 3, "triangle " + std::to_string(t));
    for (int k = 0; k < 3; ++k)
      if (lf.mesh.triangles[t][k] < 0 || lf.mesh.triangles[t][k] >= nv)
        r.fail("triangle " + std::to_string(t) + " corner " + std::to_string(k) +
               " is not a vertex index");
  }
  lf.rings = vertex_rings(lf.mesh);
  lf.textures.resize(nt);
  for (int t = 0; t < nt; ++t) {
    const std::string what = "texture of triangle " + std::to_string(t);
    TriangleTexture& tex = lf.textures[t];
    tex.size = r.i32(what + ": size");
    if (!std::binary_search(lf.sizes.begin(), lf.sizes.end(), tex.size))
      r.fail(what + ": size " + std::to_string(tex.size) + " is not one of the size classes");
    tex.largest_view = r.i32(what + ": largest view");
    tex.longest_edge_px = r.f64(what + ": longest edge");
    r.array(tex.views, r.count(what + ": view count", lf.views), what + ": views");
    for (std::size_t s = 0; s < tex.views.size(); ++s)
      if (tex.views[s] < 0 || tex.views[s] >= lf.views || (s > 0 && tex.views[s] <= tex.views[s - 1]))
        r.fail(what + ": view list must hold ascending view indices in [0, views)");
    if (tex.largest_view < -1 || tex.largest_view >= lf.views ||
        (tex.largest_view >= 0) == tex.views.empty())
      r.fail(what + ": largest view " + std::to_string(tex.largest_view) + " is inconsistent");
    r.array(tex.samples, tex.views.size() * static_cast<std::uint64_t>(tex.texels()) * kLightFieldChannels,
            what + ": samples");
  }
  lf.view_maps.resize(maps);
  for (int o = 0; o < maps; ++o) {
    const std::string what = "view map " + std::to_string(o);
    ViewMap& m = lf.view_maps[o];
    const int fb = r.i32(what + ": fallback");
    if (fb < 0 || fb > 4) r.fail(what + ": fallback " + std::to_string(fb) + " unknown");
    m.fallback = static_cast<ViewMapFallback>(fb);
    m.resolution = r.i32(what + ": resolution");
    if (lf.view_resolution != kViewResolutionAuto && m.resolution != lf.view_resolution)
      r.fail(what + ": resolution differs from the header's");
    try {
      check_map_resolution(m.resolution);
    } catch (const std::exception& e) {
      r.fail(what + ": " + e.what());
    }
    m.duplicate_views = r.count(what + ": duplicate views", lf.views);
    m.cells_inside_hull = r.count(what + ": cells inside hull", 1 << 20);
    m.cells_outside_hull = r.count(what + ": cells outside hull", 1 << 20);
    if (v2) m.cells_mls = r.count(what + ": MLS cells", 1 << 20);
    const int n_views = r.count(what + ": view count", lf.views);
    r.need(n_views, sizeof(std::int32_t) + 2 * sizeof(double), what + ": views and points");
    r.array(m.views, n_views, what + ": views");
    for (std::size_t s = 0; s < m.views.size(); ++s)
      if (m.views[s] < 0 || m.views[s] >= lf.views || (s > 0 && m.views[s] <= m.views[s - 1]))
        r.fail(what + ": view list must hold ascending view indices in [0, views)");
    m.points.resize(m.views.size());
    for (auto& p : m.points) {
      r.raw(p.data(), 2, what + ": points");
      if (!p.allFinite()) r.fail(what + ": a point is not finite");
    }
    // Each cell: its index and a blend of at least 3 slots and weights.
    const int n_cells = r.count(what + ": cell count", m.resolution * m.resolution);
    r.need(n_cells, sizeof(std::int32_t) + 3 * (sizeof(std::int32_t) + sizeof(double)), what + ": cells");
    r.array(m.cells, n_cells, what + ": cells");
    for (std::size_t c = 0; c < m.cells.size(); ++c)
      if (m.cells[c] < 0 || m.cells[c] >= m.resolution * m.resolution ||
          (c > 0 && m.cells[c] <= m.cells[c - 1]))
        r.fail(what + ": cells must be ascending indices of the N x N grid");
    m.blends.resize(m.cells.size());
    for (std::size_t c = 0; c < m.cells.size(); ++c) {
      CellBlend& b = m.blends[c];
      const int n = v2 ? r.count(what + ": blend size", kMlsNeighbours) : 3;
      if (n != 3 && n != kMlsNeighbours)
        r.fail(what + ": cell " + std::to_string(m.cells[c]) + " has a blend of " + std::to_string(n) +
               " slots (3, or " + std::to_string(kMlsNeighbours) + " for an MLS cell)");
      b.slot.resize(n);
      b.weight.resize(n);
      r.raw(b.slot.data(), b.slot.size(), what + ": blend");
      r.raw(b.weight.data(), b.weight.size(), what + ": blend");
      for (int k = 0; k < n; ++k)
        if (b.slot[k] < 0 || b.slot[k] >= static_cast<int>(m.views.size()) ||
            !std::isfinite(b.weight[k]))
          r.fail(what + ": cell " + std::to_string(m.cells[c]) + " has a bad view slot or weight");
    }
  }
  if (!r.at_end()) r.fail("unexpected bytes after the last view map");
  return lf;
}

void write_light_field_matrix(const LightFieldMatrix& m, MatrixFileKind kind, const fs::path& path) {
  BinaryWriter w(path);
  std::ostringstream h;
  h << "lfm-matrix 1\nkind " << kind_name(kind) << "\nowner " << m.owner << "\nrows "
    << m.row_count() << "\ncolumns " << m.column_count() << "\nchannels " << kLightFieldChannels
    << "\nresolution " << (kind == MatrixFileKind::texture ? 0 : m.resolution) << "\nend\n";
  w.text(h.str());
  for (const MatrixRow& r : m.rows) {
    w.i32(r.triangle);
    w.i32(r.texel);
    w.raw(&r.hat, 1);
  }
  w.raw(m.columns.data(), m.columns.size());
  for (const auto& ch : m.channel) w.raw(ch.data(), static_cast<std::size_t>(ch.size()));
  w.commit();
}

LightFieldMatrix read_light_field_matrix(const fs::path& path, MatrixFileKind* kind_out) {
  BinaryReader r(path);
  if (r.line("lfm-matrix 1") != "lfm-matrix 1")
    r.fail("not a light-field matrix (first line must be 'lfm-matrix 1')");
  const auto k = r.header("kind");
  MatrixFileKind kind;
  if (k.size() == 1 && k[0] == "vertex-centred") kind = MatrixFileKind::vertex_centred;
  else if (k.size() == 1 && k[0] == "triangle-centred") kind = MatrixFileKind::triangle_centred;
  else if (k.size() == 1 && k[0] == "texture") kind = MatrixFileKind::texture;
  else r.fail("kind must be vertex-centred, triangle-centred or texture");
  if (kind_out) *kind_out = kind;
  LightFieldMatrix m;
  m.partition = kind == MatrixFileKind::vertex_centred ? Partition::vertex_centred
                                                       : Partition::triangle_centred;
  m.owner = static_cast<int>(r.header_int("owner", 0, kMaxResampledElements));
  const long long rows = r.header_int("rows", 0, kMaxMatrixRows);
  const long long cols = r.header_int("columns", 0, kMaxMatrixColumns);
  if (r.header_int("channels", 1, 16) != kLightFieldChannels) r.fail("channels must be 3");
  m.resolution = static_cast<int>(r.header_int("resolution", 0, 1024));
  if (r.line("end") != "end") r.fail("header must end with the line 'end'");
  // The payload's size follows from the header alone (resample_io.h): a file of any other
  // size is refused before the row map or the entries are sized (the bounds above keep the
  // products below 2^63).
  const std::uint64_t payload = std::uint64_t(rows) * (2 * sizeof(std::int32_t) + sizeof(float)) +
                                std::uint64_t(cols) * sizeof(std::int32_t) +
                                std::uint64_t(kLightFieldChannels) * rows * cols * sizeof(float);
  if (payload != r.remaining())
    r.fail("header: rows " + std::to_string(rows) + " and columns " + std::to_string(cols) + " need " +
           std::to_string(payload) + " bytes after the header, the file has " +
           std::to_string(r.remaining()));
  m.rows.resize(rows);
  for (long long i = 0; i < rows; ++i) {
    MatrixRow& row = m.rows[i];
    row.triangle = r.i32("row map");
    row.texel = r.i32("row map");
    r.raw(&row.hat, 1, "row map");
    if (row.triangle < 0 || row.texel < 0 || !(row.hat >= 0 && row.hat <= 1))
      r.fail("row " + std::to_string(i) + " of the row map is invalid");
  }
  m.columns.resize(cols);
  r.raw(m.columns.data(), m.columns.size(), "column map");
  for (auto& ch : m.channel) {
    ch.resize(rows, cols);
    r.raw(ch.data(), static_cast<std::size_t>(ch.size()), "matrix entries");
  }
  if (!r.at_end()) r.fail("unexpected bytes after the matrix entries");
  for (int c = 0; c < kLightFieldChannels; ++c)
    if (!m.channel[c].allFinite()) r.fail("channel " + std::to_string(c) + " has a non-finite entry");
  return m;
}

LightFieldMatrix texture_matrix(const ResampledLightField& lf, int t) {
  const TriangleTexture& tex = lf.textures.at(t);
  LightFieldMatrix m;
  m.partition = lf.partition;
  m.owner = t;
  m.resolution = 0;
  const int nk = tex.texels(), ns = static_cast<int>(tex.views.size());
  for (int k = 0; k < nk; ++k) m.rows.push_back({t, k, 1.0f});
  m.columns = tex.views;
  for (int ch = 0; ch < kLightFieldChannels; ++ch) {
    m.channel[ch].resize(nk, ns);
    for (int s = 0; s < ns; ++s)
      for (int k = 0; k < nk; ++k) m.channel[ch](k, s) = tex.texture(s)[k * kLightFieldChannels + ch];
  }
  return m;
}

bool is_light_field_matrix_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string first;
  return in && std::getline(in, first) && first == "lfm-matrix 1";
}

Eigen::MatrixXd read_matrix_for_factor(const fs::path& path, int channel) {
  if (is_light_field_matrix_file(path)) {
    if (channel < 0 || channel >= kLightFieldChannels)
      throw std::invalid_argument(path.string() + ": channel " + std::to_string(channel) +
                                  " does not exist (0 = R, 1 = G, 2 = B)");
    const LightFieldMatrix m = read_light_field_matrix(path);
    if (m.row_count() == 0 || m.column_count() == 0)
      throw std::runtime_error(path.string() + ": the matrix is empty (" +
                               std::to_string(m.row_count()) + " x " +
                               std::to_string(m.column_count()) +
                               "): its vertex had no view (see diagnostics.json)");
    return m.channel[channel].cast<double>();
  }
  if (channel != 0)
    throw std::invalid_argument(path.string() + ": a text matrix has one channel (use channel 0)");
  return read_matrix_text(path);
}

std::size_t intermediate_bytes(const ResampledLightField& lf) {
  std::size_t bytes = 0;
  for (const TriangleTexture& tex : lf.textures) bytes += tex.samples.size() * sizeof(float);
  for (int o = 0; o < static_cast<int>(lf.view_maps.size()); ++o) {
    std::size_t rows = 0;
    if (lf.partition == Partition::vertex_centred)
      for (int t : lf.rings[o]) rows += lf.textures[t].texels();
    else
      rows = lf.textures[o].texels();
    bytes += rows * (lf.view_maps[o].cells.size() * kLightFieldChannels * sizeof(float) + 12);
  }
  return bytes;
}

std::string diagnostics_json(const ResampledLightField& lf, bool intermediate) {
  using nlohmann::json;
  const ResampleDiagnostics& d = lf.diag;
  json sizes = json::object();
  for (std::size_t k = 0; k < lf.sizes.size(); ++k)
    sizes[std::to_string(lf.sizes[k])] = k < d.size_class_counts.size() ? d.size_class_counts[k] : 0;
  json fallbacks = json::object();
  for (int f = 0; f < kViewMapFallbackCount; ++f) {
    const auto kind = static_cast<ViewMapFallback>(f);
    fallbacks[std::string(to_string(kind))] = d.fallbacks(kind);
  }
  json owners = json::array();
  std::size_t rows_total = 0, cols_total = 0, entries = 0;
  for (int o = 0; o < static_cast<int>(lf.view_maps.size()); ++o) {
    const ViewMap& m = lf.view_maps[o];
    if (m.fallback != ViewMapFallback::delaunay)
      owners.push_back({{"owner", o}, {"fallback", to_string(m.fallback)},
                        {"views", m.views.size()}, {"distinct_views", m.views.size() - m.duplicate_views}});
    std::size_t rows = 0;
    if (lf.partition == Partition::vertex_centred)
      for (int t : lf.rings[o]) rows += lf.textures[t].texels();
    else
      rows = lf.textures[o].texels();
    rows_total += rows;
    cols_total += m.cells.size();
    entries += rows * m.cells.size();
  }
  json maps_per_resolution = json::object();
  maps_per_resolution[std::to_string(kSingleViewResolution)] = d.resolution_counts[0];
  for (std::size_t k = 0; k < kViewResolutions.size(); ++k)
    maps_per_resolution[std::to_string(kViewResolutions[k])] = d.resolution_counts[k + 1];
  long long inside = 0, outside = 0, mls = 0;
  for (const ViewMap& m : lf.view_maps) {
    inside += m.cells_inside_hull;
    outside += m.cells_outside_hull;
    mls += m.cells_mls;
  }
  const json cells = {{"inside_hull", inside}, {"outside_hull", outside}, {"mls", mls}};
  json j = {
      {"format", "lfm-resample-diagnostics 1"},
      {"partition", partition_name(lf.partition)},
      {"views", lf.views},
      {"vertices", lf.mesh.vertices.size()},
      {"triangles", lf.mesh.triangles.size()},
      {"view_resolution", lf.view_resolution == kViewResolutionAuto ? json("auto") : json(lf.view_resolution)},
      {"maps_per_resolution", maps_per_resolution},
      {"view_interpolation", std::string(to_string(lf.view_interpolation))},
      {"size_classes", sizes},
      {"size_rule", "smallest S with S - 1 >= longest projected edge (pixels) in the largest view"},
      {"triangles_unseen", d.triangles_unseen},
      {"texels", d.texels},
      {"samples", d.samples},
      {"value_range", {lf.value_min, lf.value_max}},
      {"view_maps",
       {{"owner", lf.partition == Partition::vertex_centred ? "vertex" : "triangle"},
        {"count", lf.view_maps.size()},
        {"fallbacks", fallbacks},
        {"duplicate_views", d.duplicate_views},
        {"cells", cells},
        {"views_per_map", {{"min", d.views_per_map_min}, {"mean", d.views_per_map_mean},
                           {"max", d.views_per_map_max}}}}},
      {"fallback_owners", owners},
      {"matrices",
       {{"count", lf.view_maps.size()}, {"rows_total", rows_total}, {"columns_total", cols_total},
        {"entries_per_channel", entries}, {"intermediate_bytes", intermediate_bytes(lf)}}},
      {"intermediate", intermediate}};
  return lfm::json_text(j, 2) + "\n";
}

void write_resample_outputs(const ResampledLightField& lf, const fs::path& dir,
                            bool keep_intermediate, int threads) {
  if (keep_intermediate && intermediate_bytes(lf) > kMaxIntermediateBytes)
    throw std::runtime_error("--keep-intermediate would write " +
                             std::to_string(intermediate_bytes(lf) >> 20) +
                             " MB of matrices (limit " + std::to_string(kMaxIntermediateBytes >> 20) +
                             " MB): lower --view-res or --sizes, or use a smaller case");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
  // A stale diagnostics.json must not vouch for a half-rewritten folder.
  fs::remove(dir / kDiagnosticsFile, ec);
  write_resampled(lf, dir / kResampledFile);
  if (keep_intermediate) {
    fs::create_directories(dir / "textures");
    fs::create_directories(dir / "matrices");
    parallel_for(static_cast<int>(lf.textures.size()), threads, [&](int t) {
      write_light_field_matrix(texture_matrix(lf, t), MatrixFileKind::texture,
                               dir / texture_file_name(t));
    });
    const MatrixFileKind kind = lf.partition == Partition::vertex_centred
                                    ? MatrixFileKind::vertex_centred
                                    : MatrixFileKind::triangle_centred;
    for_each_matrix(lf, threads, [&](const LightFieldMatrix& m) {
      write_light_field_matrix(m, kind, dir / matrix_file_name(lf.partition, m.owner));
    });
  }
  write_file_atomic(dir / kDiagnosticsFile, diagnostics_json(lf, keep_intermediate));
}

}  // namespace lfm
