// `lfm explain`: the page itself: header, the nine steps with their navigation, the "what to
// try" box, explain.json (the numbers the pictures show, for scripts and the test), written
// into a folder that replaces DIR whole.
#include "ref/base/files.h"
#include "ref/base/json_text.h"
#include "ref/explain/explain_steps.h"

#include <nlohmann/json.hpp>

#include <fstream>
#include <memory>
#include <stdexcept>

namespace lfm {

namespace fs = std::filesystem;

namespace {

const char* const kTitles[kExplainStepCount] = {
    "The light field's parameters", "The model, the triangle and its cameras", "Normalization",
    "The views", "The light field matrix", "Factorization",
    "Triangle-centred against vertex-centred", "Hat weights: one texture, three parts", "Rendering, pass by pass"};

std::string nav(int step, bool top) {
  auto link = [&](const char* go, int target, const char* label, bool enabled) {
    return std::string("<a href=\"#step-") + std::to_string(target) + "\" data-go=\"" + go + "\"" +
           (enabled ? "" : " class=\"disabled\" aria-disabled=\"true\"") + ">" + label + "</a>";
  };
  return std::string("<nav class=\"stepnav") + (top ? " top" : "") + "\">" + link("start", 1, "&laquo; Start", step > 1) +
         link("prev", std::max(1, step - 1), "&#x25C0; Previous", step > 1) +
         link("next", std::min(kExplainStepCount, step + 1), "Next &#x25B6;", step < kExplainStepCount) +
         "<span class=\"where\">step " + std::to_string(step) + " of " + std::to_string(kExplainStepCount) +
         " &middot; keys: &larr; &rarr; (Home: start)</span></nav>";
}

}  // namespace

std::string interpolation_name(ViewInterpolation v) {
  return v == ViewInterpolation::mls ? "a moving least-squares fit (MLS; a map of fewer than " + std::to_string(kMlsNeighbours) +
                                           " views keeps the Delaunay blend)"
                                     : "their Delaunay triangulation (the paper's blend)";
}

namespace {

// Where the settings above came from, and how they stand to lfm process's defaults.
std::string settings_source(const ExplainData& d) {
  const bool defaults = d.view_resolution == kProcessViewResolution && d.view_interpolation == kProcessViewInterpolation;
  std::string s = d.input_kind == "bundle" ? "Method, rank, view-map resolution and size classes are the bundle's manifest's; "
                                           : "Method and rank are the golden images' (svd, K = 3) unless given; ";
  s += defaults ? "the view maps' resolution and blend are <code>lfm process</code>'s defaults (a resolution per vertex, "
                  "the MLS fit; <code>--view-res</code>, <code>--view-interp</code> change them)."
                : "the view maps' resolution and blend are the ones asked for (<code>--view-res</code>, "
                  "<code>--view-interp</code>); <code>lfm process</code>'s defaults differ: view maps " +
                      view_resolution_label(kProcessViewResolution) + ", blended by " +
                      std::string(to_string(kProcessViewInterpolation)) + ".";
  return s;
}

// The resolution the page shows: one N, or per vertex with the shown vertex's own.
std::string resolution_text(const ExplainData& d) {
  const int n = d.map_resolution();
  if (d.view_resolution != kViewResolutionAuto) return view_resolution_label(d.view_resolution);
  return "per vertex</b> (each map at the resolution its views can fill; vertex " + std::to_string(d.vertex) + "'s: <b>" +
         std::to_string(n) + "&times;" + std::to_string(n) + "</b>)<b>";
}

std::string input_line(const ExplainData& d) {
  const std::string views = std::to_string(d.in.calibration.views.size());
  const CameraView& c0 = d.in.calibration.views.front();
  const std::string size = std::to_string(c0.width) + "&times;" + std::to_string(c0.height);
  std::string what = d.input_kind == "case"
                         ? "a case, captured by the emulated scanner: " + views + " photographs of " + size
                         : d.input_kind == "bundle"
                               ? "a bundle made by <code>lfm process</code>, with its capture (" + views +
                                     " photographs of " + size + ")"
                               : "a capture folder (" + views + " photographs of " + size + ")";
  std::string sizes;
  for (int s : d.sizes) sizes += (sizes.empty() ? "" : ", ") + std::to_string(s);
  std::string times;
  for (const auto& [name, s] : d.stage_seconds) times += (times.empty() ? "" : ", ") + name + " " + num(s, 2) + " s";
  return "Input: <code>" + html_escape(d.input) + "</code> (" + what + ") &middot; method <b>" + d.method +
         "</b>, K = <b>" + std::to_string(d.rank) + "</b> &middot; view maps <b>" + resolution_text(d) +
         "</b>, the views blended by <b>" + interpolation_name(d.view_interpolation) + "</b> &middot; size classes " + sizes +
         " &middot; exact raster profile. " + settings_source(d) + " Time: " + times + ".";
}

// The triangles this run prepared (--triangles), a page each: a link to every other page.
std::string prepared_html(const ExplainData& d) {
  if (d.pages.empty()) return "";
  std::string s = "<p class=\"prepared\">Triangles this run prepared (click one on the model in step 2, or here):";
  for (const auto& [t, file] : d.pages)
    s += t == d.triangle ? " <b>" + std::to_string(t) + "</b>"
                         : " <a href=\"" + html_escape(file) + "\" data-page=\"" + html_escape(file) + "\">" +
                               std::to_string(t) + "</a>";
  return s + "</p>";
}

std::string try_box(const ExplainData& d) {
  const std::string in = html_escape(d.input);
  std::string other = std::to_string(d.neighbourhood.front() == d.triangle ? d.neighbourhood.back() : d.neighbourhood.front());
  return "<aside id=\"try\"><h3>What to try</h3><ul>"
         "<li>Another triangle (here a neighbour of this one): <code>build/lfm explain " + in + " --triangle " + other +
         " --out explain-" + other + "</code>; the default is printed with the reason it was chosen.</li>"
         "<li>Another method: <code>--method nmf</code> (non-negative terms: no subtracting passes in step 9, an error "
         "curve in step 6) or <code>--method power</code> (the LFM paper's power iteration with deflation).</li>"
         "<li>The paper's view blend on one grid: <code>--view-interp delaunay --view-res 16</code> (step 4 then shows "
         "the Delaunay blend, every map 16&times;16).</li>"
         "<li>Another rank: <code>--rank 1</code> (one term: the triangle-centred seams of step 7 are clearest) or "
         "<code>--rank 4</code>.</li>"
         "<li>The small matrices of step 6 by hand: <code>build/lfm factor cases/matrices/bad.txt --method power "
         "--rank 2 --trace</code>.</li>"
         "<li>A bundle: <code>build/lfm process cases/cube.json --out cube-bundle</code>, then "
         "<code>build/lfm explain cube-bundle --out explain-cube</code> renders that bundle's own pass plan.</li>"
         "<li>Keys: &larr; &rarr; previous / next, Home the start; in steps 1, 2, 7 and 9 W S A D turn the model and = &minus; zoom (step 1's drawing and the frames of steps 7 and 9 from the directions this run drew them from). "
         "In step 5 move the mouse over the matrix, the texture or the view grid.</li></ul></aside>";
}

nlohmann::json numbers(const ExplainData& d) {
  using nlohmann::json;
  const TriangleTexture& tex = d.texture();
  json partitions = json::array();
  for (const PartitionRender& p : d.partitions)
    partitions.push_back({{"partition", p.partition}, {"rank", p.rank}, {"seam_rmse", p.seam_rmse},
                          {"interior_rmse", p.interior_rmse}, {"seam_pairs", p.seam_pairs},
                          {"interior_pairs", p.interior_pairs}, {"psnr_db", p.psnr_db}});
  json labels = json::array();
  for (const ExplainFrame& f : d.passes) labels.push_back(f.label);
  // Steps 7 and 9's directions (explain.h TurnedFrames), in steps of turn_step_deg.
  json turned = {{"turn_step_deg", kTurnStepDeg}, {"directions", json::array()}};
  for (const TurnedFrames& t : d.turned) turned["directions"].push_back({t.yaw, t.pitch});
  json stages = json::object();
  for (const auto& [n, s] : d.stage_seconds) stages[n] = s;
  const ViewMap& m = d.lf.view_maps[d.vertex];
  json pages = json::array();
  for (const auto& [t, file] : d.pages) pages.push_back({{"triangle", t}, {"page", file}});
  return {{"format", "lfm-explain 1"}, {"page", d.page_file}, {"pages", pages},
          {"input", d.input}, {"input_kind", d.input_kind}, {"name", d.name},
          {"method", d.method}, {"rank", d.rank}, {"view_resolution", d.view_resolution},
          {"view_interpolation", std::string(to_string(d.view_interpolation))}, {"sizes", d.sizes},
          {"views", d.vis.views}, {"triangles", d.in.mesh.triangles.size()},
          {"triangle", d.triangle}, {"default_triangle", d.default_triangle}, {"why", d.why},
          {"triangle_views", d.vis.views_of_triangle(d.triangle).size()},
          {"size_class", tex.size}, {"longest_edge_px", tex.longest_edge_px}, {"largest_view", tex.largest_view},
          {"corner", d.corner}, {"vertex", d.vertex},
          {"texel", {{"index", d.texel}, {"i", d.texel_i}, {"j", d.texel_j}}},
          {"camera", d.camera}, {"camera_sees_neighbourhood", d.camera_sees_neighbourhood},
          {"neighbourhood", d.neighbourhood}, {"region_triangles", d.region.size()},
          {"view_map", {{"views", m.views.size()}, {"fallback", std::string(to_string(m.fallback))},
                        {"duplicate_views", m.duplicate_views}, {"cells", m.cells.size()},
                        {"cells_inside_hull", m.cells_inside_hull}, {"cells_outside_hull", m.cells_outside_hull},
                        {"cells_mls", m.cells_mls}}},
          {"matrix", {{"owner", d.matrix.owner}, {"rows", d.matrix.row_count()}, {"columns", d.matrix.column_count()},
                      {"row", d.row}, {"column", d.column}, {"cell", d.matrix.columns[d.column]},
                      {"row_triangle", d.region[d.matrix.rows[d.row].triangle]}, {"row_texel", d.matrix.rows[d.row].texel}}},
          {"passes", d.passes.size()}, {"pass_labels", labels}, {"bundle_is_input", d.bundle_is_input},
          {"psnr_final_db", d.psnr_final}, {"psnr_seed_db", d.psnr_seed},
          {"max_seed_difference", d.max_seed_diff}, {"mean_seed_difference", d.mean_seed_diff},
          {"partitions", partitions}, {"crop", d.crop}, {"turned", turned}, {"stage_seconds", stages}};
}

// The factorization module inline (one self-contained page); emscripten's output never holds
// "</script", which would end the element early: refused here rather than written broken.
std::string module_script(std::string_view module) {
  if (module.empty()) return "";
  if (module.find("</script") != std::string_view::npos)
    throw std::runtime_error("the factorization module holds \"</script\": it cannot be inlined");
  return "<script id=\"lm-module\">" + std::string(module) + "</script>\n";
}

std::string document(const ExplainData& d, Pictures& pictures) {
  std::string sections;
  for (int s = 1; s <= kExplainStepCount; ++s) {
    const std::string body = s <= 5 ? explain_step_early(s, d, pictures) : explain_step_late(s, d, pictures);
    sections += "<section class=\"step\" id=\"step-" + std::to_string(s) + "\" data-step=\"" + std::to_string(s) +
                "\"><h2><span class=\"num\">Step " + std::to_string(s) + " of 9</span>" + kTitles[s - 1] + "</h2>" +
                nav(s, true) + body + nav(s, false) + "</section>\n";
  }
  std::string bar;
  for (int s = 1; s <= kExplainStepCount; ++s)
    bar += "<a href=\"#step-" + std::to_string(s) + "\" data-go=\"" + std::to_string(s) + "\" data-step=\"" +
           std::to_string(s) + "\">" + std::to_string(s) + " " + kTitles[s - 1] + "</a>";
  const std::string name = html_escape(d.name);
  return "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
         "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
         "<title>lfm explain: " + name + ", triangle " + std::to_string(d.triangle) + "</title><style>" + kExplainCss +
         "</style></head><body>\n<header><h1>Light Field Mapping, step by step: " + name + ", triangle " +
         std::to_string(d.triangle) + "</h1><p class=\"lead\">What the stages of <code>lfm</code> (Chen, Bouguet, Chu, "
         "Grzeszczuk, <i>Light Field Mapping</i>, SIGGRAPH 2002) did at one triangle, in the order the data flows: every "
         "picture is an intermediate result of a real run, drawn from that stage's numbers. Triangle " +
         std::to_string(d.triangle) + ": " + html_escape(d.why) + ".</p><p class=\"settings\">" + input_line(d) +
         "</p>" + prepared_html(d) + "<nav id=\"stepbar\">" + bar +
         "</nav></header>\n<main>\n" + sections + "</main>\n" + try_box(d) +
         "\n<script type=\"application/json\" id=\"mesh-data\">" + mesh_json(d) + "</script>\n<script>" +
         kExplainScript + "</script>\n" + module_script(d.factor_module) + "<script>" + kLearnerScript +
         "</script>\n</body></html>\n";
}

// The output rule of an explain page's folder (raster/atomic_file.h): recognised by its
// content (explain.json, or the error page), so it carries no marker.
const OutputFolderRule& explain_folder_rule() {
  static const OutputFolderRule rule{"an lfm explain page", [](const fs::path& dir) -> std::string {
    if (fs::exists(dir / kExplainDataFile)) return "";
    if (fs::exists(dir / "index.html") && !fs::exists(dir / "img")) {
      // An error page written earlier (write_explain_error_page): it holds nothing else.
      std::ifstream in(dir / "index.html");
      std::string head(200, '\0');
      in.read(head.data(), static_cast<std::streamsize>(head.size()));
      if (head.find("lfm explain: no page") != std::string::npos) return "";
    }
    return "it is not empty and holds no earlier lfm explain page (no " + std::string(kExplainDataFile) + ")";
  }};
  return rule;
}

}  // namespace

const char* explain_step_title(int step) { return kTitles[step - 1]; }

void check_explain_out(const fs::path& dir) { check_output_folder(dir, explain_folder_rule()); }

namespace {

// The pages of one run into one folder (the first is index.html with explain.json).
void write_pages(const std::vector<const ExplainData*>& all, const fs::path& dir) {
  Temporary staging(dir, explain_folder_rule());
  for (const ExplainData* d : all) {
    const bool first = d == all.front();
    const std::string stem = first ? "" : "triangle-" + std::to_string(d->triangle);
    Pictures pictures(staging.path(), stem);
    write_file_atomic(staging.path() / d->page_file, document(*d, pictures));
    write_file_atomic(staging.path() / (first ? std::string(kExplainDataFile) : stem + ".json"),
                      lfm::json_text(numbers(*d), 2) + "\n");
  }
  staging.commit();
}

}  // namespace

void write_explain_page(const ExplainData& d, const fs::path& dir) { write_pages({&d}, dir); }

void write_explain_pages(const std::vector<ExplainData>& pages, const fs::path& dir) {
  std::vector<const ExplainData*> all;
  for (const ExplainData& d : pages) all.push_back(&d);
  write_pages(all, dir);
}

bool write_explain_error_page(const std::string& message, const fs::path& dir) {
  if (!output_folder_problem(dir, explain_folder_rule()).empty()) return false;
  std::unique_ptr<Temporary> made;
  try {
    made = std::make_unique<Temporary>(dir, explain_folder_rule());
  } catch (const std::runtime_error&) {
    return false;  // locked by another run: the error page is not worth a second error
  }
  Temporary& staging = *made;
  write_file_atomic(staging.path() / "index.html",
                    "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>lfm explain: no page</title>"
                    "<style>body{font:16px/1.5 system-ui,sans-serif;margin:40px;max-width:900px}"
                    "pre{white-space:pre-wrap;background:#fff3f0;border:1px solid #e0a090;padding:12px}</style></head>"
                    "<body><h1>lfm explain: no page</h1><p>The last run of <code>lfm explain</code> into this folder "
                    "could not make a page. What is missing, and how to make it:</p><pre id=\"error\">" +
                        html_escape(message) + "</pre></body></html>\n");
  staging.commit();
  return true;
}

}  // namespace lfm
