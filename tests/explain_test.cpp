// lfm explain (issue 13): the page for the cube and the bunny, opened in headless Chromium
// (Debian's `chromium`, installed by build.sh): every step present, every image loaded, the
// navigation through every step and back, a screenshot of each step; the pictures checked
// against the numbers the stages report (the matrix picture's size is the matrix's rows x
// columns, the highlighted row is the texel the caption names, the pass frames are the pass
// plan's passes); and damaged bundles answered with what is missing and how to make it.
#include "ref/base/files.h"
#include "ref/base/image_io.h"
#include "ref/bundle/bundle.h"
#include "ref/pipeline/pipeline.h"
#include "ref/resampling/decomposition.h"
#include "ref/resampling/view_resampling.h"
#include "ref/explain/explain.h"
#include "ref/explain/explain_steps.h"

#include "chromium.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <regex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kOut = fs::path(LFM_BINARY_DIR) / "explain-test";
const std::string kSource = LFM_SOURCE_DIR;

struct Run {
  int status = -1;
  std::string out;  // stdout and stderr together
};
Run run(const std::string& command) {
  Run r;
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  REQUIRE(p != nullptr);
  std::array<char, 4096> buf{};
  while (std::size_t n = std::fread(buf.data(), 1, buf.size(), p)) r.out.append(buf.data(), n);
  const int w = pclose(p);
  r.status = WIFEXITED(w) ? WEXITSTATUS(w) : -1;
  return r;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Headless Chromium (tests/chromium.h: the flags ../shared/FACTS.md gives).
Run chromium(const std::string& args) {
  Run r;
  r.out = lfm::test::run_chromium("--virtual-time-budget=8000 " + args, "", &r.status);
  return r;
}

// The script the test injects into a copy of the page: it reads the page's state, drives the
// navigation through the page's own links and keys, and leaves its findings in the DOM.
const char* const kProbe = R"js(<script>
window.addEventListener('load', function () {
  function cur() { var c = document.querySelectorAll('section.step.current'); return c.length === 1 ? +c[0].dataset.step : -c.length; }
  function shown() { return Array.prototype.filter.call(document.querySelectorAll('section.step'), function (s) { return getComputedStyle(s).display !== 'none'; }).length; }
  function key(k) { document.dispatchEvent(new KeyboardEvent('keydown', { key: k, bubbles: true })); }
  function click(sel) { var a = document.querySelector('section.step.current ' + sel); if (a) a.click(); }
  var r = { steps: [], images: [], forward: [], back: [], other: [], shown: [] };
  document.querySelectorAll('section.step').forEach(function (s) { r.steps.push(+s.dataset.step); });
  document.querySelectorAll('img').forEach(function (i) { r.images.push([i.getAttribute('src'), i.naturalWidth, i.naturalHeight, i.complete ? 1 : 0]); });
  r.forward.push(cur()); r.shown.push(shown());
  for (var k = 0; k < 9; ++k) { key('ArrowRight'); r.forward.push(cur()); r.shown.push(shown()); }
  for (var k = 0; k < 9; ++k) { click('a[data-go=prev]'); r.back.push(cur()); }
  click('a[data-go=next]'); r.other.push(cur());
  click('a[data-go=next]'); r.other.push(cur());
  key('ArrowLeft'); r.other.push(cur());
  document.querySelector('#stepbar a[data-step="7"]').click(); r.other.push(cur());
  click('a[data-go=start]'); r.other.push(cur());
  key('End'); key('Home'); r.other.push(cur());
  var m = document.getElementById('matrix'), f = document.getElementById('matrix-figure');
  r.matrix = [m.naturalWidth, m.naturalHeight, +m.dataset.cols, +m.dataset.rows];
  r.highlight = [+document.getElementById('mx-row').getAttribute('data-row'), +f.dataset.row, +f.dataset.texel, +f.dataset.triangle];
  r.caption = f.querySelector('figcaption').textContent;
  // Step 2: W S A D and = turn and zoom the wireframe (the script redraws it).
  window.lfmExplain.show(2);
  var before = document.getElementById('wf-edges').getAttribute('d'), vb = document.getElementById('wireframe').getAttribute('viewBox');
  var rig = document.getElementById('rig-mesh').getAttribute('d');
  var frame = +document.getElementById('wf-overview-frame').getAttribute('width');
  key('d'); key('w'); key('=');
  var frame2 = +document.getElementById('wf-overview-frame').getAttribute('width');
  r.wire = [before !== document.getElementById('wf-edges').getAttribute('d'), vb !== document.getElementById('wireframe').getAttribute('viewBox'),
            rig !== document.getElementById('rig-mesh').getAttribute('d'),
            // the overview: the view's frame zoomed with the view (= is 1.25)
            Math.abs(frame / frame2 - 1.25) < 0.01];
  // Step 1: the keys turn and zoom the drawing (one direction shown at a time).
  window.lfmExplain.show(1);
  function diagram() { var s = document.querySelectorAll('#step-1 svg.diagram:not(.off)'); return s.length === 1 && s[0].getBoundingClientRect().width > 0 ? [+s[0].dataset.yaw, +s[0].dataset.pitch, s[0].getAttribute('viewBox')] : [s.length]; }
  r.diagram = [diagram()];
  key('d'); key('d'); key('w'); r.diagram.push(diagram());
  key('a'); key('s'); key('s'); key('='); r.diagram.push(diagram());
  // Step 5: pointing at the matrix moves the highlight to the row and column under the pointer.
  window.lfmExplain.show(5);
  var box = document.getElementById('matrix-box').getBoundingClientRect();
  document.getElementById('matrix-box').dispatchEvent(new MouseEvent('mousemove', { bubbles: true,
    clientX: box.left + box.width * 0.3, clientY: box.top + box.height * 0.6 }));
  r.hover = [+document.getElementById('mx-row').getAttribute('data-row'), +document.getElementById('mx-col').getAttribute('data-col'),
             document.getElementById('mx-readout').textContent.split('\n')[0]];
  // Steps 7 and 9: W S A D show every picture from the next direction the run rendered (one
  // frame of each picture at a time; the photograph's note where the rig has none), = enlarges;
  // the two steps share the direction.
  function turned(step) {
    var out = [];
    document.querySelectorAll('#step-' + step + ' .turnset').forEach(function (s) {
      var on = Array.prototype.filter.call(s.querySelectorAll('img.turn, .turn-none'), function (e) { return getComputedStyle(e).display !== 'none'; });
      if (on.length !== 1) { out.push([on.length]); return; }
      var e = on[0], w = Math.round(e.getBoundingClientRect().width);
      out.push(e.tagName === 'IMG' ? [+e.dataset.yaw, +e.dataset.pitch, e.naturalWidth, w, e.getAttribute('src')] : ['none', w]);
    });
    return out;
  }
  function readout(step) { return document.querySelector('#step-' + step + ' .turn-readout').textContent; }
  window.lfmExplain.show(7);
  r.turn = [turned(7)];
  key('d'); key('d'); key('d'); key('w'); r.turn.push(turned(7)); r.readout = [readout(7)];
  key('='); r.turn.push(turned(7));
  window.lfmExplain.show(9); r.turn.push(turned(9));
  key('a'); key('a'); key('a'); key('a'); key('a'); key('s'); key('s'); key('s'); r.turn.push(turned(9));
  key('d'); key('d'); key('w'); key('-'); r.turn.push(turned(9)); r.readout.push(readout(9));
  window.lfmExplain.show(1);
  r.errors = window.__errors;
  r.passes = [document.querySelectorAll('img.pass-frame').length, +document.getElementById('pass-frames').dataset.passes];
  var pre = document.createElement('pre');
  pre.id = 'probe';
  pre.textContent = JSON.stringify(r);
  document.body.appendChild(pre);
});
</script>)js";

json probe(const fs::path& page, const char* script = kProbe, const std::string& file = "index.html") {
  std::string html = read_text(page / file);
  REQUIRE(html.find("</body>") != std::string::npos);
  html.insert(html.rfind("</body>"), script);
  // Errors anywhere in the page's script are collected from the start.
  html.insert(html.find("<head>") + 6, "<script>window.__errors=[];window.addEventListener('error',"
                                       "function(e){window.__errors.push(String(e.message));});</script>");
  lfm::write_file_atomic(page / "probe.html", html);
  const Run r = chromium("--dump-dom file://" + fs::absolute(page / "probe.html").string());
  fs::remove(page / "probe.html");
  const std::smatch m = [&] {
    std::smatch s;
    std::regex_search(r.out, s, std::regex("<pre id=\"probe\">([^<]*)</pre>"));
    return s;
  }();
  INFO(r.out.substr(0, 2000));
  REQUIRE(m.size() == 2);
  std::string text = m[1];
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"&quot;", "\""}, {"&lt;", "<"}, {"&gt;", ">"}, {"&amp;", "&"}})
    for (std::size_t p = text.find(from); p != std::string::npos; p = text.find(from, p + 1)) text.replace(p, from.size(), to);
  return json::parse(text);
}

// Steps 7 and 9 turned by the keys (kProbe's r.turn): each picture shows one frame, the one of
// the direction the keys reached (clamped to the directions in explain.json), loaded, under
// its own file; the photograph's note where the rig has no photograph; = and - resize.
void check_turns(const fs::path& page, const json& numbers, const json& r) {
  std::vector<std::array<int, 2>> dirs;
  for (const json& d : numbers["turned"]["directions"]) dirs.push_back({d[0].get<int>(), d[1].get<int>()});
  REQUIRE(dirs.size() == static_cast<std::size_t>((2 * lfm::kTurnYawSteps + 1) * (2 * lfm::kTurnPitchSteps + 1) - 1));
  const int Y = lfm::kTurnYawSteps, P = lfm::kTurnPitchSteps;
  // Expected direction at each record: start, d d d w, =, step 9, a x5 s x3, d d w -.
  const std::array<std::array<int, 2>, 6> want = {{{0, 0}, {Y, -1}, {Y, -1}, {Y, -1}, {-Y, P}, {2 - Y, P - 1}}};
  REQUIRE(r["turn"].size() == want.size());
  std::vector<double> base_width;
  for (std::size_t k = 0; k < want.size(); ++k) {
    const json& sets = r["turn"][k];
    INFO("record " << k << ": " << sets.dump());
    REQUIRE(sets.size() >= 4);
    for (std::size_t i = 0; i < sets.size(); ++i) {
      const json& e = sets[i];
      REQUIRE(e.size() >= 2);
      const bool centre = want[k][0] == 0 && want[k][1] == 0;
      if (e[0] == "none") {  // the photograph, turned
        CHECK_FALSE(centre);
        CHECK(e[1].get<int>() > 0);
        continue;
      }
      CHECK(e[0].get<int>() == want[k][0]);
      CHECK(e[1].get<int>() == want[k][1]);
      CHECK(e[2].get<int>() > 0);  // loaded
      const std::string src = e[4];
      CHECK(fs::exists(page / src));
      const std::string suffix = "-y" + std::to_string(want[k][0]) + "p" + std::to_string(want[k][1]) + ".png";
      CHECK((centre ? src.find("-y") == std::string::npos : src.size() > suffix.size() &&
                                                              src.compare(src.size() - suffix.size(), suffix.size(), suffix) == 0));
    }
  }
  // The photograph shows no turned frame: its note, in both steps; every other picture turns.
  CHECK(r["turn"][1][0][0] == "none");
  CHECK(r["turn"][3][1][0] == "none");
  // = enlarges by 1.25 and - undoes it (a picture's width, within a pixel of rounding).
  const double w0 = r["turn"][1][1][3].get<double>(), w1 = r["turn"][2][1][3].get<double>();
  CHECK(std::abs(w1 - w0 * 1.25) <= 1.5);
  const double w3 = r["turn"][3][0][3].get<double>(), w5 = r["turn"][5][0][3].get<double>();
  CHECK(std::abs(w3 - w5 * 1.25) <= 1.5);
  CHECK(r["readout"][0].get<std::string>().find("turned " + std::to_string(static_cast<int>(Y * lfm::kTurnStepDeg)) + "\u00b0") !=
        std::string::npos);
}

// Every browser check of issue 13 on one page; returns nothing, fails where the page is wrong.
void check_page(const fs::path& page, const std::string& name) {
  const json numbers = json::parse(read_text(page / lfm::kExplainDataFile));
  const json r = probe(page);
  CHECK(r["steps"] == json({1, 2, 3, 4, 5, 6, 7, 8, 9}));
  // Every image loads (no broken image), and there are many.
  CHECK(r["images"].size() > 30);
  for (const json& img : r["images"]) {
    INFO("image " << img.dump());
    CHECK(img[1].get<int>() > 0);
    CHECK(img[2].get<int>() > 0);
    CHECK(img[3].get<int>() == 1);
  }
  // Navigation: the arrow keys reach every step (and stop at the last), Previous goes back to
  // the first, Next, the step bar and Start go where they say; one step shown at a time.
  CHECK(r["forward"] == json({1, 2, 3, 4, 5, 6, 7, 8, 9, 9}));
  CHECK(r["shown"] == json({1, 1, 1, 1, 1, 1, 1, 1, 1, 1}));
  CHECK(r["back"] == json({8, 7, 6, 5, 4, 3, 2, 1, 1}));
  CHECK(r["other"] == json({2, 3, 2, 7, 1, 1}));
  CHECK(r["errors"] == json::array());
  CHECK(r["wire"] == json({true, true, true, true}));
  CHECK(r["diagram"] == json::parse(R"([[0, 0, "0 0 600 420"], [2, 1, "0.0 0.0 600.0 420.0"], [1, -1, "60.0 42.0 480.0 336.0"]])"));
  // Hovering: the point at 30% of the width and 60% of the height of the matrix picture.
  const json& mxs = numbers["matrix"];
  const int hover_row = static_cast<int>(0.6 * mxs["rows"].get<int>()), hover_col = static_cast<int>(0.3 * mxs["columns"].get<int>());
  CHECK(std::abs(r["hover"][0].get<int>() - hover_row) <= 1);
  CHECK(std::abs(r["hover"][1].get<int>() - hover_col) <= 1);
  CHECK(r["hover"][2].get<std::string>().rfind("row " + std::to_string(r["hover"][0].get<int>()) + ": triangle ", 0) == 0);
  // The matrix picture is the matrix: columns x rows pixels, the stage's sizes.
  const json& mx = numbers["matrix"];
  CHECK(r["matrix"] == json({mx["columns"], mx["rows"], mx["columns"], mx["rows"]}));
  // The highlighted row is the texel the caption names.
  CHECK(r["highlight"] == json({mx["row"], mx["row"], mx["row_texel"], mx["row_triangle"]}));
  const std::string caption = r["caption"];
  const std::string named = "row " + std::to_string(mx["row"].get<int>()) + " = texel (" +
                            std::to_string(numbers["texel"]["i"].get<int>()) + ", " +
                            std::to_string(numbers["texel"]["j"].get<int>()) + ") of triangle " +
                            std::to_string(numbers["triangle"].get<int>());
  INFO(caption);
  CHECK(caption.find(named) != std::string::npos);
  CHECK(numbers["texel"]["index"] == mx["row_texel"]);
  // One frame per pass of the plan.
  CHECK(r["passes"] == json({numbers["passes"], numbers["passes"]}));
  check_turns(page, numbers, r);
  // A screenshot of each step (the README shows two of them).
  const fs::path shots = kOut / "screenshots";
  fs::create_directories(shots);
  for (int s = 1; s <= 9; ++s) {
    const fs::path png = shots / (name + "-step-" + std::to_string(s) + ".png");
    fs::remove(png);
    chromium("--screenshot=" + png.string() + " --window-size=1200,900 'file://" +
             fs::absolute(page / "index.html").string() + "?step=" + std::to_string(s) + "'");
    INFO(png);
    REQUIRE(fs::exists(png));
    const lfm::Image img = lfm::read_image(png.string());
    CHECK(img.width == 1200);
    // Not blank: the step's pictures make many distinct grey levels.
    std::array<int, 256> seen{};
    for (std::size_t p = 0; p < img.pixels.size(); p += img.channels) ++seen[static_cast<int>(img.pixels[p] * 255 + 0.5)];
    int levels = 0;
    for (int c : seen) levels += c > 0;
    CHECK(levels > 60);
  }
}

lfm::ExplainOptions options(const std::string& input) {
  lfm::ExplainOptions o;
  o.input = input;
  o.matrices_dir = kSource + "/cases/matrices";
  o.threads = 2;
  return o;
}

}  // namespace

TEST_CASE("explain on the cube: the region matrix equals the whole mesh matrix bit for bit and the page shows it") {
  const lfm::ExplainData d = lfm::explain_prepare(options(kSource + "/cases/cube.json"));
  fs::create_directories(kOut);
  lfm::write_explain_page(d, kOut / "cube");
  // Steps 7 and 9 turned: each turned camera is the page camera turned about T's centroid (the
  // centroid stays at its pixel and at its distance, the camera moves by the turn's angle), and
  // its frames differ from the page camera's. The final frame is the vertex-centred K render
  // (explain_render.cpp reuses it): the page camera's two pictures are the same bytes.
  {
    const auto& T = d.in.mesh.triangles[d.triangle];
    const Eigen::Vector3d o = (d.in.mesh.vertices[T[0]] + d.in.mesh.vertices[T[1]] + d.in.mesh.vertices[T[2]]) / 3.0;
    const lfm::CameraView& page_cam = d.in.calibration.views[d.camera];
    REQUIRE(d.turned.size() == 14);
    for (const lfm::TurnedFrames& t : d.turned) {
      const lfm::CameraView c = lfm::turned_camera(d, t.yaw, t.pitch);
      INFO("yaw " << t.yaw << " pitch " << t.pitch);
      CHECK((*c.project(o) - *page_cam.project(o)).norm() < 1e-9);
      CHECK(std::abs((c.center() - o).norm() - (page_cam.center() - o).norm()) < 1e-9);
      const double step = lfm::kTurnStepDeg * M_PI / 180;
      const Eigen::Vector3d a = c.center() - o, b = page_cam.center() - o;
      const double angle = std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0));
      CHECK(angle > 0);
      CHECK(angle <= (std::abs(t.yaw) + std::abs(t.pitch)) * step + 1e-9);
      if (t.pitch == 0) {  // a yaw alone turns about the page camera's vertical axis by yaw steps
        const Eigen::Vector3d up = page_cam.R.transpose() * Eigen::Vector3d::UnitY();
        CHECK(std::abs(a.dot(up) - b.dot(up)) < 1e-9);
        const Eigen::Vector3d pa = a - a.dot(up) * up, pb = b - b.dot(up) * up;
        CHECK(std::abs(std::acos(std::clamp(pa.normalized().dot(pb.normalized()), -1.0, 1.0)) - std::abs(t.yaw) * step) < 1e-9);
      }
      REQUIRE(t.partitions.size() == d.partitions.size());
      const lfm::ImageU8 centre = lfm::crop_picture(d.partitions.back().image, d.crop);
      CHECK(t.partitions.back().pixels != centre.pixels);
    }
    CHECK(read_text(kOut / "cube" / "img" / "step9-final.png") == read_text(kOut / "cube" / "img" / "step7-vertex-centred-3.png"));
  }
  // The same stages on the whole mesh (what lfm process runs).
  lfm::Temporary capture(kOut / "cube-capture");
  const lfm::PipelineInput in = lfm::read_input(kSource + "/cases/cube.json", capture.path(), 2, false);
  lfm::ProcessOptions po;
  po.resample.threads = 2;
  po.resample.view_resolution = d.view_resolution;  // explain's defaults: lfm process's (explain.h)
  po.resample.view_interpolation = d.view_interpolation;
  CHECK(d.view_resolution == lfm::kProcessViewResolution);
  CHECK(d.view_interpolation == lfm::kProcessViewInterpolation);
  po.factor.rank = d.rank;
  lfm::ResampledLightField lf = lfm::resample_input(in, po.resample);
  const lfm::LightFieldMatrix whole = lfm::light_field_matrix(lf, d.vertex);
  REQUIRE(whole.row_count() == d.matrix.row_count());
  REQUIRE(whole.column_count() == d.matrix.column_count());
  CHECK(whole.columns == d.matrix.columns);
  for (Eigen::Index r = 0; r < whole.row_count(); ++r) {
    CHECK(whole.rows[r].triangle == d.region[d.matrix.rows[r].triangle]);
    CHECK(whole.rows[r].texel == d.matrix.rows[r].texel);
  }
  for (int c = 0; c < 3; ++c) CHECK((whole.channel[c].array() == d.matrix.channel[c].array()).all());
  const std::vector<lfm::MatrixRow> rows = lfm::matrix_rows(lf, d.vertex);
  CHECK(rows[d.row].triangle == d.triangle);
  CHECK(rows[d.row].texel == d.texel);
  // The pass plan of the whole mesh's bundle has as many passes as the frames shown.
  const lfm::Bundle b = lfm::bundle_light_field(lf, in, po);
  CHECK(b.passes.size() == d.passes.size());
  check_page(kOut / "cube", "cube");
}

TEST_CASE("explain on the bunny: lfm explain CASE prints its choice and writes a complete page") {
  fs::create_directories(kOut);
  const Run r = run(std::string(LFM_EXE) + " explain " + kSource + "/cases/bunny.json --out " +
                    (kOut / "bunny").string() + " --threads 2");
  INFO(r.out);
  REQUIRE(r.status == 0);
  CHECK(r.out.find("(default): seen fully unoccluded by") != std::string::npos);
  const json numbers = json::parse(read_text(kOut / "bunny" / lfm::kExplainDataFile));
  CHECK(numbers["default_triangle"] == true);
  CHECK(numbers["size_class"] == 32);  // the largest class holding 1% of the bunny's triangles
  CHECK(numbers["view_map"]["fallback"] == "delaunay");
  // At explain's defaults the page is the pipeline's (lfm process): a resolution per vertex and
  // the MLS fit, named in the header and shown in step 4 with the Delaunay triangulation beside it.
  CHECK(numbers["view_resolution"] == lfm::kViewResolutionAuto);
  CHECK(numbers["view_interpolation"] == "mls");
  CHECK(numbers["view_map"]["cells_mls"].get<int>() > 0);
  const std::string html = read_text(kOut / "bunny" / "index.html");
  for (const char* says : {"view maps <b>per vertex</b>", "the views blended by <b>a moving least-squares fit (MLS",
                           "<code>lfm process</code>'s defaults (a resolution per vertex, the MLS fit",
                           "is this vertex's own</b> (a resolution per vertex)", "<b>3. The fitted view map</b>",
                           "<b>2. Their Delaunay triangulation</b>", "class=\"edge\""}) {
    INFO(says);
    CHECK(html.find(says) != std::string::npos);
  }
  check_page(kOut / "bunny", "bunny");
}

TEST_CASE("explain with --view-interp delaunay --view-res 16 names the paper's blend and the grid") {
  fs::create_directories(kOut);
  const fs::path page = kOut / "cube-delaunay-16";
  const Run r = run(std::string(LFM_EXE) + " explain " + kSource + "/cases/cube.json --view-interp delaunay --view-res 16 --out " +
                    page.string() + " --threads 2");
  INFO(r.out);
  REQUIRE(r.status == 0);
  const json numbers = json::parse(read_text(page / lfm::kExplainDataFile));
  CHECK(numbers["view_resolution"] == 16);
  CHECK(numbers["view_interpolation"] == "delaunay");
  const std::string html = read_text(page / "index.html");
  for (const char* says : {"view maps <b>16x16</b>", "the views blended by <b>their Delaunay triangulation (the paper's blend)",
                           "<code>lfm process</code>'s defaults differ: view maps per vertex, blended by mls"}) {
    INFO(says);
    CHECK(html.find(says) != std::string::npos);
  }
  CHECK(html.find("moving least-squares fit (MLS") == std::string::npos);
  CHECK(html.find("is this vertex's own") == std::string::npos);
}

namespace {

// Clicks on step 2's wireframe: a prepared triangle, an unprepared one, and the header's link;
// the page's navigate() is replaced to record where each would go.
const char* const kClickProbe = R"js(<script>
window.addEventListener('load', function () {
  var r = { went: [], note: '' }, e = window.lfmExplain, m = JSON.parse(document.getElementById('mesh-data').textContent);
  e.navigate = function (url) { r.went.push(url); };
  e.show(2);
  function clickTriangle(t) {
    document.getElementById('wireframe').scrollIntoView({ block: 'center' });
    var c = e.triangleCentre(t);
    if (!c) return false;
    var el = document.elementFromPoint(c[0], c[1]);  // what the pointer is over: the wireframe's drawing
    if (!el || !el.closest('#wireframe')) return false;
    el.dispatchEvent(new MouseEvent('click', { bubbles: true, clientX: c[0], clientY: c[1] }));
    return true;
  }
  r.target = +Object.keys(m.pages)[0];
  r.clicked = clickTriangle(r.target);
  r.picked = e.pick(0, 0);
  // An unprepared triangle facing the camera.
  for (var t = 0; t < m.t.length; ++t)
    if (t !== m.T && !m.pages[String(t)] && e.triangleCentre(t)) { r.other = t; clickTriangle(t); break; }
  r.note = document.getElementById('wf-pick').textContent;
  e.show(5);
  document.querySelector('.prepared a[data-page]').click();
  r.errors = window.__errors;
  var pre = document.createElement('pre');
  pre.id = 'probe';
  pre.textContent = JSON.stringify(r);
  document.body.appendChild(pre);
});
</script>)js";

// A screenshot of step `step` of PAGE/FILE with the header's run times and the prepared
// triangles' links hidden (they differ between a run of several triangles and a run of one).
lfm::Image step_shot(const fs::path& page, const std::string& file, int step, const std::string& tag) {
  std::string html = read_text(page / file);
  // Animations off: the blinking triangle would be caught at another phase in each screenshot.
  html.insert(html.find("</head>"), "<style>header .settings,header .prepared{display:none!important}"
                                    "*{animation:none!important}</style>");
  const fs::path copy = page / ("shot-" + file);
  lfm::write_file_atomic(copy, html);
  const fs::path png = kOut / "screenshots" / (tag + "-step-" + std::to_string(step) + ".png");
  fs::create_directories(png.parent_path());
  fs::remove(png);
  chromium("--screenshot=" + png.string() + " --window-size=1000,800 'file://" + fs::absolute(copy).string() +
           "?step=" + std::to_string(step) + "'");
  fs::remove(copy);
  REQUIRE(fs::exists(png));
  return lfm::read_image(png.string());
}

}  // namespace

TEST_CASE("explain --triangles: clicking a prepared triangle opens pages equal to a --triangle T run's") {
  fs::create_directories(kOut);
  const std::string exe = LFM_EXE, cube = kSource + "/cases/cube.json";
  // The default triangle's neighbour on its face of the cube (2 and 3 share a face).
  const int T = 3;
  const fs::path many = kOut / "cube-triangles", one = kOut / "cube-triangle-3";
  const Run a = run(exe + " explain " + cube + " --triangles " + std::to_string(T) + " --out " + many.string() + " --threads 2");
  INFO(a.out);
  REQUIRE(a.status == 0);
  const Run b = run(exe + " explain " + cube + " --triangle " + std::to_string(T) + " --out " + one.string() + " --threads 2");
  INFO(b.out);
  REQUIRE(b.status == 0);
  const json idx = json::parse(read_text(many / lfm::kExplainDataFile));
  const std::string file = "triangle-" + std::to_string(T) + ".html";
  CHECK(idx["pages"] == json::parse("[{\"triangle\": 2, \"page\": \"index.html\"}, {\"triangle\": " + std::to_string(T) +
                                    ", \"page\": \"" + file + "\"}]"));
  const json other = json::parse(read_text(many / ("triangle-" + std::to_string(T) + ".json")));
  CHECK(other["triangle"] == T);
  // The click: the front-most facing triangle under the pointer, its page at step 2.
  const json r = probe(many, kClickProbe);
  CHECK(r["errors"] == json::array());
  CHECK(r["target"] == T);
  CHECK(r["clicked"] == true);
  REQUIRE(r["went"].size() == 2);
  CHECK(r["went"][0] == file + "?step=2");
  CHECK(r["went"][1] == file + "?step=5");
  CHECK(r["note"].get<std::string>().find("Triangle " + std::to_string(r["other"].get<int>()) + " was not prepared by this run: "
                                          "make its page with lfm explain") != std::string::npos);
  // The page the click opens is the --triangle T run's: every step's section is the same HTML
  // (its pictures under img/triangle-T/), every picture the same bytes, and not the first page's.
  auto section = [](const std::string& html, int step) {
    const std::size_t a = html.find("<section class=\"step\" id=\"step-" + std::to_string(step) + "\"");
    REQUIRE(a != std::string::npos);
    return html.substr(a, html.find("</section>", a) - a);
  };
  const std::string sub = "img/triangle-" + std::to_string(T) + "/";
  const std::string x_html = read_text(many / file), y_html = read_text(one / "index.html"),
                    first_html = read_text(many / "index.html");
  for (int s = 1; s <= 9; ++s) {
    std::string x = section(x_html, s);
    for (std::size_t p = x.find(sub); p != std::string::npos; p = x.find(sub, p)) x.replace(p, sub.size(), "img/");
    INFO("step " << s);
    CHECK(x == section(y_html, s));
    CHECK(section(first_html, s) != section(y_html, s));
  }
  int pictures = 0;
  for (const auto& e : fs::directory_iterator(one / "img")) {
    INFO(e.path());
    CHECK(read_text(e.path()) == read_text(many / sub / e.path().filename()));
    ++pictures;
  }
  CHECK(pictures > 30);
  // And its screenshots: equal to the --triangle T page's, step by step, up to Chromium's own
  // variation (two screenshots of one page here differ in 14 pixels by 2 levels, in a rotated
  // chart label of step 6): at most kShotPixels pixels, by at most kShotLevels levels.
  constexpr int kShotPixels = 100, kShotLevels = 3;
  for (int s = 1; s <= 9; ++s) {
    const lfm::Image x = step_shot(many, file, s, "clicked"), y = step_shot(one, "index.html", s, "triangle-3");
    INFO("step " << s);
    REQUIRE(x.width == y.width);
    REQUIRE(x.height == y.height);
    REQUIRE(x.channels == y.channels);
    int differ = 0, most = 0;
    for (std::size_t p = 0; p < x.pixels.size(); p += x.channels) {
      int d = 0;
      for (int c = 0; c < x.channels; ++c)
        d = std::max(d, static_cast<int>(std::lround(std::abs(x.pixels[p + c] - y.pixels[p + c]) * 255)));
      differ += d > 0;
      most = std::max(most, d);
    }
    CHECK(differ <= kShotPixels);
    CHECK(most <= kShotLevels);
  }
}

TEST_CASE("explain on a bundle renders its own pass plan and a damaged bundle says what is missing") {
  fs::create_directories(kOut);
  const fs::path bundle = kOut / "cube-bundle";
  fs::remove_all(bundle);
  const std::string exe = LFM_EXE;
  REQUIRE(run(exe + " process " + kSource + "/cases/cube.json --out " + bundle.string() + " --threads 2").status == 0);
  const Run ok = run(exe + " explain " + bundle.string() + " --out " + (kOut / "cube-from-bundle").string());
  INFO(ok.out);
  REQUIRE(ok.status == 0);
  const json numbers = json::parse(read_text(kOut / "cube-from-bundle" / lfm::kExplainDataFile));
  CHECK(numbers["bundle_is_input"] == true);
  CHECK(numbers["passes"] == lfm::read_bundle(bundle, false, false).passes.size());
  const json r = probe(kOut / "cube-from-bundle");
  CHECK(r["passes"] == json({numbers["passes"], numbers["passes"]}));

  // Damaged copies: each answered with the missing part and how to make it, and the output
  // folder holds a page saying so (never a blank page).
  auto damaged = [&](const std::string& tag, const std::function<void(const fs::path&)>& damage,
                     const std::vector<std::string>& says) {
    const fs::path copy = kOut / ("damaged-" + tag), page = kOut / ("damaged-" + tag + "-page");
    fs::remove_all(copy);
    fs::remove_all(page);
    fs::copy(bundle, copy, fs::copy_options::recursive);
    damage(copy);
    const Run e = run(exe + " explain " + copy.string() + " --out " + page.string());
    INFO(tag << ": " << e.out);
    CHECK(e.status == 3);
    const std::string html = read_text(page / "index.html");
    for (const std::string& s : says) {
      CHECK(e.out.find(s) != std::string::npos);
      CHECK(html.find(s) != std::string::npos);
    }
  };
  damaged("no-capture", [](const fs::path& b) { fs::remove_all(b / "capture"); },
          {"capture/calibration.txt is missing", "--capture-dir", "lfm process CASE.json --out"});
  damaged("no-photograph", [](const fs::path& b) { fs::remove(b / "capture/images/view_0003.png"); },
          {"view_0003.png is missing", "--capture-dir"});
  damaged("no-manifest", [](const fs::path& b) { fs::remove(b / "manifest.json"); },
          {"manifest.json is missing", "lfm process CASE.json --out"});
  damaged("old-version", [](const fs::path& b) {
    json m = json::parse(read_text(b / "manifest.json"));
    m["version"] = 0;
    lfm::write_file_atomic(b / "manifest.json", m.dump());
  }, {"damaged or was made by an older lfm", "lfm process CASE.json --out"});
  damaged("no-atlas", [](const fs::path& b) { fs::remove(b / "view_0_pos.png"); },
          {"view_0_pos.png", "lfm process CASE.json --out"});

  // A missing input names the file and what the argument is.
  const Run missing = run(exe + " explain " + (kOut / "no-such.json").string() + " --out " + (kOut / "no-page").string());
  CHECK(missing.status == 3);
  CHECK(missing.out.find("no-such.json: no such file or folder") != std::string::npos);
  // A folder that is not an explain page is never replaced.
  const Run refused = run(exe + " explain " + bundle.string() + " --out " + kSource + "/cases");
  CHECK(refused.status == 3);
  CHECK(refused.out.find("is left alone") != std::string::npos);
  CHECK(fs::exists(kSource + "/cases/cube.json"));
}

TEST_CASE("explain step 4: the triangulation drawn is the one the view map blends came from") {
  // Points like a vertex's view directions: a jittered spiral in the unit disk, one duplicate.
  std::vector<int> views;
  std::vector<Eigen::Vector2d> points;
  for (int k = 0; k < 90; ++k) {
    const double r = std::sqrt((k + 0.5) / 90) * 0.97, a = k * 2.399963229728653;
    views.push_back(k);
    points.push_back({r * std::cos(a), r * std::sin(a)});
  }
  points[40] = points[12];
  const lfm::ViewMap m = lfm::build_view_map(views, points, 16);
  REQUIRE(m.fallback == lfm::ViewMapFallback::delaunay);
  const std::vector<std::array<int, 3>> tris = lfm::view_map_delaunay(points);
  REQUIRE(!tris.empty());
  int inside = 0;
  for (const lfm::CellBlend& b : m.blends) {
    REQUIRE(b.size() == 3);
    std::array<int, 3> slots = {b.slot[0], b.slot[1], b.slot[2]};
    if (slots[0] == slots[1] || slots[1] == slots[2] || slots[0] == slots[2]) continue;  // hull-edge blends
    std::sort(slots.begin(), slots.end());
    bool found = false;
    for (std::array<int, 3> t : tris) {
      std::sort(t.begin(), t.end());
      found = found || t == slots;
    }
    CHECK(found);
    ++inside;
  }
  CHECK(inside == m.cells_inside_hull);
  for (const auto& t : tris)
    for (int s : t) CHECK(s != 40);  // the duplicate point is dropped, as the stage drops it
}
