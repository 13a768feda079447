// The small text matrix format read by `lfm factor` (and written by write_matrix_text):
//   - one matrix row per line, entries separated by spaces or tabs;
//   - '#' starts a comment that runs to the end of the line; blank lines are ignored;
//   - every entry is a finite decimal number (std::from_chars syntax: 1, -2.5, 3e-7);
//   - every row has the same number of entries; at least one row.
// Errors name the file, the line (1-based) and the entry, and say what to do.
// Not read here yet: the matrices the resampling stage will write (that stage does not exist
// yet); when it does, its reader belongs beside this one and `lfm factor` will take either.
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <string>
#include <string_view>

namespace lfm {

// `name` is the file name used in error messages.
Eigen::MatrixXd parse_matrix_text(std::string_view text, std::string_view name);
Eigen::MatrixXd read_matrix_text(const std::filesystem::path& path);

// Writes `comment` (each line prefixed "# ") and the matrix with round-trip precision, to a
// temporary name first and then renamed, so a reader never sees half a file.
void write_matrix_text(const std::filesystem::path& path, const Eigen::MatrixXd& m,
                       std::string_view comment);

// Tolerance for printing a value as an integer: a value within this relative distance of an
// integer is one, as far as a hand-made integer matrix and its exact factorization go
// (double rounding in a K-term product is ~1e-15 relative; 1e-9 leaves a wide margin).
inline constexpr double kIntegerPrintTol = 1e-9;

// A value for people: an integer when within kIntegerPrintTol of one (and |x| < 1e15),
// otherwise `digits` significant digits. Never prints "-0".
std::string format_value(double x, int digits = 6);

}  // namespace lfm
