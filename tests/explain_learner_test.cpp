// lfm explain, step 6's own-matrix grid: in headless Chromium a probe enters matrices, methods
// and ranks into the page's grid as a learner would (the inputs, the method menu, the rank, the
// Factorize button, the presets) and reads back every number the page shows with its place in
// `lfm factor --json`'s output (data-p) and its exact value (data-v); each must equal, bit for
// bit, what `lfm factor FILE --method M --rank K --trace --json` prints for the same numbers,
// and the page must show every number of that output. The good and the bad presets must show
// what ref/explain/README.md says they show.
#include "ref/base/files.h"
#include "ref/base/json_text.h"

#include "chromium.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kOut = fs::path(LFM_BINARY_DIR) / "explain-learner-test";
const std::string kSource = LFM_SOURCE_DIR;

std::string run(const std::string& command, int* status) {
  std::string out;
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  REQUIRE(p != nullptr);
  std::array<char, 4096> buf{};
  while (std::size_t n = std::fread(buf.data(), 1, buf.size(), p)) out.append(buf.data(), n);
  const int w = pclose(p);
  *status = WIFEXITED(w) ? WEXITSTATUS(w) : -1;
  return out;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Case {
  std::string name;  // the matrix (a preset's id, or a label)
  std::vector<std::vector<std::string>> rows;  // as typed
  std::string method;
  int rank;
};

// Matrices typed into the grid: the seed's two, a signed outer product, the identity, a matrix
// with a negative entry, a wide one with decimals and exponents, and a tall one.
const std::vector<Case>& cases() {
  static const std::vector<Case> c = [] {
    const std::vector<std::pair<std::string, std::vector<std::vector<std::string>>>> m = {
        {"good", {{"2", "1", "0", "4"}, {"4", "2", "0", "8"}, {"6", "3", "0", "12"}}},
        {"bad", {{"4", "1", "2", "0"}, {"1", "3", "0", "2"}, {"2", "0", "5", "1"}}},
        {"outer", {{"3", "1", "2"}, {"6", "2", "4"}, {"-3", "-1", "-2"}, {"1.5", "0.5", "1"}}},
        {"identity", {{"1", "0", "0"}, {"0", "1", "0"}, {"0", "0", "1"}}},
        {"negative", {{"2", "1", "0"}, {"1", "-3", "1"}, {"0", "1", "2"}}},
        {"wide", {{"0.1", "2.5", "-3e-1", "4", "0.75", "1"}, {"1.25", "0", "2", "-1", "3.5", "0.2"},
                  {"5", "1.5", "0.5", "2", "-0.25", "7"}, {"0.3", "0.6", "0.9", "1.2", "1.5", "1.8"},
                  {"2", "-2", "2", "-2", "2", "2.5"}}},
        {"tall", {{"1", "2"}, {"3", "4.5"}, {"0.5", "6"}, {"7", "1"}, {"2", "2"}, {"1e-3", "3"}, {"4", "0"}}},
    };
    std::vector<Case> out;
    const std::vector<int> ranks = {1, 2, 2, 3, 3, 3, 2};
    for (std::size_t i = 0; i < m.size(); ++i)
      for (const char* method : {"svd", "nmf", "power"})
        out.push_back({m[i].first, m[i].second, method, ranks[i]});
    return out;
  }();
  return c;
}

// The probe: enters each case through the page's controls, then the presets, and leaves what
// the page shows in the DOM.
std::string probe_script() {
  json list = json::array();
  for (const Case& c : cases()) list.push_back({{"rows", c.rows}, {"method", c.method}, {"rank", c.rank}});
  return R"js(<script>
window.__errors = [];
window.addEventListener('error', function (e) { window.__errors.push(String(e.message)); });
window.addEventListener('load', function () {
  var CASES = )js" + lfm::json_text(list) + R"js(;
  function $(id) { return document.getElementById(id); }
  function change(e) { e.dispatchEvent(new Event('change', { bubbles: true })); }
  function shown() {
    var e = $('lm-error');
    var w = document.querySelectorAll('#lm-out p.warn');
    return { error: e ? e.textContent : '', warnings: w.length,
             numbers: Array.prototype.map.call(document.querySelectorAll('#lm-out span.n'), function (s) {
               return [s.dataset.p, s.dataset.v, s.textContent]; }) };
  }
  window.lfmExplain.show(6);
  window.lfmLearner.whenReady(function () {
    var r = { cases: [], presets: [], bad_entry: '', errors: null };
    CASES.forEach(function (c) {
      $('lm-rows').value = c.rows.length; change($('lm-rows'));
      $('lm-cols').value = c.rows[0].length; change($('lm-cols'));
      document.querySelectorAll('#lm-grid input').forEach(function (e) { e.value = c.rows[+e.dataset.i][+e.dataset.j]; });
      $('lm-method').value = c.method; $('lm-rank').value = c.rank;
      $('lm-run').click();
      r.cases.push(shown());
    });
    // The presets, as a learner uses them: pick one, then change the method or K.
    ['svd', 'nmf', 'power'].forEach(function (m) {
      $('lm-method').value = m;
      document.querySelector('button[data-preset=good]').click();
      r.presets.push(['good', m, +$('lm-rank').value, shown()]);
      document.querySelector('button[data-preset=bad]').click();
      [1, 2, 3].forEach(function (k) { $('lm-rank').value = k; $('lm-run').click(); r.presets.push(['bad', m, k, shown()]); });
    });
    // A typing error is named, not factorized.
    document.querySelector('#lm-grid input').value = '1,5';
    $('lm-run').click();
    r.bad_entry = shown().error;
    r.errors = window.__errors;
    var pre = document.createElement('pre');
    pre.id = 'probe';
    pre.textContent = JSON.stringify(r);
    document.body.appendChild(pre);
  });
});
</script>)js";
}

json probe(const fs::path& page) {
  std::string html = read_text(page / "index.html");
  REQUIRE(html.find("<head>") != std::string::npos);
  html.insert(html.find("<head>") + 6, probe_script());
  lfm::write_file_atomic(page / "probe.html", html);
  int status = 0;
  const std::string dom = lfm::test::run_chromium(
      "--virtual-time-budget=20000 --dump-dom file://" + fs::absolute(page / "probe.html").string(), "", &status);
  fs::remove(page / "probe.html");
  std::string text = lfm::test::element_text(dom, "probe");
  INFO(dom.substr(0, 1500));
  REQUIRE(!text.empty());
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"&quot;", "\""}, {"&lt;", "<"}, {"&gt;", ">"}, {"&amp;", "&"}})
    for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
      text.replace(at, from.size(), to);
  return json::parse(text);
}

// `lfm factor FILE --method M --rank K --trace --json` on the typed numbers.
json native(const Case& c, int rank, const std::string& method, int index) {
  const fs::path file = kOut / ("matrix-" + std::to_string(index) + ".txt");
  std::string text;
  for (const auto& row : c.rows) {
    for (std::size_t j = 0; j < row.size(); ++j) text += (j ? " " : "") + row[j];
    text += "\n";
  }
  lfm::write_file_atomic(file, text);
  int status = 0;
  const std::string out = run(std::string(LFM_EXE) + " factor " + file.string() + " --method " + method +
                                  " --rank " + std::to_string(rank) + " --trace --json", &status);
  REQUIRE(status == 0);
  return json::parse(out);
}

// Every floating-point leaf of lfm factor's output, by path ("surface.0.1", "trace.3.w.0.0").
void float_paths(const json& j, const std::string& path, std::set<std::string>& out) {
  if (j.is_number_float()) out.insert(path);
  if (j.is_array())
    for (std::size_t i = 0; i < j.size(); ++i) float_paths(j[i], path + (path.empty() ? "" : ".") + std::to_string(i), out);
  if (j.is_object())
    for (const auto& [k, v] : j.items()) float_paths(v, path + (path.empty() ? "" : ".") + k, out);
}

double at_path(const json& j, const std::string& path) {
  const json* p = &j;
  std::istringstream in(path);
  std::string part;
  while (std::getline(in, part, '.')) p = p->is_array() ? &(*p)[std::stoul(part)] : &p->at(part);
  return p->get<double>();
}

std::uint64_t bits(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

// What the page showed for one case against lfm factor's output: the same paths, the same bits.
void compare(const json& shown, const json& ref, const Case& c, const std::string& method, int rank) {
  INFO(c.name << " " << method << " K = " << rank);
  CHECK(shown["error"].get<std::string>().empty());
  CHECK(shown["warnings"] == 0);  // no "drew past the module's table" warning
  std::set<std::string> expected, got;
  float_paths(ref, "", expected);
  const std::size_t rows = c.rows.size(), cols = c.rows[0].size();
  for (std::size_t i = 0; i < rows; ++i)
    for (std::size_t j = 0; j < cols; ++j) expected.insert("residual." + std::to_string(i) + "." + std::to_string(j));
  int mismatches = 0;
  for (const json& n : shown["numbers"]) {
    const std::string path = n[0].get<std::string>();
    const double page = std::strtod(n[1].get<std::string>().c_str(), nullptr);
    got.insert(path);
    double want;
    if (path.rfind("residual.", 0) == 0) {
      const std::size_t i = std::stoul(path.substr(9)), j = std::stoul(path.substr(path.rfind('.') + 1));
      want = std::strtod(c.rows[i][j].c_str(), nullptr) - ref["reconstruction"][i][j].get<double>();
    } else {
      REQUIRE_MESSAGE(expected.count(path) == 1, path << " is not in lfm factor's output");
      want = at_path(ref, path);
    }
    if (bits(page) != bits(want) && ++mismatches <= 5)
      FAIL_CHECK(path << ": page " << n[1].get<std::string>() << ", lfm factor " << want);
    // The text shown is that value, to the 6 digits printed.
    const double text = std::strtod(n[2].get<std::string>().c_str(), nullptr);
    CHECK(std::abs(text - want) <= 5e-6 * std::abs(want) + 1e-9);
  }
  CHECK(mismatches == 0);
  std::string missing, extra;
  for (const std::string& e : expected) if (!got.count(e) && missing.size() < 300) missing += e + " ";
  for (const std::string& g : got) if (!expected.count(g) && extra.size() < 300) extra += g + " ";
  INFO("not on the page: " << missing << "; not in lfm factor's output: " << extra);
  CHECK(got == expected);  // every number of lfm factor's output is on the page
}

}  // namespace

TEST_CASE("explain step 6: the learner's matrices factorized on the page equal lfm factor --json bit for bit") {
  REQUIRE(lfm::test::chromium_available());
  fs::create_directories(kOut);
  int status = 0;
  const std::string made = run(std::string(LFM_EXE) + " explain " + kSource + "/cases/cube.json --out " +
                                   (kOut / "page").string() + " --threads 2", &status);
  INFO(made);
  REQUIRE(status == 0);
  const std::string html = read_text(kOut / "page" / "index.html");
  REQUIRE_MESSAGE(html.find("id=\"lm-module\"") != std::string::npos,
                  "the page carries no factorization module: build lfm with emscripten (LFM_EXPLAIN_WASM)");
  const json r = probe(kOut / "page");
  CHECK(r["errors"].empty());
  REQUIRE(r["cases"].size() == cases().size());
  for (std::size_t i = 0; i < cases().size(); ++i) {
    const Case& c = cases()[i];
    compare(r["cases"][i], native(c, c.rank, c.method, static_cast<int>(i)), c, c.method, c.rank);
  }
  // The presets: good and bad are the worked matrices (cases/matrices/), compared the same way.
  for (const json& p : r["presets"]) {
    const std::string id = p[0], method = p[1];
    const int rank = p[2];
    const Case& c = *std::find_if(cases().begin(), cases().end(), [&](const Case& x) { return x.name == id; });
    const json ref = native(c, rank, method, 100);
    compare(p[3], ref, c, method, rank);
    // ref/explain/README.md: one term reproduces the good matrix, for every method; the bad one
    // keeps a residual at K = 1 and 2 (svd: exactly the Eckart-Young bound) and reaches zero at 3.
    const double err = at_path(ref, "rel_error");
    INFO(id << " " << method << " K = " << rank << ": relative error " << err);
    if (id == "good") CHECK((rank == 1 && err < 1e-12));
    if (id == "bad" && rank < 3) CHECK(err > 0.1);
    if (id == "bad" && rank < 3 && method == "svd") CHECK(std::abs(err - at_path(ref, "bound")) < 1e-12);
    if (id == "bad" && rank == 3 && method != "nmf") CHECK(err < 1e-9);
  }
  CHECK(r["presets"].size() == 12);
  CHECK(r["bad_entry"].get<std::string>().find("row 1, column 1") != std::string::npos);
}
