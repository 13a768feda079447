// `lfm explain`, the run: the real stages on the chosen triangle's region (explain.h says which
// and why the region's results equal a whole-mesh run's).
#include "ref/explain/explain.h"

#include "ref/base/files.h"
#include "ref/base/matrix_io.h"
#include "ref/base/progress.h"
#include "ref/resampling/resampling.h"
#include "ref/scene/case.h"
#include "ref/explain/explain_steps.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <unistd.h>

namespace lfm {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

struct Stages {
  ExplainData& d;
  bool say;
  Clock::time_point t0 = Clock::now();
  void begin(const char* what) {
    if (say) std::fprintf(stderr, "explain: %s\n", what);
    t0 = Clock::now();
  }
  void end(const char* name) {
    d.stage_seconds.emplace_back(name, std::chrono::duration<double>(Clock::now() - t0).count());
  }
};

// The bundle's own capture, or the one --capture-dir names, so that a damaged bundle gets one
// message saying what is missing and how to make it; the capture's mesh, under whatever name a
// real capture gives it, is found and checked by read_capture (capture_mesh_file).
fs::path bundle_capture(const fs::path& bundle, const ExplainOptions& o) {
  const fs::path cap = o.capture_dir.empty() ? bundle / "capture" : o.capture_dir;
  for (const char* f : {"calibration.txt"})
    if (!fs::exists(cap / f))
      throw std::runtime_error(
          (cap / f).string() + " is missing: lfm explain resamples the chosen triangle from the "
          "photographs, and " + (o.capture_dir.empty() ? "this bundle has none (it was processed "
          "with --capture-dir, or its capture/ folder was removed)" : "--capture-dir names no "
          "capture folder") + ". Point --capture-dir at the folder lfm process captured into, or "
          "make the bundle again with `lfm process CASE.json --out " + bundle.string() +
          "`, which keeps the photographs in " + (bundle / "capture").string());
  return cap;
}

void read_bundle_input(ExplainData& d, const fs::path& dir, const ExplainOptions& o) {
  if (!fs::exists(dir / kBundleManifest))
    throw std::runtime_error(
        (dir / kBundleManifest).string() + " is missing: " + dir.string() + " is not a bundle, "
        "or lfm process did not finish (it writes the manifest last). Make the bundle with "
        "`lfm process CASE.json --out " + dir.string() + "`, or give lfm explain the case file");
  try {
    d.bundle = read_bundle(dir, false, true);
  } catch (const std::exception& e) {
    throw std::runtime_error(dir.string() + " is damaged or was made by an older lfm (" + e.what() +
                             "). Make it again with `lfm process CASE.json --out " + dir.string() + "`");
  }
  const fs::path cap = bundle_capture(dir, o);
  d.in = read_capture(cap);
  const Mesh& a = d.in.mesh;
  const Mesh& b = d.bundle.mesh;
  if (a.vertices.size() != b.vertices.size() || a.triangles != b.triangles)
    throw std::runtime_error(cap.string() + " does not belong to " + dir.string() + ": its mesh has " +
                             std::to_string(a.triangles.size()) + " triangles, the bundle's " +
                             std::to_string(b.triangles.size()) + ". Point --capture-dir at the "
                             "bundle's own capture, or make the bundle again with lfm process");
  d.name = d.bundle.name;
  d.method = o.method.empty() ? d.bundle.method : o.method;
  d.rank = o.rank > 0 ? o.rank : d.bundle.rank;
  d.view_resolution = d.bundle.view_resolution;
  d.sizes = d.bundle.sizes;
  d.bundle_is_input = d.method == d.bundle.method && d.rank == d.bundle.rank;
}

void check_photographs(const ExplainData& d, const ExplainOptions& o) {
  for (std::size_t u = 0; u < d.in.calibration.views.size(); ++u) {
    const fs::path p = d.in.capture_dir / d.in.calibration.views[u].image;
    if (!fs::exists(p))
      throw std::runtime_error(p.string() + " is missing (the photograph of view " + std::to_string(u) +
                               ", named in calibration.txt)" +
                               (o.capture_dir.empty() ? "; point --capture-dir at a complete capture"
                                                      : "; --capture-dir names an incomplete capture"));
  }
}

// The size rule (resampling.h) for every triangle: the longest projected edge over the views
// that see it, first maximum kept, exactly as ResampleLF measures it.
void size_rule(ExplainData& d) {
  const int nt = static_cast<int>(d.in.mesh.triangles.size());
  d.longest_edge_px.assign(nt, 0.0);
  d.size_class.assign(nt, d.sizes.front());
  for (int t = 0; t < nt; ++t) {
    const auto& tri = d.in.mesh.triangles[t];
    const std::vector<int> views = d.vis.views_of_triangle(t);
    for (int u : views) {
      const CameraView& cam = d.in.calibration.views[u];
      std::array<Eigen::Vector2d, 3> px;
      for (int k = 0; k < 3; ++k) px[k] = *cam.project(d.in.mesh.vertices[tri[k]]);
      const double len = std::max({(px[1] - px[0]).norm(), (px[2] - px[1]).norm(), (px[0] - px[2]).norm()});
      d.longest_edge_px[t] = std::max(d.longest_edge_px[t], len);
    }
    if (!views.empty()) d.size_class[t] = size_class_for(d.longest_edge_px[t], d.sizes);
  }
}

// `option` names where a requested triangle came from (--triangle or --triangles).
void choose_triangle(ExplainData& d, int requested, const std::string& option) {
  const int nt = static_cast<int>(d.in.mesh.triangles.size());
  const std::vector<int> views = d.vis.views_per_triangle();
  if (requested >= 0) {
    if (requested >= nt)
      throw std::runtime_error(option + " " + std::to_string(requested) + ": the mesh has " +
                               std::to_string(nt) + " triangles (0 .. " + std::to_string(nt - 1) + ")");
    if (views[requested] == 0)
      throw std::runtime_error(option + " " + std::to_string(requested) + " is seen fully unoccluded "
                               "by no view: the light field has no data there; leave --triangle out "
                               "for a well-observed one");
    d.triangle = requested;
    d.default_triangle = false;
    d.why = "chosen on the command line; seen fully unoccluded by " + std::to_string(views[requested]) +
            " of " + std::to_string(d.vis.views) + " views, size class " +
            std::to_string(d.size_class[requested]);
    return;
  }
  std::vector<int> count(d.sizes.size(), 0);
  int seen = 0;
  for (int t = 0; t < nt; ++t)
    if (views[t] > 0) {
      ++seen;
      ++count[std::lower_bound(d.sizes.begin(), d.sizes.end(), d.size_class[t]) - d.sizes.begin()];
    }
  if (seen == 0) throw std::runtime_error(d.input + ": no view sees any triangle fully: nothing to explain");
  int cls = 0;
  for (int k = static_cast<int>(d.sizes.size()) - 1; k >= 0; --k)
    if (count[k] >= kExplainMinClassShare * seen && count[k] > 0) { cls = k; break; }
  int best = -1;
  for (int t = 0; t < nt; ++t)
    if (views[t] > 0 && d.size_class[t] == d.sizes[cls] && (best < 0 || views[t] > views[best])) best = t;
  d.triangle = best;
  std::string larger;
  for (std::size_t k = cls + 1; k < d.sizes.size(); ++k)
    larger += (larger.empty() ? "" : ", ") + std::to_string(count[k]) + " in " + std::to_string(d.sizes[k]);
  d.why = "seen fully unoccluded by " + std::to_string(views[best]) + " of " + std::to_string(d.vis.views) +
          " views, the most of the " + std::to_string(count[cls]) + " triangles of size class " +
          std::to_string(d.sizes[cls]) + ", the largest class holding at least " +
          num(100 * kExplainMinClassShare, 2) + "% of the " + std::to_string(seen) + " seen triangles" +
          (larger.empty() ? "" : " (larger classes: " + larger + ")");
}

std::vector<int> sorted_union(const std::vector<std::vector<int>>& rings, const std::vector<int>& vertices) {
  std::set<int> s;
  for (int v : vertices) s.insert(rings[v].begin(), rings[v].end());
  return {s.begin(), s.end()};
}

// Views that see every triangle of `tris` (ascending).
std::vector<int> views_seeing_all(const Visibility& vis, const std::vector<int>& tris) {
  std::vector<int> out;
  for (int u = 0; u < vis.views; ++u) {
    bool all = true;
    for (int t : tris) all = all && vis(u, t);
    if (all) out.push_back(u);
  }
  return out;
}

// Projected area of triangle t in a view, in pixels: the page camera sees it most nearly
// face-on among the candidates (the rig's cameras are equally far from its target).
double projected_area(const ExplainData& d, int view, int t) {
  const CameraView& cam = d.in.calibration.views[view];
  const auto& tri = d.in.mesh.triangles[t];
  std::array<Eigen::Vector2d, 3> px;
  for (int k = 0; k < 3; ++k) px[k] = *cam.project(d.in.mesh.vertices[tri[k]]);
  const Eigen::Vector2d a = px[1] - px[0], b = px[2] - px[0];
  return 0.5 * std::abs(a.x() * b.y() - a.y() * b.x());
}

void choose_neighbourhood(ExplainData& d) {
  const auto rings = vertex_rings(d.in.mesh);
  const auto& T = d.in.mesh.triangles[d.triangle];
  d.neighbourhood = sorted_union(rings, {T[0], T[1], T[2]});
  std::set<int> verts;
  for (int t : d.neighbourhood)
    for (int v : d.in.mesh.triangles[t]) verts.insert(v);
  d.region = sorted_union(rings, {verts.begin(), verts.end()});
  // The matrix shown: the corner whose view map holds the most views (ties: lowest corner).
  std::size_t most = 0;
  for (int c = 0; c < 3; ++c) {
    const std::size_t n = views_seeing_all(d.vis, rings[T[c]]).size();
    if (c == 0 || n > most) { most = n; d.corner = c; }
  }
  d.vertex = T[d.corner];
  // The page camera: sees all of D, T's projected area largest there; else among T's views.
  std::vector<int> cams = views_seeing_all(d.vis, d.neighbourhood);
  d.camera_sees_neighbourhood = !cams.empty();
  if (cams.empty()) cams = d.vis.views_of_triangle(d.triangle);
  double best = -1;
  for (int u : cams) {
    const double e = projected_area(d, u, d.triangle);
    if (e > best) { best = e; d.camera = u; }
  }
}

// The region as a mesh of its own: every vertex kept (indices unchanged), the region's
// triangles in ascending order, with their frames and visibility taken from the whole mesh.
struct Region {
  Mesh mesh;
  VertexFrames frames;
  Visibility vis;
};
Region make_region(const ExplainData& d) {
  Region r;
  r.mesh.vertices = d.in.mesh.vertices;
  r.frames = d.in.frames;
  r.frames.face_normals.clear();
  r.frames.face_areas.clear();
  for (int t : d.region) {
    r.mesh.triangles.push_back(d.in.mesh.triangles[t]);
    r.frames.face_normals.push_back(d.in.frames.face_normals[t]);
    r.frames.face_areas.push_back(d.in.frames.face_areas[t]);
  }
  const int nr = static_cast<int>(d.region.size());
  r.vis.views = d.vis.views;
  r.vis.triangles = nr;
  r.vis.visible.assign(static_cast<std::size_t>(r.vis.views) * nr, 0);
  for (int u = 0; u < r.vis.views; ++u)
    for (int i = 0; i < nr; ++i) r.vis.visible[static_cast<std::size_t>(u) * nr + i] = d.vis(u, d.region[i]);
  return r;
}

int cell_column(const ExplainData& d) {
  const CameraView& cam = d.in.calibration.views[d.camera];
  const Eigen::Vector2d p = view_map_point(d.in.mesh.vertices[d.vertex], cam.center(),
                                           d.in.frames.tangents[d.vertex], d.in.frames.bitangents[d.vertex]);
  int best = 0;
  double dist = std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < d.matrix.columns.size(); ++c) {
    const double e = (view_cell_center(d.matrix.columns[c], d.map_resolution()) - p).squaredNorm();
    if (e < dist) { dist = e; best = static_cast<int>(c); }
  }
  return best;
}

WorkedMatrix work(const fs::path& file, const std::string& shown, factor::Method m, int rank) {
  if (!fs::exists(file))
    throw std::runtime_error(file.string() + " is missing (a small matrix step 6 works through, one of "
                             "cases/matrices/): point --matrices at the folder holding " +
                             kExplainGoodMatrix + " and " + kExplainBadMatrix);
  WorkedMatrix w;
  w.file = shown;
  w.a = read_matrix_text(file);
  w.rank = rank;
  factor::FactorOptions o;
  o.method = m;
  o.rank = rank;
  o.trace = [&](const factor::TraceStep& s) { w.trace.push_back(s); };
  w.f = factor::factorize(w.a, o);
  return w;
}

}  // namespace

int ExplainData::sub_of(int full_triangle) const {
  const auto it = std::lower_bound(region.begin(), region.end(), full_triangle);
  return it != region.end() && *it == full_triangle ? static_cast<int>(it - region.begin()) : -1;
}

ImageU8 photograph_u8(const ExplainData& d, int view) {
  const Image img = read_image((d.in.capture_dir / d.in.calibration.views[view].image).string());
  ImageU8 out{img.width, img.height, 3, {}};
  out.pixels.resize(static_cast<std::size_t>(img.width) * img.height * 3);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      for (int c = 0; c < 3; ++c)
        out.pixels[(static_cast<std::size_t>(y) * img.width + x) * 3 + c] = static_cast<std::uint8_t>(
            std::lround(std::clamp(img.at(x, y, std::min(c, img.channels - 1)), 0.0f, 1.0f) * 255));
  return out;
}

namespace {

// The stages every triangle of the run shares (the input, CalcVisibility, the size rule), then
// the triangle's own (prepare_triangle), so that --triangles costs one capture.
void prepare_common(ExplainData& d, const ExplainOptions& o, std::unique_ptr<Temporary>& temp_capture) {
  d.input = o.input;
  Stages st{d, o.progress};
  const bool bars = o.progress && stderr_is_terminal();
  const int threads = std::max(1, o.threads);
  factor::parse_method(o.method.empty() ? kExplainMethod : o.method);  // throws naming the methods
  if (o.rank < 0) throw std::runtime_error("--rank " + std::to_string(o.rank) + ": K must be at least 1");
  // The worked matrices first: a missing file should not cost a capture.
  for (const char* f : {kExplainGoodMatrix, kExplainBadMatrix})
    if (!fs::exists(o.matrices_dir / f))
      throw std::runtime_error((o.matrices_dir / f).string() + " is missing (a small matrix step 6 works "
                               "through): point --matrices at the folder holding " + kExplainGoodMatrix +
                               " and " + kExplainBadMatrix + " (the project's cases/matrices)");

  if (is_case_file(o.input)) {
    d.input_kind = "case";
    fs::path cap = o.capture_dir;
    if (cap.empty()) {
      temp_capture = std::make_unique<Temporary>(fs::temp_directory_path() /
                                                 ("lfm-explain-capture-" + std::to_string(getpid())));
      cap = temp_capture->path();
    }
    st.begin("capture (the emulated scanner), ParseSDF, GenVerInfo, ReadCalibFile");
    d.in = read_input(o.input, cap, threads, bars);
    st.end("capture and read");
    d.name = d.in.scene_case->name;
    d.method = o.method.empty() ? kExplainMethod : o.method;
    d.rank = o.rank > 0 ? o.rank : kExplainRank;
    d.view_resolution = o.view_resolution > 0 ? o.view_resolution : kExplainViewResolution;
    d.sizes = default_size_classes();
  } else if (fs::is_directory(o.input) && !fs::exists(fs::path(o.input) / kBundleManifest) &&
             fs::exists(fs::path(o.input) / "calibration.txt")) {
    d.input_kind = "capture";
    st.begin("ParseSDF, GenVerInfo, ReadCalibFile (a capture folder)");
    d.in = read_capture(o.input);
    st.end("read");
    d.name = fs::path(o.input).filename().string();
    d.method = o.method.empty() ? kExplainMethod : o.method;
    d.rank = o.rank > 0 ? o.rank : kExplainRank;
    d.view_resolution = o.view_resolution > 0 ? o.view_resolution : kExplainViewResolution;
    d.sizes = default_size_classes();
  } else if (fs::is_directory(o.input)) {
    d.input_kind = "bundle";
    st.begin("reading the bundle and its capture");
    read_bundle_input(d, o.input, o);
    st.end("read");
  } else {
    throw std::runtime_error(o.input + ": no such file or folder (the first argument names a case file, "
                             "CASE.json, or a bundle folder made by lfm process)");
  }
  check_photographs(d, o);
  if (o.view_resolution > 0) check_view_resolution(o.view_resolution);  // names the choices
  if (!o.view_interpolation.empty()) d.view_interpolation = view_interpolation_from_string(o.view_interpolation);

  st.begin("CalcVisibility (whole mesh)");
  VisibilityOptions vo;
  vo.threads = threads;
  vo.progress = bars;
  d.vis = CalcVisibility(d.in.mesh, d.in.frames, d.in.calibration, vo);
  st.end("visibility");
  size_rule(d);
}

void prepare_triangle(ExplainData& d, int requested, const std::string& option, const ExplainOptions& o) {
  Stages st{d, o.progress};
  const bool bars = o.progress && stderr_is_terminal();
  const int threads = std::max(1, o.threads);
  choose_triangle(d, requested, option);
  choose_neighbourhood(d);
  if (o.progress) std::fprintf(stderr, "explain: triangle %d\n", d.triangle);

  st.begin("ResampleLF on the triangle's region (vertex-centred and triangle-centred)");
  const Region r = make_region(d);
  const ImageSource images = [&](int u) {
    return read_image((d.in.capture_dir / d.in.calibration.views[u].image).string());
  };
  ResampleOptions ro;
  ro.sizes = d.sizes;
  ro.view_resolution = d.view_resolution;
  ro.view_interpolation = d.view_interpolation;
  ro.threads = threads;
  ro.progress = bars;
  d.lf = ResampleLF(r.mesh, r.frames, d.in.calibration, r.vis, images, ro);
  ro.partition = Partition::triangle_centred;
  d.lf_tri = ResampleLF(r.mesh, r.frames, d.in.calibration, r.vis, images, ro);
  st.end("resample");
  d.sub_triangle = d.sub_of(d.triangle);
  for (std::size_t i = 0; i < d.region.size(); ++i)
    if (d.lf.textures[i].size != d.size_class[d.region[i]])
      throw std::logic_error("explain: the size rule disagrees with ResampleLF at triangle " +
                             std::to_string(d.region[i]));
  const TriangleTexture& tex = d.texture();
  d.texel_i = d.texel_j = static_cast<int>(std::lround((tex.size - 1) / 3.0));
  d.texel = texel_index(d.texel_i, d.texel_j, tex.size);
  d.matrix = light_field_matrix(d.lf, d.vertex);
  if (d.matrix.column_count() == 0)
    throw std::runtime_error("triangle " + std::to_string(d.triangle) + ": no view sees the whole ring of any of its "
                             "vertices, so their view maps have no views and their matrices no columns (fallback "
                             "no_views); choose another --triangle, or leave it out for a well-observed one");
  for (std::size_t k = 0; k < d.matrix.rows.size(); ++k)
    if (d.matrix.rows[k].triangle == d.sub_triangle && d.matrix.rows[k].texel == d.texel) d.row = static_cast<int>(k);
  d.column = cell_column(d);

  st.begin("CalcDecomp: factorization of the region's matrices");
  ProcessOptions po;
  po.resample = ro;
  po.resample.partition = Partition::vertex_centred;
  po.factor.method = factor::parse_method(d.method);
  po.factor.rank = d.rank;
  po.float_atlases = false;
  d.factors = factor_light_field(d.lf, po);
  const LightFieldFactors tri_k = factor_light_field(d.lf_tri, po);
  ProcessOptions po1 = po;
  po1.factor.rank = 1;
  std::optional<LightFieldFactors> vert_1, tri_1;
  if (d.rank != 1) {
    vert_1 = factor_light_field(d.lf, po1);
    tri_1 = factor_light_field(d.lf_tri, po1);
  }
  for (int c = 0; c < kLightFieldChannels; ++c) {
    const Eigen::MatrixXd a = d.matrix.channel[c].cast<double>();
    factor::FactorOptions so;
    so.method = factor::Method::svd;
    so.solver = factor::SvdSolver::dense;
    so.rank = static_cast<int>(std::min<Eigen::Index>({kExplainSpectrum, a.rows(), a.cols()}));
    so.compute_bound = false;
    d.spectrum[c] = factor::factorize(a, so).diag.singular_values;
    factor::FactorOptions to = po.factor;
    to.compute_bound = false;
    if (to.method == factor::Method::nmf) {
      to.tol = kProcessNmfTol;
      to.max_iter = kProcessNmfMaxIter;
    }
    to.trace = [&d, c](const factor::TraceStep& s) {
      factor::TraceStep kept = s;  // the numbers the page draws, not the vectors
      kept.vector.resize(0);
      kept.surface.resize(0, 0);
      kept.view.resize(0, 0);
      d.trace[c].push_back(std::move(kept));
    };
    factor::factorize(a, to);
  }
  const factor::Method m = factor::parse_method(d.method);
  // Named as given: the source tree's folder as cases/matrices/, another as its path.
  auto shown = [&](const char* file) {
    const fs::path dir = o.matrices_dir.lexically_normal();
    return (dir.filename() == "matrices" && dir.parent_path().filename() == "cases" ? fs::path("cases/matrices")
                                                                                       : o.matrices_dir) / file;
  };
  d.worked.push_back(work(o.matrices_dir / kExplainGoodMatrix, shown(kExplainGoodMatrix).string(), m, 1));
  // The bad matrix at every K up to its full rank (at most kExplainWorkedRanks).
  const Eigen::MatrixXd bad = read_matrix_text(o.matrices_dir / kExplainBadMatrix);
  const int ranks = static_cast<int>(std::min<Eigen::Index>(kExplainWorkedRanks, std::min(bad.rows(), bad.cols())));
  for (int k = 1; k <= ranks; ++k)
    d.worked.push_back(work(o.matrices_dir / kExplainBadMatrix, shown(kExplainBadMatrix).string(), m, k));
  st.end("factor");

  st.begin("TileToImage on the region, and the viewer through raster/");
  PipelineInput sub;
  sub.scene_case = d.in.scene_case;
  sub.capture_dir = d.in.capture_dir;
  sub.mesh = r.mesh;
  sub.frames = r.frames;
  sub.calibration = d.in.calibration;
  const Bundle vk = tile_light_field(d.lf, sub, d.factors, po);
  const Bundle tk = tile_light_field(d.lf_tri, sub, tri_k, po);
  std::optional<Bundle> v1, t1;
  if (vert_1) {
    v1 = tile_light_field(d.lf, sub, *vert_1, po1);
    t1 = tile_light_field(d.lf_tri, sub, *tri_1, po1);
  }
  if (!d.bundle_is_input) {
    const std::array<std::uint8_t, 3> background = d.input_kind == "bundle" ? d.bundle.background : vk.background;
    d.bundle = vk;
    d.bundle.background = background;
  }
  ExplainBundles eb{&vk, &tk, v1 ? &*v1 : nullptr, t1 ? &*t1 : nullptr};
  explain_render(d, eb, threads);
  d.largest_photo = photograph_u8(d, d.texture().largest_view);
  st.end("tile and render");
}

}  // namespace

std::vector<ExplainData> explain_prepare_all(const ExplainOptions& o) {
  std::unique_ptr<Temporary> temp_capture;  // a case's capture, kept until every triangle is run
  ExplainData base;
  prepare_common(base, o, temp_capture);
  // The page's triangle first (--triangle, or the default), then --triangles in their order.
  std::vector<int> asked{o.triangle};
  for (int t : o.triangles) {
    if (t < 0) throw std::runtime_error("--triangles " + std::to_string(t) + ": a triangle index is 0 or more");
    asked.push_back(t);
  }
  std::vector<ExplainData> out;
  std::vector<int> done;
  for (std::size_t i = 0; i < asked.size(); ++i) {
    const int t = asked[i];
    if (std::find(done.begin(), done.end(), t) != done.end()) continue;
    ExplainData d = base;
    prepare_triangle(d, t, i == 0 ? "--triangle" : "--triangles", o);
    if (std::find(done.begin(), done.end(), d.triangle) == done.end()) {  // --triangles naming the default
      done.push_back(d.triangle);
      out.push_back(std::move(d));
    }
    done.push_back(t);
  }
  // Each page's file and the list every page links to.
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i].page_file = i == 0 ? std::string("index.html") : "triangle-" + std::to_string(out[i].triangle) + ".html";
  std::vector<std::pair<int, std::string>> pages;
  for (const ExplainData& d : out) pages.emplace_back(d.triangle, d.page_file);
  if (out.size() > 1)
    for (ExplainData& d : out) d.pages = pages;
  return out;
}

ExplainData explain_prepare(const ExplainOptions& o) {
  ExplainOptions one = o;
  one.triangles.clear();
  return std::move(explain_prepare_all(one).front());
}

}  // namespace lfm
