// The texts the kit carries (tools/conform_kit.h): its README and the renderer's spec. The
// spec is also the project README's section "Writing your own renderer", verbatim
// (tests/conform_test.cpp checks it): edit both together.
#include "ref/tools/conform_kit.h"

namespace lfm {

const std::string_view kKitReadme = R"KIT(# lfm conformance kit

Everything needed to check an implementation of Light Field Mapping's multi-pass renderer
(a GPU, WebGL or software renderer of `lfm` bundles) against the reference implementation:
one test per case and camera, listed in `manifest.json` as `CASE/CAMERA`. Written by
`lfm conform export`; identical bytes for identical sources (`SHA256SUMS` lists every file).

    README.md                          this file
    SPEC.md                            the renderer's specification: what to draw, in which
                                       arithmetic, what may differ, measured (read this first)
    manifest.json                      the tests, their files and the tolerance each one uses
    cases/CASE/bundle/                 the bundle to render (manifest.json + RGB8 PNG atlases);
                                       its "cameras" hold every camera of the tests
    cases/CASE/cameras.json            every camera with full parameters (pinhole, position,
                                       axes, fields of view, viewport, near/far, GL matrices)
    expected/PROFILE/CASE/CAMERA.png   the expected images: exact (any correct implementation,
                                       compared with a tolerance), llvmpipe and softpipe (the
                                       Mesa drivers, compared for identity), wide (a half-float
                                       colour buffer instead of RGBA8, with a tolerance)
    actual/CASE/CAMERA.png             YOUR images: render every test of manifest.json at the
                                       camera's size, top row first, any format OpenImageIO
                                       reads (CAMERA.png first, else the one CAMERA.*)
    actual/implementation.json         optional: {"subpixel_bits": N}, your GL_SUBPIXEL_BITS
                                       when it is below 8 (SPEC.md "Declared precision")
    results/                           written by lfm conform check

Check, from a build of lfm:

    lfm conform check KIT                      # --profile exact: lfm verify --tolerance auto
    lfm conform check KIT --profile llvmpipe   # identity with OSMesa llvmpipe's arithmetic
    lfm conform check KIT --profile wide       # the tolerance, for a renderer into RGBA16F

It prints a dEQP-style summary (per test: result, mode, threshold, max difference, pixels
over threshold, pixels passed by position deviation; then passed / warnings / failed /
missing), and writes results/diff/CASE/CAMERA.png, results/junit.xml, results/report.html
(expected / actual / diff side by side, self-contained) and results/results.json. Exit
status: 0 every test passed, 1 warnings only, 2 a test failed, 3 tests missing (none failed),
4 error, 5 usage error.

    lfm conform run KIT --driver llvmpipe|softpipe|egl|webgl|reference [--fault F] [--variant V]

renders the kit with lfm's own implementations (OpenGL through its GL worker, its WebGL2
viewer in headless Chromium, or its rasterizer), correct or deliberately broken, into actual/,
with its run report actual/implementation.json.
)KIT";

const std::string_view kRendererSpec = R"SPEC(## Writing your own renderer

This section is the whole specification of a bundle renderer: an implementer needs no other
section of this README (it is also `SPEC.md` of every conformance kit, generated from
`ref/tools/conform_spec.cpp`). It says what to draw, in which arithmetic, what a correct
implementation may still differ in, and how to check one with the conformance kit, as dEQP
and piglit check GL drivers. Every figure comes from the command beside it, on Debian 12
with Mesa 22.3.6 (OSMesa) and 2 shared cores; KIT is a folder written by
`build/lfm conform export --out KIT`.

### The conformance kit (`lfm conform`, `ref/tools/conform_kit.h`)

```
build/lfm conform export --out KIT [--cases cube,bunny] [--cases-dir cases] [--threads N] [--json]
build/lfm conform check KIT [--profile exact|llvmpipe|softpipe|wide] [--subpixel-bits N] [--actual DIR] [--out DIR] [--cases C] [--no-reports] [--json]
build/lfm conform run KIT --driver reference|llvmpipe|softpipe|egl|webgl [--profile P] [--fault F] [--variant V] [--actual DIR] [--cases C]
```

**Export** processes every case of `cases/` exactly as `golden/` is made (captured by the
emulated scanner, svd, K = 3, view maps per vertex (`auto`), vertex-centred, 8-bit atlases only) and writes:

| path in KIT | content |
|---|---|
| `README.md`, `SPEC.md` | how to use the kit; this section |
| `manifest.json` | `format` `"lfm-conformance-kit"`, `version` 1, `pipeline`, `layout`, `profiles` (each rule with its reason) and `tests[]`: `name` (`CASE/CAMERA`), `case`, `camera`, `kind` (`render`: a held-out camera of the case, `rig`: a capture camera, `held_out`: the bisector camera of `golden/`), `width`, `height`, `term_passes`, `bundle`, `cameras`, `expected` {profile: image}, `tolerance` {profile: rule with its threshold} |
| `cases/CASE/bundle/` | the bundle (format below); its `cameras` hold every camera of the kit, so `lfm render`, `lfm export-draws` and `lfm verify --bundle` take `--camera view_0000` too |
| `cases/CASE/cameras.json` | `{"case": CASE, "cameras": [...]}`: every camera with full parameters (below) |
| `expected/PROFILE/CASE/CAMERA.png` | our rasterizer (`raster/`) under PROFILE = `exact`, `llvmpipe`, `softpipe`, `wide`: RGB8, top row first. `expected/exact/` is `golden/` byte for byte |
| `SHA256SUMS` | every other file, `sha256sum -c` format |
| `actual/CASE/CAMERA.png` | **written by the implementation under test** (not by export): any format OpenImageIO reads (`CAMERA.png` first, else the one `CAMERA.*`), 8 or more bits, RGB or RGBA (alpha ignored), top row first, the camera's size |
| `actual/implementation.json` | optional, **written by the implementation under test** (and by `conform run`, as its run report): a JSON object; `conform check` reads `subpixel_bits`, the implementation's declared subpixel precision (its `GL_SUBPIXEL_BITS`, an integer of at least 4), and builds the exact rule for it (below) |
| `results/` | written by `conform check` |

Two exports are identical byte for byte (no time stamps, sorted JSON keys, PNGs through the
same encoder; measured: `diff -r` of an export with `--threads 2` and one with `--threads 1`
finds nothing). All cases: 20 tests, 162 files, 23 MB (the bunny's 2452×2506 surface atlases
are most of it), 33-78 s on 2 cores (`lfm conform export --out KIT --threads 2`, another test
suite running beside it). `--cases` exports some cases only. A WebGL viewer of the bundles will write
its canvas readbacks into `actual/CASE/CAMERA.png` the same way.

**Check** compares `actual/` (or `--actual DIR`) with `expected/PROFILE/` using `lfm verify`'s
comparator (`ref/compare/verify.h` `verify_images`, with `ref/compare/plan_tolerance.h`'s map
from the test's bundle and camera), under the profile's rule:

| `--profile` | expected images | rule | why |
|---|---|---|---|
| `exact` (default) | `golden/` | `lfm verify --tolerance auto`: per channel 1 + ceil(2·sqrt(term passes)) = 12 at the kit's 30 term passes, mean absolute difference ≤ 1.0, position deviation of 1 pixel only at *ambiguous* pixels (centre within 1/64 pixel of a visible edge), any painted pixel outside the plan's coverage fails | any correct implementation of this spec (a GPU, WebGL, another rasterizer) rounds its bilinear lookups, products and blends differently from ours, by about one unit per pass with no common sign, and may cover an edge pixel the other way |
| `llvmpipe`, `softpipe` | our rasterizer under the profile that reproduces that Mesa driver bit for bit | identical (`--exact` with the map) | the profile *is* the driver's arithmetic: any difference is a change in Mesa, in the GL state or in the draw list |
| `wide` | our rasterizer under the `wide` profile: a half-float (RGBA16F) colour buffer, float texel filtering | the same as `exact` | for an implementation that departs from the spec's RGBA8 buffer by rendering into a float target: its products are not rounded to 8 bits after every pass, so it is compared with a frame that does not round them either |

**Declared precision.** The exact rule assumes 8 subpixel bits (D3D11, llvmpipe). OpenGL ES
3.0 and Vulkan allow an implementation as few as 4 (`GL_SUBPIXEL_BITS`,
`subPixelPrecisionBits`); Chromium's WebGL on SwiftShader has 4. Snapped that coarsely, vertices
move edges and the depth planes through them far enough that a pixel near an edge may show
another triangle than ours (even one hidden everywhere in our frame) or none. An
implementation declares its precision in `actual/implementation.json` (`"subpixel_bits": N`),
or the checker gives `--subpixel-bits N` (which wins); `conform check` prints which it used.
For N < 8: the ambiguity band is 4 snapping steps (1/4 pixel at 4 bits), every pixel whose
visible triangle differs when our rasterizer snaps to N bits (either fill rule) is ambiguous,
and an ambiguous pixel over threshold also passes when it matches our frame rendered at N bits
within its threshold (`alternative_passes` in `results.json`; verify's `--subpixel-bits`).
Nothing else changes: the thresholds, the mean bound and the rule away from edges are the
8-bit ones, and the Mesa profiles are compared identically whatever is declared. A declaration
below 4 is refused (exit 4 naming the file; `--subpixel-bits` below 4 is a usage error).

**The wide rule, measured** (`lfm conform run KIT --driver D [--variant half-float-target]`, then
`lfm conform check KIT --profile P`): llvmpipe into RGBA16F passes `wide` on all 20 tests (max
4, largest mean 0.62) where it fails `exact` on one (`single-triangle/view_0000`, mean 1.07);
softpipe into RGBA16F passes both (largest mean 0.13 under `wide`: softpipe filters in float
like `wide`); RGBA8 implementations pass `wide` too (llvmpipe max 5, largest mean 0.75; our
`exact` frames max 5, 0.75; the WebGL viewer, every test), since the rule bounds rounding on
either side. The WebGL viewer into RGBA16F (`--driver webgl --variant half-float-target`,
SwiftShader) passes both, and is closest to `wide` of all: largest mean 0.25 over the 20 tests,
0.06 on the bunny's `front`. `tests/conform_test.cpp` checks the llvmpipe, exact and wide rows,
`tests/viewer_test.cpp` the viewer's.

The expected images of all four profiles are exported, so that checking needs no
rasterizer and no atlas (at a declared precision below 8, check reads the atlases to render
the frame at it), and an outsider can compare with any tool; `lfm verify
KIT/expected/exact/CASE/CAMERA.png KIT/actual/CASE/CAMERA.png --bundle KIT/cases/CASE/bundle
--camera CAMERA` is the same comparison as `--profile exact` for one test. Check prints a
dEQP-style summary: per test the result, the mode, the threshold, the largest difference
(`max`), the largest away from ambiguous edge pixels (`edge-`), the pixels that differ at all,
those over threshold, those passed by position deviation and the mean; then the totals
(passed, warnings, failed, missing) and the tests not passed by name. It writes `results/`
(replaced whole): `diff/CASE/CAMERA.png` (verify's colour key: dark grey not counted, black
identical, blue within threshold, yellow passed by position deviation, red over threshold,
magenta outside the coverage), `actual/CASE/CAMERA.png` (what was compared, as PNG),
`junit.xml` (one `<testcase classname="lfm-conform-PROFILE.CASE" name="CAMERA">`, a
`<failure>` per failed test, an `<error>` per missing one), `report.html` (one page, every
image inlined, no script or network: expected / actual / diff side by side) and
`results.json` (every figure, and verify's JSON per test). **Exit status** (the worst
applies): 0 every test passed; 1 warnings only (verify's warn: a few pixels within twice
their threshold); 2 a test failed (pixels, size, unreadable image); 3 tests missing, none
failed; 4 error (no kit, unreadable kit, reports not writable); 5 usage error. `export` and
`run` exit 0, 4 or 5.

**Run** renders the kit with this project's implementations: `--driver reference` is
`raster/` under `--profile`; `llvmpipe`, `softpipe` and `egl` draw through real OpenGL in the
GL worker (`ref/gl/gl_render.h` `GlSession`: OSMesa, or EGL on a GPU, else Mesa
surfaceless), from the draw list `ref/render/render.h` `build_draw_list` makes. On a machine
with a GPU, `build/lfm conform run KIT --driver egl` then `build/lfm conform check KIT` is
the command to run. `--driver webgl` renders the kit with this project's WebGL2 viewer (`lfm
view`, README "The WebGL viewer") in headless Chromium, one page load per case, and records in
`actual/implementation.json` the backend the browser used (`renderer`, `webgl`) and its
`subpixel_bits`. `--fault F` (the list of `lfm render --fault`) and `--variant V` (the
mistakes measured below; with `webgl` the page's own: `rgb-scale-on-unit0`, `drop-subtract`,
`mirror-view-map`) render a deliberately broken implementation. Every run writes
`actual/implementation.json` (driver, variant, fault, renderer, images, seconds; GL drivers
their GL renderer and version), replacing an older one.

Measured, every test of the kit:

| commands | result |
|---|---|
| `lfm conform run KIT --driver llvmpipe` (24 s), `lfm conform check KIT --profile llvmpipe` | 20 of 20 pass, max difference 0 everywhere |
| `lfm conform run KIT --driver softpipe` (35 s), `lfm conform check KIT --profile softpipe` | 20 of 20 pass, max difference 0 everywhere |
| the same runs, `lfm conform check KIT --profile exact` | 20 of 20 pass within tolerance (figures per camera below) |
| `lfm conform run KIT --driver egl` on this machine (no GPU: EGL surfaceless, llvmpipe), `lfm conform check KIT --profile llvmpipe` | 20 of 20 pass, max difference 0 (no GPU has been measured: none was lent to this work) |
| `lfm conform run KIT --driver reference --fault F`, `lfm conform check KIT` for each of the six faults | every faulted image fails, named by test, except `add-for-subtract` at `cube/view_0012`, `cube-grey/view_0012` and `cube-adaptive/view_0012` (see below) |
| `lfm conform run KIT --driver webgl` (27 s), `lfm conform check KIT --profile exact` | 20 of 20 pass, 0 pixels over threshold, under the rule for the 4 subpixel bits the browser declares (ANGLE on SwiftShader; with `--subpixel-bits 8`: 7 fail) |

`tests/conform_test.cpp` runs all of this, the Mesa drivers and the faults included, and the
exit statuses (`tests/viewer_test.cpp` the WebGL rows); "Verifying another implementation" has the comparator's rules in full.

### The bundle (`KIT/cases/CASE/bundle/`)

`manifest.json` and RGB8 PNG atlases. Shapes (`[...]` an array, `{...}` an object; matrices
are row-major, each row an axis or a row of R, unless said otherwise):

```
{"format": "lfm-bundle", "version": 1, "name": "cube", "method": "svd", "rank": 3,
 "partition": "vertex-centred", "slots": 3,            // triangle-centred: 1
 "background": [r, g, b],                              // 8-bit sRGB clear colour
 "mesh": {"vertices": [[x, y, z], ...],                // world units, doubles
          "triangles": [[i0, i1, i2], ...]},           // counter-clockwise from the front
 "owners": {"count": O, "frames": [[xx, xy, xz, yx, yy, yz, zx, zy, zz], ...]},
                                                       // owner o's x, y, z axes in world space
 "view_maps": {"resolution": N, "tile": N + 2, "atlas": [Wv, Hv], "tiles": [[tx, ty], ...]},
 "surface_maps": {"sizes": [8, 16, ...], "atlas": [Ws, Hs],
                  "triangle_size": [S, ...],           // per triangle
                  "blocks": [[[bx, by], ...slots], ...]},  // per triangle, per slot
 "terms": [{"rgb_scale": 1 | 2 | 4,
            "surface": {"pos": "surface_0_pos.png", "neg": "surface_0_neg.png" | null},
            "view": {"pos": "view_0_pos.png", "neg": null}}, ...],    // one per term
 "passes": [{"kind": "depth"},
            {"kind": "term", "term": k, "slot": j, "surface": "pos" | "neg",
             "view": "pos" | "neg", "blend": "add" | "reverse_subtract"}, ...],
 "cameras": [{"name": "corner", "width": W, "height": H, "fx": .., "fy": .., "cx": .., "cy": ..,
              "skew": .., "rotation": [r00, r01, r02, r10, ..., r22], "translation": [tx, ty, tz]}, ...],
 "float_atlases": false,
 "stats": {"factor_rel_error": .., "clamped_values": 0, "clamped_extrapolated": 0}}
```

**Version 2 (per-owner modelling: adaptive rank, view resolution per vertex)** adds, with
`"version": 2`:

```
 "owners": {..., "ranks": [k_0, k_1, ...],             // owner o has terms 0 .. k_o - 1 (0 <= k_o <= rank)
            "rank_target": "psnr=30"},                 // "" when the ranks were not chosen by a target
 "view_maps": {"resolution": N,                        // the largest N_o; no "tile" key
               "resolutions": [N_0, N_1, ...],         // owner o's N_o: 1, 8, 16 or 32; its tile is (N_o + 2)^2
               ..., "tiles": [[tx, ty] | null, ...]},  // null: an owner of rank 0
 "surface_maps": {..., "blocks": [[[bx, by] | null, ...slots], ...]},   // null: its owner has rank 0
 "terms": [{..., "surface_atlas": [Ws, Hs_k], "view_atlas": [Wv, Hv_k]}, ...],  // term k's own sizes
 "passes": [..., {"kind": "term", ..., "triangles": n}, ...]   // how many triangles it draws
```

Pass (term k, slot j) draws the triangles whose slot-j owner has k_o > k, in mesh order, and
no other; its texture coordinates divide by term k's atlas sizes (`surface_atlas`,
`view_atlas`), not by `surface_maps.atlas` and `view_maps.atlas` (which are term 0's), and
slot j's view-map coordinate uses its owner's own N_o. Every other rule is version 1's. A
version-1 bundle is a version-2 bundle whose owners all have rank `rank` and resolution N and
whose terms all have the bundle's atlas sizes.

An owner is a vertex (vertex-centred: owner of slot j of triangle t is its corner vertex
`triangles[t][j]`) or a triangle (triangle-centred: owner of slot 0 of t is t). A triangle's
block in every surface atlas is the (S+2)×(S+2) texels from (bx−1, by−1) to (bx+S, by+S).
Atlas texel (x, y) is pixel (x, y) of the PNG counting rows from the top of the file. The
kit's meshes have 3 (`single-triangle`) to 1,839 (`bunny`) vertices; every case has 30 term
passes (15 add, 15 reverse-subtract) after the depth pass; `cube-adaptive` is the cube as a
version-2 bundle (case key `modelling`: vertex ranks 1 to 3 for a 45 dB light field), whose
passes draw 1 to 12 triangles each, 136 in all against the cube's 360, with view maps of one
resolution (16); the view resolution is per vertex in the other cases (the pipeline's
`auto`): the bunny's 1,839 maps are all 32×32 (a version-1 bundle), the single triangle's
8×8 (version 1); the cube's and the grey cube's are 8×8 (4) and one cell (4, rank 1: 216
triangles drawn against 360), the occluder's 32, 16, 8 and one cell (tiles of 34, 18, 10 and
3 texels; four vertices of rank 0, two of rank 1; 162 triangles drawn against 300): version
2; the bunny's term 0 has
RGB_SCALE 2, every other term 1; `cube-grey` has the background (63, 89, 124), every other
case black.

### The cameras (`KIT/cases/CASE/cameras.json`)

Each camera: `name`, `kind`, `width`, `height`, `fx`, `fy`, `cx`, `cy`, `skew`, `rotation`
(R, row-major), `translation` (t), as in the bundle: a distortion-free pinhole with
X_cam = R·X + t (x right, y down, z forward), pixel (u, v) = (fx·X/Z + skew·Y/Z + cx,
fy·Y/Z + cy), pixel centres at integers, v down. Derived, for convenience: `position` (−Rᵀt),
`right`, `down`, `forward` (the rows of R), `fov_x_deg`, `fov_y_deg` (2·atan(W/(2fx))),
`viewport` [0, 0, W, H], `near`, `far` (the rule below, evaluated), `min_depth`, `max_depth`
(of the mesh's vertices), `vertices_behind` (vertices with Z ≤ 0: 0 for every kit camera),
and `gl_modelview`, `gl_projection`: column-major 4×4 matrices with clip = P·M·(X, 1) equal
to the formula below in exact arithmetic. Every camera of the kit (position, forward, up = −down
rounded to 4 digits; skew 0 everywhere; the files hold every digit):

| test | kind | size | fx = fy | (cx, cy) | position | forward | up | fov x | near | far |
|---|---|---|---|---|---|---|---|---|---|---|
| `bunny/front` | render | 512×512 | 787.8870 | (255.5, 255.5) | (0, 4.85, 30) | (-0.0001606, -0.0008078, -1) | (0, 1, -0.0008078) | 36° | 25.9288 | 34.0643 |
| `bunny/high-left` | render | 512×512 | 787.8870 | (255.5, 255.5) | (-18, 20, 14) | (0.6576, -0.5545, -0.5101) | (0.4381, 0.8322, -0.3399) | 36° | 21.7242 | 32.6011 |
| `bunny/close-side` | render | 512×512 | 955.4050 | (255.5, 255.5) | (22, 6, -3) | (-0.9892, -0.05279, 0.1367) | (-0.05229, 0.9986, 0.007225) | 30° | 17.4341 | 27.6059 |
| `bunny/view_0000` | rig | 512×512 | 787.8870 | (255.5, 255.5) | (2.443, 34.73, 0.0404) | (-0.08158, -0.9967, 0) | (-0.9967, 0.08158, 0) | 36° | 24.9347 | 35.39 |
| `bunny/view_0150` | rig | 512×512 | 787.8870 | (255.5, 255.5) | (-8.357, 4.726, -28.77) | (0.2784, 0.003333, 0.9605) | (-0.000928, 1, -0.003202) | 36° | 25.305 | 34.2845 |
| `cube/corner` | render | 64×64 | 87.9193 | (31.5, 31.5) | (5, 4, 3) | (-0.7071, -0.5657, -0.4243) | (-0.4851, 0.8246, -0.291) | 40° | 5.32027 | 8.85581 |
| `cube/view_0000` | rig | 64×64 | 87.9193 | (31.5, 31.5) | (2.285, 7.667, 0) | (-0.2857, -0.9583, 0) | (-0.9583, 0.2857, 0) | 40° | 6.68845 | 9.33643 |
| `cube/view_0012` | rig | 64×64 | 87.9193 | (31.5, 31.5) | (-6.916, -0.3333, 4.008) | (0.8645, 0.04167, -0.501) | (-0.03605, 0.9991, 0.02089) | 40° | 6.52697 | 9.50117 |
| `cube-adaptive/corner` | render | 64×64 | 87.9193 | (31.5, 31.5) | (5, 4, 3) | (-0.7071, -0.5657, -0.4243) | (-0.4851, 0.8246, -0.291) | 40° | 5.32027 | 8.85581 |
| `cube-adaptive/view_0000` | rig | 64×64 | 87.9193 | (31.5, 31.5) | (2.285, 7.667, 0) | (-0.2857, -0.9583, 0) | (-0.9583, 0.2857, 0) | 40° | 6.68845 | 9.33643 |
| `cube-adaptive/view_0012` | rig | 64×64 | 87.9193 | (31.5, 31.5) | (-6.916, -0.3333, 4.008) | (0.8645, 0.04167, -0.501) | (-0.03605, 0.9991, 0.02089) | 40° | 6.52697 | 9.50117 |
| `cube-grey/corner` | render | 64×64 | 87.9193 | (31.5, 31.5) | (5, 4, 3) | (-0.7071, -0.5657, -0.4243) | (-0.4851, 0.8246, -0.291) | 40° | 5.32027 | 8.85581 |
| `cube-grey/view_0000` | rig | 64×64 | 87.9193 | (31.5, 31.5) | (2.285, 7.667, 0) | (-0.2857, -0.9583, 0) | (-0.9583, 0.2857, 0) | 40° | 6.68845 | 9.33643 |
| `cube-grey/view_0012` | rig | 64×64 | 87.9193 | (31.5, 31.5) | (-6.916, -0.3333, 4.008) | (0.8645, 0.04167, -0.501) | (-0.03605, 0.9991, 0.02089) | 40° | 6.52697 | 9.50117 |
| `occluder/view_0000` | rig | 128×128 | 154.5097 | (63.5, 63.5) | (0, 0, 10) | (0, 0, -1) | (0, 1, 0) | 45° | 8.91 | 10.1 |
| `occluder/view_0002` | rig | 128×128 | 91.4015 | (63.5, 63.5) | (-3, 0, 6) | (0.4472, 0, -0.8944) | (0, 1, 0) | 70° | 5.75564 | 7.67866 |
| `occluder/held_out` | held_out | 128×128 | 154.5097 | (63.5, 63.5) | (-1.919, 0, 8.131) | (0.2298, 0, -0.9732) | (0, 1, 0) | 45° | 7.42077 | 8.90174 |
| `single-triangle/straight` | render | 32×32 | 43.9596 | (15.5, 15.5) | (0, 0, 5) | (0, 0, -1) | (0, 1, 0) | 40° | 4.95 | 5.05 |
| `single-triangle/view_0000` | rig | 32×32 | 43.9596 | (15.5, 15.5) | (1.74, 0, 4.688) | (-0.348, 0, -0.9375) | (-0.9375, 0, 0.348) | 40° | 4.60549 | 5.40147 |
| `single-triangle/view_0004` | rig | 32×32 | 43.9596 | (15.5, 15.5) | (-4.427, -0.7831, 2.187) | (0.8855, 0.1566, -0.4375) | (0.4308, 0.0762, 0.8992) | 40° | 3.91832 | 5.78613 |

### Drawing a frame

Any API works; in OpenGL terms (GL 1.3 fixed function with ARB_texture_env_combine and
EXT_blend_subtract, or the same arithmetic in shaders):

1. **Framebuffer.** Draw into a framebuffer object with an RGBA8 colour buffer and a 24-bit
   depth buffer (a stencil is irrelevant), W×H of the camera, viewport (0, 0, W, H), depth
   range [0, 1]. No multisampling, no dithering (`glDisable(GL_DITHER)`: on by default), no
   culling, no alpha test, no fog, no scissor. Clear colour `background`/255 with alpha 0,
   clear depth 1. *Why an FBO:* Mesa's Gallium drivers keep a window-system framebuffer with
   row 0 at the top and invert the viewport for it, so every fragment is rasterized and
   interpolated from mirrored geometry: measured, the same GL state drawn into OSMesa's own buffer instead of an FBO
   differs at 219 pixels of the bunny's `front` under llvmpipe, by at most 2 (137 under
   softpipe, by 1; `lfm conform run KIT --driver llvmpipe --variant window-framebuffer
   --cases bunny`, then `lfm conform check KIT --profile llvmpipe --cases bunny`: 192-416
   pixels on each bunny camera). Within the exact tolerance, but no longer bit-exact.
   *Why RGBA8, not a half-float buffer:* an RGBA16F colour buffer skips the 8-bit rounding
   after every pass and is more accurate (with float filtering, the `wide` profile, it wins
   back all 0.37 dB of the bunny's interior that rasterization costs at K = 3; llvmpipe into
   RGBA16F, which filters in 8 bits and stores toward zero, 0.13: "Accuracy against ground
   truth"), but the expected images are RGBA8's: measured (`lfm conform run KIT
   --driver llvmpipe --variant half-float-target`, then `lfm conform check KIT`), 19 of the
   20 tests pass the exact rule, max 3-6 per channel, and `single-triangle/view_0000` fails it
   by the mean (1.07 > 1.0: on 135 pixels the expected image's own per-pass rounding, which a
   half-float buffer does not share, does not average out); softpipe into RGBA16F passes the
   bunny's `front` and the single triangle's three tests.
2. **Textures.** Every atlas as GL_RGB8 from the PNG's RGB bytes, rows uploaded in file order
   (so texel row y is at t = (y + 0.5)/height: do not flip), `GL_UNPACK_ALIGNMENT` 1 (atlas
   widths are odd multiples of 3 bytes), `GL_LINEAR` for minification and magnification, no
   mipmaps (`GL_TEXTURE_MAX_LEVEL` 0), `GL_CLAMP_TO_EDGE` on s and t.
3. **Positions** (per vertex, once per frame; below). Submit the same float clip-space
   (x, y, z, w) in every pass (identity modelview and projection), so that depth EQUAL
   matches bit for bit.
4. **Depth pre-pass** (`{"kind": "depth"}`, always first): every triangle in mesh order, unit
   0 a 1×1 GL_RGB8 texture holding (0, 0, 0), `GL_NEAREST`, texture coordinate (0.5, 0.5) at
   every corner, `GL_COMBINE` with `GL_REPLACE` of the texture, RGB_SCALE 1; unit 1 disabled;
   blending off; **colour writes on**; depth test LESS with depth writes. The object's pixels
   become black (alpha 1), the rest keeps the clear colour. Leaving colour writes off (or
   skipping the black) adds the light field to the background instead: invisible on a black
   background, so the kit has `cube-grey`: `lfm conform run KIT --driver reference --variant
   depth-pass-no-color`, `lfm conform check KIT`: its three tests fail with max difference 124
   (the background's blue), mean 86-91, every other test passes with difference 0.
5. **Term passes**, in manifest order, every triangle in mesh order (version 2: the pass's
   triangles, those whose slot owner has a rank above the term), each drawn once per pass:
   unit 0 the pass's surface atlas (`terms[k].surface[pos|neg]`) with `GL_COMBINE`,
   `GL_REPLACE` of `GL_TEXTURE`, **RGB_SCALE 1**; unit 1 the view atlas
   (`terms[k].view[pos|neg]`) with `GL_COMBINE`, `GL_MODULATE` of `GL_PREVIOUS` and
   `GL_TEXTURE`, **RGB_SCALE = `terms[k].rgb_scale`** (alpha: MODULATE, scale 1); primary
   colour white; blending on, `glBlendFunc(GL_ONE, GL_ONE)`, `glBlendEquation(GL_FUNC_ADD)`
   for `add`, `GL_FUNC_REVERSE_SUBTRACT` (framebuffer minus fragment) for
   `reverse_subtract`; depth test EQUAL without depth writes. Each pass's result is
   clamp(s·surface·view, 0, 1) per channel, and the RGBA8 framebuffer saturates after every
   pass (add: min(255, dst + src); subtract: max(0, dst − src)): the order of the passes is
   part of the data. *RGB_SCALE belongs on unit 1*: on unit 0 the product becomes
   clamp(s·surface)·view, which clips early: `lfm conform run KIT --driver llvmpipe --variant
   rgb-scale-on-unit0 --cases bunny`, `lfm conform check KIT --profile llvmpipe --cases bunny`:
   4,345 pixels of `front` differ, max 63 (1,528-6,796 pixels, max 38-63, on the five bunny
   cameras), and all five fail under `--profile exact` too (max 38-64, 394-3,261 pixels over
   threshold); the small cases have RGB_SCALE 1 and do not see it.
6. **Read back** with `glReadPixels(GL_RGBA, GL_UNSIGNED_BYTE)`, `GL_PACK_ALIGNMENT` 1; GL's
   row 0 is the bottom row: write the rows in reverse order so that the file's first row is
   the top (pixel (u, v) of the camera is GL window (u + 0.5, H − 0.5 − v)). Alpha is not
   compared (under ONE/ONE blending it is the clear alpha plus the passes').

### The arithmetic (what must be followed for bit-exactness)

All in IEEE-754 double, evaluated left to right as written (no fused multiply-add), each
result rounded once to float (round to nearest):

- **Near and far.** Over all mesh vertices, Z = ((R₂₀·X + R₂₁·Y) + R₂₂·Z_w) + t₂ (the third
  row of R·X + t), zmin = min Z, zmax = max Z. Then f = zmax·(1 + 0.01) and n = zmin·(1 − 0.01),
  **clamped** to n = max(n, 1e-4·f); when zmin ≤ 0 (the camera inside the mesh's depth range),
  n = 1e-4·f. When zmax ≤ 0 (nothing in front), n = 1, f = 2. Vertices behind the camera
  (Z ≤ 0, w ≤ 0) are not special-cased: the GL clipper cuts their triangles at the near plane,
  and the tolerance map treats every pixel of such a triangle as ambiguous (two correct
  clippers make different edges). No kit camera has a vertex behind it.
- **Positions.** With (X, Y, Z) = R·X_w + t as above (each row ((r0·x + r1·y) + r2·z) + t_i):
  x_clip = (2/W)·((fx·X + skew·Y) + (cx + 0.5)·Z) − Z,
  y_clip = Z − (2/H)·(fy·Y + (cy + 0.5)·Z),
  z_clip = ((f + n)·Z − (2·f)·n)/(f − n), w_clip = Z.
- **Surface coordinates** (unit 0), triangle t, slot j, block (bx, by), size S:
  corner 0 ((bx + 0.5)/Ws, (by + 0.5)/Hs), corner 1 ((bx + S − 0.5)/Ws, (by + 0.5)/Hs),
  corner 2 ((bx + 0.5)/Ws, (by + S − 0.5)/Hs), the same in every term (version 2: Ws, Hs
  and Wv, Hv below are the pass's term's `surface_atlas` and `view_atlas`).
- **View-map coordinates** (unit 1), slot j's owner o (frame axes x_o, y_o, tile (tx, ty),
  resolution N: `view_maps.resolution`, version 2 the owner's `view_maps.resolutions[o]`),
  corner c at P_c: C = −Rᵀt (each component −((R₀ᵢ·t₀ + R₁ᵢ·t₁) + R₂ᵢ·t₂)),
  d = C − P_c, d = d / sqrt((d_x² + d_y²) + d_z²) (a division per component),
  x = (d_x·x_o.x + d_y·x_o.y) + d_z·x_o.z, y likewise with y_o,
  s = (tx + 1 + ((x + 1)·N)/2)/Wv, t = (ty + 1 + ((y + 1)·N)/2)/Hv.

Written out from the kit's JSON files alone, these give `ref/render/render.h`'s draw list
bit for bit on all 20 tests (`tests/conform_test.cpp`, `spec_mismatches`). Measured
shortcuts (`lfm conform run KIT --driver reference --profile P --variant V`, then
`lfm conform check KIT --profile P`):

| variant | P = exact | P = llvmpipe | P = softpipe | verdict |
|---|---|---|---|---|
| `double-matrix`: positions as one double 4×4 product P·M (`gl_projection`·`gl_modelview`), rounded once | identical on all 20 | identical on all 20 | identical on all 20 | harmless |
| `float-view-coords`: the view-map coordinates in float | 2-9 pixels of each bunny camera differ by 1 | 5-16 pixels, max 2 | 4-9 pixels, max 1 | within tolerance, not bit-exact |
| `float-matrices`: `glLoadMatrixf` of the two matrices and float vertices (GL's own transform) | 13-163 pixels of four bunny cameras, max 2 | bunny 179-464 pixels, max 2 | bunny 97-203, max 1, and 1 pixel of `occluder/view_0002` | within tolerance, not bit-exact |

So any double evaluation rounded once to float is safe in practice; float transforms cost
bit-exactness against the Mesa profiles (not the exact tolerance).

### How much a correct implementation differs, camera by camera

`lfm conform run KIT --driver llvmpipe` (then `softpipe`), `lfm conform check KIT --profile
exact`. Both drivers pass every test. `max`: largest channel difference; `edge-`: largest
away from ambiguous pixels; `differ`: pixels not identical; `dev`: pixels over threshold that
passed by position deviation; the threshold is 12 everywhere:

| test | counted pixels (llvmpipe) | llvmpipe max / edge- / differ / mean | softpipe max / edge- / differ / dev / mean |
|---|---|---|---|
| `bunny/front` | 43,518 | 5 / 5 / 26,082 / 0.36 | 7 / 4 / 38,637 / 0 / 0.63 |
| `bunny/high-left` | 40,895 | 4 / 4 / 25,335 / 0.38 | 172 / 4 / 36,875 / 2 / 0.67 |
| `bunny/close-side` | 81,357 | 5 / 5 / 45,528 / 0.33 | 159 / 4 / 71,337 / 1 / 0.61 |
| `bunny/view_0000` | 30,840 | 4 / 4 / 18,304 / 0.36 | 4 / 4 / 27,834 / 0 / 0.66 |
| `bunny/view_0150` | 40,590 | 5 / 5 / 23,268 / 0.34 | 4 / 4 / 35,516 / 0 / 0.61 |
| `cube/corner` | 1,056 | 3 / 3 / 592 / 0.28 | 2 / 2 / 866 / 0 / 0.48 |
| `cube/view_0000` | 690 | 3 / 3 / 406 / 0.30 | 3 / 3 / 598 / 0 / 0.52 |
| `cube/view_0012` | 733 | 3 / 3 / 372 / 0.23 | 3 / 3 / 623 / 0 / 0.50 |
| `cube-adaptive/corner` | 1,056 | 3 / 3 / 592 / 0.28 | 2 / 2 / 879 / 0 / 0.47 |
| `cube-adaptive/view_0000` | 690 | 3 / 3 / 401 / 0.30 | 3 / 3 / 596 / 0 / 0.53 |
| `cube-adaptive/view_0012` | 733 | 3 / 3 / 353 / 0.22 | 3 / 3 / 613 / 0 / 0.47 |
| `cube-grey/corner` | 1,056 | 3 / 3 / 603 / 0.29 | 2 / 2 / 856 / 0 / 0.46 |
| `cube-grey/view_0000` | 690 | 4 / 4 / 422 / 0.30 | 3 / 3 / 579 / 0 / 0.51 |
| `cube-grey/view_0012` | 733 | 3 / 3 / 355 / 0.23 | 3 / 3 / 644 / 0 / 0.52 |
| `occluder/view_0000` | 2,968 | 4 / 4 / 1,104 / 0.42 | 3 / 3 / 1,641 / 0 / 0.65 |
| `occluder/view_0002` | 2,082 | 4 / 4 / 701 / 0.38 | 3 / 3 / 1,077 / 0 / 0.60 |
| `occluder/held_out` | 4,208 | 4 / 4 / 1,547 / 0.41 | 3 / 3 / 2,196 / 0 / 0.59 |
| `single-triangle/straight` | 162 | 2 / 2 / 106 / 0.45 | 3 / 3 / 132 / 0 / 0.68 |
| `single-triangle/view_0000` | 144 | 2 / 2 / 101 / 0.47 | 3 / 3 / 121 / 0 / 0.75 |
| `single-triangle/view_0004` | 72 | 2 / 2 / 41 / 0.38 | 2 / 2 / 60 / 0 / 0.66 |

Away from edges both Mesa drivers differ from the exact profile by at most 5: the bilinear weights and lerps are rounded per step instead of once (README "The
OpenGL cross-check"). The two large figures are silhouette pixels: at `bunny/high-left`
(359, 245) and `bunny/close-side` (94, 299) the pixel centre lies within 1/64 pixel of the
bunny's outline; softpipe covers it (red 172 and 159), the exact profile
leaves it background (0, 0, 0). Both pass only by position deviation: the same colour lies one
pixel away in both images. That is the one place where a correct implementation may differ by
a whole colour, and why the tolerance map marks those pixels.

### Mistakes the kit catches

`lfm conform run KIT --driver reference --fault F` (or `--variant V` with the driver given),
then `lfm conform check KIT`; exit status 2 in every row, the failing tests named:

| fault or variant | what is broken | tests failed (of 20) | bunny `front`: max / over threshold |
|---|---|---|---|
| `drop-pass` | the first term pass left out | 20 | 235 / 33,689 |
| `swap-term-textures` | the first passes of terms 0 and 1 exchange their view textures | 20 | 228 / 32,407 |
| `add-for-subtract` | FUNC_ADD where the plan says REVERSE_SUBTRACT | 17: not `cube/view_0012`, `cube-grey/view_0012`, `cube-adaptive/view_0012` (the subtracted term is tiny there: max 8, mean 0.33-0.40; `tests/conform_test.cpp`) | 64 / 3,392 |
| `half-pixel-offset` | every vertex shifted by half a pixel | 20 | 181 / 778 |
| `mirror-view-map` | view-map x mirrored | 20 | 86 / 6,926 |
| `slot-rect-off-by-one` | slot 0's surface block read one texel to the right | 20 (the cube's by the mean: max 8-11, mean 1.06-1.85) | 21 / 3,445 |
| `depth-pass-no-color` | the depth pre-pass leaves the colour alone | 3: `cube-grey` | 0 / 0 (black background) |
| `rgb-scale-on-unit0` (`--driver llvmpipe`) | RGB_SCALE on the surface unit | the 5 bunny tests | 66 / 2,221 |
| `half-float-target` (`--driver llvmpipe`) | an RGBA16F colour buffer instead of RGBA8 | 1: `single-triangle/view_0000`, by the mean (1.07); with `--profile llvmpipe` all 20 (not the driver's RGBA8 bytes) | 6 / 0 |
| `one-view-resolution` (`--driver webgl`) | every owner's view map read at `view_maps.resolution` | 7: the cube's, the grey cube's and the occluder's but the cubes' `view_0012` | 0 / 0 (one N) |

A WebGL or GPU implementation is checked the same way: write `KIT/actual/CASE/CAMERA.png`
for every test of `KIT/manifest.json`, run `lfm conform check KIT`, read
`KIT/results/report.html`.
)SPEC";

}  // namespace lfm
