// `lfm explain`, steps 6 to 9: factorization (with the seed's small matrices worked through),
// the two partitions, the hat weights, and rendering pass by pass.
#include "ref/base/matrix_io.h"
#include "ref/resampling/decomposition.h"
#include "ref/resampling/resampling.h"
#include "ref/resampling/view_resampling.h"
#include "ref/explain/explain_steps.h"

#include <algorithm>
#include <cmath>
#include <deque>

namespace lfm {

namespace {

std::string S(int x) { return std::to_string(x); }
std::string S(std::size_t x) { return std::to_string(x); }

// One picture of steps 7 and 9 from every direction the keys reach (explain.h TurnedFrames):
// the page camera's `centre` shown, each turned frame class "off" until W S A D reach it; a
// picture with no turned frames (the photograph: the rig has none from a turned camera) shows
// a note of its size there instead.
template <class Pick>
std::string turn_set(Pictures& pics, const ExplainData& d, const std::string& name, const PictureFile& centre,
                     double scale, const std::string& alt, Pick pick) {
  std::string h = "<span class=\"turnset\">" + img_html(centre, scale, alt, "data-yaw=\"0\" data-pitch=\"0\"", "turn");
  bool any = false;
  for (const TurnedFrames& t : d.turned) {
    const ImageU8* image = pick(t);
    if (!image) continue;
    any = true;
    const PictureFile f = pics.add(name + "-y" + S(t.yaw) + "p" + S(t.pitch), *image);
    h += img_html(f, scale, alt + " (turned)", "data-yaw=\"" + S(t.yaw) + "\" data-pitch=\"" + S(t.pitch) + "\"", "turn off");
  }
  if (!any && !d.turned.empty())
    h += "<span class=\"turn-none off\" style=\"width:" + S(static_cast<int>(std::lround(centre.width * scale))) +
         "px;height:" + S(static_cast<int>(std::lround(centre.height * scale))) + "px\">No photograph from this direction: "
         "the rig has none. W S A D back to the page camera.</span>";
  return h + "</span>";
}

// What the keys do on steps 7 and 9, and which camera is shown (the script fills it in).
std::string turn_help(const ExplainData& d) {
  if (d.turned.empty()) return "";
  return " <b>W S A D</b> turn the model about triangle " + S(d.triangle) + "'s centre by " + num(kTurnStepDeg, 3) +
         "&deg; a key, as in step 2 (up to " + num(kTurnYawSteps * kTurnStepDeg, 3) + "&deg; either way and " +
         num(kTurnPitchSteps * kTurnStepDeg, 3) + "&deg; up and down: the " + S(d.turned.size() + 1) +
         " directions this run rendered the frames from), = and &minus; enlarge them; the photograph and the numbers "
         "are the page camera's.";
}
std::string turn_readout() {
  return "<p class=\"turn-readout\" data-deg=\"" + num(kTurnStepDeg, 6) + "\">Camera: the page camera.</p>";
}

std::string table(const Eigen::MatrixXd& m) {
  std::string s = "<table class=\"mtab\">";
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    s += "<tr>";
    for (Eigen::Index j = 0; j < m.cols(); ++j) s += "<td>" + format_value(m(i, j), 4) + "</td>";
    s += "</tr>";
  }
  return s + "</table>";
}

std::string vec(const Eigen::VectorXd& v) {
  std::string s;
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + format_value(v(i), 6);
  return s;
}

// One worked matrix: the factors, the reconstruction, the residual, the error and its bound.
std::string worked(const WorkedMatrix& w, bool full) {
  using factor::TraceStep;
  std::string s = "<div><h4>" + html_escape(w.file) + ", " + w.f.diag.method + ", K = " + S(w.rank) + "</h4>";
  if (full) s += "A =" + table(w.a);
  s += "surface factors (unit columns):" + table(w.f.surface) + "view factors (carry the scale):" + table(w.f.view) +
       "surface &middot; view<sup>T</sup> =" + table(w.f.reconstruction()) + "residual =" +
       table(w.a - w.f.reconstruction());
  s += "relative error " + format_value(w.f.diag.rel_error, 6) + ", best possible at K = " + S(w.rank) +
       " (Eckart&ndash;Young) " + format_value(w.f.diag.eckart_young_bound, 6);
  // The method's own steps.
  std::string steps;
  int shown = 0, total = 0;
  for (const TraceStep& t : w.trace) total += t.kind == TraceStep::Kind::power_step || t.kind == TraceStep::Kind::nmf_step;
  for (const TraceStep& t : w.trace) {
    if (t.kind == TraceStep::Kind::svd_result) steps += "<tr><td>singular values</td><td>" + vec(t.values) + "</td></tr>";
    if (t.kind == TraceStep::Kind::power_term)
      steps += "<tr><td>term " + S(t.term + 1) + " accepted</td><td>&sigma; = " + format_value(t.rayleigh, 8) +
               " after " + S(t.iteration) + " iterations; residual error " + format_value(t.rel_error, 6) + "</td></tr>";
    if (t.kind == TraceStep::Kind::note) steps += "<tr><td>note</td><td>" + html_escape(t.text) + "</td></tr>";
    const bool it = t.kind == TraceStep::Kind::power_step || t.kind == TraceStep::Kind::nmf_step;
    if (it && (shown < 4 || t.iteration <= 4)) {
      ++shown;
      if (t.kind == TraceStep::Kind::power_step)
        steps += "<tr><td>term " + S(t.term + 1) + ", iteration " + S(t.iteration) + "</td><td>v = (" + vec(t.vector) +
                 "), u<sup>T</sup>Rv = " + format_value(t.rayleigh, 8) + "</td></tr>";
      else
        steps += "<tr><td>sweep " + S(t.iteration) + "</td><td>relative error " + format_value(t.rel_error, 8) + "</td></tr>";
    }
    if (t.kind == TraceStep::Kind::nmf_init)
      steps += "<tr><td>NNDSVD start</td><td>relative error " + format_value(t.rel_error, 8) + "</td></tr>";
  }
  if (total > shown) steps += "<tr><td colspan=\"2\">&hellip; " + S(total - shown) + " more iterations (lfm factor --trace prints them all)</td></tr>";
  if (!steps.empty()) s += "<table class=\"numbers\">" + steps + "</table>";
  return s + "</div>";
}

// What the worked matrices show, from their results: an error counts as zero below
// kWorkedZeroError (rounding of a few products of small integers is ~1e-16).
constexpr double kWorkedZeroError = 1e-12;
std::string worked_sentence(const ExplainData& d) {
  if (d.worked.empty()) return "";
  const WorkedMatrix& good = d.worked.front();
  std::string s = "<code>" + html_escape(good.file) + "</code> (" + S(static_cast<int>(good.a.rows())) + "&times;" +
                  S(static_cast<int>(good.a.cols())) + ") at K = " + S(good.rank) + ": relative error " +
                  format_value(good.f.diag.rel_error, 6) +
                  (good.f.diag.rel_error < kWorkedZeroError ? ", so " + S(good.rank) + " term(s) reproduce it exactly. "
                                                            : ", so K = " + S(good.rank) + " does not reproduce it. ");
  if (d.worked.size() < 2) return s;
  const WorkedMatrix& bad = d.worked[1];
  std::string errors;
  int zero = 0;
  for (std::size_t i = 1; i < d.worked.size(); ++i) {
    const WorkedMatrix& w = d.worked[i];
    errors += std::string(i > 1 ? ", " : "") + "K = " + S(w.rank) + ": " + format_value(w.f.diag.rel_error, 4);
    if (zero == 0 && w.f.diag.rel_error < kWorkedZeroError) zero = w.rank;
  }
  s += "<code>" + html_escape(bad.file) + "</code> by K (relative error " + errors + "): ";
  s += zero > 0 ? "the first K that reaches zero is " + S(zero) + "." : "no K shown here reaches zero.";
  return s;
}

std::string step6(const ExplainData& d, Pictures& pics) {
  const OwnerFactors& of = d.factors.owners[d.vertex];
  const TriangleTexture& tex = d.texture();
  const int Sz = tex.size, N = d.map_resolution(), texels = tex.texels();
  int start = 0;
  while (start < static_cast<int>(d.matrix.rows.size()) && d.matrix.rows[start].triangle != d.sub_triangle) ++start;
  const bool nonneg = d.method == "nmf";
  std::string terms;
  for (int k = 0; k < d.rank && d.matrix.column_count() > 0; ++k) {
    std::vector<std::array<double, 3>> g(texels), h(d.matrix.column_count());
    double gs = 0, hs = 0, energy = 0, norm2 = 0;
    for (int c = 0; c < 3; ++c) {
      for (int t = 0; t < texels; ++t) gs = std::max(gs, std::abs(g[t][c] = of.surface[c](start + t, k)));
      for (Eigen::Index j = 0; j < d.matrix.column_count(); ++j) hs = std::max(hs, std::abs(h[j][c] = of.view[c](j, k)));
      energy += of.view[c].col(k).cast<double>().squaredNorm();
      norm2 += of.norm[c] * of.norm[c];
    }
    const PictureFile gp = pics.add("step6-surface-" + S(k + 1), signed_texture_picture(g, Sz, gs, nonneg));
    const PictureFile hp = pics.add("step6-view-" + S(k + 1), grid_picture(h, N, hs, !nonneg));
    terms += figure_html("<div class=\"pair\">" + img_html(gp, std::max(2.0, std::floor(150.0 / Sz)), "surface map") +
                             img_html(hp, std::max(2.0, std::floor(150.0 / N)), "view map") + "</div>",
                         "<b>Term " + S(k + 1) + "</b>: surface map g<sub>" + S(k + 1) + "</sub> on triangle " +
                             S(d.triangle) + "'s rows (left) and view map h<sub>" + S(k + 1) + "</sub> (right, " + S(N) + "&times;" +
                             S(N) + ", y up); " + (nonneg ? "black is 0" : "mid grey is 0, lighter positive, darker negative") +
                             ", each scaled to its largest value. Share of ||F||&sup2;: " + num(norm2 > 0 ? energy / norm2 : 0, 3) + ".",
                         "CalcDecomp, second half: <code>factor_light_field</code> (<code>ref/factorization/</code>)");
  }
  std::string errors;
  for (int c = 0; c < 3; ++c) errors += (c ? ", " : "") + num(of.norm[c] > 0 ? of.error[c] / of.norm[c] : 0, 3);
  const std::string trace = svg_trace(d);
  std::string sv;
  for (Eigen::Index k = 0; k < std::min<Eigen::Index>(d.rank + 2, d.spectrum[1].size()); ++k)
    sv += (k ? ", " : "") + num(d.spectrum[1](k), 4);
  std::string work;
  for (std::size_t i = 0; i < d.worked.size(); ++i) work += worked(d.worked[i], i <= 1 || d.worked[i].rank == 1);
  return "<p class=\"intro\">Each channel of F<sub>" + S(d.vertex) + "</sub> is approximated by K = " + S(d.rank) +
         " products of a surface map (a column over the texels) and a view map (a column over the cells): F &asymp; "
         "g<sub>1</sub>h<sub>1</sub><sup>T</sup> + &hellip; + g<sub>K</sub>h<sub>K</sub><sup>T</sup>, by <b>" + d.method +
         "</b>. Relative error of this vertex's approximation (R, G, B): " + errors + ".</p><div class=\"figs\">" + terms +
         figure_html(svg_spectrum(d),
                     "<b>Singular values</b> of F<sub>" + S(d.vertex) + "</sub> per channel (log scale; shaded: the K kept). "
                     "G channel: " + sv + ". The error of the best rank-K approximation is the energy of the rest (Eckart&ndash;Young).",
                     "<code>factorize</code>, svd with the dense solver (<code>ref/factorization/factorization.h</code>)") +
         (trace.empty() ? "" : figure_html(trace, d.method == "nmf" ? "<b>NMF error by sweep</b> (HALS from an NNDSVD start, the "
                                               "pipeline's stopping rule)." : "<b>Power iteration</b>: each term's estimate of "
                                               "its singular value, iteration by iteration, then deflation.",
                                               "<code>factorize</code> with a trace, on this matrix")) +
         "</div><h3>By hand: the seed's &ldquo;good&rdquo; and &ldquo;bad&rdquo; matrices</h3><p class=\"intro\">The same "
         "method on two small matrices (<code>lfm factor FILE --method " + d.method + " --rank K --trace</code> prints "
         "every step). " + worked_sentence(d) + "</p><div class=\"work\">" + work + "</div>" + learner_html(d);
}

std::string step7(const ExplainData& d, Pictures& pics) {
  const double scale = std::max(1.0, 240.0 / d.crop[2]);
  const PictureFile truth = pics.add("step7-photograph", crop_picture(dim_outside(d.truth, d.mask), d.crop));
  std::string figs = figure_html(turn_set(pics, d, "step7-photograph", truth, scale, "photograph",
                                          [](const TurnedFrames&) { return static_cast<const ImageU8*>(nullptr); }),
                                 "<b>The photograph</b> of the page camera " + S(d.camera) + " (the ground truth), "
                                 "the neighbourhood bright.", "the capture");
  std::string rows;
  for (std::size_t i = 0; i < d.partitions.size(); ++i) {
    const PartitionRender& p = d.partitions[i];
    const PictureFile f = pics.add("step7-" + p.partition + "-" + S(p.rank), crop_picture(p.image, d.crop));
    figs += figure_html(turn_set(pics, d, "step7-" + p.partition + "-" + S(p.rank), f, scale, p.partition,
                                 [i](const TurnedFrames& t) { return &t.partitions[i]; }),
                        "<b>" + p.partition + ", K = " + S(p.rank) + "</b>: jumps between neighbouring pixels off from the "
                        "photograph's by " + num(p.seam_rmse, 3) + " (RMSE, 8-bit units) across triangle edges, " +
                            num(p.interior_rmse, 3) + " inside triangles.",
                        p.partition == "vertex-centred" ? "ResampleLF, CalcDecomp, TileToImage, the viewer (vertex-centred)"
                                                        : "the same stages with <code>--triangle-centred</code>");
    rows += "<tr><td>" + p.partition + "</td><td>" + S(p.rank) + "</td><td>" + num(p.seam_rmse, 3) + "</td><td>" +
            num(p.interior_rmse, 3) + "</td><td>" + S(static_cast<std::size_t>(p.seam_pairs)) + " / " +
            S(static_cast<std::size_t>(p.interior_pairs)) + "</td><td>" + num(p.psnr_db, 4) + "</td></tr>";
  }
  return "<p class=\"intro\">Triangle-centred, each triangle's light field is a matrix of its own, approximated on its own: "
         "two neighbours approximate their shared edge differently, and the edge shows, like flat shading. "
         "Vertex-centred, every texel is the sum of three vertex matrices blended by hat functions that are continuous "
         "across edges, like Gouraud shading (LFM paper, section 3.1, figure 3). The neighbourhood from the page camera, "
         "both ways; the seam is measured as in <code>lfm eval</code>: for 4-adjacent pixel pairs of the neighbourhood, the "
         "jump between them minus the photograph's, across edges and inside triangles." + turn_help(d) + "</p>" +
         turn_readout() + "<div class=\"figs\">" + figs +
         "</div><table class=\"numbers\"><tr><th>partition</th><th>K</th><th>seam RMSE</th><th>interior RMSE</th>"
         "<th>pairs across / inside</th><th>PSNR dB (neighbourhood)</th></tr>" + rows + "</table>";
}

std::string step8(const ExplainData& d, Pictures& pics) {
  const TriangleTexture& tex = d.texture();
  const int Sz = tex.size, slot = tex.slot_of(d.camera), n = tex.texels() * 3;
  const float* original = tex.texture(slot);
  std::vector<float> sum(n, 0.0f);
  std::string hats, parts;
  const double scale = std::max(2.0, std::floor(150.0 / Sz));
  const auto& T = d.in.mesh.triangles[d.triangle];
  for (int c = 0; c < 3; ++c) {
    const std::vector<float> part = weighted_texture(tex, slot, c);
    for (int k = 0; k < n; ++k) sum[k] += part[k];
    hats += figure_html(img_html(pics.add("step8-hat-" + S(c), hat_picture(c, Sz)), scale, "hat weight"),
                        "hat weight of corner " + S(c) + " (vertex " + S(T[c]) + "): 1 there, 0 on the far edge", "");
    parts += (c ? "<span class=\"eq\">+</span>" : "") +
             figure_html(img_html(pics.add("step8-part-" + S(c), texture_picture(part.data(), Sz)), scale, "part"),
                         "part of vertex " + S(T[c]) + ": hat &times; texture, the rows of this triangle in F<sub>" +
                             S(T[c]) + "</sub>", "");
  }
  double worst = 0;
  for (int k = 0; k < n; ++k) worst = std::max(worst, std::abs(double(sum[k]) - double(original[k])));
  return "<p class=\"intro\">Vertex-centred partitioning splits triangle " + S(d.triangle) + "'s texture (here in the page "
         "camera's view " + S(d.camera) + ") into three parts, one per corner, each weighted by that corner's hat "
         "function; the three weights of every texel sum to 1, so the parts sum back to the texture. Each part becomes "
         "rows of its vertex's matrix (step 5).</p><div class=\"figs\">" + hats + "</div><div class=\"figs\">" + parts +
         "<span class=\"eq\">=</span>" +
         figure_html(img_html(pics.add("step8-sum", texture_picture(sum.data(), Sz)), scale, "sum"),
                     "<b>their sum</b> (in float, as the rows are weighted)", "") +
         figure_html(img_html(pics.add("step8-original", texture_picture(original, Sz)), scale, "original"),
                     "<b>the original</b> texture", "") +
         "</div><p class=\"note\" id=\"hat-difference\" data-max=\"" + num(worst, 6) + "\">Largest difference between the "
         "sum and the original over the " + S(tex.texels()) + " texels and 3 channels: <b>" + num(worst, 3) + "</b> (" +
         num(worst * 255, 3) + " of one 8-bit step; the check stage allows 4 float epsilons relative).<span class=\"stage\">"
         "<code>weighted_texture</code> and the hat weights (<code>ref/resampling/decomposition.h</code>)</span></p>";
}

std::string step9(const ExplainData& d, Pictures& pics) {
  const double thumb = std::max(1.0, 150.0 / d.crop[2]), big = std::max(1.0, 240.0 / d.crop[2]);
  std::string frames;
  int term_passes = 0;
  for (std::size_t p = 0; p < d.passes.size(); ++p) {
    term_passes += p > 0;
    char name[32];
    std::snprintf(name, sizeof name, "step9-pass-%03zu", p);
    const PictureFile f = pics.add(name, crop_picture(d.passes[p].image, d.crop));
    frames += "<figure>" + img_html(f, thumb, "after pass " + S(p), "data-pass=\"" + S(p) + "\"", "pass-frame") +
              "<figcaption>after pass " + S(p) + ": " + html_escape(d.passes[p].label) + "</figcaption></figure>";
  }
  const ImageU8& final_image = d.passes.back().image;
  const PictureFile fin = pics.add("step9-final", crop_picture(final_image, d.crop));
  const PictureFile tru = pics.add("step9-photograph", crop_picture(d.truth, d.crop));
  const PictureFile seed = pics.add("step9-seed-form", crop_picture(d.seed_form, d.crop));
  const PictureFile diff = pics.add("step9-seed-difference", crop_picture(difference_picture(d.seed_form, final_image, 4), d.crop));
  const std::string what = d.bundle_is_input ? "the bundle's own pass plan (all of the object is shaded)"
                                             : "the pass plan of the region's bundle; only the neighbourhood is shaded, the "
                                               "rest of the mesh is drawn in the depth pre-pass, so it hides what it hides in "
                                               "the photograph";
  const int slots = d.bundle.slots;
  std::deque<ImageU8> turned_difference;  // the turned frames' |seed's - ours| x 4 (stable addresses)
  return "<p class=\"intro\">The viewer turns the bundle into " + S(d.passes.size()) + " passes of fixed-function "
         "texturing (" + what + "): a depth pre-pass, then for every term and slot (the triangle's " + S(slots) +
         " corners) the product of a surface atlas and a view atlas, MODULATE with the term's RGB_SCALE, blended ONE/ONE; "
         "the additions (pos&times;pos, neg&times;neg) of every term first, then the subtractions (pos&times;neg, neg&times;pos), "
         "because the framebuffer saturates after every pass. The framebuffer after each pass, from the page camera " +
         S(d.camera) + " with the exact profile:</p><div class=\"passes\" id=\"pass-frames\" data-passes=\"" + S(d.passes.size()) +
         "\">" + frames + "</div><h3>The result, the photograph, and the seed's formula</h3><p class=\"intro\">The frames after every pass are the "
         "page camera's; the final frame, the seed's formula and their difference below turn." + turn_help(d) + "</p>" + turn_readout() + "<div class=\"figs\">" +
         figure_html(turn_set(pics, d, "step9-final", fin, big, "final frame",
                              [](const TurnedFrames& t) { return &t.final_image; }), "<b>Ours</b>, after all " + S(d.passes.size()) + " passes (" +
                     S(term_passes) + " term passes): " + num(d.psnr_final, 4) + " dB PSNR against the photograph over the "
                     "neighbourhood's pixels.", "the viewer: <code>build_draw_list</code> (<code>ref/render/render.h</code>) "
                     "executed by <code>raster::execute</code>, pass by pass") +
         figure_html(turn_set(pics, d, "step9-photograph", tru, big, "photograph",
                              [](const TurnedFrames&) { return static_cast<const ImageU8*>(nullptr); }), "<b>The photograph</b> of camera " + S(d.camera) + " (the ground truth; "
                     "<code>lfm truth CASE --camera " + S(d.camera) + "</code> gives it byte for byte).", "the capture") +
         figure_html(turn_set(pics, d, "step9-seed-form", seed, big, "seed's formula",
                              [](const TurnedFrames& t) { return &t.seed_form; }), "<b>The seed's formula</b> g<sub>1</sub> + g<sub>1</sub>h<sub>1</sub> + "
                     "&hellip; + g<sub>K</sub>h<sub>K</sub>: the same passes, then term 1's surface atlas drawn alone "
                     "(texture 0, no view map) for every slot: " + num(d.psnr_seed, 4) + " dB.", "the same draw list plus "
                     "those passes, <code>raster::execute</code>") +
         figure_html(turn_set(pics, d, "step9-seed-difference", diff, big, "difference",
                              [&](const TurnedFrames& t) {
                                turned_difference.push_back(difference_picture(t.seed_form, t.final_image, 4));
                                return &turned_difference.back();
                              }), "|seed's &minus; ours| &times; 4: largest " + S(d.max_seed_diff) +
                     ", mean " + num(d.mean_seed_diff, 3) + " (8-bit units, neighbourhood pixels).", "") +
         "</div><p class=\"note\" id=\"seed-note\">What the reference renders: f &asymp; &Sigma;<sub>k=1..K</sub> "
         "g<sub>k</sub>&middot;h<sub>k</sub> for each of the triangle's three vertices (3K products per triangle, each "
         "split into its sign parts), the sum of the K products and nothing else. The seed (section 2.2.3) remarks that "
         "the original viewer's scheme &ldquo;is not quite right&rdquo; and that it really renders g<sub>1</sub> + "
         "g<sub>1</sub>&middot;h<sub>1</sub> + g<sub>2</sub>&middot;h<sub>2</sub> + &hellip; + g<sub>K</sub>&middot;"
         "h<sub>K</sub>. Read literally, that adds the first surface map once more without any view map: a "
         "view-independent layer on top of the approximation. Drawn here as the atlas stores g<sub>1</sub> (TileToImage "
         "scales each surface map so that both factors of a product use their 8 bits equally, which makes g<sub>1</sub> "
         "about the square root of the light field; with unit-norm surface maps the layer would be faint instead, but "
         "it is never part of f), it brightens every pixel (here by up to " +
         S(d.max_seed_diff) + " levels) and moves the result away from the photograph (" + num(d.psnr_final, 4) + " dB "
         "against " + num(d.psnr_seed, 4) + " dB). It would be right only for a factorization whose first view map is the "
         "constant 1 plus h<sub>1</sub>, which no method here computes.</p>";
}

}  // namespace

std::string explain_step_late(int step, const ExplainData& d, Pictures& pictures) {
  switch (step) {
    case 6: return step6(d, pictures);
    case 7: return step7(d, pictures);
    case 8: return step8(d, pictures);
    default: return step9(d, pictures);
  }
}

}  // namespace lfm
