// `lfm explain`, steps 1 to 5: the parameters, the model, normalization, the views, the matrix.
#include "ref/base/json_text.h"
#include "ref/resampling/resampling.h"
#include "ref/resampling/view_resampling.h"
#include "ref/explain/explain_steps.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <set>

namespace lfm {

namespace {

std::string S(int x) { return std::to_string(x); }
std::string S(std::size_t x) { return std::to_string(x); }

std::string step1(const ExplainData& d) {
  const LightFieldParameters p = light_field_parameters(d);
  const int Sz = d.texture().size;
  const std::string caption =
      "<b>f(r, s, &theta;, &phi;)</b>: the light leaving point P of the surface toward a camera. The surface is triangle " +
      S(d.triangle) + " of the mesh; P is texel (" + S(d.texel_i) + ", " + S(d.texel_j) + ") of its normalized triangle, so "
      "r = i/(S&minus;1) = " + num(p.r, 3) + " and s = j/(S&minus;1) = " + num(p.s, 3) + " (S = " + S(Sz) +
 ", step 3). The axes are the triangle's frame: z its normal, x its tangent by GenVerInfo's rule (the frame a "
      "triangle-centred view map uses). The camera is rig camera " + S(d.camera) + " (the page camera), " + num(p.distance, 3) + " units away, drawn closer; the direction d to "
      "it makes &theta; = " + num(p.theta_deg, 3) + "&deg; with the normal and &phi; = " + num(p.phi_deg, 4) +
      "&deg; with the tangent. The view map (step 4) indexes directions by (x, y) = (sin &theta; cos &phi;, sin &theta; sin "
      " &phi;) in a vertex's frame; from vertex " + S(d.vertex) + " (in its own frame) this camera is at (" + num(p.view_map_xy.x(), 3) + ", " +
      num(p.view_map_xy.y(), 3) + "). W S A D turn the drawing, = and &minus; zoom.";
  return "<p class=\"intro\">The seed's first animation: the surface, a point on it, a camera, the coordinates on the "
         "surface, the vector to the camera, then (r, s) and (&theta;, &phi;) appear one after another. Here they are drawn "
         "from the chosen triangle's real corners, its frame and one real camera of the rig.</p><div class=\"figs\">" +
         figure_html(svg_parameters(d) + "<br><button class=\"replay\" type=\"button\">replay</button>", caption,
                     "ParseSDF (the triangle), GenVerInfo (<code>ref/scene/frames.h</code>: the normal and tangent rule), ReadCalibFile "
                     "(<code>ref/scene/calibration.h</code>: the camera), the texel layout of ResampleLF "
                     "(<code>ref/resampling/resampling.h</code>)") +
         "</div>";
}

std::string step2(const ExplainData& d) {
  const VisibilityStats vs = visibility_stats(d.vis);
  const std::size_t seen = d.vis.views_of_triangle(d.triangle).size();
  const std::string wire =
      "The mesh (" + S(d.in.mesh.vertices.size()) + " vertices, " + S(d.in.mesh.triangles.size()) +
      " triangles) seen by the page camera " + S(d.camera) + ", edges of the triangles facing it. <b>Triangle " +
      S(d.triangle) + "</b> blinks; the other " + S(d.neighbourhood.size() - 1) +
      " triangles of its three vertex rings (its neighbourhood) are orange; the blue dot is vertex " + S(d.vertex) +
      " (corner " + S(d.corner) + "), whose matrix steps 4 to 6 show. With the script: W S A D turn the model about the "
      "triangle, = and &minus; zoom; click a triangle to make it the page's triangle (one this run prepared with "
      "<code>--triangles</code> opens its page at this step; another is named with the command that makes its page).";
  const std::string rig =
      "The " + S(d.vis.views) + " cameras of the rig, seen from beside the triangle with its normal up (dashed: its "
      "plane). <b>Filled: the " + S(seen) + " cameras that see it fully unoccluded</b>: in front, front-facing, all three "
      "corners inside the image, nearest in a 2&times;2-samples depth buffer and no occluder on exact rays from its "
      "corners and centroid. Hollow: the others (faded: behind the drawing plane); black ring: the page camera.";
  std::string cam_note =
      d.camera_sees_neighbourhood
          ? "The page camera is, of the cameras that see every triangle of the neighbourhood fully, the one that sees "
            "the triangle largest (most nearly face-on): steps 7 and 9 render the neighbourhood from it, and its "
            "photograph is the ground truth."
          : "No camera sees every triangle of the neighbourhood fully; the page camera is, of the cameras that see the "
            "triangle, the one that sees it largest (most nearly face-on).";
  return "<p class=\"intro\">" + cam_note + " Over the whole mesh a triangle is seen by " + S(vs.min_per_triangle) +
         " to " + S(vs.max_per_triangle) + " views (mean " + num(vs.mean_per_triangle, 3) + "), " +
         S(vs.triangles_unseen) + " by none.</p><div class=\"figs\">" +
         figure_html(svg_wireframe(d), wire, "ParseSDF (<code>ref/scene/mesh.h</code>), ReadCalibFile (the camera's "
                                             "projection, <code>ref/scene/calibration.h</code>)") +
         figure_html(svg_rig(d), rig, "CalcVisibility (<code>ref/resampling/visibility.h</code>) on the whole mesh") +
         "</div>";
}

std::string step3(const ExplainData& d, Pictures& pics) {
  const TriangleTexture& tex = d.texture();
  const int Sz = tex.size, lv = tex.largest_view;
  const CameraView& cam = d.in.calibration.views[lv];
  const auto& T = d.in.mesh.triangles[d.triangle];
  std::array<Eigen::Vector2d, 3> px;
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (int k = 0; k < 3; ++k) {
    px[k] = *cam.project(d.in.mesh.vertices[T[k]]);
    x0 = std::min(x0, px[k].x()), y0 = std::min(y0, px[k].y()), x1 = std::max(x1, px[k].x()), y1 = std::max(y1, px[k].y());
  }
  const int side = std::min({cam.width, cam.height, static_cast<int>(std::ceil(std::max(x1 - x0, y1 - y0) * 1.8 + 8))});
  const int cx = static_cast<int>(std::lround((x0 + x1) / 2)), cy = static_cast<int>(std::lround((y0 + y1) / 2));
  const std::array<int, 4> r = {std::clamp(cx - side / 2, 0, cam.width - side), std::clamp(cy - side / 2, 0, cam.height - side),
                                side, side};
  const PictureFile photo = pics.add("step3-photo", crop_picture(d.largest_photo, r));
  const double scale = std::max(1.0, std::floor(360.0 / side));
  std::string overlay = "<svg class=\"overlay\" viewBox=\"" + num(r[0] - 0.5, 8) + " " + num(r[1] - 0.5, 8) + " " +
                        S(side) + " " + S(side) + "\" preserveAspectRatio=\"none\"><polygon points=\"";
  for (const auto& p : px) overlay += num(p.x(), 7) + "," + num(p.y(), 7) + " ";
  overlay += "\" fill=\"none\" stroke=\"#ffd23f\" stroke-width=\"2\" vector-effect=\"non-scaling-stroke\"/>";
  const Eigen::Vector2d mid = (px[0] + px[1] + px[2]) / 3;
  for (int k = 0; k < 3; ++k) {
    overlay += "<circle cx=\"" + num(px[k].x(), 7) + "\" cy=\"" + num(px[k].y(), 7) + "\" r=\"" + num(3 / scale, 3) +
               "\" fill=\"#ffd23f\"/>";
    // Corner numbers, 16 screen pixels outside the corner (the view box is in photograph pixels).
    const Eigen::Vector2d at = px[k] + (px[k] - mid).normalized() * (16 / scale);
    overlay += "<text x=\"" + num(at.x(), 7) + "\" y=\"" + num(at.y() + 5 / scale, 7) + "\" style=\"font-size:" +
               num(15 / scale, 3) + "px;stroke-width:" + num(3 / scale, 3) + "px;fill:#000;text-anchor:middle\">" +
               S(k) + "</text>";
  }
  overlay += "</svg>";
  const int slot = tex.slot_of(lv);
  const PictureFile texture = pics.add("step3-texture", texture_picture(tex.texture(slot), Sz));
  const double tscale = std::max(2.0, std::floor(360.0 / Sz));
  std::string rule = "Size classes ";
  std::string steps;
  for (int s : d.sizes) {
    rule += S(s) + (s == d.sizes.back() ? "" : ", ");
    steps += "<tr><td>" + S(s) + "</td><td>" + S(s - 1) + "</td><td>" + (s - 1 >= tex.longest_edge_px ? "&ge;" : "&lt;") +
             " " + num(tex.longest_edge_px, 4) + "</td><td>" + (s == Sz ? "<b>chosen</b>" : "") + "</td></tr>";
  }
  std::vector<int> counts(d.sizes.size(), 0);
  for (std::size_t t = 0; t < d.size_class.size(); ++t)
    if (!d.vis.views_of_triangle(static_cast<int>(t)).empty())
      ++counts[std::lower_bound(d.sizes.begin(), d.sizes.end(), d.size_class[t]) - d.sizes.begin()];
  std::string dist;
  for (std::size_t k = 0; k < d.sizes.size(); ++k) dist += "<td>" + S(counts[k]) + "</td>";
  std::string head;
  for (int s : d.sizes) head += "<th>" + S(s) + "</th>";
  // The same texels in a few other views: the light field changes with the direction.
  std::string strip;
  const int nviews = static_cast<int>(tex.views.size());
  for (int k = 0; k < std::min(6, nviews); ++k) {
    const int s = nviews <= 6 ? k : k * (nviews - 1) / 5;
    const PictureFile p = pics.add("step3-view-" + S(tex.views[s]), texture_picture(tex.texture(s), Sz));
    strip += "<figure class=\"thumb\">" + img_html(p, std::max(1.0, std::floor(96.0 / Sz)), "texture in view " + S(tex.views[s])) +
             "<figcaption>view " + S(tex.views[s]) + "</figcaption></figure>";
  }
  return "<p class=\"intro\">Every triangle is resampled onto a right isosceles triangle of S &times; S texels; S comes "
         "from the view where the triangle is largest, so no photograph's detail is lost.</p><div class=\"figs\">" +
         figure_html("<div class=\"stack\">" + img_html(photo, scale, "the triangle in its largest view") + overlay + "</div>",
                     "Triangle " + S(d.triangle) + " (yellow, its corners numbered) in <b>view " + S(lv) + ", where it is largest</b>: its longest "
                     "projected edge is L = " + num(tex.longest_edge_px, 4) + " pixels (lens distortion included), the "
                     "largest over the " + S(tex.views.size()) + " views that see it. The photograph, " + S(side) + "&times;" +
                     S(side) + " pixels around it.",
                     "the photograph (capture), the size rule of ResampleLF (<code>ref/resampling/resampling.h</code>)") +
         figure_html(img_html(texture, tscale, "the normalized triangle"),
                     "Its <b>resampled texture</b> in that view: S = " + S(Sz) + ", " + S(texel_count(Sz)) +
                     " texels (i + j &le; S &minus; 1). Corner 0 is at the bottom left, corner 1 at the bottom right, "
                     "corner 2 at the top left; texel (i, j) samples the photograph bilinearly at the surface point with "
                     "barycentric weights (S&minus;1&minus;i&minus;j, i, j)/(S&minus;1).",
                     "ResampleLF (<code>ref/resampling/resampling.h</code>)") +
         "<figure><table class=\"numbers\"><tr><th>S</th><th>S &minus; 1</th><th>against L</th><th></th></tr>" + steps +
         "</table><figcaption><b>The size rule</b>: S is the smallest class with S &minus; 1 &ge; L (neighbouring texels at "
         "most a pixel apart in the largest view), else the largest class. " + rule + ". Over the mesh:<table class=\"numbers\">"
         "<tr>" + head + "</tr><tr>" + dist + "</tr></table><span class=\"stage\">ResampleLF's size rule, "
         "<code>size_class_for</code></span></figcaption></figure></div><h3>The same texels in other views</h3><div "
         "class=\"figs\">" + strip + "</div>";
}

std::string step4(const ExplainData& d) {
  const ViewMap& m = d.lf.view_maps[d.vertex];
  const int N = d.map_resolution();
  const std::string fallback =
      m.fallback == ViewMapFallback::delaunay
          ? "No fallback: " + S(m.views.size()) + " views (" + S(m.duplicate_views) + " duplicate points), " +
                S(m.cells_inside_hull) + " cells blended inside the hull, " + S(m.cells_outside_hull) + " outside it."
          : "<b>Fallback taken: " + std::string(to_string(m.fallback)) + "</b> (" + S(m.views.size()) +
                (m.views.size() == 1 ? " view, " : " views, ") + S(m.duplicate_views) + " duplicates): too few distinct directions for a triangulation, so "
                "every cell is filled by the rule of that fallback (ref/resampling/README.md \"View maps\").";
  // Under a per-vertex resolution (lfm process's default) the map's N is the stage's choice.
  std::string resolution;
  if (d.view_resolution == kViewResolutionAuto) {
    std::string classes;
    for (int r : kViewResolutions) classes += (classes.empty() ? "" : ", ") + S(r);
    resolution = " <b>Its resolution, " + S(N) + "&times;" + S(N) + ", is this vertex's own</b> (a resolution per vertex): " +
                 (m.views.size() <= 1 || N == kSingleViewResolution
                      ? "one distinct view makes a constant map, stored as the single cell of a 1&times;1 grid."
                      : "the median spacing of its view points is d = " + num(view_spacing(m.points), 3) +
                            ", and N is the smallest of " + classes + " with cells at most d / " +
                            num(kViewCellsPerSpacing, 2) + " wide (2/N &le; d/" + num(kViewCellsPerSpacing, 2) +
                            "), else the largest (<code>choose_view_resolution</code>).");
  }
  std::array<int, kViewMapFallbackCount> region{};
  std::set<int> verts;
  for (int t : d.neighbourhood)
    for (int v : d.in.mesh.triangles[t]) verts.insert(v);
  for (int v : verts) ++region[static_cast<int>(d.lf.view_maps[v].fallback)];
  std::string others;
  for (int f = 0; f < kViewMapFallbackCount; ++f)
    if (region[f]) others += (others.empty() ? "" : ", ") + S(region[f]) + " " + std::string(to_string(ViewMapFallback(f)));
  const std::string stage = "ResampleLF, the view half (<code>ref/resampling/view_resampling.h</code>)";
  // What filled this map, from the map itself: a fallback, the MLS fit, or the Delaunay blend.
  const bool fell_back = m.fallback != ViewMapFallback::delaunay;
  const bool fitted = !fell_back && m.cells_mls > 0;
  const std::string how =
      fell_back ? "A fallback fills the " + S(N) + "&times;" + S(N) + " grid"
      : fitted ? "A moving least-squares fit (MLS: a quadratic in (x, y) through the " + S(kMlsNeighbours) +
                     " nearest views of each cell) blends them onto a regular " + S(N) + "&times;" + S(N) +
                     " grid; their Delaunay triangulation, the paper's blend, is drawn beside it"
               : "Their Delaunay triangulation blends them onto a regular " + S(N) + "&times;" + S(N) + " grid" +
                     (d.view_interpolation == ViewInterpolation::mls ? " (MLS was asked for, but this map has fewer than " +
                                                                           S(kMlsNeighbours) + " views)" : "");
  const std::string tri_caption =
      fell_back ? "<b>2. No triangulation</b>: the " + std::string(to_string(m.fallback)) + " fallback needs none; the "
                  "points are drawn again."
                : "<b>2. Their Delaunay triangulation</b> (CGAL, exact predicates, the points inserted in the order the stage "
                  "inserts them, so these are the triangles its blends came from)" +
                      std::string(fitted ? ": the paper's blend, which here fills only the cells the MLS fit leaves (" +
                                               S(m.cells_inside_hull - m.cells_mls) + " of the " + S(m.cells_inside_hull) +
                                               " inside the hull)." : ".");
  const std::string map_caption =
      fell_back ? "<b>3. The view map</b>: every one of the " + S(m.cells.size()) + " used cells filled by the " +
                      std::string(to_string(m.fallback)) + " rule. Framed: the cell of the page camera's direction, the "
                      "matrix column step 5 highlights."
      : fitted ? "<b>3. The fitted view map</b>: " + S(m.cells_mls) + " of the " + S(m.cells_inside_hull) + " cells inside "
                     "the hull take the MLS fit of their nearest views, the rest the barycentric blend of their Delaunay "
                     "triangle; dotted cells lie outside the hull and take the nearest hull edge's blend. Framed: the cell "
                     "of the page camera's direction, the matrix column step 5 highlights."
               : "<b>3. The view map</b>: each of the " + S(m.cells.size()) + " used cells (centre inside the disk) "
                 "takes the barycentric blend of the three views of its Delaunay triangle; dotted cells lie outside "
                 "the hull and take the nearest hull edge's blend. Framed: the cell of the page camera's direction, "
                 "the matrix column step 5 highlights.";
  return "<p class=\"intro\">The views of vertex " + S(d.vertex) + " (the cameras that see every triangle of its ring) "
         "become points of the unit disk: the (x, y) of the unit direction to each camera in the vertex's frame. " + how +
         ": the view map, whose used cells are the matrix's columns (the seed's figure 20, in three pictures). " +
         fallback + resolution + " Over the neighbourhood's " + S(verts.size()) + " vertices: " + others + ".</p><div class=\"figs\">" +
         figure_html(svg_view_map(d, 0),
                     "<b>1. The " + S(m.views.size()) + (m.views.size() == 1 ? " view direction" : " view directions") + "</b> of vertex " + S(d.vertex) +
                     ", coloured by what each photograph shows at texel (" + S(d.texel_i) + ", " + S(d.texel_j) +
                     ") of triangle " + S(d.triangle) + "; circled: the page camera.", stage) +
         figure_html(svg_view_map(d, 1), tri_caption, stage) + figure_html(svg_view_map(d, 2), map_caption, stage) +
         "</div>";
}

std::string step5(const ExplainData& d, Pictures& pics) {
  const LightFieldMatrix& M = d.matrix;
  const int R = static_cast<int>(M.row_count()), C = static_cast<int>(M.column_count());
  double top = 0;
  for (int ch = 0; ch < 3; ++ch) top = std::max(top, static_cast<double>(M.channel[ch].maxCoeff()));
  const double gain = top > 0 ? 1 / top : 1;
  const PictureFile pic = pics.add("step5-matrix", matrix_picture(M, gain));
  const double sx = std::clamp(std::floor(520.0 / C), 1.0, 8.0);
  const double sy = std::min(640.0 / R, 4.0);
  const int w = static_cast<int>(std::lround(C * sx)), h = static_cast<int>(std::lround(R * sy));
  const TriangleTexture& tex = d.texture();
  const int Sz = tex.size, N = d.map_resolution();
  nlohmann::json rows = nlohmann::json::array(), cols = nlohmann::json::array();
  int start = -1;
  for (int r = 0; r < R; ++r) {
    const MatrixRow& mr = M.rows[r];
    const int size = d.lf.textures[mr.triangle].size;
    const auto ij = texel_coords(mr.texel, size);
    rows.push_back({d.region[mr.triangle], mr.texel, ij[0], ij[1], std::round(mr.hat * 1e4) / 1e4});
    if (mr.triangle == d.sub_triangle && start < 0) start = r;
  }
  for (int c = 0; c < C; ++c) cols.push_back({M.columns[c], M.columns[c] % N, M.columns[c] / N});
  const nlohmann::json data = {{"rows", rows}, {"cols", cols}, {"S", Sz}, {"start", start}, {"T", d.triangle}};
  int blocks = 1;
  for (int r = 1; r < R; ++r) blocks += M.rows[r].triangle != M.rows[r - 1].triangle;
  const MatrixRow& hr = M.rows[d.row];
  const int cell = M.columns[d.column];
  const PictureFile tpic = pics.add("step5-texture", texture_picture(tex.texture(tex.slot_of(d.camera)), Sz));
  std::string entry;
  for (int ch = 0; ch < 3; ++ch) entry += (ch ? ", " : "") + num(M.channel[ch](d.row, d.column), 4);
  const std::string readout = "row " + S(d.row) + ": triangle " + S(d.triangle) + ", texel (" + S(d.texel_i) + ", " +
                              S(d.texel_j) + ") = index " + S(d.texel) + ", hat " + num(hr.hat, 4) + "\ncolumn " +
                              S(d.column) + ": view-map cell (" + S(cell % N) + ", " + S(cell / N) + "), index " + S(cell);
  // The lens: the rows around the highlighted one at zy pixels per row (the same picture as a
  // background, moved by the script).
  const int half = 12, zy = 8;
  const std::string lens =
      "<div id=\"mx-zoom\" data-zx=\"" + num(sx, 6) + "\" data-zy=\"" + S(zy) + "\" data-half=\"" + S(half) +
      "\" style=\"width:" + S(w) + "px;height:" + S((2 * half + 1) * zy) + "px;background-image:url(" + pic.file +
      ");background-size:" + S(w) + "px " + S(R * zy) + "px;background-position:0px " + S(-(d.row - half) * zy) +
      "px\"><div class=\"zrow\" style=\"top:" + S(half * zy - 2) + "px;height:" + S(zy + 4) +
      "px\"></div><div class=\"zcol\" id=\"mx-zoom-col\" style=\"left:" + num(d.column * sx, 6) + "px;width:" +
      num(sx, 6) + "px\"></div><div class=\"zcross\" id=\"mx-zoom-cross\" style=\"left:" + num(d.column * sx, 6) +
      "px;top:" + S(half * zy) + "px;width:" + num(sx, 6) + "px;height:" + S(zy) + "px\"></div></div>";
  return "<p class=\"intro\">Vertex " + S(d.vertex) + "'s part of the light field as one matrix F (one per colour "
         "channel; here the three channels as the colour of each pixel): a row per texel of its ring, a column per "
         "view-map cell. Each entry is the texel's value in that direction, weighted by the vertex's hat function "
         "(step 8), so the rows of each triangle fade toward the edge opposite the vertex.</p><div class=\"figs\">" +
         figure_html("<div class=\"stack\" id=\"matrix-box\">" +
                         img_html(pic, 1.0, "the light field matrix", "id=\"matrix\" data-rows=\"" + S(R) +
                                  "\" data-cols=\"" + S(C) + "\" style=\"width:" + S(w) + "px;height:" + S(h) + "px\"") +
                         svg_matrix_overlay(d) + "</div>" + lens + "<pre id=\"mx-readout\">" + readout + "</pre>",
                     "<b>F<sub>" + S(d.vertex) + "</sub>: " + S(R) + " rows &times; " + S(C) + " columns</b>, one pixel per "
                     "entry (the picture's pixels; drawn " + num(sx, 3) + "&times; wide and " + num(sy, 3) + "&times; tall, "
                     "brightened &times;" + num(gain, 3) + " so the largest entry is white). Rows: the texels of the " +
                     S(blocks) + " triangles of the vertex's ring in ascending triangle order (white lines between them), "
                     "each in texel order. Columns: the " + S(C) + " used cells of the " + S(N) + "&times;" + S(N) +
                     " view map. <b>Highlighted: row " + S(d.row) + " = texel (" + S(d.texel_i) + ", " + S(d.texel_j) +
                     ") of triangle " + S(d.triangle) + "</b> and column " + S(d.column) + " = the page camera's cell (" +
                     S(cell % N) + ", " + S(cell / N) + "); at their crossing F = (" + entry + "). Below it, the " +
                     S(2 * half + 1) + " rows around the highlighted one, " + S(zy) + " pixels per row.",
                     "CalcDecomp, first half: <code>light_field_matrix</code> (<code>ref/resampling/decomposition.h</code>)",
                     "id=\"matrix-figure\" data-row=\"" + S(d.row) + "\" data-col=\"" + S(d.column) + "\" data-texel=\"" +
                         S(d.texel) + "\" data-triangle=\"" + S(d.triangle) + "\"") +
         figure_html(img_html(tpic, std::max(2.0, std::floor(208.0 / Sz)), "pick a texel", "id=\"tex-picker\""),
                     "Triangle " + S(d.triangle) + "'s texture in the page camera's view: point at a texel to highlight "
                     "its row.", "ResampleLF") +
         figure_html(svg_cell_picker(d), "The view map's used cells, coloured by the highlighted row (divided by its hat "
                     "weight): point at a cell to highlight its column.", "ResampleLF, the view half") +
         "</div><script type=\"application/json\" id=\"matrix-data\">" + lfm::json_text(data) + "</script>";
}

}  // namespace

std::string explain_step_early(int step, const ExplainData& d, Pictures& pictures) {
  switch (step) {
    case 1: return step1(d);
    case 2: return step2(d);
    case 3: return step3(d, pictures);
    case 4: return step4(d);
    default: return step5(d, pictures);
  }
}

}  // namespace lfm
