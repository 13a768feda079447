// Internals of `lfm explain` shared by its translation units (explain.h is the interface):
// the renders of steps 7 and 9, the view-map triangulation of step 4, and the page's pictures.
#pragma once

#include "ref/base/escape.h"
#include "ref/resampling/view_resampling.h"
#include "ref/explain/explain.h"

#include <Eigen/Core>

#include <array>
#include <string>
#include <vector>

namespace lfm {

// Step 4's triangulation is the stage's own: view_resampling.h view_map_delaunay.

// Steps 7 and 9: fills data.passes, truth, seed_form, mask, the scores, partitions and crop.
// `region_k` is the region's vertex-centred bundle at the page's rank; the others are the
// renders step 7 compares (triangle-centred at the page's rank, both partitions at K = 1;
// null when the same as one already given).
struct ExplainBundles {
  const Bundle* vertex_k = nullptr;
  const Bundle* triangle_k = nullptr;
  const Bundle* vertex_1 = nullptr;
  const Bundle* triangle_1 = nullptr;
};
void explain_render(ExplainData& data, const ExplainBundles& bundles, int threads);

// The page camera turned by yaw and pitch steps of kTurnStepDeg about T's centroid (the
// cameras of ExplainData::turned).
CameraView turned_camera(const ExplainData& data, int yaw_steps, int pitch_steps);

// An 8-bit copy of a photograph (round(v * 255), as the scanner wrote it).
ImageU8 photograph_u8(const ExplainData& data, int view);

// A human label of pass p of a bundle's plan ("term 2, slot 1: surface pos x view neg, subtract").
std::string pass_label(const Bundle& b, int pass);

// HTML text escaping: ref/base/escape.h html_escape, the one every page writer uses.

// The views' blend for the page's text ("their Delaunay triangulation (the paper's blend)", ...).
std::string interpolation_name(ViewInterpolation v);

// Number formatting for the page: `digits` significant digits, no "-0".
std::string num(double x, int digits = 4);

}  // namespace lfm

namespace lfm {

// Pictures (explain_figures.cpp): 8-bit PNGs of the stages' numbers at their natural size (one
// pixel per texel, matrix entry, view cell or photograph pixel); the page scales them up with
// nearest-neighbour filtering, so what is seen is what was computed.
struct PictureFile {
  std::string file;  // relative to the page: img/NAME.png
  int width = 0, height = 0;
};
class Pictures {
 public:
  // Pictures go to page_dir/img/SUB/ (SUB empty: page_dir/img/).
  explicit Pictures(std::filesystem::path page_dir, std::string sub = "")
      : dir_(std::move(page_dir)), sub_(std::move(sub)) {}
  PictureFile add(const std::string& name, const ImageU8& image);
  int count() const { return count_; }

 private:
  std::filesystem::path dir_;
  std::string sub_;
  int count_ = 0;
};

ImageU8 crop_picture(const ImageU8& image, const std::array<int, 4>& rect);
// A normalized triangle's texels (texel-major RGB, resampling.h order) as an S x S RGBA image:
// texel (i, j) at column i, row j counted from the bottom (corner 0 bottom left, corner 1
// bottom right, corner 2 top left); texels outside the triangle transparent. gain multiplies.
ImageU8 texture_picture(const float* rgb, int size, double gain = 1);
// Signed values (per texel, 3 channels) the same way: 128 + 127 v / scale per channel (grey is
// 0), or 255 v / scale when non_negative.
ImageU8 signed_texture_picture(const std::vector<std::array<double, 3>>& v, int size, double scale,
                               bool non_negative);
// View-map cells (per used cell, in used_view_cells order) as an N x N image, row y counted
// from the bottom (y = -1 at the bottom, as the view map's axes); unused cells dark.
ImageU8 grid_picture(const std::vector<std::array<double, 3>>& v, int resolution, double scale,
                     bool signed_values);
// The light-field matrix: width = columns, height = rows, RGB of the three channels times gain.
ImageU8 matrix_picture(const LightFieldMatrix& m, double gain);
// Hat weight of `corner` over the texels of size class S, grey.
ImageU8 hat_picture(int corner, int size);
// |a - b| per channel times gain, over the whole image.
ImageU8 difference_picture(const ImageU8& a, const ImageU8& b, int gain);
// A masked copy: pixels outside `mask` dimmed to a quarter (the photograph around D).
ImageU8 dim_outside(const ImageU8& image, const std::vector<std::uint8_t>& mask);

// Step 1's numbers: the texel's surface point P, the page camera's direction from P in the
// triangle's frame (its face normal z, x by GenVerInfo's tangent rule: the frame a
// triangle-centred view map uses), its angles, and the view-map point of that camera at the
// matrix's vertex (what the vertex-centred view map is indexed by).
struct LightFieldParameters {
  Eigen::Vector3d x = Eigen::Vector3d::UnitX(), y = Eigen::Vector3d::UnitY(), z = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d point = Eigen::Vector3d::Zero(), local = Eigen::Vector3d::UnitZ();
  double r = 0, s = 0, theta_deg = 0, phi_deg = 0, distance = 0;
  Eigen::Vector2d view_map_xy = Eigen::Vector2d::Zero();
};
LightFieldParameters light_field_parameters(const ExplainData& d);

// Drawings (explain_svg.cpp): inline SVG from the stages' numbers.
// Step 1: the drawing from every direction the keys reach (one shown, the others class "off"):
// kDiagramYawSteps steps of kDiagramYawStep degrees either way about the normal, and
// kDiagramPitchSteps of kDiagramPitchStep up and down (about 3 KB of page each).
inline constexpr int kDiagramYawSteps = 4, kDiagramPitchSteps = 2;
inline constexpr double kDiagramYawStep = 20, kDiagramPitchStep = 12;
std::string svg_parameters(const ExplainData& d);       // step 1
std::string svg_parameters_at(const ExplainData& d, int yaw, int pitch);
std::string svg_wireframe(const ExplainData& d);        // step 2: the model, T blinking
std::string svg_rig(const ExplainData& d);              // step 2: the cameras that see T
std::string svg_view_map(const ExplainData& d, int stage);  // step 4: 0 points, 1 Delaunay, 2 grid
std::string svg_cell_picker(const ExplainData& d);      // step 5: the grid, a cell per column
std::string svg_matrix_overlay(const ExplainData& d);   // step 5: row and column highlight
std::string svg_spectrum(const ExplainData& d);         // step 6: singular values
std::string svg_trace(const ExplainData& d);            // step 6: nmf error / power estimates
std::string mesh_json(const ExplainData& d);            // the wireframe script's data

// <img> of a picture shown `scale` times its natural size (nearest-neighbour).
std::string img_html(const PictureFile& p, double scale, const std::string& alt, const std::string& attrs = "",
                     const std::string& extra_class = "");

// The page (explain_page.cpp, explain_steps_early.cpp, explain_steps_late.cpp).
inline constexpr int kExplainStepCount = 9;
extern const char* const kExplainCss;
extern const char* const kExplainScript;
const char* explain_step_title(int step);  // 1-based
// The inside of a step's section (figures, captions, numbers); steps 1-5 and 6-9.
std::string explain_step_early(int step, const ExplainData& d, Pictures& pictures);
std::string explain_step_late(int step, const ExplainData& d, Pictures& pictures);
// Step 6's grid for the learner's own matrix (explain_learner.cpp) and its script.
std::string learner_html(const ExplainData& d);
extern const char* const kLearnerScript;
// A figure: content, then a caption and the stage that made it.
std::string figure_html(const std::string& content, const std::string& caption, const std::string& stage,
                        const std::string& attrs = "");

}  // namespace lfm
