// `lfm explain`, step 6's second level: the learner's own matrix (the seed: "the user may fill
// in the matrices"), factorized on the page by the factorization stage itself compiled to
// WebAssembly (ref/explain/wasm/: the module returns what `lfm factor --trace --json` prints).
// The page script below only moves numbers between the grid, the module and the tables: it
// computes nothing but the residual A - reconstruction, one IEEE subtraction per entry, as
// `lfm factor` prints it.
#include "ref/base/json_text.h"
#include "ref/explain/explain_steps.h"

#include <nlohmann/json.hpp>

namespace lfm {

namespace {

// Presets besides the two worked matrices (cases/matrices/good.txt and bad.txt, read by the
// run): each shows one thing about the methods, named in its label.
struct Preset {
  const char* id;
  const char* label;
  int rank;
  std::vector<std::vector<double>> rows;
};
const std::vector<Preset>& extra_presets() {
  static const std::vector<Preset> p = {
      // u v^T with u = (1, 2, -1, 0.5), v = (3, 1, 2): signs and fractions, still rank 1.
      {"outer", "rank-1 outer product (signed)", 1,
       {{3, 1, 2}, {6, 2, 4}, {-3, -1, -2}, {1.5, 0.5, 1}}},
      // Every singular value equal: no term is preferred, each removes the same energy.
      {"identity", "3 x 3 identity", 2, {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}},
      // A negative entry: NMF's factors cannot be negative, so it cannot reach zero error
      // even at full rank, where svd can.
      {"negative", "a negative entry (try nmf)", 3, {{2, 1, 0}, {1, -3, 1}, {0, 1, 2}}},
  };
  return p;
}

}  // namespace

// Limits of the grid: the module's native log/cos table covers the random draws of a matrix
// this size at these ranks (ref/explain/wasm/libm_table.cpp).
inline constexpr int kLearnerMaxSize = 8;

std::string learner_html(const ExplainData& d) {
  using nlohmann::json;
  json presets = json::array();
  for (const WorkedMatrix& w : d.worked) {
    const bool good = &w == &d.worked.front();
    if (!good && w.rank != 2) continue;  // one entry per file: bad.txt at K = 2
    json rows = json::array();
    for (Eigen::Index i = 0; i < w.a.rows(); ++i) {
      json r = json::array();
      for (Eigen::Index j = 0; j < w.a.cols(); ++j) r.push_back(w.a(i, j));
      rows.push_back(r);
    }
    presets.push_back({{"id", good ? "good" : "bad"}, {"label", w.file}, {"rank", w.rank}, {"rows", rows}});
  }
  for (const Preset& p : extra_presets()) presets.push_back({{"id", p.id}, {"label", p.label}, {"rank", p.rank}, {"rows", p.rows}});
  std::string buttons;
  for (const json& p : presets)
    buttons += "<button type=\"button\" data-preset=\"" + html_escape(p["id"].get<std::string>()) + "\">" +
               html_escape(p["label"].get<std::string>()) + "</button>";
  const std::string max = std::to_string(kLearnerMaxSize);
  const bool module = !d.factor_module.empty();
  // "</" inside a script element would end it: JSON's "\/" keeps the text the same data.
  std::string data = json_text(presets);
  for (std::size_t at = data.find("</"); at != std::string::npos; at = data.find("</", at)) data.replace(at, 2, "<\\/");
  return "<h3>Your own matrix</h3><div id=\"learner\" data-module=\"" + std::string(module ? "1" : "0") +
         "\"><p class=\"intro\">Type a matrix (up to " + max + "&times;" + max + "), choose a method and K: the page "
         "factorizes it with the project's own factorization stage, compiled to WebAssembly and carried inside this "
         "page, and shows what <code>lfm factor FILE --method M --rank K --trace --json</code> prints for the same "
         "numbers: the factors, the reconstruction and its residual, the error and the Eckart&ndash;Young bound, and "
         "every step of the method.</p>" +
         (module ? "" : "<p class=\"warn\" id=\"lm-missing\">This page was made by an <code>lfm</code> built without "
                        "emscripten (<code>LFM_EXPLAIN_WASM</code> off), so it carries no factorization module: "
                        "<code>lfm factor</code> gives the same numbers on the command line.</p>") +
         "<div class=\"lm-controls\">Presets: " + buttons + "<br>rows <input id=\"lm-rows\" type=\"number\" min=\"1\" max=\"" +
         max + "\" value=\"3\"> columns <input id=\"lm-cols\" type=\"number\" min=\"1\" max=\"" + max +
         "\" value=\"4\"> method <select id=\"lm-method\"><option>svd</option><option>nmf</option><option>power</option>"
         "</select> K <input id=\"lm-rank\" type=\"number\" min=\"1\" max=\"" + max + "\" value=\"1\"> "
         "<button type=\"button\" id=\"lm-run\"" + (module ? "" : " disabled") + ">Factorize</button></div>"
         "<table id=\"lm-grid\" class=\"mtab\"></table><div id=\"lm-out\" aria-live=\"polite\"></div></div>"
         "<script type=\"application/json\" id=\"lm-presets\">" + data + "</script>";
}

const char* const kLearnerScript = R"js(
(function () {
  'use strict';
  var root = document.getElementById('learner');
  if (!root) return;
  var presets = JSON.parse(document.getElementById('lm-presets').textContent);
  var grid = document.getElementById('lm-grid'), out = document.getElementById('lm-out');
  var rowsIn = document.getElementById('lm-rows'), colsIn = document.getElementById('lm-cols');
  var methodIn = document.getElementById('lm-method'), rankIn = document.getElementById('lm-rank');
  var M = null, ready = [];
  var MAX = +rowsIn.max;
  // std::from_chars's general format (ref/base/matrix_io.h): what lfm factor accepts.
  var NUMBER = /^[-]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$/;
  function clamp(v) { return Math.max(1, Math.min(MAX, v | 0)); }
  function cells() { return Array.prototype.slice.call(grid.querySelectorAll('input')); }
  function shape(r, c, values) {
    var old = {};
    cells().forEach(function (e) { old[e.dataset.i + ',' + e.dataset.j] = e.value; });
    grid.textContent = '';
    for (var i = 0; i < r; ++i) {
      var tr = grid.insertRow();
      for (var j = 0; j < c; ++j) {
        var e = document.createElement('input');
        e.dataset.i = i; e.dataset.j = j; e.size = 6;
        e.value = values ? String(values[i][j]) : (old[i + ',' + j] !== undefined ? old[i + ',' + j] : '0');
        tr.insertCell().appendChild(e);
      }
    }
    rowsIn.value = r; colsIn.value = c;
  }
  // A value for people, as lfm factor prints it (ref/base/matrix_io.h format_value): an integer
  // within 1e-9 of one, otherwise 6 significant digits; never "-0".
  function fmt(x) {
    var r = Math.round(x);
    if (Math.abs(x - r) <= 1e-9 * Math.max(1, Math.abs(x)) && Math.abs(x) < 1e15) return r === 0 ? '0' : String(r);
    var s = Number(x.toPrecision(6)).toString();
    return s === '-0' ? '0' : s;
  }
  // Every number shown carries its place in lfm factor's JSON (data-p) and its exact value (data-v).
  function n(x, path) { return '<span class="n" data-p="' + path + '" data-v="' + (Object.is(x, -0) ? '-0' : String(x)) + '">' + fmt(x) + '</span>'; }
  function esc(s) { return String(s).replace(/&/g, '&amp;').replace(/</g, '&lt;'); }
  function mat(m, path) {
    return '<table class="mtab">' + m.map(function (row, i) {
      return '<tr>' + row.map(function (x, j) { return '<td>' + n(x, path + '.' + i + '.' + j) + '</td>'; }).join('') + '</tr>';
    }).join('') + '</table>';
  }
  function vec(v, path) { return '(' + v.map(function (x, i) { return n(x, path + '.' + i); }).join(', ') + ')'; }
  function step(s, t) {
    var p = 'trace.' + t;
    if (s.kind === 'svd') return '<tr><td>svd</td><td>singular values ' + vec(s.singular_values, p + '.singular_values') +
      '<br>U (before the sign rule)' + mat(s.u, p + '.u') + 'V' + mat(s.v, p + '.v') + '</td></tr>';
    if (s.kind === 'power_step') return '<tr><td>term ' + s.term + ', iteration ' + s.iteration + '</td><td>v = ' +
      vec(s.v, p + '.v') + ', u<sup>T</sup>Rv = ' + n(s.rayleigh, p + '.rayleigh') + ', change ' + n(s.change, p + '.change') + '</td></tr>';
    if (s.kind === 'power_term') return '<tr><td>term ' + s.term + ' accepted</td><td>after ' + s.iteration + ' iterations: &sigma; = ' +
      n(s.rayleigh, p + '.rayleigh') + ', v = ' + vec(s.v, p + '.v') + ' (last change ' + n(s.change, p + '.change') +
      '); deflated, residual relative error ' + n(s.rel_error, p + '.rel_error') + '</td></tr>';
    if (s.kind === 'nmf_init' || s.kind === 'nmf_step') return '<tr><td>' + (s.kind === 'nmf_init' ? 'NNDSVD start' : 'sweep ' + s.iteration) +
      '</td><td>relative error ' + n(s.rel_error, p + '.rel_error') + ' (decrease ' + n(s.decrease, p + '.decrease') + ' of itself)' + '<br>W (surface)' + mat(s.w, p + '.w') + 'H (view)' + mat(s.h, p + '.h') + '</td></tr>';
    return '<tr><td>note</td><td>' + esc(s.text) + '</td></tr>';
  }
  function render(j, a) {
    if (j.error) { out.innerHTML = '<p class="warn" id="lm-error">' + esc(j.error) + '</p>'; return; }
    var residual = a.map(function (row, i) { return row.map(function (x, c) { return x - j.reconstruction[i][c]; }); });
    var h = '<p id="lm-summary"><b>' + esc(j.method) + '</b> (' + esc(j.solver) + '), K = ' + j.rank + ': ' + j.iterations +
      ' iteration(s), ' + (j.converged ? 'converged' : 'NOT converged') + (j.fallback ? '; fallback: ' + esc(j.fallback) : '') +
      (j.note ? '; note: ' + esc(j.note) : '') + '.</p><div class="lm-tables"><div>surface factors (unit columns)' +
      mat(j.surface, 'surface') + '</div><div>view factors (carry the scale)' + mat(j.view, 'view') +
      '</div><div>surface &middot; view<sup>T</sup>' + mat(j.reconstruction, 'reconstruction') + '</div><div>residual A &minus; reconstruction' +
      mat(residual, 'residual') + '</div></div><p>relative error ' + n(j.rel_error, 'rel_error') + ', the best any rank-' + j.rank +
      ' method can do (Eckart&ndash;Young) ' + n(j.bound, 'bound') + '; share of ||A||&sup2; by term ' + vec(j.term_energy, 'term_energy') +
      (j.singular_values.length ? '; singular values ' + vec(j.singular_values, 'singular_values') : '') + '.</p>' +
      '<h4>The steps (<code>lfm factor --trace</code>)</h4><div class="lm-trace"><table class="numbers">' +
      j.trace.map(step).join('') + '</table></div>';
    if (M.ccall('lfm_libm_misses', 'number', [], []) > 0)
      h += '<p class="warn">The random start drew past the module\'s table of native cosines and logarithms: the last bits '
        + 'may differ from lfm factor\'s.</p>';
    out.innerHTML = h;
  }
  function run() {
    var r = clamp(rowsIn.value), c = clamp(colsIn.value), a = [], bad = null;
    cells().forEach(function (e) {
      var t = e.value.trim();
      e.classList.toggle('bad', !NUMBER.test(t));
      if (!NUMBER.test(t) && !bad) bad = 'row ' + (+e.dataset.i + 1) + ', column ' + (+e.dataset.j + 1) + ': "' + t + '" is not a number';
      (a[e.dataset.i] = a[e.dataset.i] || [])[e.dataset.j] = Number(t);
    });
    if (bad) { out.innerHTML = '<p class="warn" id="lm-error">' + esc(bad) + ' (write a decimal number such as 2, -0.5 or 3e-7)</p>'; return null; }
    if (!M) return null;
    var p = M._malloc(8 * r * c);
    for (var i = 0; i < r; ++i) for (var k = 0; k < c; ++k) M.HEAPF64[(p >> 3) + i * c + k] = a[i][k];
    var text = M.ccall('lfm_factor_json', 'string', ['number', 'number', 'number', 'string', 'string', 'number'],
                       [p, r, c, 'page', methodIn.value, clamp(rankIn.value)]);
    M._free(p);
    var j = JSON.parse(text);
    render(j, a);
    return j;
  }
  root.addEventListener('click', function (e) {
    var b = e.target.closest('button[data-preset]');
    if (!b) return;
    var p = presets.filter(function (q) { return q.id === b.dataset.preset; })[0];
    shape(p.rows.length, p.rows[0].length, p.rows);
    rankIn.value = p.rank;
    run();
  });
  rowsIn.addEventListener('change', function () { shape(clamp(rowsIn.value), clamp(colsIn.value)); });
  colsIn.addEventListener('change', function () { shape(clamp(rowsIn.value), clamp(colsIn.value)); });
  document.getElementById('lm-run').addEventListener('click', run);
  // The step keys (arrows, W S A D) belong to the page, not to a number being typed.
  root.addEventListener('keydown', function (e) { e.stopPropagation(); if (e.key === 'Enter') run(); });
  shape(presets[0].rows.length, presets[0].rows[0].length, presets[0].rows);
  window.lfmLearner = { run: run, shape: shape, whenReady: function (f) { if (M) f(); else ready.push(f); } };
  // Compiled synchronously (-sWASM_ASYNC_COMPILATION=0): the factory returns the module, whose
  // `ready` promise resolves once its runtime has started.
  if (typeof LfmFactorModule === 'function') {
    var made = LfmFactorModule();
    (typeof made.then === 'function' ? made : made.ready).then(function (m) {
      M = m; run(); ready.forEach(function (f) { f(); });
    });
  }
})();
)js";

}  // namespace lfm
