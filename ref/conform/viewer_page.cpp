// The `lfm view` page (viewer.h): HTML, CSS and a WebGL2 renderer of the bundle format that
// follows ref/render/README.md and "Bundle format" and nothing else.
#include "ref/conform/viewer.h"

namespace lfm {

const std::string& viewer_page_html() {
  static const std::string page = R"LFMPAGE(<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>lfm view</title>
<style>
body { font: 14px/1.4 sans-serif; margin: 12px; background: #1b1d22; color: #dde; }
header { margin-bottom: 8px; }
canvas { border: 1px solid #556; display: block; cursor: grab; }
select, button { font: inherit; }
.help { color: #aab; }
#frames, #webgl { display: none; }
#status { color: #aab; }
</style></head>
<body>
<header><b>lfm view</b> <span id="name"></span> &middot; camera <select id="camera"></select>
<span id="info"></span></header>
<canvas id="canvas" tabindex="0"></canvas>
<p class="help">W/S/A/D or drag: turn the model &middot; = / &minus; or the wheel: zoom &middot;
choosing a camera resets the view. Rendered with WebGL2 as a fixed-function GPU would: a depth
pre-pass, then every term pass of the plan (surface atlas &times; view atlas &times; RGB_SCALE,
ONE/ONE add or reverse subtract, depth EQUAL) into an RGBA8 framebuffer object
(<code>?variant=half-float-target</code>: RGBA16F).</p>
<div id="status">loading</div><pre id="webgl"></pre><div id="frames"></div>
<script src="bundle.js"></script>
<script>
"use strict";
const B = window.LFM_BUNDLE, ATLAS = window.LFM_ATLASES;
const params = new URLSearchParams(location.search);
// Deliberately broken variants, for checking the checker (viewer_browser.h viewer_variants):
// rgb-scale-on-unit0 (RGB_SCALE applied to the surface texel before the product, where
// fixed-function GL with the scale on unit 0 would clamp it), drop-subtract (reverse-subtract
// passes left out), mirror-view-map (view-map x mirrored), one-view-resolution (every owner
// read at view_maps.resolution, ignoring a version-2 bundle's per-owner resolutions). And one
// departure from the spec that is not a mistake: half-float-target (an RGBA16F colour buffer
// instead of RGBA8, EXT_color_buffer_float; read back as floats and rounded to 8 bits once,
// to nearest even, as raster/'s half_float buffer is; checked with conform check --profile wide).
const VARIANT = params.get("variant") || "";
const VARIANTS = ["", "rgb-scale-on-unit0", "drop-subtract", "mirror-view-map", "one-view-resolution",
                  "half-float-target", "bc1-s3tc-upload"];
const HALF = VARIANT === "half-float-target";
const statusEl = document.getElementById("status");

// ---- Cameras (calibration.h conventions: X_cam = R X + t, pixel centres at integers, v down)
function toCamera(c, X) {
  const R = c.rotation, t = c.translation;
  return [R[0] * X[0] + R[1] * X[1] + R[2] * X[2] + t[0],
          R[3] * X[0] + R[4] * X[1] + R[5] * X[2] + t[1],
          R[6] * X[0] + R[7] * X[1] + R[8] * X[2] + t[2]];
}
function centreOf(c) {  // C = -R^T t
  const R = c.rotation, t = c.translation;
  return [-(R[0] * t[0] + R[3] * t[1] + R[6] * t[2]),
          -(R[1] * t[0] + R[4] * t[1] + R[7] * t[2]),
          -(R[2] * t[0] + R[5] * t[1] + R[8] * t[2])];
}
// The depth range of a frame (ref/render/README.md): n = 0.99 min Z, f = 1.01 max Z over
// the mesh's vertices, n >= 1e-4 f.
function depthRange(c) {
  let zmin = Infinity, zmax = -Infinity;
  for (const v of B.mesh.vertices) {
    const z = toCamera(c, v)[2];
    zmin = Math.min(zmin, z);
    zmax = Math.max(zmax, z);
  }
  if (!(zmax > 0)) return [1, 2];
  const far = zmax * (1 + 0.01);
  let near = zmin > 0 ? zmin * (1 - 0.01) : 0;
  near = Math.max(near, 1e-4 * far);
  return [near, far];
}

// ---- Per-frame vertex data: clip positions and texture coordinates, in double, each rounded
// once to float (Float32Array) as the reference's draw list does.
const tris = B.mesh.triangles, verts = B.mesh.vertices, nt = tris.length;
// View maps: one N for every owner (version 1), or owner o's own B.view_maps.resolutions[o].
const resOf = o => B.view_maps.resolutions && VARIANT !== "one-view-resolution" ? B.view_maps.resolutions[o]
                                                                               : B.view_maps.resolution;
// Adaptive rank (bundle version 2): owner o has B.owners.ranks[o] terms, and term k's atlases
// have their own sizes; a fixed-rank bundle gives every owner B.rank and every term the
// bundle's atlas sizes.
const rankOf = o => B.owners.ranks ? B.owners.ranks[o] : B.rank;
const atlasSize = (k, kind) => B.terms[k][kind + "_atlas"] || B[kind + "_maps"].atlas;
const ownerOf = (t, j) => B.slots === 3 ? tris[t][j] : t;
// The triangles of each draw: set 0 the depth pre-pass (every triangle), set 1 + k * slots + j
// term k's passes of slot j (the triangles whose slot-j owner has term k), ascending.
const drawSets = [Array.from({length: nt}, (_, t) => t)];
for (let k = 0; k < B.rank; ++k)
  for (let j = 0; j < B.slots; ++j) {
    const list = [];
    for (let t = 0; t < nt; ++t) if (rankOf(ownerOf(t, j)) > k) list.push(t);
    drawSets.push(list);
  }
function frameData(c) {
  const [n, f] = depthRange(c);
  const W = c.width, H = c.height;
  const clip = verts.map(v => {
    const p = toCamera(c, v), X = p[0], Y = p[1], Z = p[2];
    return [(2 / W) * (c.fx * X + c.skew * Y + (c.cx + 0.5) * Z) - Z,
            Z - (2 / H) * (c.fy * Y + (c.cy + 0.5) * Z),
            ((f + n) * Z - 2 * f * n) / (f - n), Z];
  });
  const C = centreOf(c);
  return drawSets.map((list, set) => {
    const k = set === 0 ? -1 : Math.floor((set - 1) / B.slots), j = set === 0 ? 0 : (set - 1) % B.slots;
    const pos = new Float32Array(list.length * 12), s0 = new Float32Array(list.length * 6),
          s1 = new Float32Array(list.length * 6);
    const [Ws, Hs] = k < 0 ? [1, 1] : atlasSize(k, "surface"), [Wv, Hv] = k < 0 ? [1, 1] : atlasSize(k, "view");
    list.forEach((t, e) => {
      for (let q = 0; q < 3; ++q) pos.set(clip[tris[t][q]], (e * 3 + q) * 4);
      if (k < 0) return;  // the depth pre-pass samples nothing
      const S = B.surface_maps.triangle_size[t];
      const bx = B.surface_maps.blocks[t][j][0], by = B.surface_maps.blocks[t][j][1];
      const corner = [[0.5, 0.5], [S - 0.5, 0.5], [0.5, S - 0.5]];
      const owner = ownerOf(t, j);
      const F = B.owners.frames[owner], tile = B.view_maps.tiles[owner], N = resOf(owner);
      for (let q = 0; q < 3; ++q) {
        const i = (e * 3 + q) * 2;
        s0[i] = (bx + corner[q][0]) / Ws;
        s0[i + 1] = (by + corner[q][1]) / Hs;
        const P = verts[tris[t][q]];
        const dx = C[0] - P[0], dy = C[1] - P[1], dz = C[2] - P[2];
        const len = Math.sqrt(dx * dx + dy * dy + dz * dz);
        const d = [dx / len, dy / len, dz / len];
        let x = d[0] * F[0] + d[1] * F[1] + d[2] * F[2];
        if (VARIANT === "mirror-view-map") x = -x;
        const y = d[0] * F[3] + d[1] * F[4] + d[2] * F[5];
        s1[i] = (tile[0] + 1 + (x + 1) * N / 2) / Wv;
        s1[i + 1] = (tile[1] + 1 + (y + 1) * N / 2) / Hv;
      }
    });
    return {pos, uv0: s0, uv1: s1, count: list.length * 3};
  });
}

// ---- WebGL2
const canvas = document.getElementById("canvas");
const gl = canvas.getContext("webgl2", {antialias: false, depth: false, stencil: false, alpha: false,
                                         preserveDrawingBuffer: true});
const VS = `#version 300 es
in vec4 a_pos; in vec2 a_uv0; in vec2 a_uv1;
out vec2 v_uv0; out vec2 v_uv1;
void main() { v_uv0 = a_uv0; v_uv1 = a_uv1; gl_Position = a_pos; }`;
// Fixed-function MODULATE of unit 0 (surface) by unit 1 (view) with RGB_SCALE on the product,
// clamped to [0, 1] as the texture combiner clamps; the depth pre-pass draws black.
const FS = `#version 300 es
precision highp float;
uniform sampler2D u_surface; uniform sampler2D u_view; uniform float u_scale; uniform int u_mode;
in vec2 v_uv0; in vec2 v_uv1; out vec4 o;
void main() {
  if (u_mode == 0) { o = vec4(0.0, 0.0, 0.0, 1.0); return; }
  vec3 s = texture(u_surface, v_uv0).rgb, v = texture(u_view, v_uv1).rgb;
  if (u_mode == 2) { o = vec4(clamp(s * u_scale, 0.0, 1.0) * v, 1.0); return; }  // fault
  o = vec4(clamp(s * v * u_scale, 0.0, 1.0), 1.0);
}`;
function shader(type, src) {
  const s = gl.createShader(type);
  gl.shaderSource(s, src);
  gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
  return s;
}
// The half-float buffer shown on the canvas: each pixel copied (the canvas converts to 8 bits).
const COPY_VS = `#version 300 es
void main() { gl_Position = vec4(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0, 0.0, 1.0); }`;
const COPY_FS = `#version 300 es
precision highp float;
uniform sampler2D u_frame; out vec4 o;
void main() { o = texelFetch(u_frame, ivec2(gl_FragCoord.xy), 0); }`;
let program, loc, textures = {}, fbo = null, fboSize = [0, 0], fboColor = null, buffers = null, copyProgram = null;
function setupGl() {
  if (!gl) throw new Error("WebGL2 is not available in this browser");
  program = gl.createProgram();
  gl.attachShader(program, shader(gl.VERTEX_SHADER, VS));
  gl.attachShader(program, shader(gl.FRAGMENT_SHADER, FS));
  gl.bindAttribLocation(program, 0, "a_pos");
  gl.bindAttribLocation(program, 1, "a_uv0");
  gl.bindAttribLocation(program, 2, "a_uv1");
  gl.linkProgram(program);
  if (!gl.getProgramParameter(program, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(program));
  loc = {surface: gl.getUniformLocation(program, "u_surface"), view: gl.getUniformLocation(program, "u_view"),
         scale: gl.getUniformLocation(program, "u_scale"), mode: gl.getUniformLocation(program, "u_mode")};
  if (HALF) {
    if (!gl.getExtension("EXT_color_buffer_float"))
      throw new Error("half-float-target: this WebGL2 has no EXT_color_buffer_float");
    copyProgram = gl.createProgram();
    gl.attachShader(copyProgram, shader(gl.VERTEX_SHADER, COPY_VS));
    gl.attachShader(copyProgram, shader(gl.FRAGMENT_SHADER, COPY_FS));
    gl.linkProgram(copyProgram);
    if (!gl.getProgramParameter(copyProgram, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(copyProgram));
  }
}
// What this browser's WebGL is (the backend, its declared subpixel precision, the depth bits
// of our framebuffer object), for the run's report.
function webglInfo() {
  const dbg = gl.getExtension("WEBGL_debug_renderer_info");
  gl.bindFramebuffer(gl.FRAMEBUFFER, fbo);
  const info = {
    renderer: dbg ? gl.getParameter(dbg.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER),
    vendor: dbg ? gl.getParameter(dbg.UNMASKED_VENDOR_WEBGL) : gl.getParameter(gl.VENDOR),
    version: gl.getParameter(gl.VERSION),
    subpixel_bits: gl.getParameter(gl.SUBPIXEL_BITS),
    depth_bits: gl.getFramebufferAttachmentParameter(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT,
                                                     gl.FRAMEBUFFER_ATTACHMENT_DEPTH_SIZE),
    s3tc: !!gl.getExtension("WEBGL_compressed_texture_s3tc"), bc1: bc1Upload};
  gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  return info;
}
// BC1 atlases (ref/bundle/README.md "Compressed atlases"): a KTX 1 file holding one
// GL_COMPRESSED_RGB_S3TC_DXT1_EXT image; its blocks start after the 64-byte header, the
// key/value data and the 4-byte imageSize.
function ktxBlocks(name, bytes) {
  const v = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  if (bytes.length < 68 || v.getUint32(28, true) !== 0x83F0) throw new Error("atlas " + name + " is not a BC1 KTX file");
  const w = v.getUint32(36, true), h = v.getUint32(40, true), kv = v.getUint32(60, true);
  const size = v.getUint32(64 + kv, true);
  if (size !== w * h / 2 || 68 + kv + size !== bytes.length) throw new Error("atlas " + name + ": KTX sizes disagree");
  return {w, h, blocks: bytes.subarray(68 + kv, 68 + kv + size)};
}
// Without WEBGL_compressed_texture_s3tc: the blocks decoded here by the EXT spec's formula
// (ref/conform/SPEC.md "BC1 atlases": the RGB565 endpoints as reals c/31 and c/63, the 1/3,
// 2/3 and 1/2 colours real combinations of them, each channel rounded once to 8 bits,
// halves up; index 3 of the 3-colour mode black), in integers, and uploaded as RGB8.
function decodeBc1(w, h, blocks) {
  const out = new Uint8Array(w * h * 3), bw = w / 4;
  const chan = c => [(c >> 11) & 31, (c >> 5) & 63, c & 31], max = [31, 63, 31];
  // round(255 n / d), halves up, for the combination n / d of a channel's units.
  const q = (n, d) => Math.floor((510 * n + d) / (2 * d));
  for (let b = 0; b < blocks.length / 8; ++b) {
    const o = 8 * b, c0 = blocks[o] | blocks[o + 1] << 8, c1 = blocks[o + 2] | blocks[o + 3] << 8;
    const e0 = chan(c0), e1 = chan(c1);
    const pal = [e0.map((x, c) => q(x, max[c])), e1.map((x, c) => q(x, max[c]))];
    if (c0 > c1) {
      pal.push(e0.map((x, c) => q(2 * x + e1[c], 3 * max[c])), e0.map((x, c) => q(x + 2 * e1[c], 3 * max[c])));
    } else {
      pal.push(e0.map((x, c) => q(x + e1[c], 2 * max[c])), [0, 0, 0]);
    }
    const bx = b % bw, by = Math.floor(b / bw);
    for (let t = 0; t < 16; ++t) {
      const idx = (blocks[o + 4 + (t >> 2)] >> (2 * (t & 3))) & 3, x = 4 * bx + (t & 3), y = 4 * by + (t >> 2);
      out.set(pal[idx], 3 * (y * w + x));
    }
  }
  return out;
}
let bc1Upload = "none";
async function loadAtlases() {
  // By default the page decodes BC1 blocks itself by the EXT formula (viewer.h: the browser's
  // own decode, SwiftShader's, differs by more than the exact rule's mean allows); the
  // variant bc1-s3tc-upload hands the blocks to WebGL through the extension.
  const s3tc = VARIANT === "bc1-s3tc-upload" ? gl.getExtension("WEBGL_compressed_texture_s3tc") : null;
  if (VARIANT === "bc1-s3tc-upload" && !s3tc) throw new Error("bc1-s3tc-upload: this browser has no WEBGL_compressed_texture_s3tc");
  for (const [name, url] of Object.entries(ATLAS)) {
    const tex = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, tex);
    gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
    if (url.startsWith("data:application/octet-stream")) {  // a KTX file of BC1 blocks
      const bin = atob(url.slice(url.indexOf(",") + 1)), bytes = new Uint8Array(bin.length);
      for (let i = 0; i < bin.length; ++i) bytes[i] = bin.charCodeAt(i);
      const {w, h, blocks} = ktxBlocks(name, bytes);
      if (s3tc) {
        gl.compressedTexImage2D(gl.TEXTURE_2D, 0, s3tc.COMPRESSED_RGB_S3TC_DXT1_EXT, w, h, 0, blocks);
        bc1Upload = "WEBGL_compressed_texture_s3tc";
      } else {
        gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGB8, w, h, 0, gl.RGB, gl.UNSIGNED_BYTE, decodeBc1(w, h, blocks));
        bc1Upload = "decoded by the page";
      }
    } else {
      const img = await new Promise((resolve, reject) => {
        const im = new Image();
        im.onload = () => resolve(im);
        im.onerror = () => reject(new Error("atlas " + name + " does not decode"));
        im.src = url;
      });
      // PNG rows in file order, bytes as stored: no flip, no premultiplication, no colour management.
      gl.pixelStorei(gl.UNPACK_FLIP_Y_WEBGL, false);
      gl.pixelStorei(gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, false);
      gl.pixelStorei(gl.UNPACK_COLORSPACE_CONVERSION_WEBGL, gl.NONE);
      gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGB8, gl.RGB, gl.UNSIGNED_BYTE, img);
    }
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
    textures[name] = tex;
  }
}
function ensureFbo(W, H) {
  if (fbo && fboSize[0] === W && fboSize[1] === H) return;
  fbo = gl.createFramebuffer();
  gl.bindFramebuffer(gl.FRAMEBUFFER, fbo);
  if (HALF) {  // a texture, so that the canvas can be drawn from it
    fboColor = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, fboColor);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA16F, W, H, 0, gl.RGBA, gl.HALF_FLOAT, null);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, fboColor, 0);
    gl.bindTexture(gl.TEXTURE_2D, null);  // bound while drawn into, it would be a feedback loop
  } else {
    const color = gl.createRenderbuffer();
    gl.bindRenderbuffer(gl.RENDERBUFFER, color);
    gl.renderbufferStorage(gl.RENDERBUFFER, gl.RGBA8, W, H);
    gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.RENDERBUFFER, color);
  }
  const depth = gl.createRenderbuffer();
  gl.bindRenderbuffer(gl.RENDERBUFFER, depth);
  gl.renderbufferStorage(gl.RENDERBUFFER, gl.DEPTH_COMPONENT24, W, H);
  gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.RENDERBUFFER, depth);
  if (gl.checkFramebufferStatus(gl.FRAMEBUFFER) !== gl.FRAMEBUFFER_COMPLETE) throw new Error("incomplete FBO");
  fboSize = [W, H];
}
function upload(data) {
  const mk = (arr, size, index) => {
    const b = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, b);
    gl.bufferData(gl.ARRAY_BUFFER, arr, gl.STATIC_DRAW);
    return {b, size, index};
  };
  if (buffers) for (const v of buffers.vaos) gl.deleteVertexArray(v);
  const vaos = [], counts = [];
  for (const set of data) {
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    for (const a of [mk(set.pos, 4, 0), mk(set.uv0, 2, 1), mk(set.uv1, 2, 2)]) {
      gl.bindBuffer(gl.ARRAY_BUFFER, a.b);
      gl.enableVertexAttribArray(a.index);
      gl.vertexAttribPointer(a.index, a.size, gl.FLOAT, false, 0, 0);
    }
    vaos.push(vao);
    counts.push(set.count);
  }
  gl.bindVertexArray(null);
  buffers = {vaos, counts};
}
function draw(c) {
  const W = c.width, H = c.height;
  canvas.width = W;
  canvas.height = H;
  ensureFbo(W, H);
  upload(frameData(c));
  gl.bindFramebuffer(gl.FRAMEBUFFER, fbo);
  gl.viewport(0, 0, W, H);
  gl.disable(gl.DITHER);
  gl.disable(gl.CULL_FACE);
  gl.enable(gl.DEPTH_TEST);
  gl.clearColor(B.background[0] / 255, B.background[1] / 255, B.background[2] / 255, 0);
  gl.clearDepth(1);
  gl.depthMask(true);
  gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
  gl.useProgram(program);
  gl.uniform1i(loc.surface, 0);
  gl.uniform1i(loc.view, 1);
  for (const p of B.passes) {
    if (p.kind === "depth") {
      gl.disable(gl.BLEND);
      gl.depthFunc(gl.LESS);
      gl.depthMask(true);
      gl.uniform1i(loc.mode, 0);
      gl.bindVertexArray(buffers.vaos[0]);
      gl.drawArrays(gl.TRIANGLES, 0, buffers.counts[0]);
    } else {
      const term = B.terms[p.term];
      if (VARIANT === "drop-subtract" && p.blend !== "add") continue;
      gl.enable(gl.BLEND);
      gl.blendFunc(gl.ONE, gl.ONE);
      gl.blendEquation(p.blend === "add" ? gl.FUNC_ADD : gl.FUNC_REVERSE_SUBTRACT);
      gl.depthFunc(gl.EQUAL);
      gl.depthMask(false);
      gl.uniform1i(loc.mode, VARIANT === "rgb-scale-on-unit0" ? 2 : 1);
      gl.uniform1f(loc.scale, term.rgb_scale);
      gl.activeTexture(gl.TEXTURE0);
      gl.bindTexture(gl.TEXTURE_2D, textures[term.surface[p.surface]]);
      gl.activeTexture(gl.TEXTURE1);
      gl.bindTexture(gl.TEXTURE_2D, textures[term.view[p.view]]);
      const set = 1 + p.term * B.slots + p.slot;
      gl.bindVertexArray(buffers.vaos[set]);
      gl.drawArrays(gl.TRIANGLES, 0, buffers.counts[set]);
    }
  }
  gl.bindVertexArray(null);
  if (HALF) {  // blitting float to 8 bits is not allowed: a copy pass instead
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.disable(gl.BLEND);
    gl.disable(gl.DEPTH_TEST);
    gl.useProgram(copyProgram);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, fboColor);
    gl.uniform1i(gl.getUniformLocation(copyProgram, "u_frame"), 0);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    gl.bindTexture(gl.TEXTURE_2D, null);
  } else {
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, fbo);
    gl.bindFramebuffer(gl.DRAW_FRAMEBUFFER, null);
    gl.blitFramebuffer(0, 0, W, H, 0, 0, W, H, gl.COLOR_BUFFER_BIT, gl.NEAREST);
  }
  document.getElementById("info").textContent =
      `${B.method} K=${B.rank}, ${B.passes.length} passes, ${W}x${H}`;
}
// The framebuffer as "W H BASE64" (RGBA, glReadPixels order: bottom row first) in #frame-I.
function readback(c, index) {
  const px = new Uint8Array(c.width * c.height * 4);
  gl.bindFramebuffer(gl.READ_FRAMEBUFFER, fbo);
  if (HALF) {  // the floats, each clamped and rounded to 8 bits once (to nearest, ties to even)
    const f = new Float32Array(px.length);
    gl.readPixels(0, 0, c.width, c.height, gl.RGBA, gl.FLOAT, f);
    for (let i = 0; i < f.length; ++i) {
      const x = Math.min(Math.max(f[i], 0), 1) * 255;
      let r = Math.round(x);
      if (r - x === 0.5 && r % 2 === 1) r -= 1;
      px[i] = r;
    }
  } else {
    gl.readPixels(0, 0, c.width, c.height, gl.RGBA, gl.UNSIGNED_BYTE, px);
  }
  let s = "";
  for (let i = 0; i < px.length; i += 0x8000) s += String.fromCharCode.apply(null, px.subarray(i, i + 0x8000));
  const el = document.createElement("pre");
  el.id = "frame-" + index;
  el.textContent = `${c.width} ${c.height} ${btoa(s)}`;
  document.getElementById("frames").appendChild(el);
}

// ---- Interaction: orbit about the mesh's bounding-box centre, zoom along the view direction.
let camera = null;
const target = (() => {
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (const v of verts) for (let k = 0; k < 3; ++k) { lo[k] = Math.min(lo[k], v[k]); hi[k] = Math.max(hi[k], v[k]); }
  return [0, 1, 2].map(k => 0.5 * (lo[k] + hi[k]));
})();
function rotateAbout(axis, angle) {  // turns the camera about `axis` (world) through `target`
  const [ux, uy, uz] = axis, c = Math.cos(angle), s = Math.sin(angle), C1 = 1 - c;
  const Q = [c + ux * ux * C1, ux * uy * C1 - uz * s, ux * uz * C1 + uy * s,
             uy * ux * C1 + uz * s, c + uy * uy * C1, uy * uz * C1 - ux * s,
             uz * ux * C1 - uy * s, uz * uy * C1 + ux * s, c + uz * uz * C1];
  const R = camera.rotation, Cc = centreOf(camera);
  const rel = [0, 1, 2].map(k => Cc[k] - target[k]);
  const Cn = [0, 1, 2].map(i => target[i] + Q[3 * i] * rel[0] + Q[3 * i + 1] * rel[1] + Q[3 * i + 2] * rel[2]);
  const Rn = [];  // R Q^T
  for (let i = 0; i < 3; ++i)
    for (let j = 0; j < 3; ++j) Rn.push(R[3 * i] * Q[3 * j] + R[3 * i + 1] * Q[3 * j + 1] + R[3 * i + 2] * Q[3 * j + 2]);
  setPose(Rn, Cn);
}
function setPose(R, Cc) {
  camera.rotation = R;
  camera.translation = [0, 1, 2].map(i => -(R[3 * i] * Cc[0] + R[3 * i + 1] * Cc[1] + R[3 * i + 2] * Cc[2]));
}
function zoom(factor) {
  const Cc = centreOf(camera);
  setPose(camera.rotation, [0, 1, 2].map(k => target[k] + (Cc[k] - target[k]) * factor));
}
function up() { const R = camera.rotation; return [-R[3], -R[4], -R[5]]; }     // image up (v is down)
function right() { const R = camera.rotation; return [R[0], R[1], R[2]]; }
const step = Math.PI / 36;
document.addEventListener("keydown", e => {
  if (!camera) return;
  const k = e.key.toLowerCase();
  if (k === "a") rotateAbout(up(), -step); else if (k === "d") rotateAbout(up(), step);
  else if (k === "w") rotateAbout(right(), -step); else if (k === "s") rotateAbout(right(), step);
  else if (k === "=" || k === "+") zoom(1 / 1.1); else if (k === "-") zoom(1.1);
  else return;
  draw(camera);
});
let drag = null;
canvas.addEventListener("mousedown", e => { drag = [e.clientX, e.clientY]; });
window.addEventListener("mouseup", () => { drag = null; });
window.addEventListener("mousemove", e => {
  if (!drag || !camera) return;
  const dx = e.clientX - drag[0], dy = e.clientY - drag[1];
  drag = [e.clientX, e.clientY];
  if (dx) rotateAbout(up(), dx * 0.01);
  if (dy) rotateAbout(right(), dy * 0.01);
  draw(camera);
});
canvas.addEventListener("wheel", e => { e.preventDefault(); zoom(e.deltaY > 0 ? 1.1 : 1 / 1.1); draw(camera); });

function copyCamera(c) { return JSON.parse(JSON.stringify(c)); }
function namedCamera(name) {
  const c = B.cameras.find(x => x.name === name);
  if (!c) throw new Error(B.cameras.length ? "no camera named " + name : "the bundle names no camera: use ?view=");
  return copyCamera(c);
}
// ?keys=...: key presses replayed after a camera is chosen (how a test drives the controls).
function replayKeys() {
  for (const key of params.get("keys") || "") document.dispatchEvent(new KeyboardEvent("keydown", {key}));
}
async function main() {
  if (!VARIANTS.includes(VARIANT)) throw new Error("unknown variant " + VARIANT + " (" + VARIANTS.slice(1).join(", ") + ")");
  document.getElementById("name").textContent = B.name;
  const select = document.getElementById("camera");
  for (const c of B.cameras) select.add(new Option(c.name, c.name));
  setupGl();
  await loadAtlases();
  // ?cameras=[...]: every camera of the list (a name or a camera object) drawn and read back in
  // turn, as lfm conform run --driver webgl does; the last one stays on screen.
  const list = params.has("cameras") ? JSON.parse(params.get("cameras")) : null;
  if (list) {
    list.forEach((entry, index) => {
      camera = typeof entry === "string" ? namedCamera(entry) : copyCamera(entry);
      draw(camera);
      replayKeys();
      if (params.get("readback") === "1") readback(camera, index);
    });
  } else if (params.has("view")) {
    camera = JSON.parse(params.get("view"));
    select.add(new Option("(given)", "(given)"));
    select.value = "(given)";
  } else {
    const name = params.get("camera") || (B.cameras.length ? B.cameras[0].name : null);
    camera = namedCamera(name);
    select.value = name;
  }
  select.addEventListener("change", () => {
    const c = B.cameras.find(x => x.name === select.value);
    if (c) { camera = copyCamera(c); draw(camera); }
  });
  if (!list) {
    draw(camera);
    replayKeys();
    if (params.get("readback") === "1") readback(camera, 0);
  }
  const info = webglInfo();
  document.getElementById("webgl").textContent = JSON.stringify(info);
  document.getElementById("info").textContent += ` · ${info.renderer}`;
  statusEl.textContent = "done";
}
main().catch(e => { statusEl.textContent = "error: " + (e && e.message ? e.message : e); });
</script>
</body></html>
)LFMPAGE";
  return page;
}

}  // namespace lfm
