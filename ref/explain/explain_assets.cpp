// `lfm explain`: the page's style sheet and its one small script, inline (the page opens from
// the file system: no external scripts, fonts or network). Without the script the page is one
// long document with every step and picture; with it, one step at a time, previous / next /
// start and the arrow keys, the matrix highlight following the mouse, and the wireframe turned
// with W S A D and zoomed with = and -.
#include "ref/explain/explain_steps.h"

namespace lfm {

extern const char* const kExplainCss;
extern const char* const kExplainScript;

const char* const kExplainCss = R"css(
:root{--bg:#f7f6f2;--fg:#1f1f23;--muted:#55555c;--accent:#b8322a;--panel:#fff;--line:#d9d6cc;--hl:#ffd23f}
*{box-sizing:border-box}
body{margin:0;background:var(--bg);color:var(--fg);font:16px/1.5 system-ui,-apple-system,"Segoe UI",Roboto,"DejaVu Sans",Arial,sans-serif}
header{padding:12px 28px 6px;border-bottom:1px solid var(--line);background:#fff}
h1{margin:0 0 2px;font-size:24px}
h2{margin:0 0 10px;font-size:22px}
h2 .num{display:inline-block;font-size:14px;font-weight:600;color:#fff;background:var(--accent);border-radius:4px;padding:1px 8px;margin-right:10px;vertical-align:3px}
.lead{margin:2px 0;max-width:1200px;font-size:15px}
.settings{margin:2px 0 4px;color:var(--muted);font-size:13px;max-width:1200px}
code{font:14px/1.4 "DejaVu Sans Mono",Menlo,Consolas,monospace;background:#efede6;border-radius:3px;padding:0 3px}
#stepbar{display:flex;flex-wrap:wrap;gap:4px;margin:8px 0 6px}
#stepbar a{font-size:14px;text-decoration:none;color:var(--fg);border:1px solid var(--line);border-radius:14px;padding:1px 10px;background:#fbfaf7}
#stepbar a.current{background:var(--accent);border-color:var(--accent);color:#fff}
main{padding:8px 28px}
section.step{padding:14px 0 22px;border-bottom:2px solid var(--line)}
.js section.step{display:none;border-bottom:0}
.js section.step.current{display:block}
body.js:not([data-current="1"]) header .lead,body.js:not([data-current="1"]) header .settings{display:none}
.intro{max-width:1100px;margin:0 0 12px}
.figs{display:flex;flex-wrap:wrap;gap:16px;align-items:flex-start}
figure{margin:0;background:var(--panel);border:1px solid var(--line);border-radius:6px;padding:10px;width:min-content}
figcaption{font-size:14px;color:var(--muted);margin-top:6px;min-width:250px}
.pair{display:flex;gap:8px;align-items:flex-end}
#mx-zoom{position:relative;background-repeat:no-repeat;image-rendering:pixelated;border:1px solid #999;margin-top:8px;background-color:#333}
#mx-zoom .zrow{position:absolute;left:0;right:0;border-top:2px solid var(--hl);border-bottom:2px solid var(--hl);background:rgba(255,210,63,.18)}
#mx-zoom .zcol{position:absolute;top:0;bottom:0;border-left:2px solid var(--hl);border-right:2px solid var(--hl);background:rgba(255,210,63,.18)}
figcaption b{color:var(--fg)}
.stage{display:block;margin-top:4px;font-size:13px;color:#6d4a12}
.stage::before{content:"Stage: ";font-weight:600}
img.px{image-rendering:pixelated;image-rendering:crisp-edges;display:block;background:repeating-conic-gradient(#e9e6dd 0 25%,#f7f5ef 0 50%) 0 0/12px 12px}
.stack{position:relative;display:inline-block;line-height:0}
.stack svg.overlay{position:absolute;left:0;top:0;width:100%;height:100%;overflow:visible}
.numbers{font-size:14px;border-collapse:collapse;margin:6px 0}
.numbers td,.numbers th{border:1px solid var(--line);padding:2px 8px;text-align:right}
.numbers th{background:#f1efe8;text-align:left}
.mtab{border-collapse:collapse;font:13px/1.3 "DejaVu Sans Mono",Menlo,monospace;margin:4px 0}
.mtab td{border:1px solid var(--line);padding:1px 6px;text-align:right;min-width:3.2em}
.work{display:flex;flex-wrap:wrap;gap:18px;align-items:flex-start}
.work>div{background:#fff;border:1px solid var(--line);border-radius:6px;padding:8px 10px}
.work h4{margin:0 0 4px;font-size:14px}
.note{background:#fff8e0;border:1px solid #ecd58a;border-radius:6px;padding:8px 12px;max-width:1100px;font-size:15px}
.eq{font-size:20px;align-self:center;padding:0 2px}
.passes{display:grid;grid-template-columns:repeat(auto-fill,minmax(170px,1fr));gap:10px}
.passes figure{padding:6px}
.passes figcaption{font-size:12px}
.stepnav{display:flex;gap:10px;align-items:center;margin-top:16px}
.stepnav.top{margin:0 0 10px}
.stepnav.top a{padding:1px 10px;font-weight:500;font-size:14px}
.stepnav a{display:inline-block;text-decoration:none;border:1px solid #999;border-radius:5px;padding:4px 14px;background:#fff;color:var(--fg);font-weight:600}
.stepnav a.disabled{opacity:.35;pointer-events:none}
.stepnav .where{color:var(--muted);font-size:14px}
#try{margin:18px 28px 40px;padding:12px 18px;border:2px solid #6b8e23;border-radius:8px;background:#f5fae9;max-width:1100px}
#try h3{margin:0 0 6px}
#try li{margin:3px 0}
button.replay{font-size:13px;margin-top:6px}
svg text{font:13px system-ui,"DejaVu Sans",sans-serif;fill:#222;paint-order:stroke;stroke:#fff;stroke-width:3px;stroke-linejoin:round}
svg text.small{font-size:12px}
svg text.end{text-anchor:end}
svg text.middle{text-anchor:middle}
svg text.tick{font-size:11px;stroke-width:2px}
.diagram .surface{fill:#bcd7f0;stroke:#2d5d8a;stroke-width:1.5}
.diagram .point{fill:var(--accent)}
.diagram .camera{fill:#444;stroke:#111}
.diagram .axis{stroke:#333;stroke-width:2}
.diagram .axislabel{fill:#333}
.diagram .view{stroke:#c77800;stroke-width:2.5}
.diagram .viewlabel{fill:#c77800;font-weight:700}
.diagram .param{stroke:#2d5d8a;stroke-dasharray:4 3;fill:#2d5d8a}
.diagram .angle{stroke:#7a3fa0;fill:none;stroke-width:1.6}
.diagram text.angle{fill:#7a3fa0;stroke:#fff}
.diagram text.param{stroke:#fff}
.play .appear{animation:appear .6s both;animation-delay:calc(var(--i) * .55s)}
@keyframes appear{from{opacity:0}to{opacity:1}}
.wire .wirebg,.rig .wirebg{fill:#fff}
.wire .wireedges{fill:none;stroke:#777;stroke-width:.7;vector-effect:non-scaling-stroke}
.wire .ring{fill:#f5b041;fill-opacity:.55;stroke:none}
.wire .chosen{fill:var(--accent);stroke:#600;stroke-width:1;vector-effect:non-scaling-stroke}
.blink{animation:blink 1.1s steps(1,end) infinite}
@keyframes blink{50%{fill:var(--hl)}}
.wire .vertexdot{fill:#1a5fb4}
.rig .rigmesh{fill:none;stroke:#999;stroke-width:.5}
.rig .horizon{stroke:#2d5d8a;stroke-dasharray:5 4}
.rig .cam{fill:#fff;stroke:#888;stroke-width:1}
.rig .cam.seen{fill:#e67e22;stroke:#a04000}
.rig .cam.behind{opacity:.45}
.rig .cam.page{stroke:#000;stroke-width:2.5}
.rig .ray{stroke:#e67e22;stroke-opacity:.25;stroke-width:1}
.rig .tri-dot{fill:var(--accent)}
.viewmap .disk,.picker .disk{fill:#fdfdfb;stroke:#444}
.viewmap .faint{stroke:#ccc}
.viewmap .edge{stroke:#555;stroke-width:.8}
.viewmap .viewpoint{stroke:#222;stroke-width:.7}
.viewmap .pagecam{fill:none;stroke:#000;stroke-width:2}
.viewmap .picked,.picker .picked{stroke:#000;stroke-width:2}
.viewmap .outside{fill:#fff;stroke:#333;stroke-width:.5}
.viewmap text.fallback{fill:var(--accent);font-weight:700}
.picker rect{cursor:crosshair}
.overlay .block{stroke:#fff;stroke-width:1;vector-effect:non-scaling-stroke;stroke-opacity:.8}
.overlay .band{fill:var(--hl);fill-opacity:.28;stroke:var(--hl);stroke-width:1.5;vector-effect:non-scaling-stroke}
.overlay .cross{fill:#fff;fill-opacity:.95;stroke:#000;stroke-width:1.5;vector-effect:non-scaling-stroke}
#matrix-box{cursor:crosshair}
#mx-readout{font:13px/1.4 "DejaVu Sans Mono",Menlo,monospace;background:#fff;border:1px solid var(--line);padding:4px 8px;margin:6px 0 0;white-space:pre-wrap;min-width:250px}
figure.thumb figcaption,.passes figcaption{min-width:0}
#mx-zoom .zcross{position:absolute;background:rgba(255,255,255,.92);outline:1.5px solid #000}
.chart .axisline{stroke:#333}
.chart .grid{stroke:#e3e0d8}
.chart .kept{fill:#fff1c1}
#learner{border-top:1px solid var(--line);margin-top:12px}
.lm-controls{margin:6px 0;line-height:2.2}
.lm-controls button{margin-right:6px}
.lm-controls input{width:3.5em}
#lm-grid input{width:5em;font:13px "DejaVu Sans Mono",Menlo,monospace;text-align:right}
#lm-grid input.bad{background:#ffe0dc}
.lm-tables{display:flex;flex-wrap:wrap;gap:16px}
.lm-trace{max-height:420px;overflow:auto;border:1px solid var(--line);padding:4px}
.warn{color:#8a2a10}
svg.diagram.off{display:none}
.prepared{margin:2px 0 4px;font-size:14px}
.prepared a{margin:0 2px}
p.pick{margin:4px 0 0;font-size:13px;color:var(--accent);max-width:440px;min-height:1em}
#wireframe{cursor:pointer}
.wirebox{position:relative;line-height:0;width:min-content}
.wirebox .overview{position:absolute;right:4px;top:4px;border:1px solid #999;background:#fff;pointer-events:none}
.overview .obg{fill:#fff}
.overview .dot{fill:var(--accent)}
.overview .frame{fill:none;stroke:var(--accent);stroke-width:1.5;vector-effect:non-scaling-stroke}
.turnset{display:inline-block;line-height:0}
.turnset .off{display:none}
.turn-none{display:inline-flex;align-items:center;justify-content:center;text-align:center;line-height:1.3;padding:8px;font-size:13px;color:var(--muted);background:#eeebe3;border:1px dashed #aaa}
.turn-readout{margin:4px 0 8px;font-size:14px;color:#1a5fb4}
)css";

const char* const kExplainScript = R"js(
(function () {
  'use strict';
  var steps = Array.prototype.slice.call(document.querySelectorAll('section.step'));
  var count = steps.length, cur = 1;
  document.body.classList.add('js');
  function show(k, navigated) {
    k = Math.max(1, Math.min(count, k | 0));
    cur = k;
    steps.forEach(function (s) { s.classList.toggle('current', +s.dataset.step === k); });
    document.querySelectorAll('#stepbar a').forEach(function (a) { a.classList.toggle('current', +a.dataset.step === k); });
    document.body.setAttribute('data-current', k);
    var play = document.querySelector('#step-' + k + ' svg.diagram:not(.off)');
    if (play) { play.classList.remove('play'); void play.getBoundingClientRect(); play.classList.add('play'); }
    if (!navigated) return;
    var h = '#step-' + k;
    if (location.hash !== h) { try { history.replaceState(null, '', h); } catch (e) { location.hash = h; } }
    steps[k - 1].scrollIntoView({ block: 'start' });
  }
  // #step-N (a link, a bookmark) or ?step=N (a screenshot that should not scroll).
  function fromHash() {
    var m = /^#step-(\d+)$/.exec(location.hash) || /[?&]step=(\d+)/.exec(location.search);
    return m ? +m[1] : 1;
  }
  document.addEventListener('click', function (e) {
    var pg = e.target.closest ? e.target.closest('a[data-page]') : null;
    if (pg) { e.preventDefault(); window.lfmExplain.navigate(pg.getAttribute('data-page') + '?step=' + cur); return; }
    var a = e.target.closest ? e.target.closest('a[data-go]') : null;
    if (!a) return;
    e.preventDefault();
    var g = a.getAttribute('data-go');
    show(g === 'start' ? 1 : g === 'prev' ? cur - 1 : g === 'next' ? cur + 1 : +g, true);
  });
  document.querySelectorAll('button.replay').forEach(function (b) {
    b.addEventListener('click', function () { show(cur, false); });
  });

  // Step 2: the wireframe and the rig, turned with W S A D and zoomed with = and -.
  var mesh = null, yaw = 0, pitch = 0, zoom = 1, wire = null;
  var md = document.getElementById('mesh-data');
  if (md) { try { mesh = JSON.parse(md.textContent); } catch (e) { mesh = null; } }
  function rotate(q) {  // yaw about the second axis, then pitch about the first
    var cy = Math.cos(yaw), sy = Math.sin(yaw), cp = Math.cos(pitch), sp = Math.sin(pitch);
    var x = cy * q[0] + sy * q[2], z = -sy * q[0] + cy * q[2], y = q[1];
    return [x, cp * y - sp * z, sp * y + cp * z];
  }
  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function cross(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }
  function f(x) { return x.toFixed(1); }
  function project() {  // the wireframe's projection at the current turn (drawWire, the click)
    var c = mesh.cam, R = c.R, o = mesh.centroid;
    var oc = [dot(R.slice(0, 3), o) + c.t[0], dot(R.slice(3, 6), o) + c.t[1], dot(R.slice(6, 9), o) + c.t[2]];
    var cam = mesh.v.map(function (X) {
      var d = sub(X, o), q = [dot(R.slice(0, 3), d), dot(R.slice(3, 6), d), dot(R.slice(6, 9), d)];
      var r = rotate(q);
      return [r[0] + oc[0], r[1] + oc[1], r[2] + oc[2]];
    });
    var px = cam.map(function (p) { return [c.fx * p[0] / p[2] + c.skew * p[1] / p[2] + c.cx, c.fy * p[1] / p[2] + c.cy]; });
    function facing(t) {
      var a = cam[t[0]], b = cam[t[1]], d = cam[t[2]];
      if (a[2] <= 0 || b[2] <= 0 || d[2] <= 0) return false;
      var n = cross(sub(b, a), sub(d, a)), m = [(a[0] + b[0] + d[0]) / 3, (a[1] + b[1] + d[1]) / 3, (a[2] + b[2] + d[2]) / 3];
      return -dot(m, n) > 0;
    }
    wire = { px: px, cam: cam, facing: facing };
    return wire;
  }
  function drawWire() {
    var w = project(), px = w.px, facing = w.facing, seen = {}, path = [];
    mesh.t.forEach(function (t) {
      if (!facing(t)) return;
      for (var e = 0; e < 3; ++e) {
        var a = t[e], b = t[(e + 1) % 3], k = Math.min(a, b) + ',' + Math.max(a, b);
        if (seen[k]) continue;
        seen[k] = 1;
        path.push('M' + f(px[a][0]) + ' ' + f(px[a][1]) + 'L' + f(px[b][0]) + ' ' + f(px[b][1]));
      }
    });
    document.getElementById('wf-edges').setAttribute('d', path.join(''));
    function pts(t) { return t.map(function (v) { return f(px[v][0]) + ',' + f(px[v][1]); }).join(' '); }
    var ring = '';
    mesh.D.forEach(function (i) { if (i !== mesh.T && facing(mesh.t[i])) ring += '<polygon class="ring" points="' + pts(mesh.t[i]) + '"/>'; });
    document.getElementById('wf-ring').innerHTML = ring;
    var chosen = document.querySelector('#wireframe .chosen');
    chosen.setAttribute('points', pts(mesh.t[mesh.T]));
    chosen.style.display = facing(mesh.t[mesh.T]) ? '' : 'none';
    var vd = document.getElementById('wf-vertex');
    vd.setAttribute('cx', f(px[mesh.vertex][0]));
    vd.setAttribute('cy', f(px[mesh.vertex][1]));
    var v = mesh.view, side = v[2] / zoom, cx = v[0] + v[2] / 2, cy = v[1] + v[2] / 2;
    var vb = [cx - side / 2, cy - side / 2, side, side].map(f).join(' ');
    var svg = document.getElementById('wireframe');
    svg.setAttribute('viewBox', vb);
    var bg = svg.querySelector('.wirebg');
    bg.setAttribute('x', f(cx - side / 2)); bg.setAttribute('y', f(cy - side / 2));
    bg.setAttribute('width', f(side)); bg.setAttribute('height', f(side));
    vd.setAttribute('r', f(side / 110));
    // The overview: the whole model at this turn (the facing triangles' corners), the view framed.
    var ov = document.getElementById('wf-overview');
    if (!ov) return;
    var x0 = v[0], y0 = v[1], x1 = v[0] + v[2], y1 = v[1] + v[2];
    mesh.t.forEach(function (t) {
      if (!facing(t)) return;
      t.forEach(function (i) { x0 = Math.min(x0, px[i][0]); y0 = Math.min(y0, px[i][1]); x1 = Math.max(x1, px[i][0]); y1 = Math.max(y1, px[i][1]); });
    });
    var os = Math.max(x1 - x0, y1 - y0) * (1 + 2 * 0.04), ox = (x0 + x1) / 2 - os / 2, oy = (y0 + y1) / 2 - os / 2;
    ov.setAttribute('viewBox', [ox, oy, os, os].map(f).join(' '));
    var ob = document.getElementById('wf-overview-bg');
    document.getElementById('wf-overview-edges').setAttribute('stroke-width', f(os / ov.width.baseVal.value));
    ob.setAttribute('x', f(ox)); ob.setAttribute('y', f(oy)); ob.setAttribute('width', f(os)); ob.setAttribute('height', f(os));
    var T = mesh.t[mesh.T], dot = document.getElementById('wf-overview-dot');
    dot.setAttribute('cx', f((px[T[0]][0] + px[T[1]][0] + px[T[2]][0]) / 3));
    dot.setAttribute('cy', f((px[T[0]][1] + px[T[1]][1] + px[T[2]][1]) / 3));
    dot.setAttribute('r', f(os / 40));
    var fr = document.getElementById('wf-overview-frame');
    fr.setAttribute('x', f(cx - side / 2)); fr.setAttribute('y', f(cy - side / 2));
    fr.setAttribute('width', f(side)); fr.setAttribute('height', f(side));
  }
  // Step 2: clicking a triangle of the wireframe makes it the page's triangle: the front-most
  // facing triangle under the pointer (nearest centroid depth); a triangle the run prepared
  // (--triangles) opens its page at this step, another is named with the command that makes it.
  function pickTriangle(x, y) {
    if (!wire) project();
    var best = -1, depth = Infinity;
    mesh.t.forEach(function (t, i) {
      if (!wire.facing(t)) return;
      var a = wire.px[t[0]], b = wire.px[t[1]], c = wire.px[t[2]];
      var d0 = (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0]);
      var d1 = (c[0] - b[0]) * (y - b[1]) - (c[1] - b[1]) * (x - b[0]);
      var d2 = (a[0] - c[0]) * (y - c[1]) - (a[1] - c[1]) * (x - c[0]);
      if (!((d0 >= 0 && d1 >= 0 && d2 >= 0) || (d0 <= 0 && d1 <= 0 && d2 <= 0))) return;
      var z = wire.cam[t[0]][2] + wire.cam[t[1]][2] + wire.cam[t[2]][2];
      if (z < depth) { depth = z; best = i; }
    });
    return best;
  }
  function triangleCentre(i) {  // client coordinates of triangle i's centroid on the wireframe
    var svg = document.getElementById('wireframe');
    if (!wire) project();
    if (!svg || !wire.facing(mesh.t[i])) return null;
    var t = mesh.t[i], pt = svg.createSVGPoint();
    pt.x = (wire.px[t[0]][0] + wire.px[t[1]][0] + wire.px[t[2]][0]) / 3;
    pt.y = (wire.px[t[0]][1] + wire.px[t[1]][1] + wire.px[t[2]][1]) / 3;
    var q = pt.matrixTransform(svg.getScreenCTM());
    return [q.x, q.y];
  }
  var wf = document.getElementById('wireframe');
  if (wf && mesh) {
    wf.addEventListener('click', function (e) {
      var pt = wf.createSVGPoint();
      pt.x = e.clientX; pt.y = e.clientY;
      var q = pt.matrixTransform(wf.getScreenCTM().inverse()), t = pickTriangle(q.x, q.y);
      var note = document.getElementById('wf-pick');
      if (t < 0) return;
      if (t === mesh.T) { note.textContent = 'Triangle ' + t + ' is this page\'s triangle.'; return; }
      var page = mesh.pages ? mesh.pages[String(t)] : null;
      if (page) { window.lfmExplain.navigate(page + '?step=' + cur); return; }
      note.textContent = 'Triangle ' + t + ' was not prepared by this run: ' + mesh.remake.replace('TRIANGLE', t) +
        (mesh.pages ? ' (prepared here: ' + Object.keys(mesh.pages).join(', ') + ')' : '') + '.';
    });
  }
  function drawRig() {
    var g = mesh.rig, toward = cross(g.right, g.up), s = g.scale * zoom;
    function local(X) { var d = sub(X, g.o); return rotate([dot(d, g.right), dot(d, g.up), dot(d, toward)]); }
    function P(q) { return [220 + s * q[0], 220 - s * q[1]]; }
    var lv = mesh.v.map(local), seen = {}, path = [];
    mesh.t.forEach(function (t) {
      var n = cross(sub(lv[t[1]], lv[t[0]]), sub(lv[t[2]], lv[t[0]]));
      if (n[2] <= 0) return;
      for (var e = 0; e < 3; ++e) {
        var a = t[e], b = t[(e + 1) % 3], k = Math.min(a, b) + ',' + Math.max(a, b);
        if (seen[k]) continue;
        seen[k] = 1;
        var p = P(lv[a]), q = P(lv[b]);
        path.push('M' + f(p[0]) + ' ' + f(p[1]) + 'L' + f(q[0]) + ' ' + f(q[1]));
      }
    });
    document.getElementById('rig-mesh').setAttribute('d', path.join(''));
    var html = '';
    g.cams.forEach(function (c, u) {
      var q = local([c[0], c[1], c[2]]), p = P(q), cls = 'cam' + (c[3] ? ' seen' : '') + (q[2] < 0 ? ' behind' : '') + (u === g.page ? ' page' : '');
      if (c[3]) html += '<line x1="220" y1="220" x2="' + f(p[0]) + '" y2="' + f(p[1]) + '" class="ray"/>';
      html += '<circle cx="' + f(p[0]) + '" cy="' + f(p[1]) + '" r="' + (c[3] ? 4 : 3) + '" class="' + cls + '"><title>view ' + u + '</title></circle>';
    });
    document.getElementById('rig-cams').innerHTML = html;
    document.getElementById('rig-horizon').style.display = (yaw === 0 && pitch === 0) ? '' : 'none';
  }
  // Step 1: W S A D show the drawing from the next direction it was made from (explain_svg.cpp
  // svg_parameters), = and - zoom it about its centre.
  var dyaw = 0, dpitch = 0, dzoom = 1;
  function turnDiagram(e) {
    var k = e.key.toLowerCase(), all = document.querySelectorAll('#step-1 svg.diagram');
    if (!all.length) return;
    var ys = 0, ps = 0;
    all.forEach(function (s) { ys = Math.max(ys, +s.dataset.yaw); ps = Math.max(ps, +s.dataset.pitch); });
    if (k === 'w') dpitch = Math.min(ps, dpitch + 1); else if (k === 's') dpitch = Math.max(-ps, dpitch - 1);
    else if (k === 'a') dyaw = Math.max(-ys, dyaw - 1); else if (k === 'd') dyaw = Math.min(ys, dyaw + 1);
    else if (k === '=' || k === '+') dzoom *= 1.25; else if (k === '-') dzoom /= 1.25;
    else return;
    e.preventDefault();
    var w = 600 / dzoom, h = 420 / dzoom;
    all.forEach(function (s) {
      s.classList.toggle('off', !(+s.dataset.yaw === dyaw && +s.dataset.pitch === dpitch));
      s.setAttribute('viewBox', [300 - w / 2, 210 - h / 2, w, h].map(f).join(' '));
    });
  }
  // Steps 7 and 9: W S A D show the frames from the next direction lfm explain rendered them
  // from (the page camera turned about the triangle by step 2's key step, with step 2's signs:
  // explain_render.cpp turned_camera), = and - enlarge them. The two steps share the direction.
  var tyaw = 0, tpitch = 0, tzoom = 1;
  function applyTurn() {
    document.querySelectorAll('.turnset').forEach(function (set) {
      var found = false;
      set.querySelectorAll('img.turn').forEach(function (im) {
        var on = +im.dataset.yaw === tyaw && +im.dataset.pitch === tpitch;
        im.classList.toggle('off', !on);
        found = found || on;
        if (!im.dataset.w) { im.dataset.w = im.getAttribute('width'); im.dataset.h = im.getAttribute('height'); }
        im.setAttribute('width', Math.round(im.dataset.w * tzoom));
        im.setAttribute('height', Math.round(im.dataset.h * tzoom));
      });
      var none = set.querySelector('.turn-none');
      if (none) {
        none.classList.toggle('off', found);
        if (!none.dataset.w) { none.dataset.w = parseFloat(none.style.width); none.dataset.h = parseFloat(none.style.height); }
        none.style.width = Math.round(none.dataset.w * tzoom) + 'px';
        none.style.height = Math.round(none.dataset.h * tzoom) + 'px';
      }
    });
    document.querySelectorAll('.turn-readout').forEach(function (p) {
      var d = +p.dataset.deg;
      p.textContent = tyaw === 0 && tpitch === 0 ? 'Camera: the page camera.' :
        'Camera: the page camera, the model turned ' + (tyaw * d) + '\u00b0 about its vertical axis and ' + (tpitch * d) +
        '\u00b0 about its horizontal axis through the triangle (no photograph from here; the numbers are the page camera\'s).';
    });
  }
  function turnFrames(e) {
    var k = e.key.toLowerCase(), all = document.querySelectorAll('img.turn'), ys = 0, ps = 0;
    if (!all.length) return;
    all.forEach(function (im) { ys = Math.max(ys, +im.dataset.yaw); ps = Math.max(ps, +im.dataset.pitch); });
    if (k === 'w') tpitch = Math.max(-ps, tpitch - 1); else if (k === 's') tpitch = Math.min(ps, tpitch + 1);
    else if (k === 'a') tyaw = Math.max(-ys, tyaw - 1); else if (k === 'd') tyaw = Math.min(ys, tyaw + 1);
    else if (k === '=' || k === '+') tzoom *= 1.25; else if (k === '-') tzoom /= 1.25;
    else return;
    e.preventDefault();
    applyTurn();
  }
  document.addEventListener('keydown', function (e) {
    if (e.altKey || e.ctrlKey || e.metaKey) return;
    if (e.key === 'ArrowRight') { show(cur + 1, true); e.preventDefault(); return; }
    if (e.key === 'ArrowLeft') { show(cur - 1, true); e.preventDefault(); return; }
    if (e.key === 'Home') { show(1, true); e.preventDefault(); return; }
    if (cur === 1) { turnDiagram(e); return; }
    if (cur === 7 || cur === 9) { turnFrames(e); return; }
    if (!mesh || cur !== 2) return;
    var k = e.key.toLowerCase(), step = Math.PI / 18;
    if (k === 'w') pitch -= step; else if (k === 's') pitch += step;
    else if (k === 'a') yaw -= step; else if (k === 'd') yaw += step;
    else if (k === '=' || k === '+') zoom *= 1.25; else if (k === '-') zoom /= 1.25;
    else return;
    e.preventDefault();
    drawWire();
    drawRig();
  });

  // Step 5: the matrix highlight follows a texel (a matrix row) and a view (a matrix column).
  var mxd = document.getElementById('matrix-data');
  var mx = mxd ? JSON.parse(mxd.textContent) : null;
  function setCell(row, col) {
    if (!mx) return;
    row = Math.max(0, Math.min(mx.rows.length - 1, row));
    col = Math.max(0, Math.min(mx.cols.length - 1, col));
    var r = document.getElementById('mx-row'), c = document.getElementById('mx-col'), x = document.getElementById('mx-cross');
    r.setAttribute('y', row); r.setAttribute('data-row', row);
    c.setAttribute('x', col); c.setAttribute('data-col', col);
    x.setAttribute('x', col); x.setAttribute('y', row);
    var ri = mx.rows[row], ci = mx.cols[col], v = '';
    document.getElementById('mx-readout').textContent =
      'row ' + row + ': triangle ' + ri[0] + ', texel (' + ri[2] + ', ' + ri[3] + ') = index ' + ri[1] + ', hat ' + ri[4] +
      '\ncolumn ' + col + ': view-map cell (' + ci[1] + ', ' + ci[2] + '), index ' + ci[0] + v;
    document.querySelectorAll('#cell-picker rect').forEach(function (e) { e.classList.toggle('picked', +e.getAttribute('data-col') === col); });
    var lens = document.getElementById('mx-zoom');
    if (lens) {
      var zx = +lens.getAttribute('data-zx'), zy = +lens.getAttribute('data-zy'), half = +lens.getAttribute('data-half');
      lens.style.backgroundPosition = '0px ' + (-(row - half) * zy) + 'px';
      document.getElementById('mx-zoom-col').style.left = (col * zx) + 'px';
      document.getElementById('mx-zoom-cross').style.left = (col * zx) + 'px';
    }
  }
  var box = document.getElementById('matrix-box');
  if (box && mx) {
    var pick = function (e) {
      var b = box.getBoundingClientRect();
      setCell(Math.floor((e.clientY - b.top) / b.height * mx.rows.length), Math.floor((e.clientX - b.left) / b.width * mx.cols.length));
    };
    box.addEventListener('mousemove', pick);
    box.addEventListener('click', pick);
    var tex = document.getElementById('tex-picker');
    if (tex) {
      var texPick = function (e) {
        var b = tex.getBoundingClientRect(), S = mx.S;
        var i = Math.floor((e.clientX - b.left) / b.width * S), j = S - 1 - Math.floor((e.clientY - b.top) / b.height * S);
        if (i < 0 || j < 0 || i + j > S - 1) return;
        var cur = +document.getElementById('mx-col').getAttribute('data-col');
        setCell(mx.start + j * S - j * (j - 1) / 2 + i, cur);
      };
      tex.addEventListener('mousemove', texPick);
      tex.addEventListener('click', texPick);
    }
    document.querySelectorAll('#cell-picker rect').forEach(function (rc) {
      var go = function () { setCell(+document.getElementById('mx-row').getAttribute('data-row'), +rc.getAttribute('data-col')); };
      rc.addEventListener('mouseenter', go);
      rc.addEventListener('click', go);
    });
  }

  window.addEventListener('hashchange', function () { if (fromHash() !== cur) show(fromHash(), true); });
  window.lfmExplain = { show: show, current: function () { return cur; }, count: count, pick: pickTriangle,
                        triangleCentre: triangleCentre, turn: function () { return [tyaw, tpitch]; }, navigate: function (url) { location.href = url; } };
  show(fromHash());
})();
)js";

}  // namespace lfm
