// Stage CheckResampling: validates what resampling produced, apart from producing it (the
// checker recomputes what it verifies with its own loops, in double).
//
// Checks, each counted; the result is ok only when every one holds:
//  1. textures: size is one of the size classes and follows the size class rule for the
//     recorded longest edge; every sample finite and inside the recorded value range.
//  2. hat weights: for every size class, every texel's three hat weights lie in [0, 1] and sum
//     to 1 within kHatSumTolerance.
//  3. weighted parts: for every triangle and view, the three hat-weighted parts (as the
//     vertex-centred rows weight them, in float) sum back to the texture within
//     kPartSumTolerance (relative).
//  4. view maps: views ascending and seeing every triangle of the owner's ring (or the
//     triangle); points finite and in the unit disk (kDiskTolerance); the fallback agrees with
//     the number of distinct points; used cells are exactly the grid's disk cells (none when
//     there is no view); blends use existing slots with weights summing to 1
//     (kBlendSumTolerance): three slots with weights >= 0, or (interpolation mls, counted
//     as the map's cells_mls, only inside the hull) kMlsNeighbours distinct slots.
//  5. matrices: each owner's matrix (assembled, or read from matrices/ when the folder holds
//     them) has the right shape (rows: its ring's texels; columns: its used cells), the row
//     and column maps, finite entries inside the value range (widened by an MLS blend's
//     negative weights: n (hi - lo) on each side for negative part n), and every entry equal to
//     hat x blend recomputed in double within kMatrixTolerance (relative). Matrix files on disk
//     must equal the assembled matrices bit for bit; texture files likewise.
//  6. owners: every owner either has a Delaunay view map or is listed in diagnostics.json
//     "fallback_owners" with its fallback and view count, and nothing else is listed.
#pragma once

#include "ref/resampling/resampling.h"

#include <nlohmann/json_fwd.hpp>

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace lfm {

// Three quotients k / (S - 1), each correctly rounded (half an ulp of 1 each), plus two
// roundings of their sum: 5 half-ulps of 1 = 5.6e-16; 1e-15 leaves a margin.
inline constexpr double kHatSumTolerance = 1e-15;
// Each weighted part is a float rounding of hat x sample (relative error 2^-24); their sum,
// formed in double, is within 3 x 2^-24 of the sample: 4 x FLT_EPSILON leaves a margin.
inline constexpr double kPartSumTolerance = 4 * 1.1920929e-07;
// Matrix entries are one float rounding of a double value: relative 2^-24, plus the double
// blend's own rounding; 2 x FLT_EPSILON.
inline constexpr double kMatrixTolerance = 2 * 1.1920929e-07;
// Barycentric weights are ratios of double cross products, renormalized: sum within 1e-12.
inline constexpr double kBlendSumTolerance = 1e-12;
// A unit direction's (x, y) has norm <= 1 up to double rounding of the normalization.
inline constexpr double kDiskTolerance = 1e-12;
// Failures listed in the report (the count is always complete).
inline constexpr std::size_t kMaxReportedFailures = 20;

struct CheckOptions {
  int threads = 1;
};

struct CheckReport {
  bool ok = false;
  std::string dir;
  int owners = 0;                   // matrices: vertices or triangles
  int owners_delaunay = 0;          // resampled on a Delaunay view map
  int owners_fallback = 0;          // resampled through a fallback (1, 2 or collinear views)
  int owners_without_views = 0;     // no view: an empty matrix, listed as a fallback
  std::array<int, kViewMapFallbackCount> fallback_counts{};  // indexed by ViewMapFallback
  int fallbacks(ViewMapFallback f) const { return fallback_counts[static_cast<int>(f)]; }
  std::size_t textures_checked = 0, samples_checked = 0;
  std::size_t matrices_checked = 0, matrix_entries_checked = 0;
  std::size_t matrix_files_checked = 0, texture_files_checked = 0;
  double max_part_sum_error = 0;    // relative, check 3
  double max_matrix_error = 0;      // relative, check 5
  std::size_t failure_count = 0;
  std::vector<std::string> failures;  // the first kMaxReportedFailures
  std::string summary() const;        // one line
};

// Checks a light field in memory (checks 1-5 without files).
CheckReport check_light_field(const ResampledLightField& lf, const CheckOptions& options = {});
// Checks a resampling output folder (resample_io.h): all of the above. Never throws for bad
// content: a missing or unreadable file is a failure in the report.
CheckReport CheckResampling(const std::filesystem::path& dir, const CheckOptions& options = {});

// `lfm check DIR --json`: {"dir", "ok", "owners", ..., "failures", "summary"} (README
// "lfm check DIR"); `dir` as given.
nlohmann::json check_report_json(const std::string& dir, const CheckReport& report);

}  // namespace lfm
