// `lfm chart DIR`: the charts of a sweep (DIR/sweep.csv) and of its stability map
// (DIR/stability.json), drawn by gnuplot (base/chart.h) as SVG and PNG into DIR:
//   pareto_frame_time  frame time (exact rasterizer) against interior PSNR, the front marked
//   pareto_bytes       bundle bytes against interior PSNR, the front marked
//   psnr_rank          interior PSNR against rank, a line per method and view resolution
//   adaptive           bytes against interior PSNR: rank-target rows against fixed-rank rows
//   compression        two panels, file bytes and GPU texture bytes (RGBA8, or BC1 blocks)
//                      against interior PSNR: every row a point coloured by its compression
//                      (shape: its order), one Pareto front over all of
//                      them (only when some row is compressed)
//   stability          the factorization stability map: a mark per (matrix, method, rank)
// The front's settings are labelled; the knee (sweep.h kKneeSlopeFraction) is ringed.
#pragma once

#include "ref/base/chart.h"
#include "ref/studies/sweep.h"

#include <nlohmann/json_fwd.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace lfm {

// The same colour for a method in every chart, and for a compression kind (none, VQ, BC1,
// VQ + BC1) in the compression chart.
std::string method_color(const std::string& method);
std::string compression_color(const std::string& compression);

struct NamedChart {
  std::string name;  // file stem
  Chart chart;
  ChartStyle style;
};

// The sweep's charts (those with something to draw: no adaptive chart without target rows).
std::vector<NamedChart> sweep_charts(const std::vector<SweepRow>& rows, const std::string& case_name);
// The stability map from stability.json's contents (stability.h stability_json).
NamedChart stability_chart(const nlohmann::json& stability);

struct ChartFiles {
  std::vector<std::filesystem::path> files;  // every SVG and PNG written
  std::vector<SweepRow> rows;
};
// Reads DIR/sweep.csv (and DIR/stability.json when present) and writes every chart as
// DIR/NAME.svg and DIR/NAME.png. Throws std::runtime_error naming the file.
ChartFiles write_sweep_charts(const std::filesystem::path& dir);

}  // namespace lfm
