// View resampling (the view half of ResampleLF): the views of one vertex ring, as points of its
// view map, resampled onto a regular grid by barycentric blending on a 2D Delaunay triangulation
// (LFM paper, section 3.3 and figure 4; the view map is indexed by the (x, y) of the unit view
// direction in the vertex frame, section 3.2).
//
// Grid. The view map of resolution N covers [-1, 1]^2 with N x N cells; cell (i, j) (column i,
// row j, both 0-based, row 0 at y = -1) has index j * N + i and its centre at
//   x = -1 + (2 i + 1) / N,   y = -1 + (2 j + 1) / N.
// A cell is used when its centre lies in the closed unit disk (x^2 + y^2 <= 1); cells outside
// the disk are unused and never appear in a matrix (no view direction maps there).
//
// Blend rule for a used cell with centre c, given the distinct view points p_k:
//  - Delaunay (3 or more distinct points, not all collinear): c inside the convex hull (or on
//    it) gets the barycentric weights of the Delaunay triangle containing it (CGAL's
//    Delaunay_triangulation_2, exact predicates); a cell outside the hull gets the linear blend
//    of the two end points of the hull edge nearest to c, at the point of that edge nearest to
//    c (ties: the hull edge whose (first, second) view-slot pair is smallest, with the edge's
//    slots in counter-clockwise hull order, so the rule does not depend on where CGAL's
//    circulator starts). Barycentric interpolation reproduces functions linear in (x, y) exactly inside
//    the hull; outside it, the light field is extended constant along the normal to the hull.
//  - Fallbacks (a normal situation on real data: views only from one side, few photographs):
//    no_views     no view sees the whole ring: the map has no used cell (a matrix with zero
//                 columns); the renderer has no data for the ring.
//    single_view  one distinct point: every used cell takes that view with weight 1.
//    two_views    two distinct points: the segment rule below.
//    collinear    3 or more distinct points on one line: the segment rule below.
//    Segment rule: the points are ordered along their line; c is projected onto the line,
//    clamped to the extreme points, and blended linearly between the two neighbouring points.
//  - Points that coincide exactly with an earlier point (same view direction to the last bit)
//    are dropped: the earlier (lower view index) point keeps the cell; counted in
//    duplicate_views.
// Each blend holds three view slots (indices into ViewMap::views) with weights summing to 1;
// unused slots carry weight 0 and repeat slot 0, so every blend can be evaluated the same way.
//
// Does not implement: visibility weighting of views, the paper's optional view-map
// reparameterizations, blending across vertex rings.
#pragma once

#include <Eigen/Core>

#include <array>
#include <string>
#include <string_view>
#include <vector>

namespace lfm {

// View-map resolutions the project supports (the paper's view maps are 32 x 32).
inline constexpr std::array<int, 3> kViewResolutions = {8, 16, 32};
inline constexpr int kDefaultViewResolution = 32;

// Resolution per owner (`--view-res auto`): instead of one N for every map, each owner's map
// gets the N its views can fill. The views' spacing d on the map is the median, over the
// distinct points, of each point's distance to its nearest other point (for an even count the
// mean of the two middle values; a lattice of spacing h gives h, and clustered or nearly
// collinear points are measured along where they are). A grid resolves a piecewise-linear
// blend of points spaced d when its cells are at most d / kViewCellsPerSpacing wide (two cells
// per spacing: the sampling theorem's two samples per period), so N is the smallest of
// kViewResolutions with 2 / N <= d / kViewCellsPerSpacing, else the largest. The fallback for
// a barely visible owner: one distinct view makes a constant map, stored as the one cell of a
// 1 x 1 grid (kSingleViewResolution; its centre (0, 0) is in the disk, so the map has one used
// cell and the owner's matrix one column). An owner without views gets kSingleViewResolution
// too and has no used cell (rank 0: the bundle stores nothing for it).
inline constexpr int kViewResolutionAuto = -1;
inline constexpr int kSingleViewResolution = 1;
inline constexpr double kViewCellsPerSpacing = 2.0;

enum class ViewMapFallback { delaunay = 0, no_views = 1, single_view = 2, two_views = 3, collinear = 4 };
inline constexpr int kViewMapFallbackCount = 5;
std::string_view to_string(ViewMapFallback f);  // "delaunay", "no_views", "single_view", ...
// Throws std::invalid_argument naming the accepted spellings.
ViewMapFallback view_map_fallback_from_string(std::string_view s);

// The blend of one used cell: value = sum_k weight[k] * value_of_view(slot[k]).
struct CellBlend {
  std::array<int, 3> slot{0, 0, 0};       // indices into ViewMap::views
  std::array<double, 3> weight{0, 0, 0};  // >= 0, sum 1 (to double rounding)
};

struct ViewMap {
  int resolution = 0;                   // N
  ViewMapFallback fallback = ViewMapFallback::no_views;
  std::vector<int> views;               // global view (photograph) indices, ascending
  std::vector<Eigen::Vector2d> points;  // the view-map point of each view
  std::vector<int> cells;               // used cell indices (j * N + i), ascending
  std::vector<CellBlend> blends;        // one per used cell, same order as `cells`
  int duplicate_views = 0;              // views whose point repeats an earlier one
  int cells_inside_hull = 0;            // Delaunay only: cells blended inside the hull
  int cells_outside_hull = 0;           // cells filled by the outside-hull or segment rule
};

// Centre of cell `cell` of an N x N grid, and whether it is used (closed unit disk).
Eigen::Vector2d view_cell_center(int cell, int resolution);
bool view_cell_used(int cell, int resolution);
// The used cells of an N x N grid, ascending (the column order of every light-field matrix).
std::vector<int> used_view_cells(int resolution);

// Validates N (one of kViewResolutions); throws std::invalid_argument otherwise.
void check_view_resolution(int resolution);
// The same, also accepting kViewResolutionAuto (what `--view-res` takes).
void check_view_resolution_option(int resolution);
// Validates the N of one map: one of kViewResolutions or kSingleViewResolution.
void check_map_resolution(int resolution);
// "8", "16", "32", or "auto" for kViewResolutionAuto.
std::string view_resolution_name(int resolution);
// For text reports: "16x16", or "per vertex" for kViewResolutionAuto.
std::string view_resolution_label(int resolution);
// Parses what view_resolution_name writes; throws std::invalid_argument naming the choices.
int view_resolution_from_string(std::string_view s);

// The views' spacing on the map (the rule above): 0 for fewer than two distinct points.
double view_spacing(const std::vector<Eigen::Vector2d>& points);
// The rule above: the resolution of a map with these view points.
int choose_view_resolution(const std::vector<Eigen::Vector2d>& points);

// Builds the view map of one vertex (or triangle): `views` are global view indices
// (ascending), `points` their view-map coordinates (finite, in the unit disk up to rounding).
// Throws std::invalid_argument on a size mismatch or a non-finite point.
// `resolution` is checked with check_map_resolution; kViewResolutionAuto chooses it
// (choose_view_resolution).
ViewMap build_view_map(const std::vector<int>& views, const std::vector<Eigen::Vector2d>& points,
                       int resolution);

// Evaluates a blend of per-slot values (tests and the checker use it).
inline double blend_value(const CellBlend& b, const std::vector<double>& slot_values) {
  return b.weight[0] * slot_values[b.slot[0]] + b.weight[1] * slot_values[b.slot[1]] +
         b.weight[2] * slot_values[b.slot[2]];
}

// The Delaunay triangles of a view map's points (indices into `points`, each triple ascending
// by CGAL's face order, the list sorted), as the stage triangulates them: the distinct points
// in ascending slot order (a point bit-identical to an earlier one dropped), the same kernel.
// Empty when fewer than 3 distinct points or all collinear. For pictures (lfm explain) and
// tests; ResampleLF uses the triangulation itself for its cell blends.
std::vector<std::array<int, 3>> view_map_delaunay(const std::vector<Eigen::Vector2d>& points);

}  // namespace lfm
