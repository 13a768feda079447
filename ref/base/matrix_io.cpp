// Reader and writer of the small text matrix format (see matrix_io.h).
#include "ref/base/matrix_io.h"

#include "ref/base/files.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace lfm {

namespace {
[[noreturn]] void fail(std::string_view name, size_t line, const std::string& what) {
  std::ostringstream os;
  os << name << ":" << line << ": " << what;
  throw std::invalid_argument(os.str());
}
}  // namespace

Eigen::MatrixXd parse_matrix_text(std::string_view text, std::string_view name) {
  std::vector<double> values;
  size_t cols = 0, rows = 0, first_line = 0, line_no = 0;
  size_t pos = 0;
  while (pos <= text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (size_t hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    size_t count = 0, i = 0;
    while (i < line.size()) {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
      if (i >= line.size()) break;
      size_t j = i;
      while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
      const std::string_view tok = line.substr(i, j - i);
      ++count;
      double v = 0;
      // from_chars rejects a leading '+'; accept it, people write it.
      std::string_view num = tok.size() > 1 && tok[0] == '+' ? tok.substr(1) : tok;
      auto [p, ec] = std::from_chars(num.data(), num.data() + num.size(), v);
      if (ec == std::errc::result_out_of_range)
        fail(name, line_no, "entry " + std::to_string(count) + " '" + std::string(tok) +
                                "' is out of the range of a double: rescale the data");
      if (ec != std::errc() || p != num.data() + num.size())
        fail(name, line_no, "entry " + std::to_string(count) + " '" + std::string(tok) +
                                "' is not a number (entries are decimal numbers separated by "
                                "spaces; '#' starts a comment)");
      if (!std::isfinite(v))
        fail(name, line_no, "entry " + std::to_string(count) + " is '" + std::string(tok) +
                                "': NaN and Inf are not allowed, every entry must be finite");
      values.push_back(v);
      i = j;
    }
    if (count == 0) continue;
    if (rows == 0) {
      cols = count;
      first_line = line_no;
    } else if (count != cols) {
      fail(name, line_no, "row " + std::to_string(rows + 1) + " has " + std::to_string(count) +
                              " entries but row 1 (line " + std::to_string(first_line) +
                              ") has " + std::to_string(cols) +
                              ": every row needs the same number of entries");
    }
    ++rows;
    if (end == text.size()) break;
  }
  if (rows == 0)
    throw std::invalid_argument(std::string(name) +
                                ": no matrix rows (only blank lines or '#' comments): write one "
                                "row of numbers per line");
  Eigen::MatrixXd m(rows, cols);
  for (size_t r = 0; r < rows; ++r)
    for (size_t c = 0; c < cols; ++c) m(r, c) = values[r * cols + c];
  return m;
}

Eigen::MatrixXd read_matrix_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw std::invalid_argument(path.string() + ": cannot open the matrix file (check the path)");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_matrix_text(ss.str(), path.string());
}

void write_matrix_text(const std::filesystem::path& path, const Eigen::MatrixXd& m,
                       std::string_view comment) {
  std::ostringstream os;
  std::istringstream cs{std::string(comment)};
  for (std::string line; std::getline(cs, line);) os << "# " << line << "\n";
  char buf[32];
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      if (!std::isfinite(m(i, j)))
        throw std::invalid_argument(path.string() + ": refusing to write the non-finite entry (" +
                                    std::to_string(i + 1) + ", " + std::to_string(j + 1) + ")");
      std::snprintf(buf, sizeof buf, "%.17g", m(i, j));
      os << (j ? " " : "") << buf;
    }
    os << "\n";
  }
  write_file_atomic(path, os.str());
}

std::string format_value(double x, int digits) {
  const double r = std::nearbyint(x);
  if (std::abs(x) < 1e15 && std::abs(x - r) <= kIntegerPrintTol * std::max(1.0, std::abs(x))) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(r));
    return buf;
  }
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  return buf;
}

}  // namespace lfm
